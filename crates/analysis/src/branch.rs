//! Limit-cycle branches from the Hopf points: start on the square-root law, follow by
//! pseudo-arclength continuation, classify stability and bifurcations on the way.

use super::continuation::{correct_fixed, correct_fixed_last, follow, CurvePoint, Settings};
use super::harmonic::{floquet_multipliers, FourierOrbit, HarmonicBalance};
use super::shooting::{orbit_amplitudes, Shooting};
use super::{check_speed_range, AnalysisError};
use nalgebra::{Complex, DVector, Matrix3};
use shimmy_core::onset::{count_unstable, hopf_points, linearise, Criticality, HopfPoint};
use shimmy_core::params::{Parameters, TyreKind};
use shimmy_core::tyre::{LoadDependence, Memory};
use std::f64::consts::PI;

type C64 = Complex<f64>;

/// A bifurcation of the cycle detected between two consecutive points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// The branch leaves the equilibrium.
    Hopf,
    /// Turning point in speed (saddle-node of cycles): a real multiplier crosses +1.
    Fold,
    /// A real multiplier crosses −1.
    PeriodDoubling,
    /// A complex pair of multipliers crosses the unit circle (Neimark–Sacker).
    Torus,
}

impl Event {
    pub fn as_str(self) -> &'static str {
        match self {
            Event::Hopf => "hopf",
            Event::Fold => "fold",
            Event::PeriodDoubling => "period-doubling",
            Event::Torus => "torus",
        }
    }
}

/// One periodic orbit on a branch.
#[derive(Debug, Clone)]
pub struct OrbitPoint {
    pub speed: f64,
    /// Half peak-to-peak of ψ (rad) and of y₁ (m).
    pub amplitude_psi: f64,
    pub amplitude_y: f64,
    pub period: f64,
    pub stable: bool,
    /// Nontrivial Floquet multipliers, largest modulus first (the trivial 1 removed).
    pub multipliers: Vec<C64>,
    /// A bifurcation between the previous point and this one.
    pub event: Option<Event>,
    /// Somieski: the shooting start state (ψ₀, ψ̇₀ = 0, y₀) with ψ₀ a maximum.
    pub start: Option<[f64; 3]>,
    /// von Schlippe: the Fourier representation.
    pub fourier: Option<FourierOrbit>,
}

impl OrbitPoint {
    pub fn max_multiplier(&self) -> f64 {
        self.multipliers.first().map_or(0.0, |m| m.norm())
    }
}

/// A branch of cycles born at one Hopf point.
#[derive(Debug, Clone)]
pub struct Branch {
    pub hopf: HopfPoint,
    pub points: Vec<OrbitPoint>,
    pub method: &'static str,
}

/// A segment of the straight-running equilibrium with constant stability.
#[derive(Debug, Clone, Copy)]
pub struct EquilibriumSegment {
    pub from: f64,
    pub to: f64,
    pub stable: bool,
}

/// Everything the bifurcation diagram shows.
#[derive(Debug, Clone)]
pub struct Diagram {
    pub tyre: TyreKind,
    pub load: f64,
    pub range: (f64, f64),
    pub hopf: Vec<HopfPoint>,
    pub equilibrium: Vec<EquilibriumSegment>,
    pub branches: Vec<Branch>,
    /// Remarks for the user (degenerate Hopf points, branches stopped early...).
    pub notes: Vec<String>,
}

/// Branches followed per diagram (one per Hopf point, lowest speeds first).
pub const MAX_BRANCHES: usize = 4;

/// Options of the continuation.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Harmonics kept by the harmonic balance (von Schlippe).
    pub harmonics: usize,
    /// Largest arclength step in the scaled unknowns.
    pub max_step: f64,
    pub max_points: usize,
    /// Largest ψ half-amplitude followed (rad).
    pub max_amplitude: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            harmonics: 12,
            max_step: 0.08,
            max_points: 400,
            max_amplitude: 3.0,
        }
    }
}

/// The critical eigenvector of Δ(iω) at the Hopf point, scaled so its ψ entry is 1.
fn hopf_mode(p: &Parameters, load: f64, h: &HopfPoint) -> Result<[C64; 3], AnalysisError> {
    let lin = linearise(p, h.speed, load)?;
    let m = lin.characteristic_matrix(C64::new(0.0, h.omega));
    let cross = |a: &[C64; 3], b: &[C64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let norm = |v: &[C64; 3]| v.iter().map(|c| c.norm_sqr()).sum::<f64>();
    let mut best = cross(&m[0], &m[1]);
    for c in [cross(&m[0], &m[2]), cross(&m[1], &m[2])] {
        if norm(&c) > norm(&best) {
            best = c;
        }
    }
    if best[0].norm() == 0.0 {
        return Err(AnalysisError::NoConvergence(
            "critical mode has no yaw component".into(),
        ));
    }
    let q0 = best[0];
    Ok([C64::new(1.0, 0.0), best[1] / q0, best[2] / q0])
}

/// Stability segments of the equilibrium over the range, split at the Hopf speeds.
fn equilibrium_segments(
    p: &Parameters,
    load: f64,
    range: (f64, f64),
    hopf: &[HopfPoint],
) -> Result<Vec<EquilibriumSegment>, AnalysisError> {
    let mut out = Vec::new();
    let mut from = range.0;
    let mut unstable = match hopf.first() {
        Some(h) => h.unstable_below,
        None => count_unstable(&linearise(p, 0.5 * (range.0 + range.1), load)?).unstable,
    };
    for h in hopf {
        out.push(EquilibriumSegment {
            from,
            to: h.speed,
            stable: unstable == 0,
        });
        from = h.speed;
        unstable = h.unstable_above;
    }
    out.push(EquilibriumSegment {
        from,
        to: range.1,
        stable: unstable == 0,
    });
    Ok(out)
}

/// The bifurcation diagram over a speed range: equilibrium stability, Hopf points, and
/// the cycle branch of every non-degenerate Hopf point in the range.
pub fn bifurcation_diagram(
    p: &Parameters,
    load: f64,
    range: (f64, f64),
    options: &Options,
) -> Result<Diagram, AnalysisError> {
    check_speed_range(range.0, range.1)?;
    p.validate()?;
    let hopf = hopf_points(p, load, range)?;
    let equilibrium = equilibrium_segments(p, load, range, &hopf)?;
    let mut notes = Vec::new();
    let mut branches = Vec::new();
    for (i, h) in hopf.iter().enumerate() {
        if i >= MAX_BRANCHES {
            notes.push(format!(
                "{} more Hopf points above {:.3} m/s: only the branches of the first {MAX_BRANCHES} are followed (narrow the speed range to see the others)",
                hopf.len() - MAX_BRANCHES,
                h.speed
            ));
            break;
        }
        if h.criticality == Criticality::Degenerate || h.branch_side == 0 {
            notes.push(format!(
                "Hopf point at {:.4} m/s is degenerate (first Lyapunov coefficient zero: the \
                 model is linear at this order): no isolated limit cycle is born there; \
                 above onset the oscillation grows without bound",
                h.speed
            ));
            continue;
        }
        let branch = cycle_branch(p, load, range, h, options);
        match branch {
            Ok(b) => {
                if let Some(pt) = b.points.iter().find(|pt| pt.amplitude_psi > 0.5) {
                    notes.push(format!(
                        "from {:.1} m/s the yaw amplitude exceeds 0.5 rad ({:.0} deg): the \
                         small-angle tyre kinematics of the model no longer hold there",
                        pt.speed,
                        pt.amplitude_psi.to_degrees()
                    ));
                }
                let tail = b
                    .points
                    .iter()
                    .filter_map(|pt| pt.fourier.as_ref().map(FourierOrbit::tail))
                    .fold(0.0, f64::max);
                if tail > 1e-6 {
                    notes.push(format!(
                        "harmonic balance truncation: the last harmonics reach {tail:.1e} of the \
                         largest; raise --harmonics"
                    ));
                }
                branches.push(b)
            }
            Err(e) => notes.push(format!(
                "branch from the Hopf point at {:.4} m/s could not be followed: {e}",
                h.speed
            )),
        }
    }
    Ok(Diagram {
        tyre: p.tyre,
        load,
        range,
        hopf,
        equilibrium,
        branches,
        notes,
    })
}

/// Marks events between consecutive points and returns the classified points.
fn classify(points: &mut [OrbitPoint], tangent_speed: &[f64]) {
    for i in 1..points.len() {
        let (a, b) = (&points[i - 1], &points[i]);
        let real_below = |pt: &OrbitPoint| {
            pt.multipliers
                .iter()
                .filter(|m| m.im.abs() <= 1e-9 * m.norm().max(1.0) && m.re < -1.0)
                .count()
        };
        let complex_out = |pt: &OrbitPoint| {
            pt.multipliers
                .iter()
                .filter(|m| m.im.abs() > 1e-9 * m.norm().max(1.0) && m.norm() > 1.0)
                .count()
        };
        let fold = tangent_speed
            .get(i - 1)
            .zip(tangent_speed.get(i))
            .is_some_and(|(s0, s1)| s0 * s1 < 0.0);
        let event = if fold {
            Some(Event::Fold)
        } else if real_below(a) != real_below(b) {
            Some(Event::PeriodDoubling)
        } else if complex_out(a) != complex_out(b) {
            Some(Event::Torus)
        } else if a.stable != b.stable {
            // A real multiplier through +1 without a turn in V: a branch point of cycles;
            // reported as a fold of stability.
            Some(Event::Fold)
        } else {
            None
        };
        points[i].event = event;
    }
}

fn hopf_origin(h: &HopfPoint, stable: bool) -> OrbitPoint {
    OrbitPoint {
        speed: h.speed,
        amplitude_psi: 0.0,
        amplitude_y: 0.0,
        period: 2.0 * PI / h.omega,
        stable,
        multipliers: vec![C64::new(1.0, 0.0)],
        event: Some(Event::Hopf),
        start: None,
        fourier: None,
    }
}

/// Distance from the Hopf speed of the first computed cycle (relative).
const START_OFFSET: f64 = 2e-3;

/// The branch of cycles from Hopf point `h`, by the method the tyre's capabilities
/// admit: shooting for an ODE, harmonic balance for a linear tyre with a delay.
fn cycle_branch(
    p: &Parameters,
    load: f64,
    range: (f64, f64),
    h: &HopfPoint,
    options: &Options,
) -> Result<Branch, AnalysisError> {
    let capabilities = p.tyre.capabilities();
    match capabilities.memory {
        Memory::None => shooting_branch(p, load, range, h, options),
        Memory::TransportDelay if capabilities.linear_loads => {
            harmonic_balance_branch(p, load, range, h, options)
        }
        Memory::TransportDelay => Err(AnalysisError::Invalid(format!(
            "the {} tyre has a memory and nonlinear loads: no periodic-orbit method here \
             handles that combination (use a speed sweep of simulations)",
            p.tyre
        ))),
    }
}

/// The two nontrivial Floquet multipliers of monodromy matrix `m`, largest first.
fn nontrivial_multipliers(sh: &Shooting, m: &Matrix3<f64>, period: f64, speed: f64) -> Vec<C64> {
    let p = &sh.params;
    let mut mult = match p.tyre.capabilities().loads_depend_on {
        LoadDependence::FrontDeflectionOnly => {
            // det M is exact by Liouville (the trace of the Jacobian,
            // −(c + c_d)/I_z − V/σ, does not depend on the state, kinks included); with
            // the trivial multiplier 1 the two others are the roots of
            // μ² − (tr M − 1)μ + det M.
            let damping = p.c + p.tyre_damping_coefficient(speed, sh.load);
            let det = ((-damping / p.iz - speed / p.sigma) * period).exp();
            let sum = m.trace() - 1.0;
            let disc = C64::new(sum * sum - 4.0 * det, 0.0).sqrt();
            vec![
                (C64::new(sum, 0.0) + disc) * 0.5,
                (C64::new(sum, 0.0) - disc) * 0.5,
            ]
        }
        LoadDependence::General => {
            let mut all: Vec<C64> = m.complex_eigenvalues().iter().copied().collect();
            if let Some((i, _)) = all
                .iter()
                .enumerate()
                .min_by(|a, b| (a.1 - 1.0).norm().total_cmp(&(b.1 - 1.0).norm()))
            {
                all.remove(i);
            }
            all
        }
    };
    mult.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    mult
}

fn shooting_point(sh: &Shooting, z: &DVector<f64>) -> Result<OrbitPoint, AnalysisError> {
    let (x0, period, speed) = sh.unpack(z);
    let (m, _) = sh.monodromy(x0, period, speed)?;
    let mult = nontrivial_multipliers(sh, &m, period, speed);
    let p = &sh.params;
    let (amplitude_psi, amplitude_y) = orbit_amplitudes(p, sh.load, speed, x0, period, 64)?;
    let stable = mult[0].norm() < 1.0;
    Ok(OrbitPoint {
        speed,
        amplitude_psi,
        amplitude_y,
        period,
        stable,
        multipliers: mult,
        event: None,
        start: Some(x0),
        fourier: None,
    })
}

fn in_range(v: f64, range: (f64, f64)) -> bool {
    v >= range.0 && v <= range.1
}

fn shooting_branch(
    p: &Parameters,
    load: f64,
    range: (f64, f64),
    h: &HopfPoint,
    options: &Options,
) -> Result<Branch, AnalysisError> {
    let q = hopf_mode(p, load, h)?;
    let side = h.branch_side as f64;
    let v1 = h.speed * (1.0 + side * START_OFFSET);
    let delta = (v1 - h.speed).abs();
    let amp = h.amplitude_coefficient.0 * delta.sqrt();
    let period = 2.0 * PI / h.omega;
    let sh = Shooting::new(p, load, period, h.speed);
    let z_guess = sh.pack(amp, amp * q[2].re, period, v1);
    let settings = Settings {
        max_step: options.max_step,
        initial_step: 0.01,
        ..Settings::default()
    };
    // Amplitude held, speed free: Newton cannot fall onto the equilibrium.
    let (z0, j0, _) = correct_fixed(&sh, z_guess, 0, &settings)?;
    if z0[0] < 0.2 * amp || !in_range(sh.unpack(&z0).2, range) {
        return Err(AnalysisError::NoConvergence(
            "the first cycle collapsed onto the equilibrium".into(),
        ));
    }
    run_branch(
        &sh,
        z0,
        j0,
        side,
        range,
        &settings,
        options,
        h,
        "shooting",
        |z| shooting_point(&sh, z),
        |z| sh.unpack(z).2,
        |z| z[0].abs(),
    )
}

#[allow(clippy::too_many_arguments)]
fn run_branch<C: super::continuation::Curve>(
    curve: &C,
    z0: DVector<f64>,
    j0: nalgebra::DMatrix<f64>,
    side: f64,
    range: (f64, f64),
    settings: &Settings,
    options: &Options,
    h: &HopfPoint,
    method: &'static str,
    point_at: impl Fn(&DVector<f64>) -> Result<OrbitPoint, AnalysisError>,
    speed_of: impl Fn(&DVector<f64>) -> f64,
    size_of: impl Fn(&DVector<f64>) -> f64,
) -> Result<Branch, AnalysisError> {
    let n = z0.len();
    let mut direction = DVector::zeros(n);
    direction[n - 1] = side;
    let first = point_at(&z0)?;
    let mut points = vec![hopf_origin(h, first.stable), first];
    let mut tangent_speed = vec![side, side];
    let mut outside: Option<CurvePoint> = None;
    let curve_points = follow(
        curve,
        z0,
        j0,
        &direction,
        settings,
        options.max_points,
        |pt| {
            let v = speed_of(&pt.z);
            if !in_range(v, range) || size_of(&pt.z) > options.max_amplitude {
                outside = Some(pt.clone());
                return false;
            }
            true
        },
    )?;
    for cp in &curve_points {
        if outside.as_ref().is_some_and(|o| o.z == cp.z) {
            break;
        }
        let mut pt = point_at(&cp.z)?;
        pt.event = None;
        points.push(pt);
        tangent_speed.push(cp.tangent[n - 1]);
    }
    // End exactly on the range boundary when the branch left through it.
    if let Some(o) = &outside {
        let v = speed_of(&o.z);
        if !in_range(v, range) {
            let target = if v > range.1 { range.1 } else { range.0 };
            let mut z = o.z.clone();
            z[n - 1] *= target / v;
            if let Ok((z, _, _)) = correct_fixed_last(curve, z, settings) {
                if let Ok(mut pt) = point_at(&z) {
                    let sign = tangent_speed.last().copied().unwrap_or(side);
                    pt.speed = target;
                    points.push(pt);
                    tangent_speed.push(sign);
                }
            }
        }
    }
    classify(&mut points[1..], &tangent_speed[1..]);
    Ok(Branch {
        hopf: *h,
        points,
        method,
    })
}

fn harmonic_balance_point(
    hb: &HarmonicBalance,
    z: &DVector<f64>,
) -> Result<OrbitPoint, AnalysisError> {
    let orbit = hb.orbit(z)?;
    let mut mult = floquet_multipliers(&hb.params, hb.load, &orbit)?;
    // Drop the trivial multiplier: the one closest to 1.
    if let Some((i, _)) = mult
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - 1.0).norm().total_cmp(&(b.1 - 1.0).norm()))
    {
        mult.remove(i);
    }
    let (ap, ay) = orbit.amplitudes();
    let stable = mult.first().is_none_or(|m| m.norm() < 1.0);
    Ok(OrbitPoint {
        speed: orbit.speed,
        amplitude_psi: ap,
        amplitude_y: ay,
        period: orbit.period(),
        stable,
        multipliers: mult,
        event: None,
        start: None,
        fourier: Some(orbit),
    })
}

fn harmonic_balance_branch(
    p: &Parameters,
    load: f64,
    range: (f64, f64),
    h: &HopfPoint,
    options: &Options,
) -> Result<Branch, AnalysisError> {
    let side = h.branch_side as f64;
    let v1 = h.speed * (1.0 + side * START_OFFSET);
    let delta = (v1 - h.speed).abs();
    let amp = h.amplitude_coefficient.0 * delta.sqrt();
    let hb = HarmonicBalance::new(p, load, options.harmonics.max(3), h.omega, h.speed);
    let mut psi = vec![C64::new(0.0, 0.0); options.harmonics.max(3) + 1];
    psi[1] = C64::new(0.5 * amp, 0.0);
    let z_guess = hb.pack(&psi, h.omega, v1);
    let settings = Settings {
        max_step: options.max_step,
        initial_step: 0.01,
        tolerance: 1e-10,
        ..Settings::default()
    };
    let (z0, j0, _) = correct_fixed(&hb, z_guess, 1, &settings)?;
    if z0[1].abs() < 0.1 * amp {
        return Err(AnalysisError::NoConvergence(
            "the first cycle collapsed onto the equilibrium".into(),
        ));
    }
    run_branch(
        &hb,
        z0,
        j0,
        side,
        range,
        &settings,
        options,
        h,
        "harmonic balance",
        |z| harmonic_balance_point(&hb, z),
        |z| hb.unpack(z).2,
        |z| 2.0 * z[1].abs(),
    )
}

impl Diagram {
    /// An error when the diagram has no cycle branch to show, saying why.
    pub fn require_branches(&self) -> Result<(), AnalysisError> {
        if !self.branches.is_empty() {
            return Ok(());
        }
        let (lo, hi) = self.range;
        if self.hopf.is_empty() {
            let state = match self.equilibrium.first() {
                Some(s) if s.stable => "stable (no shimmy)",
                _ => "unstable",
            };
            return Err(AnalysisError::NoOnset(format!(
                "no shimmy onset between {lo} and {hi} m/s: the straight-running gear is {state} at every speed in the range"
            )));
        }
        Err(AnalysisError::NoOnset(format!(
            "no limit-cycle branch between {lo} and {hi} m/s: {}",
            self.notes.join("; ")
        )))
    }
}

/// The cycle of the first branch (from the lowest Hopf point in 1..150 m/s) at exactly
/// `speed`, if the branch reaches it before folding back: the branch is followed from
/// the Hopf point and its end is landed on `speed`.
pub fn cycle_at_speed(
    p: &Parameters,
    load: f64,
    speed: f64,
    options: &Options,
) -> Result<OrbitPoint, AnalysisError> {
    let h = shimmy_core::onset::onset(p, load, shimmy_core::onset::DEFAULT_SCAN)?
        .ok_or_else(|| AnalysisError::NoOnset("no shimmy onset in 1..150 m/s".into()))?;
    let range = if h.branch_side >= 0 {
        (0.5 * h.speed.min(speed), speed)
    } else {
        (speed, 2.0 * h.speed.max(speed))
    };
    let d = bifurcation_diagram(p, load, range, options)?;
    d.require_branches()?;
    let b = &d.branches[0];
    b.points
        .iter()
        .find(|pt| (pt.speed - speed).abs() <= 1e-9 * speed)
        .cloned()
        .ok_or_else(|| {
            AnalysisError::NoConvergence(format!(
                "the branch does not reach {speed} m/s before it turns back or ends"
            ))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(speed: f64, multipliers: &[(f64, f64)]) -> OrbitPoint {
        let m: Vec<C64> = multipliers.iter().map(|&(r, i)| C64::new(r, i)).collect();
        OrbitPoint {
            speed,
            amplitude_psi: 0.1,
            amplitude_y: 0.01,
            period: 0.02,
            stable: m.iter().all(|x| x.norm() < 1.0),
            multipliers: m,
            event: None,
            start: None,
            fourier: None,
        }
    }

    #[test]
    fn events_are_classified_from_multipliers_and_tangent() {
        // Fold: the speed component of the tangent changes sign.
        let mut pts = vec![point(20.0, &[(0.9, 0.0)]), point(20.1, &[(1.1, 0.0)])];
        classify(&mut pts, &[1.0, -1.0]);
        assert_eq!(pts[1].event, Some(Event::Fold));
        // Period doubling: a real multiplier through −1.
        let mut pts = vec![point(20.0, &[(-0.9, 0.0)]), point(20.1, &[(-1.1, 0.0)])];
        classify(&mut pts, &[1.0, 1.0]);
        assert_eq!(pts[1].event, Some(Event::PeriodDoubling));
        // Torus: a complex pair leaves the unit circle.
        let mut pts = vec![
            point(20.0, &[(0.5, 0.8), (0.5, -0.8)]),
            point(20.1, &[(0.6, 0.9), (0.6, -0.9)]),
        ];
        classify(&mut pts, &[1.0, 1.0]);
        assert_eq!(pts[1].event, Some(Event::Torus));
        // Nothing happens.
        let mut pts = vec![point(20.0, &[(0.5, 0.0)]), point(20.1, &[(0.6, 0.0)])];
        classify(&mut pts, &[1.0, 1.0]);
        assert_eq!(pts[1].event, None);
    }
}

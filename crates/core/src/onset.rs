//! The exact shimmy onset: Hopf points of the straight-running equilibrium.
//!
//! About the equilibrium the gear is the linear delay equation
//! `ẋ = A₀x(t) + A₁x(t − τ)`, x = (ψ, ψ̇, y₁), τ = 2a/V (A₁ = 0 for Somieski), with
//! characteristic matrix Δ(λ) = λI − A₀ − A₁e^{−λτ}. A Hopf point is a speed V* at
//! which a pair of roots of det Δ crosses the imaginary axis at ±iω.
//!
//! - Without delay the roots are the eigenvalues of the Jacobian A₀.
//! - With delay the spectrum is infinite; the number of roots in the right half-plane
//!   is counted exactly by the argument principle along the imaginary axis (a root
//!   cannot be missed, only located), so every change of stability along the speed
//!   scan is seen.
//!
//! Each change is bracketed, then (V*, ω) is refined by Newton's method on
//! det Δ(iω; V) = 0. Criticality comes from the first Lyapunov coefficient computed
//! with the characteristic-matrix formulas for delay equations (which reduce to the
//! usual ODE formulas when τ = 0).

use crate::params::{ParamError, Parameters};
use crate::tyre::{new_tyre, MomentExpansion};
use nalgebra::{Complex, Matrix3};
use std::fmt;

type C64 = Complex<f64>;
type CMat = [[C64; 3]; 3];

/// Default speed range scanned for crossings (m/s).
pub const DEFAULT_SCAN: (f64, f64) = (1.0, 150.0);
const SCAN_POINTS: usize = 240;

#[derive(Debug, Clone, PartialEq)]
pub enum OnsetError {
    Params(ParamError),
    NoEquilibrium(String),
    InvalidRange(String),
    NoConvergence(String),
}

impl fmt::Display for OnsetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OnsetError::Params(e) => e.fmt(f),
            OnsetError::NoEquilibrium(m)
            | OnsetError::InvalidRange(m)
            | OnsetError::NoConvergence(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for OnsetError {}

/// The linearised gear at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearisation {
    pub speed: f64,
    /// Yaw angle of the straight-running equilibrium (0 unless b₀ ≠ 0).
    pub psi_eq: f64,
    pub a0: [[f64; 3]; 3],
    pub a1: [[f64; 3]; 3],
    /// Delay in time, τ = 2a/V (0 when the tyre has no memory).
    pub delay: f64,
    /// Quadratic and cubic coefficients of the ψ̈ equation in ψ and y₁.
    pub b_psi: f64,
    pub b_y1: f64,
    pub c_psi: f64,
    pub c_y1: f64,
}

impl Linearisation {
    pub fn has_delay(&self) -> bool {
        self.delay > 0.0 && self.a1.iter().flatten().any(|v| *v != 0.0)
    }

    /// Δ(λ) = λI − A₀ − A₁ e^{−λτ}.
    pub fn characteristic_matrix(&self, lambda: C64) -> CMat {
        let z = if self.has_delay() {
            (-lambda * self.delay).exp()
        } else {
            C64::new(0.0, 0.0)
        };
        let mut m = [[C64::new(0.0, 0.0); 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let mut v = -(C64::new(self.a0[i][j], 0.0) + z * self.a1[i][j]);
                if i == j {
                    v += lambda;
                }
                m[i][j] = v;
            }
        }
        m
    }

    /// det Δ(λ).
    pub fn characteristic(&self, lambda: C64) -> C64 {
        det3(&self.characteristic_matrix(lambda))
    }

    /// Δ′(λ) = I + τA₁e^{−λτ}.
    fn characteristic_slope(&self, lambda: C64) -> CMat {
        let z = if self.has_delay() {
            (-lambda * self.delay).exp() * self.delay
        } else {
            C64::new(0.0, 0.0)
        };
        let mut m = [[C64::new(0.0, 0.0); 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = z * self.a1[i][j];
                if i == j {
                    m[i][j] += 1.0;
                }
            }
        }
        m
    }

    /// Eigenvalues of A₀ (the whole spectrum when there is no delay).
    pub fn jacobian_eigenvalues(&self) -> [C64; 3] {
        let m = Matrix3::from_fn(|i, j| self.a0[i][j]);
        let ev = m.complex_eigenvalues();
        [ev[0], ev[1], ev[2]]
    }
}

fn det3(m: &CMat) -> C64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

fn cross(a: &[C64; 3], b: &[C64; 3]) -> [C64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(v: &[C64; 3]) -> f64 {
    v.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt()
}

/// A vector v with M v = 0 for a singular 3×3 matrix (largest cross product of two rows).
fn null_vector(m: &CMat) -> [C64; 3] {
    let candidates = [
        cross(&m[0], &m[1]),
        cross(&m[0], &m[2]),
        cross(&m[1], &m[2]),
    ];
    let mut best = candidates[0];
    for c in candidates {
        if norm(&c) > norm(&best) {
            best = c;
        }
    }
    best
}

fn transpose(m: &CMat) -> CMat {
    let mut t = *m;
    for (i, row) in t.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = m[j][i];
        }
    }
    t
}

fn mat_vec(m: &CMat, v: &[C64; 3]) -> [C64; 3] {
    let mut out = [C64::new(0.0, 0.0); 3];
    for i in 0..3 {
        out[i] = m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2];
    }
    out
}

fn dot(a: &[C64; 3], b: &[C64; 3]) -> C64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Solves M x = b for a 3×3 complex system (Cramer's rule; the systems here are small
/// and well away from singular).
fn solve3(m: &CMat, b: &[C64; 3]) -> Option<[C64; 3]> {
    let d = det3(m);
    if d.norm() == 0.0 || !d.norm().is_finite() {
        return None;
    }
    let mut x = [C64::new(0.0, 0.0); 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut mk = *m;
        for i in 0..3 {
            mk[i][k] = b[i];
        }
        *xk = det3(&mk) / d;
    }
    Some(x)
}

/// Yaw angle of the straight-running equilibrium: k(ψ) = M_s,steady(ψ).
pub fn equilibrium(p: &Parameters, load: f64) -> Result<f64, OnsetError> {
    let tyre = new_tyre(p);
    let g = |psi: f64| p.stiffness(psi) - tyre.steady_moment(p, psi, load);
    let mut psi = 0.0;
    for _ in 0..100 {
        let r = g(psi);
        if r.abs() <= 1e-12 * (p.b1.abs() + 1.0) * 1e-3 {
            return Ok(psi);
        }
        let h = 1e-7;
        let slope = (g(psi + h) - g(psi - h)) / (2.0 * h);
        if slope == 0.0 || !slope.is_finite() {
            break;
        }
        psi -= r / slope;
        if !psi.is_finite() || psi.abs() > 1.5 {
            break;
        }
    }
    if g(psi).abs() < 1e-6 {
        Ok(psi)
    } else {
        Err(OnsetError::NoEquilibrium(
            "no straight-running equilibrium found near psi = 0".into(),
        ))
    }
}

/// The linearised equations at speed `speed` and vertical load `load`.
pub fn linearise(p: &Parameters, speed: f64, load: f64) -> Result<Linearisation, OnsetError> {
    Linearising::new(p, load)?.at(speed)
}

/// The part of the linearisation that does not depend on the speed (the parameters
/// checked, the equilibrium, the tyre's moment expansion), worked out once for a scan
/// over speed: it was most of each scan point's cost. [`Linearising::at`] gives what
/// [`linearise`] gives, to the bit.
pub struct Linearising<'a> {
    p: &'a Parameters,
    load: f64,
    psi_eq: f64,
    m: MomentExpansion,
}

impl<'a> Linearising<'a> {
    pub fn new(p: &'a Parameters, load: f64) -> Result<Self, OnsetError> {
        p.validate().map_err(OnsetError::Params)?;
        let psi_eq = equilibrium(p, load)?;
        let m = new_tyre(p).moment_expansion(p, psi_eq, load);
        Ok(Linearising { p, load, psi_eq, m })
    }

    /// The linearised equations at `speed`.
    pub fn at(&self, speed: f64) -> Result<Linearisation, OnsetError> {
        let (p, m, psi_eq) = (self.p, &self.m, self.psi_eq);
        if !(speed.is_finite() && speed > 0.0) {
            return Err(OnsetError::InvalidRange(format!(
                "speed must be > 0 m/s, got {speed}"
            )));
        }
        let load = self.load;
        let damping = p.c + p.tyre_damping_coefficient(speed, load);
        let kp = p.stiffness_slope(psi_eq);
        let iz = p.iz;
        let a0 = [
            [0.0, 1.0, 0.0],
            [(-kp + m.d_psi) / iz, -damping / iz, m.d_y1 / iz],
            [speed, p.e - p.a, -speed / p.sigma],
        ];
        let (a1, delay) = match m.delayed {
            Some(d) => {
                let mut a1 = [[0.0; 3]; 3];
                a1[1][0] = d.gain * d.psi_weight / iz;
                a1[1][2] = d.gain / iz;
                (a1, d.distance / speed)
            }
            None => ([[0.0; 3]; 3], 0.0),
        };
        Ok(Linearisation {
            speed,
            psi_eq,
            a0,
            a1,
            delay,
            b_psi: -(2.0 * p.b2 + 6.0 * p.b3 * psi_eq) / iz,
            b_y1: m.d2_y1 / iz,
            c_psi: -6.0 * p.b3 / iz,
            c_y1: m.d3_y1 / iz,
        })
    }
}

/// Roots in the open right half-plane, and a frequency near which the root closest to
/// the imaginary axis lies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityCount {
    pub unstable: usize,
    pub critical_omega: f64,
    /// Largest real part (exact without delay; not computed with delay: NaN).
    pub max_real: f64,
}

/// Bound Ω beyond which det Δ(iω) ≈ (iω)³ with relative error below one half.
fn asymptotic_frequency(lin: &Linearisation) -> f64 {
    // Coefficients of det(λI − M) with M = A₀ + zA₁, |z| ≤ 1, bounded term by term.
    let abs_sum = |f: &dyn Fn(f64) -> f64| -> f64 {
        // f is a polynomial of degree ≤ 3 in z; recover its coefficients from 4 samples.
        let (f0, f1, fm, f2) = (f(0.0), f(1.0), f(-1.0), f(2.0));
        let c0 = f0;
        let c2 = 0.5 * (f1 + fm) - c0;
        let odd = 0.5 * (f1 - fm);
        let odd4 = 0.5 * (f2 - c0 - 4.0 * c2);
        let c3 = (odd4 - odd) / 3.0;
        let c1 = odd - c3;
        c0.abs() + c1.abs() + c2.abs() + c3.abs()
    };
    let m_of = |z: f64| {
        let mut m = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = lin.a0[i][j] + z * lin.a1[i][j];
            }
        }
        m
    };
    let trace = |z: f64| {
        let m = m_of(z);
        m[0][0] + m[1][1] + m[2][2]
    };
    let minors = |z: f64| {
        let m = m_of(z);
        m[0][0] * m[1][1] - m[0][1] * m[1][0] + m[0][0] * m[2][2] - m[0][2] * m[2][0]
            + m[1][1] * m[2][2]
            - m[1][2] * m[2][1]
    };
    let det = |z: f64| {
        let m = m_of(z);
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let c2 = abs_sum(&trace);
    let c1 = abs_sum(&minors);
    let c0 = abs_sum(&det);
    let mut omega = 1.0_f64.max(c2).max(c1.sqrt()).max(c0.cbrt());
    while c2 / omega + c1 / (omega * omega) + c0 / (omega * omega * omega) > 0.25 {
        omega *= 1.25;
    }
    omega
}

fn wrap(angle: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut a = angle % two_pi;
    if a > std::f64::consts::PI {
        a -= two_pi;
    } else if a < -std::f64::consts::PI {
        a += two_pi;
    }
    a
}

/// Right-half-plane roots of det(λI − A) for a 3×3 A, by the Routh–Hurwitz criterion on
/// λ³ + c₂λ² + c₁λ + c₀: the sign changes along the Routh array's first column
/// (1, c₂, c₁ − c₀/c₂, c₀). None when an entry of that column is zero, or so small against
/// the terms it is the difference of that rounding could have set its sign: a root on or
/// next to the imaginary axis, where the eigenvalues decide. A few dozen operations
/// where nalgebra's eigenvalues of A took about 3400 instructions, most of a scan point's
/// work (callgrind).
pub fn routh_hurwitz_unstable(a: &[[f64; 3]; 3]) -> Option<usize> {
    let c2 = -(a[0][0] + a[1][1] + a[2][2]);
    let minors = [
        a[0][0] * a[1][1] - a[0][1] * a[1][0],
        a[0][0] * a[2][2] - a[0][2] * a[2][0],
        a[1][1] * a[2][2] - a[1][2] * a[2][1],
    ];
    let c1: f64 = minors.iter().sum();
    let det = a[0][0] * minors[2] - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    let c0 = -det;
    let b1 = c1 - c0 / c2;
    // Each coefficient is a sum of products: its rounding error is a few ulps of the
    // magnitudes of its terms, which bound what can be trusted of its sign.
    let scale2 = a[0][0].abs() + a[1][1].abs() + a[2][2].abs();
    let pair = |i: usize, j: usize| (a[i][i] * a[j][j]).abs() + (a[i][j] * a[j][i]).abs();
    let scale1 = pair(0, 1) + pair(0, 2) + pair(1, 2);
    const PERMUTATIONS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [1, 2, 0],
        [2, 0, 1],
        [0, 2, 1],
        [1, 0, 2],
        [2, 1, 0],
    ];
    let scale0: f64 = PERMUTATIONS
        .iter()
        .map(|q| (a[0][q[0]] * a[1][q[1]] * a[2][q[2]]).abs())
        .sum();
    let scale_b1 = scale1 + (scale0 + (c0 / c2).abs() * scale2) / c2.abs();
    let trust = 64.0 * f64::EPSILON;
    let firm = |v: f64, scale: f64| v.is_finite() && v.abs() > trust * scale;
    if !(firm(c2, scale2) && firm(c0, scale0) && firm(b1, scale_b1)) {
        return None;
    }
    let column = [1.0, c2, b1, c0];
    Some(
        column
            .windows(2)
            .filter(|w| (w[0] > 0.0) != (w[1] > 0.0))
            .count(),
    )
}

/// How many roots of det Δ lie in the right half-plane: [`count_unstable`]'s count, from
/// the Routh–Hurwitz criterion where it decides.
pub fn unstable_count(lin: &Linearisation) -> usize {
    if !lin.has_delay() {
        if let Some(n) = routh_hurwitz_unstable(&lin.a0) {
            return n;
        }
    }
    count_unstable(lin).unstable
}

/// Counts the roots of det Δ in the right half-plane.
pub fn count_unstable(lin: &Linearisation) -> StabilityCount {
    if !lin.has_delay() {
        let ev = lin.jacobian_eigenvalues();
        let unstable = ev.iter().filter(|l| l.re > 0.0).count();
        let mut closest = ev[0];
        let mut max_real = f64::NEG_INFINITY;
        for l in ev {
            max_real = max_real.max(l.re);
            if l.im.abs() > 0.0 && (closest.im == 0.0 || l.re.abs() < closest.re.abs()) {
                closest = l;
            }
        }
        return StabilityCount {
            unstable,
            critical_omega: closest.im.abs(),
            max_real,
        };
    }
    // Argument principle: n_R = 3/2 − Δ arg det Δ(iω) / π over ω ∈ [0, ∞).
    let big = asymptotic_frequency(lin);
    let d_max = (0.25 / lin.delay).min(big / 400.0);
    let d_min = big * 1e-13;
    let mut omega = 0.0;
    let f0 = lin.characteristic(C64::new(0.0, 0.0));
    let mut phase = f0.arg();
    let start_phase = phase;
    let mut last = f0;
    let mut step = d_max;
    let mut steepest = (0.0, 0.0);
    while omega < big {
        let next = (omega + step).min(big);
        let f = lin.characteristic(C64::new(0.0, next));
        // arg(f·conj(last)) is the phase change in (−π, π] with one arctangent.
        let change = (f * last.conj()).arg();
        if change.abs() > std::f64::consts::FRAC_PI_4 && step > d_min {
            step *= 0.5;
            continue;
        }
        let rate = change.abs() / (next - omega);
        if rate > steepest.0 {
            steepest = (rate, 0.5 * (omega + next));
        }
        phase += change;
        last = f;
        omega = next;
        step = (step * 1.5).min(d_max);
    }
    let tail = C64::new(0.0, big).powi(3);
    let end_phase = phase - wrap((last / tail).arg());
    let winding = (end_phase - start_phase) / std::f64::consts::PI;
    let unstable = (1.5 - winding).round().max(0.0) as usize;
    StabilityCount {
        unstable,
        critical_omega: steepest.1,
        max_real: f64::NAN,
    }
}

/// Sub- or supercritical birth of the limit cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Criticality {
    /// Stable small limit cycles on the unstable side: amplitude grows from zero.
    Supercritical,
    /// Unstable small limit cycles on the stable side: amplitude jumps at onset.
    Subcritical,
    /// First Lyapunov coefficient zero (e.g. a linear model): undecided at this order.
    Degenerate,
}

impl Criticality {
    pub fn as_str(self) -> &'static str {
        match self {
            Criticality::Supercritical => "supercritical",
            Criticality::Subcritical => "subcritical",
            Criticality::Degenerate => "degenerate",
        }
    }
}

/// One crossing of the imaginary axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HopfPoint {
    pub speed: f64,
    /// Frequency of the critical pair (rad/s).
    pub omega: f64,
    /// d Re λ / dV at the crossing: positive where the gear loses stability with speed.
    pub growth_rate_slope: f64,
    /// Normal-form coefficient c₁ (real and imaginary part) with the eigenvector below.
    pub c1: (f64, f64),
    /// First Lyapunov coefficient ℓ₁ = Re c₁ / ω.
    pub first_lyapunov: f64,
    pub criticality: Criticality,
    /// Predicted limit-cycle half-amplitudes of ψ (rad) and y₁ (m) per √(m/s) of
    /// distance from the Hopf speed, on the side where small cycles exist.
    pub amplitude_coefficient: (f64, f64),
    /// +1 if the small cycles exist above the Hopf speed, −1 below, 0 if degenerate.
    pub branch_side: i8,
    /// Unstable roots just below and just above the crossing.
    pub unstable_below: usize,
    pub unstable_above: usize,
}

impl HopfPoint {
    /// True where the equilibrium loses stability as the speed increases.
    pub fn destabilising(&self) -> bool {
        self.unstable_above > self.unstable_below
    }
}

/// det Δ(iω; V) as a function of the two unknowns.
fn residual(p: &Parameters, load: f64, speed: f64, omega: f64) -> Result<C64, OnsetError> {
    Ok(linearise(p, speed, load)?.characteristic(C64::new(0.0, omega)))
}

/// Newton's method on det Δ(iω; V) = 0 for (V, ω).
pub fn refine_crossing(
    p: &Parameters,
    load: f64,
    speed: f64,
    omega: f64,
) -> Result<(f64, f64), OnsetError> {
    let (mut v, mut w) = (speed, omega);
    for _ in 0..60 {
        let r = residual(p, load, v, w)?;
        let dv = 1e-6 * v.max(1.0);
        let dw = 1e-6 * w.abs().max(1.0);
        let rv = (residual(p, load, v + dv, w)? - residual(p, load, v - dv, w)?) / (2.0 * dv);
        let rw = (residual(p, load, v, w + dw)? - residual(p, load, v, w - dw)?) / (2.0 * dw);
        // [Re rv, Re rw; Im rv, Im rw] [δv; δw] = −[Re r; Im r]
        let det = rv.re * rw.im - rw.re * rv.im;
        if det == 0.0 || !det.is_finite() {
            break;
        }
        let step_v = -(r.re * rw.im - rw.re * r.im) / det;
        let step_w = -(rv.re * r.im - r.re * rv.im) / det;
        let damp = if step_v.abs() > 0.2 * v {
            0.2 * v / step_v.abs()
        } else {
            1.0
        };
        v += damp * step_v;
        w += damp * step_w;
        if !(v > 0.0 && v.is_finite() && w.is_finite()) {
            break;
        }
        if step_v.abs() < 1e-12 * v.max(1.0) && step_w.abs() < 1e-12 * w.abs().max(1.0) {
            return Ok((v, w.abs()));
        }
    }
    Err(OnsetError::NoConvergence(format!(
        "Newton's method on the characteristic equation did not converge near V = {speed:.4} m/s"
    )))
}

/// Normal-form analysis at a refined crossing.
fn analyse_crossing(
    p: &Parameters,
    load: f64,
    speed: f64,
    omega: f64,
    below: usize,
    above: usize,
) -> Result<HopfPoint, OnsetError> {
    let lin = linearise(p, speed, load)?;
    let i_omega = C64::new(0.0, omega);
    let delta = lin.characteristic_matrix(i_omega);
    let q = null_vector(&delta);
    let mut pl = null_vector(&transpose(&delta));
    let norm_factor = dot(&pl, &mat_vec(&lin.characteristic_slope(i_omega), &q));
    if norm_factor.norm() == 0.0 {
        return Err(OnsetError::NoConvergence(
            "degenerate Hopf eigenvectors".into(),
        ));
    }
    for v in pl.iter_mut() {
        *v /= norm_factor;
    }
    let zero = C64::new(0.0, 0.0);
    let b =
        |u: &[C64; 3], w: &[C64; 3]| [zero, lin.b_psi * u[0] * w[0] + lin.b_y1 * u[2] * w[2], zero];
    let c = |u: &[C64; 3], w: &[C64; 3], z: &[C64; 3]| {
        [
            zero,
            lin.c_psi * u[0] * w[0] * z[0] + lin.c_y1 * u[2] * w[2] * z[2],
            zero,
        ]
    };
    let qb = [q[0].conj(), q[1].conj(), q[2].conj()];
    let h20 = solve3(
        &lin.characteristic_matrix(C64::new(0.0, 2.0 * omega)),
        &b(&q, &q),
    )
    .ok_or_else(|| OnsetError::NoConvergence("resonant Hopf point (2iω is a root)".into()))?;
    let h11 = solve3(&lin.characteristic_matrix(zero), &b(&q, &qb)).ok_or_else(|| {
        OnsetError::NoConvergence("a zero root coincides with the Hopf point".into())
    })?;
    let mut sum = c(&q, &q, &qb);
    let t1 = b(&qb, &h20);
    let t2 = b(&q, &h11);
    for k in 0..3 {
        sum[k] += t1[k] + 2.0 * t2[k];
    }
    let c1 = 0.5 * dot(&pl, &sum);

    // dλ/dV = −(∂ det/∂V)/(∂ det/∂λ) at λ = iω.
    let dv = 1e-6 * speed;
    let dd_dv = (linearise(p, speed + dv, load)?.characteristic(i_omega)
        - linearise(p, speed - dv, load)?.characteristic(i_omega))
        / (2.0 * dv);
    let dl = 1e-6 * omega.max(1.0);
    let dd_dl = (lin.characteristic(i_omega + dl) - lin.characteristic(i_omega - dl)) / (2.0 * dl);
    let slope = (-dd_dv / dd_dl).re;

    let l1 = c1.re / omega;
    let scale = (lin.b_psi.abs() + lin.b_y1.abs() + lin.c_psi.abs() + lin.c_y1.abs())
        .max(f64::MIN_POSITIVE);
    let degenerate = lin.b_psi == 0.0 && lin.b_y1 == 0.0 && lin.c_psi == 0.0 && lin.c_y1 == 0.0
        || c1.re.abs() < 1e-12 * scale * norm(&q).powi(2) * norm(&pl);
    let criticality = if degenerate {
        Criticality::Degenerate
    } else if l1 < 0.0 {
        Criticality::Supercritical
    } else {
        Criticality::Subcritical
    };
    let (amplitude_coefficient, branch_side) = if degenerate || slope == 0.0 {
        ((f64::NAN, f64::NAN), 0)
    } else {
        let r_per_sqrt = (slope.abs() / c1.re.abs()).sqrt();
        let side = if -slope / c1.re > 0.0 { 1 } else { -1 };
        (
            (
                2.0 * q[0].norm() * r_per_sqrt,
                2.0 * q[2].norm() * r_per_sqrt,
            ),
            side,
        )
    };
    Ok(HopfPoint {
        speed,
        omega,
        growth_rate_slope: slope,
        c1: (c1.re, c1.im),
        first_lyapunov: l1,
        criticality,
        amplitude_coefficient,
        branch_side,
        unstable_below: below,
        unstable_above: above,
    })
}

/// A root of det Δ(λ) = 0 near `guess`, by Newton's method.
pub fn root_near(lin: &Linearisation, guess: C64) -> Result<C64, OnsetError> {
    let mut lambda = guess;
    for _ in 0..100 {
        let f = lin.characteristic(lambda);
        let h = 1e-6 * lambda.norm().max(1.0);
        let slope = (lin.characteristic(lambda + h) - lin.characteristic(lambda - h)) / (2.0 * h);
        if slope.norm() == 0.0 {
            break;
        }
        let step = f / slope;
        lambda -= step;
        if !(lambda.re.is_finite() && lambda.im.is_finite()) {
            break;
        }
        if step.norm() <= 1e-13 * lambda.norm().max(1.0) {
            return Ok(lambda);
        }
    }
    Err(OnsetError::NoConvergence(format!(
        "no characteristic root found near {guess}"
    )))
}

/// Follows one characteristic root as the speed moves from `from_speed` (where it is
/// `root`) to `to_speed`, in small steps so that Newton's method stays on the same root.
pub fn follow_root(
    p: &Parameters,
    load: f64,
    from_speed: f64,
    root: C64,
    to_speed: f64,
) -> Result<C64, OnsetError> {
    let steps = 200;
    let mut lambda = root;
    for k in 1..=steps {
        let v = from_speed + (to_speed - from_speed) * k as f64 / steps as f64;
        lambda = root_near(&linearise(p, v, load)?, lambda)?;
    }
    Ok(lambda)
}

/// Every crossing of the imaginary axis for speeds in `range`, in increasing speed.
pub fn hopf_points(
    p: &Parameters,
    load: f64,
    range: (f64, f64),
) -> Result<Vec<HopfPoint>, OnsetError> {
    let (lo, hi) = range;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Err(OnsetError::InvalidRange(format!(
            "speed range must satisfy 0 < from < to, got {lo}..{hi} m/s"
        )));
    }
    if !(load.is_finite() && load >= 0.0) {
        return Err(OnsetError::InvalidRange(format!(
            "vertical load must be >= 0 N, got {load}"
        )));
    }
    p.validate().map_err(OnsetError::Params)?;
    let linearising = Linearising::new(p, load)?;
    let count_at =
        |v: f64| -> Result<usize, OnsetError> { Ok(unstable_count(&linearising.at(v)?)) };
    let ratio = (hi / lo).powf(1.0 / (SCAN_POINTS - 1) as f64);
    let mut points = Vec::new();
    let mut v_prev = lo;
    let mut c_prev = count_at(lo)?;
    for k in 1..SCAN_POINTS {
        let v = if k == SCAN_POINTS - 1 {
            hi
        } else {
            lo * ratio.powi(k as i32)
        };
        let c = count_at(v)?;
        if c != c_prev {
            // Narrow the bracket on the root count, then polish with Newton.
            let (mut a, mut b) = (v_prev, v);
            for _ in 0..40 {
                if b - a < 1e-7 * b {
                    break;
                }
                let m = 0.5 * (a + b);
                if count_at(m)? == c_prev {
                    a = m;
                } else {
                    b = m;
                }
            }
            // The roots themselves, for Newton's first frequency, only at the bracket.
            let ca = count_unstable(&linearising.at(a)?);
            let cb = count_unstable(&linearising.at(b)?);
            let guess_omega = if cb.critical_omega > 0.0 {
                cb.critical_omega
            } else {
                ca.critical_omega
            };
            let (vs, w) = refine_crossing(p, load, 0.5 * (a + b), guess_omega)?;
            let vs = if (a - 1e-6 * b..=b + 1e-6 * b).contains(&vs) {
                vs
            } else {
                0.5 * (a + b)
            };
            points.push(analyse_crossing(p, load, vs, w, ca.unstable, cb.unstable)?);
        }
        v_prev = v;
        c_prev = c;
    }
    Ok(points)
}

/// Number of characteristic roots in the right half-plane at one speed.
pub fn unstable_roots(p: &Parameters, load: f64, speed: f64) -> Result<usize, OnsetError> {
    Ok(count_unstable(&linearise(p, speed, load)?).unstable)
}

/// The shimmy onset: the lowest speed in `range` at which the gear loses stability.
pub fn onset(
    p: &Parameters,
    load: f64,
    range: (f64, f64),
) -> Result<Option<HopfPoint>, OnsetError> {
    Ok(hopf_points(p, load, range)?
        .into_iter()
        .find(HopfPoint::destabilising))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::TyreKind;

    #[test]
    fn null_vectors_annihilate_the_matrix() {
        let p = Parameters::default();
        let lin = linearise(&p, 20.0, 9000.0).unwrap();
        let ev = lin.jacobian_eigenvalues();
        let m = lin.characteristic_matrix(ev[0]);
        let q = null_vector(&m);
        let r = mat_vec(&m, &q);
        assert!(norm(&r) < 1e-8 * norm(&q) * 1e5, "{r:?}");
    }

    #[test]
    fn the_routh_hurwitz_count_is_the_eigenvalue_count() {
        // Random matrices with entries over ten decades, and the gear's own Jacobians
        // through and around onset: where the criterion answers, it answers as the
        // eigenvalues do; it declines only next to the imaginary axis.
        let mut state = 0x9e3779b97f4a7c15u64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let eigen_count = |a: &[[f64; 3]; 3]| {
            Matrix3::from_fn(|i, j| a[i][j])
                .complex_eigenvalues()
                .iter()
                .filter(|l| l.re > 0.0)
                .count()
        };
        let (mut answered, mut declined) = (0, 0);
        for _ in 0..20_000 {
            let mut a = [[0.0; 3]; 3];
            for v in a.iter_mut().flatten() {
                *v = (2.0 * uniform() - 1.0) * 10f64.powf(10.0 * uniform() - 5.0);
            }
            match routh_hurwitz_unstable(&a) {
                Some(n) => {
                    assert_eq!(n, eigen_count(&a), "{a:?}");
                    answered += 1;
                }
                None => declined += 1,
            }
        }
        assert!(
            declined * 100 < answered,
            "{declined} declined of {answered}"
        );
        for tyre in [
            TyreKind::SOMIESKI,
            TyreKind::from_code(3).expect("registered"),
        ] {
            let p = Parameters {
                tyre,
                ..Parameters::default()
            };
            for k in 0..=400 {
                let v = 1.0 + 0.2 * k as f64;
                let lin = linearise(&p, v, 9000.0).unwrap();
                assert!(!lin.has_delay());
                let exact = count_unstable(&lin).unstable;
                assert_eq!(unstable_count(&lin), exact, "{tyre} at V = {v}");
                if let Some(n) = routh_hurwitz_unstable(&lin.a0) {
                    assert_eq!(n, exact, "{tyre} at V = {v}");
                }
            }
        }
        // A pair on the axis (λ = ±2i, −1): declined, not guessed.
        let on_axis = [[0.0, 1.0, 0.0], [-4.0, 0.0, 0.0], [0.0, 0.0, -1.0]];
        assert_eq!(routh_hurwitz_unstable(&on_axis), None);
    }

    #[test]
    fn argument_count_agrees_with_eigenvalues_without_delay() {
        let p = Parameters::default();
        for v in [5.0, 15.0, 17.0, 19.0, 30.0, 80.0] {
            let mut lin = linearise(&p, v, 9000.0).unwrap();
            let exact = count_unstable(&lin).unstable;
            // A vanishing delay term routes the count through the argument principle.
            lin.delay = 1e-3;
            lin.a1[1][2] = 1e-300;
            assert_eq!(count_unstable(&lin).unstable, exact, "V = {v}");
        }
    }
}

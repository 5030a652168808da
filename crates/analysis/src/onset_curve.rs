//! The onset speed as a continuous curve against one parameter q, by pseudo-arclength
//! continuation of the Hopf condition det Δ(iω; V, q) = 0 (two real equations in the
//! three unknowns q, V, ω), not by independent solves on a grid.
//!
//! A coarse scan of independent onset solves (a dozen values of q) seeds the
//! continuation and checks it: where the lowest destabilising crossing at a scan value
//! is not on the curve already traced (another Hopf curve has come below it), a new
//! curve is started there. Where the curve leaves the scanned speed range the onset
//! disappears from it; the scan says whether the gear is then stable or unstable at
//! every speed in the range.

use super::continuation::{correct_fixed, follow, Curve, Settings};
use super::{check_speed_range, AnalysisError};
use nalgebra::{Complex, DMatrix, DVector};
use shimmy_core::onset::{count_unstable, linearise, onset, Criticality};
use shimmy_core::params::{find_param, ParamType, Parameters};

type C64 = Complex<f64>;

/// One point of an onset curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnsetPoint {
    pub param: f64,
    pub speed: f64,
    pub omega: f64,
}

/// What the coarse scan found at one parameter value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanPoint {
    pub param: f64,
    /// Lowest destabilising Hopf speed and frequency in the speed range.
    pub onset: Option<(f64, f64)>,
    pub criticality: Option<Criticality>,
    /// With no onset: whether the gear is stable at the lowest speed of the range.
    pub stable_at_low_speed: bool,
}

/// A parameter interval over which the speed range holds no onset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoOnset {
    pub from: f64,
    pub to: f64,
    /// Stable at every speed of the range (true) or unstable already at its low end.
    pub stable: bool,
}

#[derive(Debug, Clone)]
pub struct OnsetCurve {
    pub param: String,
    pub range: (f64, f64),
    pub speed_range: (f64, f64),
    /// Continuous pieces (each traced by continuation).
    pub curves: Vec<Vec<OnsetPoint>>,
    pub scan: Vec<ScanPoint>,
    pub no_onset: Vec<NoOnset>,
    pub notes: Vec<String>,
}

impl OnsetCurve {
    pub fn point_count(&self) -> usize {
        self.curves.iter().map(Vec::len).sum()
    }
}

/// det Δ(iω; V, q) = 0 in scaled unknowns (q̂, V̂, ω̂).
struct HopfCondition {
    params: Parameters,
    load: f64,
    name: String,
    q0: f64,
    q_scale: f64,
    v_scale: f64,
    w_scale: f64,
}

impl HopfCondition {
    fn unpack(&self, z: &DVector<f64>) -> (f64, f64, f64) {
        (
            self.q0 + z[0] * self.q_scale,
            z[1] * self.v_scale,
            z[2] * self.w_scale,
        )
    }
    fn pack(&self, q: f64, v: f64, w: f64) -> DVector<f64> {
        DVector::from_vec(vec![
            (q - self.q0) / self.q_scale,
            v / self.v_scale,
            w / self.w_scale,
        ])
    }
    fn det(&self, z: &DVector<f64>) -> Result<C64, AnalysisError> {
        let (q, v, w) = self.unpack(z);
        let mut p = self.params.clone();
        p.set(&self.name, q)?;
        let lin = linearise(&p, v, self.load)?;
        Ok(lin.characteristic(C64::new(0.0, w)) / self.w_scale.powi(3))
    }
}

impl Curve for HopfCondition {
    fn equations(&self) -> usize {
        2
    }
    fn residual(&self, z: &DVector<f64>) -> Result<DVector<f64>, AnalysisError> {
        let d = self.det(z)?;
        Ok(DVector::from_vec(vec![d.re, d.im]))
    }
    fn eval(&self, z: &DVector<f64>) -> Result<(DVector<f64>, DMatrix<f64>), AnalysisError> {
        let f = self.residual(z)?;
        let mut j = DMatrix::zeros(2, 3);
        for c in 0..3 {
            let h = 1e-7 * z[c].abs().max(1e-2);
            let mut zp = z.clone();
            let mut zm = z.clone();
            zp[c] += h;
            zm[c] -= h;
            // Central differences, one-sided at the edge of a parameter's valid range
            // (e.g. damping c = 0).
            let (fp, fm, span) = match (self.residual(&zp), self.residual(&zm)) {
                (Ok(fp), Ok(fm)) => (fp, fm, 2.0 * h),
                (Ok(fp), Err(_)) => (fp, f.clone(), h),
                (Err(_), Ok(fm)) => (f.clone(), fm, h),
                (Err(e), Err(_)) => return Err(e),
            };
            for i in 0..2 {
                j[(i, c)] = (fp[i] - fm[i]) / span;
            }
        }
        Ok((f, j))
    }
}

/// Checks that `name` is a real parameter that can take every value in [from, to].
pub fn check_param_range(
    p: &Parameters,
    name: &str,
    from: f64,
    to: f64,
) -> Result<(), AnalysisError> {
    let spec = find_param(name).ok_or_else(|| {
        AnalysisError::Invalid(format!(
            "unknown parameter '{name}' (see `shimmy simulate --help` or INTERFACE.md for the names)"
        ))
    })?;
    if spec.value_type == ParamType::Integer {
        return Err(AnalysisError::Invalid(format!(
            "parameter '{name}' is an integer code, not a continuous parameter: set it with --set instead"
        )));
    }
    if !(from.is_finite() && to.is_finite()) || to <= from {
        return Err(AnalysisError::Invalid(format!(
            "parameter range must satisfy --from < --to, got {from}..{to}"
        )));
    }
    for v in [from, to] {
        let mut q = p.clone();
        q.set(name, v)?;
    }
    Ok(())
}

const SCAN_VALUES: usize = 13;

/// The onset speed against parameter `name` over [from, to], for speeds in
/// `speed_range`, with about `points` points along the curve.
pub fn onset_curve(
    p: &Parameters,
    load: f64,
    name: &str,
    range: (f64, f64),
    speed_range: (f64, f64),
    points: usize,
) -> Result<OnsetCurve, AnalysisError> {
    check_param_range(p, name, range.0, range.1)?;
    check_speed_range(speed_range.0, speed_range.1)?;
    let points = points.clamp(10, 10_000);
    let (a, b) = range;
    // Coarse scan of independent solves: seeds and checks.
    let mut scan = Vec::with_capacity(SCAN_VALUES);
    for k in 0..SCAN_VALUES {
        let q = a + (b - a) * k as f64 / (SCAN_VALUES - 1) as f64;
        let mut pq = p.clone();
        pq.set(name, q)?;
        let h = onset(&pq, load, speed_range)?;
        let stable_low = count_unstable(&linearise(&pq, speed_range.0, load)?).unstable == 0;
        scan.push(ScanPoint {
            param: q,
            onset: h.map(|h| (h.speed, h.omega)),
            criticality: h.map(|h| h.criticality),
            stable_at_low_speed: stable_low,
        });
    }
    let first = scan
        .iter()
        .find_map(|s| s.onset.map(|(v, w)| (s.param, v, w)));
    let Some(_) = first else {
        let stable = scan.iter().all(|s| s.stable_at_low_speed);
        return Err(AnalysisError::NoOnset(format!(
            "no shimmy onset between {} and {} m/s for {name} in [{a}, {b}]: the gear is {} at every speed in the range",
            speed_range.0,
            speed_range.1,
            if stable { "stable" } else { "unstable" }
        )));
    };
    // Scales: the largest onset speed and frequency the scan saw, so that every scaled
    // coordinate spans at most about one over the curve and the arclength step gives
    // about `points` points whichever coordinate varies most.
    let v_ref = scan
        .iter()
        .filter_map(|s| s.onset.map(|o| o.0))
        .fold(0.0, f64::max);
    let w_ref = scan
        .iter()
        .filter_map(|s| s.onset.map(|o| o.1))
        .fold(0.0, f64::max);
    let cond = HopfCondition {
        params: p.clone(),
        load,
        name: name.to_string(),
        q0: a,
        q_scale: b - a,
        v_scale: v_ref,
        w_scale: w_ref,
    };
    let ds = 0.9 / points as f64;
    let settings = Settings {
        initial_step: ds,
        max_step: ds * 1.2,
        min_step: ds * 1e-4,
        tolerance: 1e-10,
        max_newton: 8,
        target_newton: 3,
    };
    let mut curves: Vec<Vec<OnsetPoint>> = Vec::new();
    let mut notes = Vec::new();
    let on_curve = |curves: &Vec<Vec<OnsetPoint>>, q: f64, v: f64| {
        curves.iter().any(|c| {
            c.windows(2).any(|w| {
                let (lo, hi) = if w[0].param <= w[1].param {
                    (w[0], w[1])
                } else {
                    (w[1], w[0])
                };
                if !(q >= lo.param - 1e-12 * (b - a) && q <= hi.param + 1e-12 * (b - a)) {
                    return false;
                }
                let t = if hi.param > lo.param {
                    (q - lo.param) / (hi.param - lo.param)
                } else {
                    0.0
                };
                let vc = lo.speed + t * (hi.speed - lo.speed);
                (vc - v).abs() < 2e-3 * v.max(1.0)
            })
        })
    };
    let in_box = |q: f64, v: f64| {
        q >= a - 1e-12 * (b - a)
            && q <= b + 1e-12 * (b - a)
            && v >= speed_range.0
            && v <= speed_range.1
    };
    for s in &scan {
        let Some((v0, w0)) = s.onset else { continue };
        if on_curve(&curves, s.param, v0) || curves.len() >= 6 {
            continue;
        }
        let z0 = cond.pack(s.param, v0, w0);
        let (z0, j0, _) = correct_fixed(&cond, z0, 0, &settings)?;
        let mut pieces = Vec::new();
        for dir in [-1.0, 1.0] {
            let direction = DVector::from_vec(vec![dir, 0.0, 0.0]);
            let mut piece = Vec::new();
            let mut exit: Option<DVector<f64>> = None;
            // A direction that leaves the parameter's valid range at once (e.g. c < 0
            // from c = 0) gives no points, not an error.
            let pts = follow(
                &cond,
                z0.clone(),
                j0.clone(),
                &direction,
                &settings,
                4 * points,
                |pt| {
                    let (q, v, _) = cond.unpack(&pt.z);
                    if in_box(q, v) {
                        true
                    } else {
                        exit = Some(pt.z.clone());
                        false
                    }
                },
            )
            .unwrap_or_default();
            for pt in &pts {
                let (q, v, w) = cond.unpack(&pt.z);
                if in_box(q, v) {
                    piece.push(OnsetPoint {
                        param: q,
                        speed: v,
                        omega: w,
                    });
                }
            }
            // Land the end exactly on the box.
            if let Some(z) = exit {
                let (q, v, _) = cond.unpack(&z);
                let (fixed, zz) = if q < a || q > b {
                    let target = if q < a { a } else { b };
                    let mut zz = z.clone();
                    zz[0] = (target - a) / (b - a);
                    (0, zz)
                } else {
                    let target = if v < speed_range.0 {
                        speed_range.0
                    } else {
                        speed_range.1
                    };
                    let mut zz = z.clone();
                    zz[1] = target / cond.v_scale;
                    (1, zz)
                };
                if let Ok((z2, _, _)) = correct_fixed(&cond, zz, fixed, &settings) {
                    let (q, v, w) = cond.unpack(&z2);
                    if in_box(q, v) {
                        piece.push(OnsetPoint {
                            param: q,
                            speed: v,
                            omega: w,
                        });
                    }
                }
            }
            pieces.push(piece);
        }
        let (q0, v0, w0) = cond.unpack(&z0);
        let mut curve: Vec<OnsetPoint> = pieces[0].iter().rev().copied().collect();
        curve.push(OnsetPoint {
            param: q0,
            speed: v0,
            omega: w0,
        });
        curve.extend(pieces[1].iter().copied());
        // The seed may sit on the range end, where one direction lands back on it.
        let tiny = 1e-9 * (b - a);
        curve.dedup_by(|x, y| {
            (x.param - y.param).abs() <= tiny && (x.speed - y.speed).abs() <= 1e-9 * x.speed
        });
        curves.push(curve);
    }
    // Intervals of the scan without onset, and where curves end inside the box.
    let mut no_onset: Vec<NoOnset> = Vec::new();
    for s in &scan {
        if s.onset.is_some() {
            continue;
        }
        let stable = s.stable_at_low_speed;
        match no_onset.last_mut() {
            Some(n)
                if n.stable == stable
                    && (n.to - s.param).abs() <= (b - a) / (SCAN_VALUES - 1) as f64 * 1.0001 =>
            {
                n.to = s.param
            }
            _ => no_onset.push(NoOnset {
                from: s.param,
                to: s.param,
                stable,
            }),
        }
    }
    // Sharpen the interval ends with the curve ends that leave the speed range.
    for c in &curves {
        for end in [c.first(), c.last()].into_iter().flatten() {
            let at_speed_edge = (end.speed - speed_range.0).abs() < 1e-9 * speed_range.0
                || (end.speed - speed_range.1).abs() < 1e-9 * speed_range.1;
            if at_speed_edge {
                notes.push(format!(
                    "the onset leaves the speed range {}..{} m/s at {name} = {:.6} (V = {:.3} m/s)",
                    speed_range.0, speed_range.1, end.param, end.speed
                ));
                for n in no_onset.iter_mut() {
                    let step = (b - a) / (SCAN_VALUES - 1) as f64;
                    if end.param < n.from && n.from - end.param <= step * 1.0001 {
                        n.from = end.param;
                    }
                    if end.param > n.to && end.param - n.to <= step * 1.0001 {
                        n.to = end.param;
                    }
                }
            }
        }
    }
    for n in &no_onset {
        notes.push(format!(
            "no onset in {}..{} m/s for {name} in about [{:.6}, {:.6}]: the gear is {} at every speed there",
            speed_range.0,
            speed_range.1,
            n.from,
            n.to,
            if n.stable { "stable" } else { "unstable" }
        ));
    }
    // Scan points whose onset is on no curve: the continuation missed a piece.
    for s in &scan {
        if let Some((v, _)) = s.onset {
            if !on_curve(&curves, s.param, v) {
                notes.push(format!(
                    "at {name} = {:.6} the lowest onset ({v:.3} m/s) lies on none of the traced curves",
                    s.param
                ));
            }
        }
    }
    if scan
        .iter()
        .filter_map(|s| s.criticality)
        .all(|c| c == Criticality::Degenerate)
    {
        notes.push(
            "every onset scanned is a degenerate Hopf point (a linear model): the onset speed is \
             well defined, but no limit cycle of finite amplitude is born there"
                .into(),
        );
    }
    Ok(OnsetCurve {
        param: name.to_string(),
        range,
        speed_range,
        curves,
        scan,
        no_onset,
        notes,
    })
}

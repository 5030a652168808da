//! Pseudo-arclength continuation of a one-dimensional solution curve F(z) = 0,
//! F: Rⁿ⁺¹ → Rⁿ, in variables the caller has scaled to comparable size.
//!
//! Predictor: the unit tangent t (null vector of the Jacobian, oriented like the
//! previous one). Corrector: Newton's method on the bordered system
//! `[F(z); t·(z − z_pred)] = 0` (Keller), which passes folds of any coordinate. The
//! step length adapts to the number of Newton iterations.

use super::AnalysisError;
use nalgebra::{DMatrix, DVector};

/// A curve to follow: residual and Jacobian (n × (n+1)) at a point.
pub trait Curve {
    /// Number of equations n (the curve lives in Rⁿ⁺¹).
    fn equations(&self) -> usize;
    fn eval(&self, z: &DVector<f64>) -> Result<(DVector<f64>, DMatrix<f64>), AnalysisError>;
    /// Residual only (the default evaluates the Jacobian too).
    fn residual(&self, z: &DVector<f64>) -> Result<DVector<f64>, AnalysisError> {
        Ok(self.eval(z)?.0)
    }
}

/// Step-length and convergence settings.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    pub initial_step: f64,
    pub min_step: f64,
    pub max_step: f64,
    /// Newton stops when the scaled update and residual are below this.
    pub tolerance: f64,
    pub max_newton: usize,
    /// Newton iterations the step length aims at.
    pub target_newton: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            initial_step: 0.02,
            min_step: 1e-6,
            max_step: 0.25,
            tolerance: 1e-9,
            max_newton: 8,
            target_newton: 3,
        }
    }
}

/// Unit null vector of an n × (n+1) matrix, oriented to have positive dot product with
/// `previous` (or positive last component when there is none).
pub fn tangent(
    jac: &DMatrix<f64>,
    previous: Option<&DVector<f64>>,
) -> Result<DVector<f64>, AnalysisError> {
    let n = jac.nrows();
    let m = n + 1;
    let mut a = DMatrix::zeros(m, m);
    a.view_mut((0, 0), (n, m)).copy_from(jac);
    let mut rhs = DVector::zeros(m);
    rhs[n] = 1.0;
    let border: DVector<f64> = match previous {
        Some(t) => t.clone(),
        None => {
            // The coordinate direction along which the Jacobian is least singular to
            // drop: take the last one (the continuation parameter) unless that fails.
            let mut e = DVector::zeros(m);
            e[n] = 1.0;
            e
        }
    };
    for j in 0..m {
        a[(n, j)] = border[j];
    }
    let solve = |a: DMatrix<f64>| a.lu().solve(&rhs);
    let mut t = match solve(a.clone()) {
        Some(t) if t.iter().all(|v| v.is_finite()) => t,
        _ => {
            // Border with the other coordinates in turn.
            let mut found = None;
            for k in 0..m {
                let mut b = a.clone();
                for j in 0..m {
                    b[(n, j)] = if j == k { 1.0 } else { 0.0 };
                }
                if let Some(t) = solve(b) {
                    if t.iter().all(|v| v.is_finite()) {
                        found = Some(t);
                        break;
                    }
                }
            }
            found.ok_or_else(|| {
                AnalysisError::NoConvergence("singular continuation Jacobian".into())
            })?
        }
    };
    let norm = t.norm();
    if norm == 0.0 || !norm.is_finite() {
        return Err(AnalysisError::NoConvergence("degenerate tangent".into()));
    }
    t /= norm;
    let orient = match previous {
        Some(p) => t.dot(p),
        None => t[n],
    };
    if orient < 0.0 {
        t = -t;
    }
    Ok(t)
}

/// Newton's method on F(z) = 0 with the last coordinate held fixed.
pub fn correct_fixed_last<C: Curve + ?Sized>(
    curve: &C,
    z: DVector<f64>,
    settings: &Settings,
) -> Result<(DVector<f64>, DMatrix<f64>, usize), AnalysisError> {
    let n = curve.equations();
    correct_fixed(curve, z, n, settings)
}

/// Newton's method on F(z) = 0 with coordinate `fixed` held at its value.
pub fn correct_fixed<C: Curve + ?Sized>(
    curve: &C,
    mut z: DVector<f64>,
    fixed: usize,
    settings: &Settings,
) -> Result<(DVector<f64>, DMatrix<f64>, usize), AnalysisError> {
    let n = curve.equations();
    let free: Vec<usize> = (0..=n).filter(|&k| k != fixed).collect();
    for it in 0..settings.max_newton * 2 {
        let (f, j) = curve.eval(&z)?;
        let a = DMatrix::from_fn(n, n, |r, c| j[(r, free[c])]);
        let dz = a
            .lu()
            .solve(&(-&f))
            .ok_or_else(|| AnalysisError::NoConvergence("singular Newton matrix".into()))?;
        for (k, &col) in free.iter().enumerate() {
            z[col] += dz[k];
        }
        if !z.iter().all(|v| v.is_finite()) {
            break;
        }
        if dz.norm() < settings.tolerance && f.norm() < settings.tolerance.sqrt() {
            let (_, j) = curve.eval(&z)?;
            return Ok((z, j, it + 1));
        }
    }
    Err(AnalysisError::NoConvergence(
        "Newton's method did not converge on the first point".into(),
    ))
}

/// Newton's method on the bordered system from the predicted point.
fn correct<C: Curve + ?Sized>(
    curve: &C,
    predicted: &DVector<f64>,
    t: &DVector<f64>,
    settings: &Settings,
) -> Result<(DVector<f64>, DMatrix<f64>, usize), AnalysisError> {
    let n = curve.equations();
    let m = n + 1;
    let mut z = predicted.clone();
    for it in 0..settings.max_newton {
        let (f, j) = curve.eval(&z)?;
        let mut a = DMatrix::zeros(m, m);
        a.view_mut((0, 0), (n, m)).copy_from(&j);
        for k in 0..m {
            a[(n, k)] = t[k];
        }
        let mut rhs = DVector::zeros(m);
        for k in 0..n {
            rhs[k] = -f[k];
        }
        rhs[n] = -t.dot(&(&z - predicted));
        let dz = a
            .lu()
            .solve(&rhs)
            .ok_or_else(|| AnalysisError::NoConvergence("singular bordered matrix".into()))?;
        z += &dz;
        if !z.iter().all(|v| v.is_finite()) {
            break;
        }
        if dz.norm() < settings.tolerance && f.norm() < settings.tolerance.sqrt() {
            let (f2, j2) = curve.eval(&z)?;
            if f2.norm() < 1e3 * settings.tolerance {
                return Ok((z, j2, it + 1));
            }
        }
    }
    Err(AnalysisError::NoConvergence(
        "corrector did not converge".into(),
    ))
}

/// One accepted point on the curve.
#[derive(Debug, Clone)]
pub struct CurvePoint {
    pub z: DVector<f64>,
    pub tangent: DVector<f64>,
    pub jacobian: DMatrix<f64>,
}

/// Follows the curve from a converged point `z0` (with Jacobian `j0`) in the direction
/// whose tangent has positive dot product with `direction`, calling `accept` on each new
/// point; `accept` returns false to stop. Returns the points (without z0).
pub fn follow<C: Curve + ?Sized>(
    curve: &C,
    z0: DVector<f64>,
    j0: DMatrix<f64>,
    direction: &DVector<f64>,
    settings: &Settings,
    max_points: usize,
    mut accept: impl FnMut(&CurvePoint) -> bool,
) -> Result<Vec<CurvePoint>, AnalysisError> {
    let mut t = tangent(&j0, Some(direction))?;
    let mut current = CurvePoint {
        z: z0,
        tangent: t.clone(),
        jacobian: j0,
    };
    let mut ds = settings.initial_step;
    let mut points = Vec::new();
    while points.len() < max_points {
        let predicted = &current.z + &t * ds;
        match correct(curve, &predicted, &t, settings) {
            Ok((z, j, iterations)) => {
                let t_new = tangent(&j, Some(&t))?;
                // A tangent that turns by more than ~30° means the step jumped: retry.
                if t_new.dot(&t) < 0.85 && ds > 4.0 * settings.min_step {
                    ds *= 0.5;
                    continue;
                }
                let point = CurvePoint {
                    z,
                    tangent: t_new.clone(),
                    jacobian: j,
                };
                let go_on = accept(&point);
                points.push(point.clone());
                if !go_on {
                    break;
                }
                current = point;
                t = t_new;
                if iterations <= settings.target_newton {
                    ds = (ds * 1.5).min(settings.max_step);
                } else if iterations > settings.target_newton + 2 {
                    ds = (ds * 0.6).max(settings.min_step);
                }
            }
            Err(e) => {
                ds *= 0.5;
                if ds < settings.min_step {
                    if points.is_empty() {
                        return Err(e);
                    }
                    break;
                }
            }
        }
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit circle x² + y² = 1.
    struct Circle;
    impl Curve for Circle {
        fn equations(&self) -> usize {
            1
        }
        fn eval(&self, z: &DVector<f64>) -> Result<(DVector<f64>, DMatrix<f64>), AnalysisError> {
            let f = DVector::from_vec(vec![z[0] * z[0] + z[1] * z[1] - 1.0]);
            let j = DMatrix::from_row_slice(1, 2, &[2.0 * z[0], 2.0 * z[1]]);
            Ok((f, j))
        }
    }

    #[test]
    fn follows_a_circle_through_its_folds() {
        let z0 = DVector::from_vec(vec![1.0, 0.0]);
        let (_, j0) = Circle.eval(&z0).unwrap();
        let dir = DVector::from_vec(vec![0.0, 1.0]);
        let mut angle_covered = 0.0;
        let pts = follow(&Circle, z0, j0, &dir, &Settings::default(), 400, |p| {
            angle_covered = p.z[1].atan2(p.z[0]);
            // Stop after passing the fold at (−1, 0) into the lower half.
            !(angle_covered < 0.0 && angle_covered > -1.0)
        })
        .unwrap();
        for p in &pts {
            assert!((p.z.norm() - 1.0).abs() < 1e-8);
        }
        assert!(angle_covered < 0.0, "went round past x = −1");
    }
}

//! Periodic orbits of any system without delay, for any number of states: shooting with
//! the exact monodromy matrix, and its Floquet multipliers.
//!
//! The flow is integrated by the classical fourth-order Runge–Kutta method with a fixed
//! number of steps per period, together with the variational equation Φ̇ = J(x)Φ, whose
//! columns are dual-number evaluations of the system's own right-hand side (J·Φⱼ is the
//! derivative along Φⱼ). Newton's method on (x₀, T) solves x(T; x₀) = x₀ with the phase
//! fixed by one state held at its equilibrium value at t = 0; the converged Φ(T) is the
//! monodromy matrix, whose eigenvalues are the Floquet multipliers.

use crate::hopf::{Crossing, OnsetError, System, C64};
use crate::scalar::Dual64;
use nalgebra::{DMatrix, DVector};

/// A periodic orbit at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Orbit {
    pub speed: f64,
    pub period: f64,
    /// The state at t = 0 (on the phase section).
    pub start: Vec<f64>,
    /// Half peak-to-peak of each state over the orbit, from the integration grid.
    pub half_amplitudes: Vec<f64>,
    /// Eigenvalues of the monodromy matrix, largest modulus first (one of them is the
    /// trivial 1 of the flow's direction).
    pub multipliers: Vec<C64>,
    /// Newton iterations taken.
    pub iterations: usize,
}

/// Options of the shooting method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shooting {
    /// Runge–Kutta steps per period.
    pub steps: usize,
    /// The state held at its equilibrium value at t = 0 (the phase condition): one that
    /// crosses it twice a period, a rate for instance.
    pub phase_state: usize,
    /// Convergence: Newton steps below this (relative to the orbit's size).
    pub tolerance: f64,
    pub max_iterations: usize,
}

impl Default for Shooting {
    fn default() -> Self {
        Shooting {
            steps: 800,
            phase_state: 1,
            tolerance: 1e-11,
            max_iterations: 30,
        }
    }
}

fn rhs_f64<Y: System>(sys: &Y, speed: f64, x: &[f64]) -> Vec<f64> {
    let d: Vec<Dual64> = x.iter().map(|&v| Dual64::from_re(v)).collect();
    let mut out = vec![Dual64::from_re(0.0); x.len()];
    sys.rhs(speed, &d, &d, &mut out);
    out.iter().map(|v| v.re).collect()
}

/// f(x) and J(x)·Φ, a column per dual evaluation.
fn rhs_with_tangents<Y: System>(
    sys: &Y,
    speed: f64,
    x: &[f64],
    phi: &DMatrix<f64>,
) -> (Vec<f64>, DMatrix<f64>) {
    let n = x.len();
    let mut tangent = DMatrix::zeros(n, phi.ncols());
    let mut value = vec![0.0; n];
    let mut out = vec![Dual64::from_re(0.0); n];
    for j in 0..phi.ncols() {
        let d: Vec<Dual64> = (0..n).map(|i| Dual64::new(x[i], phi[(i, j)])).collect();
        sys.rhs(speed, &d, &d, &mut out);
        for i in 0..n {
            tangent[(i, j)] = out[i].eps;
            value[i] = out[i].re;
        }
    }
    (value, tangent)
}

/// x + c·k, a Runge–Kutta stage's argument.
fn shifted(x: &[f64], k: &[f64], c: f64) -> Vec<f64> {
    x.iter().zip(k).map(|(a, b)| a + c * b).collect()
}

/// One classical Runge–Kutta step of the state and its tangents.
fn rk4_step<Y: System>(
    sys: &Y,
    speed: f64,
    x: &[f64],
    phi: &DMatrix<f64>,
    h: f64,
) -> (Vec<f64>, DMatrix<f64>) {
    let (k1, p1) = rhs_with_tangents(sys, speed, x, phi);
    let (k2, p2) = rhs_with_tangents(
        sys,
        speed,
        &shifted(x, &k1, 0.5 * h),
        &(phi + &p1 * (0.5 * h)),
    );
    let (k3, p3) = rhs_with_tangents(
        sys,
        speed,
        &shifted(x, &k2, 0.5 * h),
        &(phi + &p2 * (0.5 * h)),
    );
    let (k4, p4) = rhs_with_tangents(sys, speed, &shifted(x, &k3, h), &(phi + &p3 * h));
    let next: Vec<f64> = (0..x.len())
        .map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
        .collect();
    let phi_next = phi + (p1 + p2 * 2.0 + p3 * 2.0 + p4) * (h / 6.0);
    (next, phi_next)
}

/// x(T) and Φ(T) from x₀, with the extremes of each state along the way.
fn flow<Y: System>(
    sys: &Y,
    speed: f64,
    x0: &[f64],
    period: f64,
    steps: usize,
) -> (Vec<f64>, DMatrix<f64>, Vec<(f64, f64)>) {
    let n = x0.len();
    let h = period / steps as f64;
    let mut x = x0.to_vec();
    let mut phi = DMatrix::identity(n, n);
    let mut range: Vec<(f64, f64)> = x.iter().map(|&v| (v, v)).collect();
    for _ in 0..steps {
        (x, phi) = rk4_step(sys, speed, &x, &phi, h);
        for (r, &v) in range.iter_mut().zip(&x) {
            *r = (r.0.min(v), r.1.max(v));
        }
    }
    (x, phi, range)
}

/// The state `time` after `x0` by `steps` fixed Runge–Kutta steps, without tangents: the
/// plain simulation the tests settle onto an orbit with.
pub fn simulate<Y: System>(sys: &Y, speed: f64, x0: &[f64], time: f64, steps: usize) -> Vec<f64> {
    let h = time / steps as f64;
    let mut x = x0.to_vec();
    for _ in 0..steps {
        let k1 = rhs_f64(sys, speed, &x);
        let k2 = rhs_f64(sys, speed, &shifted(&x, &k1, 0.5 * h));
        let k3 = rhs_f64(sys, speed, &shifted(&x, &k2, 0.5 * h));
        let k4 = rhs_f64(sys, speed, &shifted(&x, &k3, h));
        for i in 0..x.len() {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    x
}

/// Shooting for the periodic orbit at `speed` from a first guess (x₀, T).
pub fn shoot<Y: System>(
    sys: &Y,
    speed: f64,
    guess: &[f64],
    period: f64,
    options: &Shooting,
) -> Result<Orbit, OnsetError> {
    let n = sys.dimension();
    if sys.delay(speed) > 0.0 {
        return Err(OnsetError::InvalidRange(
            "shooting is for systems without delay".into(),
        ));
    }
    let k = options.phase_state;
    let anchor = guess[k];
    let mut x0 = guess.to_vec();
    let mut t = period;
    for iteration in 1..=options.max_iterations {
        let (x_end, phi, range) = flow(sys, speed, &x0, t, options.steps);
        let f_end = rhs_f64(sys, speed, &x_end);
        // [Φ − I, f(x(T)); e_kᵀ, 0] [δx; δT] = −[x(T) − x₀; x₀[k] − anchor]
        let mut jac = DMatrix::zeros(n + 1, n + 1);
        let mut residual = DVector::zeros(n + 1);
        for i in 0..n {
            for j in 0..n {
                jac[(i, j)] = phi[(i, j)] - if i == j { 1.0 } else { 0.0 };
            }
            jac[(i, n)] = f_end[i];
            residual[i] = x_end[i] - x0[i];
        }
        jac[(n, k)] = 1.0;
        residual[n] = x0[k] - anchor;
        let step = jac
            .lu()
            .solve(&(-residual))
            .ok_or_else(|| OnsetError::NoConvergence("singular shooting Jacobian".into()))?;
        let size = range
            .iter()
            .map(|(lo, hi)| hi - lo)
            .fold(0.0, f64::max)
            .max(1e-300);
        for i in 0..n {
            x0[i] += step[i];
        }
        t += step[n];
        if !(t.is_finite() && t > 0.0 && x0.iter().all(|v| v.is_finite())) {
            break;
        }
        if step
            .iter()
            .take(n)
            .all(|d| d.abs() <= options.tolerance * size)
            && step[n].abs() <= options.tolerance * t
        {
            let (_, phi, range) = flow(sys, speed, &x0, t, options.steps);
            let mut multipliers: Vec<C64> = phi.complex_eigenvalues().iter().copied().collect();
            multipliers.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
            return Ok(Orbit {
                speed,
                period: t,
                start: x0,
                half_amplitudes: range.iter().map(|(lo, hi)| 0.5 * (hi - lo)).collect(),
                multipliers,
                iterations: iteration,
            });
        }
    }
    Err(OnsetError::NoConvergence(format!(
        "shooting did not converge at V = {speed} m/s"
    )))
}

/// The first guess of the orbit at `speed` from the Hopf point's normal form: the
/// critical mode scaled to the predicted amplitude, with the phase that holds
/// `phase_state` at its equilibrium value, and the period 2π/ω.
pub fn normal_form_guess(
    crossing: &Crossing,
    equilibrium: &[f64],
    speed: f64,
    reference_state: usize,
) -> (Vec<f64>, f64) {
    let q = &crossing.mode;
    let distance = (speed - crossing.speed).abs().sqrt();
    let r = q[reference_state];
    // Rotate so the reference state's component is real: its rate's is then imaginary.
    let unit = if r.norm() > 0.0 {
        r.conj() / r.norm()
    } else {
        C64::new(1.0, 0.0)
    };
    let scale = crossing.amplitude_coefficients[reference_state] * distance / r.norm().max(1e-300);
    let x0 = equilibrium
        .iter()
        .zip(q)
        .map(|(e, c)| e + scale * (c * unit).re)
        .collect();
    (x0, 2.0 * std::f64::consts::PI / crossing.omega)
}

//! Periodic orbits of the memoryless (Somieski) gear by single shooting.
//!
//! Unknowns (ψ₀, y₀, T, V) with the phase condition ψ̇(0) = 0 (the orbit starts at a
//! turning point of ψ); equations φ_T(ψ₀, 0, y₀; V) − (ψ₀, 0, y₀) = 0. The flow φ is the
//! project's own adaptive Dormand–Prince [`Simulation`], which steps exactly onto the
//! kinks of Somieski's piecewise loads, so the orbit is as accurate as the integrator
//! tolerance (not limited by the smoothness of the loads, as a Fourier or polynomial
//! representation would be). Derivatives by finite differences of the flow.
//!
//! The Floquet multipliers are the eigenvalues of the monodromy matrix ∂φ_T/∂x₀
//! (3 × 3, one multiplier is the trivial 1). The vector field is continuous across the
//! kinks (only its derivative jumps), so no saltation matrix is needed.

use super::continuation::Curve;
use super::AnalysisError;
use nalgebra::{Complex, DMatrix, DVector, Matrix3};
use rayon::prelude::*;
use shimmy_core::model::Inputs;
use shimmy_core::params::Parameters;
use shimmy_core::simulation::Simulation;

/// Integrator tolerance for the orbit itself.
pub const SHOOTING_TOLERANCE: f64 = 1e-11;
/// Finite-difference step in the scaled unknowns.
const FD_STEP: f64 = 1e-6;

/// The end state of the flow over time `t` from (ψ, ψ̇, y₁) at speed `v`, and the
/// vector field there.
pub fn flow(
    p: &Parameters,
    load: f64,
    v: f64,
    x0: [f64; 3],
    t: f64,
) -> Result<([f64; 3], [f64; 3]), AnalysisError> {
    let mut q = p.clone();
    q.psi0 = x0[0];
    q.psi_dot0 = x0[1];
    q.y0 = x0[2];
    q.tolerance = p.tolerance.min(SHOOTING_TOLERANCE);
    let mut sim = Simulation::new(q, Inputs::constant(v, load), 0.0)?;
    sim.advance_to(t)?;
    let x = sim.state();
    let f = sim.snapshot().derivative;
    Ok(([x[0], x[1], x[2]], [f[0], f[1], f[2]]))
}

/// Half peak-to-peak amplitudes of ψ and y₁ over one period of the orbit: each extremum
/// is bracketed on a grid of `n` steps and then located by bisection on the sign of the
/// derivative (from the simulator's vector field), so the amplitudes are as accurate
/// as the orbit itself.
pub fn orbit_amplitudes(
    p: &Parameters,
    load: f64,
    v: f64,
    x0: [f64; 3],
    period: f64,
    n: usize,
) -> Result<(f64, f64), AnalysisError> {
    let mut q = p.clone();
    q.psi0 = x0[0];
    q.psi_dot0 = x0[1];
    q.y0 = x0[2];
    q.tolerance = p.tolerance.min(SHOOTING_TOLERANCE);
    let mut sim = Simulation::new(q, Inputs::constant(v, load), 0.0)?;
    let mut states = Vec::with_capacity(n + 1);
    states.push(sim.clone());
    for k in 1..=n {
        sim.advance_to(period * k as f64 / n as f64)?;
        states.push(sim.clone());
    }
    // Derivative of component i (0: ψ, 2: y₁) at a simulation's current state.
    let slope = |s: &Simulation, i: usize| s.snapshot().derivative[i];
    let value = |s: &Simulation, i: usize| s.state()[i];
    let extremum = |i: usize, max: bool| -> Result<f64, AnalysisError> {
        let sign = if max { 1.0 } else { -1.0 };
        let mut best = value(&states[0], i);
        for k in 0..n {
            let (a, b) = (&states[k], &states[k + 1]);
            best = if max {
                best.max(value(b, i))
            } else {
                best.min(value(b, i))
            };
            // A maximum (minimum): the slope goes from + to − (− to +).
            if sign * slope(a, i) > 0.0 && sign * slope(b, i) <= 0.0 {
                let (mut lo, mut hi) = (a.time(), b.time());
                let mut s = a.clone();
                for _ in 0..48 {
                    if hi - lo <= 1e-13 * period {
                        break;
                    }
                    let mid = 0.5 * (lo + hi);
                    s = a.clone();
                    s.advance_to(mid)?;
                    if sign * slope(&s, i) > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                best = if max {
                    best.max(value(&s, i))
                } else {
                    best.min(value(&s, i))
                };
            }
        }
        Ok(best)
    };
    let psi = 0.5 * (extremum(0, true)? - extremum(0, false)?);
    let y = 0.5 * (extremum(2, true)? - extremum(2, false)?);
    Ok((psi, y))
}

/// Scaled end-start gap and the vector field at the end of one flow.
type Gap = ([f64; 3], [f64; 3]);

/// Scales of the unknowns: z = (ψ₀, y₀/σ, T/T_ref, V/V_ref).
#[derive(Debug, Clone, Copy)]
pub struct Scales {
    pub period: f64,
    pub speed: f64,
    pub rate: f64,
    pub y: f64,
}

/// The shooting equations as a curve in (ψ₀, y₀, T, V).
pub struct Shooting {
    pub params: Parameters,
    pub load: f64,
    pub scales: Scales,
}

impl Shooting {
    pub fn new(params: &Parameters, load: f64, period: f64, speed: f64) -> Self {
        Shooting {
            params: params.clone(),
            load,
            scales: Scales {
                period,
                speed,
                rate: 2.0 * std::f64::consts::PI / period,
                y: params.sigma,
            },
        }
    }

    /// (x₀, T, V) from scaled unknowns.
    pub fn unpack(&self, z: &DVector<f64>) -> ([f64; 3], f64, f64) {
        (
            [z[0], 0.0, z[1] * self.scales.y],
            z[2] * self.scales.period,
            z[3] * self.scales.speed,
        )
    }

    pub fn pack(&self, psi0: f64, y0: f64, period: f64, speed: f64) -> DVector<f64> {
        DVector::from_vec(vec![
            psi0,
            y0 / self.scales.y,
            period / self.scales.period,
            speed / self.scales.speed,
        ])
    }

    fn scaled_gap(&self, end: &[f64; 3], start: &[f64; 3]) -> [f64; 3] {
        [
            end[0] - start[0],
            (end[1] - start[1]) / self.scales.rate,
            (end[2] - start[2]) / self.scales.y,
        ]
    }

    fn check(&self, z: &DVector<f64>) -> Result<(), AnalysisError> {
        let (_, t, v) = self.unpack(z);
        if !(t > 0.0 && t.is_finite() && v > 0.0 && v.is_finite()) {
            return Err(AnalysisError::NoConvergence(
                "shooting left the admissible region (T > 0, V > 0)".into(),
            ));
        }
        Ok(())
    }

    /// Monodromy matrix ∂φ_T/∂x₀ by central differences, and its eigenvalues.
    pub fn monodromy(
        &self,
        x0: [f64; 3],
        period: f64,
        speed: f64,
    ) -> Result<(Matrix3<f64>, Vec<Complex<f64>>), AnalysisError> {
        let steps = [1e-6, 1e-6 * self.scales.rate, 1e-6 * self.scales.y];
        let cols: Vec<Result<[f64; 3], AnalysisError>> = (0..3)
            .into_par_iter()
            .map(|k| {
                let mut xp = x0;
                let mut xm = x0;
                xp[k] += steps[k];
                xm[k] -= steps[k];
                let (ep, _) = flow(&self.params, self.load, speed, xp, period)?;
                let (em, _) = flow(&self.params, self.load, speed, xm, period)?;
                Ok([
                    (ep[0] - em[0]) / (2.0 * steps[k]),
                    (ep[1] - em[1]) / (2.0 * steps[k]),
                    (ep[2] - em[2]) / (2.0 * steps[k]),
                ])
            })
            .collect();
        let mut m = Matrix3::zeros();
        for (k, c) in cols.into_iter().enumerate() {
            let c = c?;
            for i in 0..3 {
                m[(i, k)] = c[i];
            }
        }
        let ev = m.complex_eigenvalues();
        Ok((m, ev.iter().copied().collect()))
    }
}

impl Curve for Shooting {
    fn equations(&self) -> usize {
        3
    }

    fn residual(&self, z: &DVector<f64>) -> Result<DVector<f64>, AnalysisError> {
        self.check(z)?;
        let (x0, t, v) = self.unpack(z);
        let (end, _) = flow(&self.params, self.load, v, x0, t)?;
        Ok(DVector::from_row_slice(&self.scaled_gap(&end, &x0)))
    }

    fn eval(&self, z: &DVector<f64>) -> Result<(DVector<f64>, DMatrix<f64>), AnalysisError> {
        self.check(z)?;
        // Base run and the three perturbed runs (ψ₀, y₀, V) in parallel; T by the
        // vector field at the end point.
        let runs: Vec<Result<Gap, AnalysisError>> = [None, Some(0), Some(1), Some(3)]
            .into_par_iter()
            .map(|which| {
                let mut zz = z.clone();
                if let Some(k) = which {
                    zz[k] += FD_STEP;
                }
                let (x0, t, v) = self.unpack(&zz);
                let (end, f) = flow(&self.params, self.load, v, x0, t)?;
                Ok((self.scaled_gap(&end, &x0), f))
            })
            .collect();
        let mut results = Vec::with_capacity(4);
        for r in runs {
            results.push(r?);
        }
        let (g0, f_end) = results[0];
        let mut j = DMatrix::zeros(3, 4);
        for (col, r) in [(0usize, 1usize), (1, 2), (3, 3)] {
            for i in 0..3 {
                j[(i, col)] = (results[r].0[i] - g0[i]) / FD_STEP;
            }
        }
        let ft = [
            f_end[0] * self.scales.period,
            f_end[1] * self.scales.period / self.scales.rate,
            f_end[2] * self.scales.period / self.scales.y,
        ];
        for i in 0..3 {
            j[(i, 2)] = ft[i];
        }
        Ok((DVector::from_row_slice(&g0), j))
    }
}

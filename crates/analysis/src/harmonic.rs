//! Periodic orbits of the von Schlippe gear by harmonic balance with the exact delay
//! factor, and their Floquet multipliers from a discretised monodromy operator.
//!
//! At constant speed the von Schlippe loads are linear, and the delay is the constant
//! time τ = 2a/V, so the gear is `ξ̇ = A₀ξ(t) + A₁ξ(t − τ) + g(ξ) e₂` about its
//! straight-running equilibrium, with the only nonlinearity the polynomial structural
//! stiffness g = (b_ψ/2)ξ_ψ² + (c_ψ/6)ξ_ψ³ (plus the same in y₁ when the tyre law has
//! curvature). On a periodic orbit ξ(t − τ) is the same orbit shifted, so harmonic k
//! of the delayed term is e^{−ikωτ} times harmonic k: with s = ikω,
//!
//! ```text
//! det Δ(s) ψ_k − adj(Δ(s))₀₁ G_k = 0,     k = 0 … N,   Δ(s) = sI − A₀ − A₁e^{−sτ},
//! ```
//!
//! where G_k is harmonic k of g(ξ(t)) (alternating frequency–time: 4N + 4 samples,
//! exact for the cubic). The phase condition Im ψ₁ = 0 puts a maximum of the first
//! harmonic at t = 0. The nonlinearity is a polynomial, so the Fourier coefficients
//! decay geometrically and a few harmonics suffice; the truncation is checked by the
//! size of the last harmonic.
//!
//! Floquet: the variational equation `η̇ = A(t)η + A₁η(t − τ)` is a periodic delay
//! equation; its monodromy operator acts on (η(0), history over [−τ, 0]). Only
//! w = (A₁η)₁ of the history enters, so the operator is discretised on
//! (η(0), w(−h), …, w(−Jh)) with h = T/M ≤ τ/16, classical RK4 over one period and
//! cubic Lagrange interpolation of the stored w for the delayed values (4th order).

use super::continuation::Curve;
use super::AnalysisError;
use nalgebra::{Complex, DMatrix, DVector};
use shimmy_core::onset::{linearise, Linearisation};
use shimmy_core::params::Parameters;
use std::f64::consts::PI;

type C64 = Complex<f64>;

/// A periodic orbit from harmonic balance.
#[derive(Debug, Clone)]
pub struct FourierOrbit {
    pub speed: f64,
    pub omega: f64,
    pub psi_eq: f64,
    /// ψ_k for k = 0 … N (deviation from equilibrium), ψ(t) = ψ₀ + 2 Σ Re ψ_k e^{ikωt}.
    pub psi: Vec<C64>,
    /// y₁ harmonics (deviation from σψ_eq).
    pub y: Vec<C64>,
}

impl FourierOrbit {
    pub fn period(&self) -> f64 {
        2.0 * PI / self.omega
    }

    fn eval(c: &[C64], theta: f64) -> f64 {
        // e^{ikθ} as powers of e^{iθ}: one sine and cosine per point instead of one per
        // harmonic (the orbit is evaluated at every stage of the Floquet integration).
        let step = C64::from_polar(1.0, theta);
        let mut e = step;
        let mut v = c[0].re;
        for ck in c.iter().skip(1) {
            v += 2.0 * (ck * e).re;
            e *= step;
        }
        v
    }

    /// ψ deviation at time t.
    pub fn psi_at(&self, t: f64) -> f64 {
        Self::eval(&self.psi, self.omega * t)
    }
    pub fn y_at(&self, t: f64) -> f64 {
        Self::eval(&self.y, self.omega * t)
    }

    /// The time in [0, T) at which ψ is largest (Newton's method on ψ̇ from a grid).
    pub fn time_of_max_psi(&self) -> f64 {
        let n = 512;
        let mut best = 0;
        let mut best_v = f64::NEG_INFINITY;
        for j in 0..n {
            let v = Self::eval(&self.psi, 2.0 * PI * j as f64 / n as f64);
            if v > best_v {
                best_v = v;
                best = j;
            }
        }
        let mut th = 2.0 * PI * best as f64 / n as f64;
        for _ in 0..10 {
            let (mut d1, mut d2) = (0.0, 0.0);
            for (k, ck) in self.psi.iter().enumerate().skip(1) {
                let kf = k as f64;
                let e = ck * C64::from_polar(1.0, kf * th);
                d1 += -2.0 * kf * e.im;
                d2 += -2.0 * kf * kf * e.re;
            }
            if d2 >= 0.0 {
                break;
            }
            th -= d1 / d2;
        }
        th.rem_euclid(2.0 * PI) / self.omega
    }

    /// Half peak-to-peak amplitudes of ψ and y₁.
    pub fn amplitudes(&self) -> (f64, f64) {
        (half_peak_to_peak(&self.psi), half_peak_to_peak(&self.y))
    }

    /// Relative size of the last harmonic: the truncation error indicator.
    pub fn tail(&self) -> f64 {
        let n = self.psi.len() - 1;
        let top = self
            .psi
            .iter()
            .skip(1)
            .map(|c| c.norm())
            .fold(0.0, f64::max);
        if top == 0.0 {
            0.0
        } else {
            self.psi[n].norm().max(self.psi[n - 1].norm()) / top
        }
    }
}

/// Half peak-to-peak of a Fourier series: sampled, then each extremum polished by
/// Newton's method on the derivative.
pub fn half_peak_to_peak(c: &[C64]) -> f64 {
    let n = 256;
    let vals: Vec<f64> = (0..n)
        .map(|j| FourierOrbit::eval(c, 2.0 * PI * j as f64 / n as f64))
        .collect();
    let (mut imax, mut imin) = (0, 0);
    for j in 0..n {
        if vals[j] > vals[imax] {
            imax = j;
        }
        if vals[j] < vals[imin] {
            imin = j;
        }
    }
    let polish = |j: usize| -> f64 {
        let mut th = 2.0 * PI * j as f64 / n as f64;
        for _ in 0..8 {
            let (mut d1, mut d2) = (0.0, 0.0);
            let step = C64::from_polar(1.0, th);
            let mut power = step;
            for (k, ck) in c.iter().enumerate().skip(1) {
                let kf = k as f64;
                let e = ck * power;
                power *= step;
                d1 += 2.0 * (e * C64::new(0.0, kf)).re;
                d2 += -2.0 * kf * kf * e.re;
            }
            if d2 == 0.0 {
                break;
            }
            let step = d1 / d2;
            if step.abs() > 2.0 * PI / n as f64 {
                break;
            }
            th -= step;
        }
        FourierOrbit::eval(c, th)
    };
    0.5 * (polish(imax) - polish(imin))
}

/// Harmonic-balance equations as a curve in (Fourier coefficients, ω, V).
pub struct HarmonicBalance {
    pub params: Parameters,
    pub load: f64,
    pub harmonics: usize,
    pub omega_ref: f64,
    pub speed_ref: f64,
    samples: usize,
    /// e^{ikθ_j}, k = 0 … N, j = 0 … M−1.
    table: Vec<Vec<C64>>,
}

fn adj01(m: &[[C64; 3]; 3]) -> C64 {
    // (Δ⁻¹)₀₁ = C₁₀ / det, cofactor C₁₀ = −(m₀₁m₂₂ − m₀₂m₂₁).
    -(m[0][1] * m[2][2] - m[0][2] * m[2][1])
}

fn det3(m: &[[C64; 3]; 3]) -> C64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// y₁ harmonic from ψ harmonic: the string equation has no delay.
fn y_factor(lin: &Linearisation, s: C64) -> C64 {
    (lin.a0[2][0] + s * lin.a0[2][1]) / (s - lin.a0[2][2])
}

impl HarmonicBalance {
    pub fn new(
        params: &Parameters,
        load: f64,
        harmonics: usize,
        omega_ref: f64,
        speed_ref: f64,
    ) -> Self {
        let samples = 4 * harmonics + 4;
        let table = (0..=harmonics)
            .map(|k| {
                (0..samples)
                    .map(|j| C64::from_polar(1.0, 2.0 * PI * (k * j) as f64 / samples as f64))
                    .collect()
            })
            .collect();
        HarmonicBalance {
            params: params.clone(),
            load,
            harmonics,
            omega_ref,
            speed_ref,
            samples,
            table,
        }
    }

    /// Number of unknowns (2N + 2).
    pub fn unknowns(&self) -> usize {
        2 * self.harmonics + 2
    }

    /// ψ harmonics, ω, V from scaled unknowns.
    pub fn unpack(&self, z: &DVector<f64>) -> (Vec<C64>, f64, f64) {
        let n = self.harmonics;
        let mut psi = vec![C64::new(0.0, 0.0); n + 1];
        psi[0] = C64::new(z[0], 0.0);
        psi[1] = C64::new(z[1], 0.0);
        for k in 2..=n {
            psi[k] = C64::new(z[2 * k - 2], z[2 * k - 1]);
        }
        (
            psi,
            z[2 * n] * self.omega_ref,
            z[2 * n + 1] * self.speed_ref,
        )
    }

    pub fn pack(&self, psi: &[C64], omega: f64, speed: f64) -> DVector<f64> {
        let n = self.harmonics;
        let mut z = DVector::zeros(2 * n + 2);
        z[0] = psi[0].re;
        z[1] = psi[1].norm();
        for k in 2..=n {
            if let Some(c) = psi.get(k) {
                z[2 * k - 2] = c.re;
                z[2 * k - 1] = c.im;
            }
        }
        z[2 * n] = omega / self.omega_ref;
        z[2 * n + 1] = speed / self.speed_ref;
        z
    }

    pub fn linearisation(&self, speed: f64) -> Result<Linearisation, AnalysisError> {
        Ok(linearise(&self.params, speed, self.load)?)
    }

    /// The orbit at scaled unknowns z.
    pub fn orbit(&self, z: &DVector<f64>) -> Result<FourierOrbit, AnalysisError> {
        let (psi, omega, speed) = self.unpack(z);
        let lin = self.linearisation(speed)?;
        let y = psi
            .iter()
            .enumerate()
            .map(|(k, c)| y_factor(&lin, C64::new(0.0, k as f64 * omega)) * c)
            .collect();
        Ok(FourierOrbit {
            speed,
            omega,
            psi_eq: lin.psi_eq,
            psi,
            y,
        })
    }

    /// What the residual needs from (ω, V) alone: the linearisation and, per harmonic k,
    /// the y₁ factor, det Δ(ikω) and the cofactor of Δ(ikω) that couples the
    /// nonlinearity into ψ. They hold the delay's e^(−ikωτ), so sparing them is most of
    /// the cost when only the ψ coefficients move (all but two columns of the Jacobian).
    fn speed_factors(&self, omega: f64, speed: f64) -> Result<SpeedFactors, AnalysisError> {
        if !(omega > 0.0 && speed > 0.0 && omega.is_finite() && speed.is_finite()) {
            return Err(AnalysisError::NoConvergence(
                "harmonic balance left the admissible region (ω > 0, V > 0)".into(),
            ));
        }
        let lin = self.linearisation(speed)?;
        let n = self.harmonics;
        let mut factors = SpeedFactors {
            y: Vec::with_capacity(n + 1),
            det: Vec::with_capacity(n + 1),
            adj: Vec::with_capacity(n + 1),
            lin,
        };
        for k in 0..=n {
            let s = C64::new(0.0, k as f64 * omega);
            let delta = factors.lin.characteristic_matrix(s);
            factors.y.push(y_factor(&factors.lin, s));
            factors.det.push(det3(&delta));
            factors.adj.push(adj01(&delta));
        }
        Ok(factors)
    }

    fn residual_at(&self, z: &DVector<f64>) -> Result<DVector<f64>, AnalysisError> {
        let (psi, omega, speed) = self.unpack(z);
        let factors = self.speed_factors(omega, speed)?;
        Ok(self.residual_with(&factors, &psi))
    }

    /// ξ_ψ and ξ_y at the M sample instants of one period.
    fn samples(&self, factors: &SpeedFactors, psi: &[C64]) -> (Vec<f64>, Vec<f64>) {
        let yk: Vec<C64> = psi.iter().zip(&factors.y).map(|(c, f)| f * c).collect();
        (0..self.samples)
            .map(|j| {
                let (mut p, mut y) = (psi[0].re, yk[0].re);
                for k in 1..=self.harmonics {
                    let e = self.table[k][j];
                    p += 2.0 * (psi[k] * e).re;
                    y += 2.0 * (yk[k] * e).re;
                }
                (p, y)
            })
            .unzip()
    }

    /// Balance equation k, (det Δ(ikω) ψ_k − C(ikω) g_k)/scale_k, with g_k the k-th
    /// Fourier coefficient of the sampled nonlinearity `g`. Linear in (ψ_k, g), so it
    /// serves the residual and its derivatives alike.
    fn balance(&self, factors: &SpeedFactors, k: usize, psi_k: C64, g: &[f64]) -> C64 {
        let mut gk = C64::new(0.0, 0.0);
        for (gj, e) in g.iter().zip(&self.table[k]) {
            gk += gj * e.conj();
        }
        gk /= self.samples as f64;
        // A fixed scale (det Δ(s) ~ s³ for large s): a scale depending on the
        // unknowns would saturate the residual and stall Newton's method.
        let kf = k as f64;
        let scale = self.omega_ref.powi(3) * (1.0 + kf * kf * kf);
        (factors.det[k] * psi_k - factors.adj[k] * gk) / scale
    }

    /// Writes balance equation k into its rows: the real part of k = 0 (ψ₀ is real),
    /// real and imaginary parts of the others.
    fn put_balance(k: usize, value: C64, mut write: impl FnMut(usize, f64)) {
        if k == 0 {
            write(0, value.re);
        } else {
            write(2 * k - 1, value.re);
            write(2 * k, value.im);
        }
    }

    fn residual_with(&self, factors: &SpeedFactors, psi: &[C64]) -> DVector<f64> {
        let lin = &factors.lin;
        let (p, y) = self.samples(factors, psi);
        let g: Vec<f64> = p
            .iter()
            .zip(&y)
            .map(|(&p, &y)| {
                0.5 * lin.b_psi * p * p
                    + lin.c_psi / 6.0 * p * p * p
                    + 0.5 * lin.b_y1 * y * y
                    + lin.c_y1 / 6.0 * y * y * y
            })
            .collect();
        let mut r = DVector::zeros(2 * self.harmonics + 1);
        for (k, &psi_k) in psi.iter().enumerate().take(self.harmonics + 1) {
            Self::put_balance(k, self.balance(factors, k, psi_k, &g), |row, v| r[row] = v);
        }
        r
    }
}

impl HarmonicBalance {
    /// Harmonic k and the derivative of ψ_k along unknown c (< 2N): 1 for a real part,
    /// i for an imaginary part (the layout of [`HarmonicBalance::unpack`]).
    fn psi_unknown(c: usize) -> (usize, C64) {
        match c {
            0 => (0, C64::new(1.0, 0.0)),
            1 => (1, C64::new(1.0, 0.0)),
            _ if c.is_multiple_of(2) => (c / 2 + 1, C64::new(1.0, 0.0)),
            _ => (c.div_ceil(2), C64::new(0.0, 1.0)),
        }
    }

    /// The Jacobian's columns for the ψ unknowns, exactly. The residual is linear in ψ
    /// but for the nonlinearity g(ξ_ψ, ξ_y), whose change along a ψ direction is its
    /// slope at the samples times that direction's samples: one pass over the samples
    /// per column instead of two residuals of a central difference.
    fn psi_jacobian(&self, factors: &SpeedFactors, psi: &[C64], j: &mut DMatrix<f64>) {
        let lin = &factors.lin;
        // Slopes of g in ξ_ψ and ξ_y at the samples.
        let (p, y) = self.samples(factors, psi);
        let slope_psi: Vec<f64> = p
            .iter()
            .map(|&p| lin.b_psi * p + 0.5 * lin.c_psi * p * p)
            .collect();
        let slope_y: Vec<f64> = y
            .iter()
            .map(|&y| lin.b_y1 * y + 0.5 * lin.c_y1 * y * y)
            .collect();
        let mut dg = vec![0.0; self.samples];
        for c in 0..2 * self.harmonics {
            let (k, dpsi) = Self::psi_unknown(c);
            let dy = factors.y[k] * dpsi;
            for (jj, d) in dg.iter_mut().enumerate() {
                let (dp, dyj) = if k == 0 {
                    (dpsi.re, dy.re)
                } else {
                    let e = self.table[k][jj];
                    (2.0 * (dpsi * e).re, 2.0 * (dy * e).re)
                };
                *d = slope_psi[jj] * dp + slope_y[jj] * dyj;
            }
            for row_k in 0..=self.harmonics {
                let own = if row_k == k { dpsi } else { C64::new(0.0, 0.0) };
                let d = self.balance(factors, row_k, own, &dg);
                Self::put_balance(row_k, d, |row, v| j[(row, c)] = v);
            }
        }
    }
}

struct SpeedFactors {
    lin: Linearisation,
    y: Vec<C64>,
    det: Vec<C64>,
    adj: Vec<C64>,
}

impl Curve for HarmonicBalance {
    fn equations(&self) -> usize {
        2 * self.harmonics + 1
    }

    fn residual(&self, z: &DVector<f64>) -> Result<DVector<f64>, AnalysisError> {
        self.residual_at(z)
    }

    fn eval(&self, z: &DVector<f64>) -> Result<(DVector<f64>, DMatrix<f64>), AnalysisError> {
        let (psi, omega, speed) = self.unpack(z);
        let base = self.speed_factors(omega, speed)?;
        let f = self.residual_with(&base, &psi);
        let nu = self.unknowns();
        // The first 2N unknowns are ψ coefficients: perturbing them leaves (ω, V) and so
        // the factors unchanged.
        let psi_unknowns = 2 * self.harmonics;
        let mut j = DMatrix::zeros(nu - 1, nu);
        self.psi_jacobian(&base, &psi, &mut j);
        // ω and V enter through the delay's exponentials: central differences.
        for c in psi_unknowns..nu {
            let h = 1e-7 * z[c].abs().max(1e-3);
            let mut zp = z.clone();
            let mut zm = z.clone();
            zp[c] += h;
            zm[c] -= h;
            let fp = self.residual_at(&zp)?;
            let fm = self.residual_at(&zm)?;
            for i in 0..nu - 1 {
                j[(i, c)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        Ok((f, j))
    }
}

/// Most history nodes of the discretised monodromy operator (its size is 3 + this).
const MAX_HISTORY_NODES: usize = 240;

/// Floquet multipliers of a periodic orbit of the delay equation (all of them that the
/// discretisation resolves, largest modulus first).
pub fn floquet_multipliers(
    params: &Parameters,
    load: f64,
    orbit: &FourierOrbit,
) -> Result<Vec<C64>, AnalysisError> {
    floquet_multipliers_with(params, load, orbit, 16)
}

/// As [`floquet_multipliers`] with `per_delay` RK4 steps per delay interval τ.
pub fn floquet_multipliers_with(
    params: &Parameters,
    load: f64,
    orbit: &FourierOrbit,
    per_delay: usize,
) -> Result<Vec<C64>, AnalysisError> {
    let lin = linearise(params, orbit.speed, load)?;
    let period = orbit.period();
    let tau = lin.delay;
    let steps = if tau > 0.0 {
        ((per_delay.max(4) as f64 * period / tau).ceil() as usize).max(64)
    } else {
        128
    };
    // With a delay of many periods the history would need thousands of nodes: the
    // node count is capped (the step then grows, never beyond T/12).
    let steps = if tau > 0.0 && tau * steps as f64 / period > MAX_HISTORY_NODES as f64 {
        ((MAX_HISTORY_NODES as f64 * period / tau).ceil() as usize).max(12)
    } else {
        steps
    };
    let h = period / steps as f64;
    let hist = if tau > 0.0 {
        (tau / h).ceil() as usize + 3
    } else {
        0
    };
    let dim = 3 + hist;
    let (g0, g2) = (lin.a1[1][0], lin.a1[1][2]);
    // w values at grid indices −hist … steps, stored at offset `hist`.
    let mut w = DMatrix::<f64>::zeros(hist + steps + 1, dim);
    let mut x = DMatrix::<f64>::zeros(3, dim);
    for i in 0..3 {
        x[(i, i)] = 1.0;
    }
    for jh in 1..=hist {
        w[(hist - jh, 2 + jh)] = 1.0;
    }
    let set_w = |w: &mut DMatrix<f64>, idx: usize, x: &DMatrix<f64>| {
        for c in 0..dim {
            w[(idx, c)] = g0 * x[(0, c)] + g2 * x[(2, c)];
        }
    };
    set_w(&mut w, hist, &x);
    let delayed = |w: &DMatrix<f64>, t: f64| -> Vec<f64> {
        let mut out = vec![0.0; dim];
        if tau == 0.0 {
            return out;
        }
        let p = (t - tau) / h;
        let base = p.floor() as i64 - 1;
        let u = p - base as f64;
        // Lagrange weights on nodes 0, 1, 2, 3 at position u ∈ [1, 2).
        let lw = [
            -(u - 1.0) * (u - 2.0) * (u - 3.0) / 6.0,
            u * (u - 2.0) * (u - 3.0) / 2.0,
            -u * (u - 1.0) * (u - 3.0) / 2.0,
            u * (u - 1.0) * (u - 2.0) / 6.0,
        ];
        for (q, wq) in lw.iter().enumerate() {
            let idx = (base + q as i64 + hist as i64).clamp(0, (hist + steps) as i64) as usize;
            for c in 0..dim {
                out[c] += wq * w[(idx, c)];
            }
        }
        out
    };
    let a_at = |t: f64| -> [[f64; 3]; 3] {
        let mut a = lin.a0;
        let p = orbit.psi_at(t);
        let y = orbit.y_at(t);
        a[1][0] += lin.b_psi * p + 0.5 * lin.c_psi * p * p;
        a[1][2] += lin.b_y1 * y + 0.5 * lin.c_y1 * y * y;
        a
    };
    let rhs = |t: f64, x: &DMatrix<f64>, d: &[f64]| -> DMatrix<f64> {
        let a = a_at(t);
        let mut out = DMatrix::zeros(3, dim);
        for c in 0..dim {
            for i in 0..3 {
                out[(i, c)] = a[i][0] * x[(0, c)] + a[i][1] * x[(1, c)] + a[i][2] * x[(2, c)];
            }
            out[(1, c)] += d[c];
        }
        out
    };
    for n in 0..steps {
        let t = n as f64 * h;
        let d0 = delayed(&w, t);
        let dh = delayed(&w, t + 0.5 * h);
        let d1 = delayed(&w, t + h);
        let k1 = rhs(t, &x, &d0);
        let k2 = rhs(t + 0.5 * h, &(&x + &k1 * (0.5 * h)), &dh);
        let k3 = rhs(t + 0.5 * h, &(&x + &k2 * (0.5 * h)), &dh);
        let k4 = rhs(t + h, &(&x + &k3 * h), &d1);
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        set_w(&mut w, hist + n + 1, &x);
    }
    let mut mono = DMatrix::<f64>::zeros(dim, dim);
    for c in 0..dim {
        for i in 0..3 {
            mono[(i, c)] = x[(i, c)];
        }
        for jh in 1..=hist {
            mono[(2 + jh, c)] = w[(hist + steps - jh, c)];
        }
    }
    if !mono.iter().all(|v| v.is_finite()) {
        return Err(AnalysisError::NoConvergence(
            "monodromy operator is not finite".into(),
        ));
    }
    let mut ev: Vec<C64> = mono.complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    Ok(ev)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shimmy_core::onset::{onset, DEFAULT_SCAN};
    use shimmy_core::params::TyreKind;

    /// The equilibrium as a "periodic orbit" of any period T: at the Hopf speed the
    /// critical roots ±iω* of the characteristic equation (found by `onset`, from det Δ
    /// alone) must appear as multipliers e^{±iω*T} of the discretised monodromy
    /// operator, and no multiplier may lie outside the unit circle.
    #[test]
    fn monodromy_of_the_equilibrium_at_the_hopf_point_has_the_critical_pair() {
        let p = Parameters {
            tyre: TyreKind::VON_SCHLIPPE,
            ..Parameters::default()
        };
        let h = onset(&p, 9000.0, DEFAULT_SCAN).unwrap().unwrap();
        let period = 0.7 * 2.0 * PI / h.omega;
        let orbit = FourierOrbit {
            speed: h.speed,
            omega: 2.0 * PI / period,
            psi_eq: 0.0,
            psi: vec![C64::new(0.0, 0.0); 4],
            y: vec![C64::new(0.0, 0.0); 4],
        };
        let m = floquet_multipliers(&p, 9000.0, &orbit).unwrap();
        let expected = C64::from_polar(1.0, h.omega * period);
        let best = m
            .iter()
            .map(|mu| (mu - expected).norm().min((mu - expected.conj()).norm()))
            .fold(f64::INFINITY, f64::min);
        assert!(best < 1e-5, "closest multiplier is {best:e} from e^(i w T)");
        assert!(m.iter().all(|mu| mu.norm() < 1.0 + 1e-5), "{:?}", &m[..4]);
    }

    /// Harmonic balance at zero amplitude reduces to det Δ(iω) = 0: its residual at the
    /// Hopf point with a tiny first harmonic is tiny, and not so off it.
    #[test]
    fn harmonic_balance_reduces_to_the_characteristic_equation() {
        let p = Parameters {
            tyre: TyreKind::VON_SCHLIPPE,
            ..Parameters::default()
        };
        let h = onset(&p, 9000.0, DEFAULT_SCAN).unwrap().unwrap();
        let hb = HarmonicBalance::new(&p, 9000.0, 4, h.omega, h.speed);
        let mut psi = vec![C64::new(0.0, 0.0); 5];
        psi[1] = C64::new(1e-6, 0.0);
        let on = hb
            .residual(&hb.pack(&psi, h.omega, h.speed))
            .unwrap()
            .norm();
        let off = hb
            .residual(&hb.pack(&psi, h.omega * 1.01, h.speed))
            .unwrap()
            .norm();
        assert!(on < 1e-6 * off, "{on:e} vs {off:e}");
    }

    /// The exact ψ columns of the Jacobian against central differences of the residual,
    /// at a state with every harmonic non-zero and a large amplitude (strongly nonlinear).
    #[test]
    fn the_exact_psi_jacobian_matches_finite_differences() {
        let p = Parameters {
            tyre: TyreKind::VON_SCHLIPPE,
            ..Parameters::default()
        };
        let hb = HarmonicBalance::new(&p, 9000.0, 5, 140.0, 22.0);
        let psi: Vec<C64> = (0..=5)
            .map(|k| {
                C64::new(
                    0.3 / (1.0 + k as f64),
                    if k > 1 { 0.05 * k as f64 } else { 0.0 },
                )
            })
            .collect();
        let z = hb.pack(&psi, 150.0, 24.0);
        let (_, jac) = hb.eval(&z).unwrap();
        for c in 0..2 * hb.harmonics {
            let h = 1e-6;
            let (mut zp, mut zm) = (z.clone(), z.clone());
            zp[c] += h;
            zm[c] -= h;
            let fd = (hb.residual(&zp).unwrap() - hb.residual(&zm).unwrap()) / (2.0 * h);
            let column = jac.column(c);
            let scale = fd.norm().max(1e-12);
            let diff = (column - &fd).norm();
            assert!(
                diff < 1e-7 * scale,
                "column {c}: |Δ| = {diff:e}, |column| = {scale:e}"
            );
        }
    }

    #[test]
    fn half_peak_to_peak_of_a_cosine_with_harmonics() {
        // ψ(θ) = 2·0.3 cos θ + 2·0.01 cos 3θ: extremes at θ = 0, π: ±0.62.
        let mut c = vec![C64::new(0.0, 0.0); 4];
        c[1] = C64::new(0.3, 0.0);
        c[3] = C64::new(0.01, 0.0);
        assert!((half_peak_to_peak(&c) - 0.62).abs() < 1e-12);
    }
}

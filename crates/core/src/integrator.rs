//! Embedded Runge–Kutta steps with continuous extensions: Dormand–Prince 8(5,3) with its
//! 7th-order dense output (the default) and Dormand–Prince 5(4) with its 4th-order one.
//!
//! Only the single step lives here; step-size control, kink location and the delay
//! memory are the simulation's business ([`crate::simulation`]), because they need to
//! know about the model. Written here rather than taken from a crate because the
//! simulation needs things ODE crates do not give together: the stage values for a
//! dense output that the von Schlippe memory stores, a dense output computed only for
//! the steps that need it, a step that can be redone to a located kink with the load
//! law's branch held fixed, and an integrator state that can be serialized and restored
//! bit for bit inside an FMU.
//!
//! Coefficients: Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I*
//! (2nd ed., 1993), §II.5 and §II.6, and the authors' codes DOPRI5 and DOP853.

/// Number of state components of the gear's simulation: ψ, ψ̇, y₁ and the travelled
/// distance s. The steps below take any number `M` of components (default `N`), so that
/// a larger system (the gear on an aircraft) is integrated by the same code.
pub const N: usize = 4;
pub type State = [f64; N];

/// Coefficients of one component's continuous extension over a step, in the nested form
/// p(θ) = r₀ + θ(r₁ + (1−θ)(r₂ + θ(r₃ + (1−θ)(r₄ + θ(r₅ + (1−θ)(r₆ + θ r₇)))))).
/// The 5(4) pair fills the first five (its 4th-order extension), the 8(5,3) pair all eight.
pub const DENSE_TERMS: usize = 8;
pub type DenseCoefficients = [f64; DENSE_TERMS];

/// Which embedded pair takes the steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Dormand–Prince 5(4): 6 evaluations per step, dense output free.
    DormandPrince5,
    /// Dormand–Prince 8(5,3): 12 evaluations per step, 3 more for the dense output.
    #[default]
    DormandPrince853,
}

impl Method {
    /// Order of the solution that is propagated.
    pub fn order(self) -> u32 {
        match self {
            Method::DormandPrince5 => 5,
            Method::DormandPrince853 => 8,
        }
    }

    /// Step-size factors allowed per step (smallest, largest).
    pub fn step_factor_limits(self) -> (f64, f64) {
        match self {
            Method::DormandPrince5 => (0.2, 5.0),
            Method::DormandPrince853 => (0.333, 6.0),
        }
    }

    /// The step-size rule's factor err^(−1/(q+1)), q the order of the error estimate
    /// (4 for the 5(4) pair, 7 for the combined estimate of the 8(5,3) pair).
    pub fn step_factor(self, err: f64) -> f64 {
        match self {
            Method::DormandPrince5 => err.powf(-0.2),
            // Three square roots: the same power, at a fraction of powf's latency,
            // which sits between one step and the next.
            Method::DormandPrince853 => 1.0 / err.sqrt().sqrt().sqrt(),
        }
    }

    pub fn code(self) -> u32 {
        match self {
            Method::DormandPrince5 => 1,
            Method::DormandPrince853 => 2,
        }
    }

    pub fn from_code(code: u32) -> Option<Method> {
        match code {
            1 => Some(Method::DormandPrince5),
            2 => Some(Method::DormandPrince853),
            _ => None,
        }
    }
}

/// The polynomial x(t₀ + θh), θ ∈ [0, 1], of one step, per component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseOutput<const M: usize = N> {
    pub t0: f64,
    pub h: f64,
    pub coeff: [DenseCoefficients; M],
}

impl<const M: usize> DenseOutput<M> {
    pub fn component(&self, i: usize, theta: f64) -> f64 {
        eval_dense(&self.coeff[i], theta)
    }

    pub fn state(&self, theta: f64) -> [f64; M] {
        let mut x = [0.0; M];
        for (i, xi) in x.iter_mut().enumerate() {
            *xi = self.component(i, theta);
        }
        x
    }
}

/// max over [0, 1] of the basis function multiplying r_k (k ≥ 2), θ^⌈k/2⌉(1−θ)^⌊k/2⌋:
/// for θ^a(1−θ)^b it is aᵃbᵇ/(a+b)^(a+b).
const BASIS_MAX: [f64; DENSE_TERMS] = [
    0.0,
    0.0,
    1.0 / 4.0,
    4.0 / 27.0,
    1.0 / 16.0,
    108.0 / 3125.0,
    1.0 / 64.0,
    6912.0 / 823543.0,
];

/// Bounds of one component's continuous extension over θ ∈ [0, 1] (not tight, but
/// safe: each basis polynomial is bounded by its maximum on the interval).
pub fn dense_bounds(r: &DenseCoefficients) -> (f64, f64) {
    let (a, b) = (r[0], r[0] + r[1]);
    let spread: f64 = r
        .iter()
        .zip(BASIS_MAX.iter())
        .skip(2)
        .map(|(c, m)| c.abs() * m)
        .sum();
    (a.min(b) - spread, a.max(b) + spread)
}

/// Evaluates one component's continuous extension at θ.
#[inline]
pub fn eval_dense(r: &DenseCoefficients, theta: f64) -> f64 {
    let t1 = 1.0 - theta;
    r[0] + theta
        * (r[1]
            + t1 * (r[2]
                + theta * (r[3] + t1 * (r[4] + theta * (r[5] + t1 * (r[6] + theta * r[7]))))))
}

/// [`eval_dense`] regrouped in powers of u = θ(1 − θ): the same polynomial, with a chain
/// of 8 dependent operations from θ instead of 15, for a value that every evaluation of
/// the right-hand side waits for (the von Schlippe tyre's delayed point). It rounds
/// differently, by a few units of the last place; u ≤ 1/4 keeps the grouping as well
/// conditioned as the nested form.
#[inline]
pub fn eval_dense_short_chain(r: &DenseCoefficients, theta: f64) -> f64 {
    let t1 = 1.0 - theta;
    let u = theta * t1;
    let inner = (r[2] + theta * r[3]) + u * ((r[4] + theta * r[5]) + u * (r[6] + theta * r[7]));
    r[0] + theta * (r[1] + t1 * inner)
}

/// d/dθ of [`eval_dense`].
#[inline]
pub fn eval_dense_slope(r: &DenseCoefficients, theta: f64) -> f64 {
    // p_k = r_k + m_k p_{k+1}, with m_k = θ for even k and 1 − θ for odd k.
    let t1 = 1.0 - theta;
    let mut value = r[DENSE_TERMS - 1];
    let mut slope = 0.0;
    for k in (0..DENSE_TERMS - 1).rev() {
        let (m, dm) = if k % 2 == 0 { (theta, 1.0) } else { (t1, -1.0) };
        slope = dm * value + m * slope;
        value = r[k] + m * value;
    }
    slope
}

/// Everything one attempted step produced.
#[derive(Debug, Clone)]
pub struct StepResult<const M: usize = N> {
    pub method: Method,
    pub t0: f64,
    pub h: f64,
    pub x0: [f64; M],
    pub x_new: [f64; M],
    /// f(t + h, x_new): the next step's first stage.
    pub k_new: [f64; M],
    /// The propagated solution minus the embedded one of lower order (h included).
    error_high: [f64; M],
    /// For the 8(5,3) pair, the 3rd-order estimate that guards the 5th-order one.
    error_low: [f64; M],
    /// Stage derivatives, k[0] = f(t, x); which are used depends on the method.
    k: [[f64; M]; 12],
}

/// One dense-output coefficient of component i: h Σ dⱼ kⱼ[i]. Always inlined: as a call
/// per coefficient it was a fifth of a von Schlippe step (callgrind).
#[inline(always)]
fn dense_row<const M: usize>(h: f64, d: &[f64; 12], stages: &[&[f64; M]; 12], i: usize) -> f64 {
    h * d
        .iter()
        .zip(stages.iter())
        .map(|(di, s)| di * s[i])
        .sum::<f64>()
}

impl<const M: usize> StepResult<M> {
    /// Scaled error norm of the step: accept when ≤ 1. `weights[i]` is the reciprocal of
    /// the absolute error allowed in component i; components from `C` on are not
    /// controlled (the gear's distance s).
    pub fn error_norm<const C: usize>(&self, weights: &[f64; C]) -> f64 {
        let mut high = 0.0;
        let mut low = 0.0;
        for i in 0..C {
            let e = self.error_high[i] * weights[i];
            high += e * e;
            let l = self.error_low[i] * weights[i];
            low += l * l;
        }
        match self.method {
            Method::DormandPrince5 => (high / C as f64).sqrt(),
            Method::DormandPrince853 => {
                // Hairer's combination: the 5th-order estimate, kept honest by the 3rd
                // when the two disagree (it behaves like an 8th-order error in h).
                let denominator = high + 0.01 * low;
                if denominator <= 0.0 {
                    0.0
                } else {
                    high / (C as f64 * denominator).sqrt()
                }
            }
        }
    }

    /// The step's continuous extension (for the 8(5,3) pair, three more evaluations).
    pub fn dense_output<F>(&self, f: &mut F) -> DenseOutput<M>
    where
        F: FnMut(f64, &[f64; M]) -> [f64; M],
    {
        match self.method {
            Method::DormandPrince5 => self.dense_output_5(),
            Method::DormandPrince853 => self.dense_output_853(f),
        }
    }

    /// The cubic Hermite interpolant of component i through the step's end values and
    /// slopes, in the nested form's first four coefficients (which both continuous
    /// extensions share): x₀, Δ, r₂ = h f₀ − Δ, r₃ = Δ − h f₁ − r₂. Costs no evaluation.
    fn hermite(&self, i: usize) -> [f64; 4] {
        let diff = self.x_new[i] - self.x0[i];
        let r2 = self.h * self.k[0][i] - diff;
        [self.x0[i], diff, r2, diff - self.h * self.k_new[i] - r2]
    }

    /// Bounds of component i over the step from its cubic Hermite interpolant: free, and
    /// the caller adds a margin for the interpolant's error before trusting them.
    pub fn hermite_bounds(&self, i: usize) -> (f64, f64) {
        let [x0, diff, r2, r3] = self.hermite(i);
        dense_bounds(&[x0, diff, r2, r3, 0.0, 0.0, 0.0, 0.0])
    }

    /// Bounds over θ ∈ [0, 1] of q(θ) = (H(θ) − H(0))/θ for the Hermite interpolant H of
    /// component i: when q keeps one sign the component stays on one side of its start
    /// value throughout the step.
    pub fn hermite_departure_bounds(&self, i: usize) -> (f64, f64) {
        // H − x₀ = θ(Δ + (1−θ)r₂ + θ(1−θ)r₃).
        let [_, diff, r2, r3] = self.hermite(i);
        let (a, b) = (diff + r2, diff);
        (
            a.min(b) + (0.25 * r3).min(0.0),
            a.max(b) + (0.25 * r3).max(0.0),
        )
    }

    fn dense_output_5(&self) -> DenseOutput<M> {
        use dp5::*;
        let (h, k) = (self.h, &self.k);
        let mut coeff = [[0.0; DENSE_TERMS]; M];
        for (i, c) in coeff.iter_mut().enumerate() {
            let [x0, diff, r2, r3] = self.hermite(i);
            *c = [
                x0,
                diff,
                r2,
                r3,
                h * (D1 * k[0][i]
                    + D3 * k[2][i]
                    + D4 * k[3][i]
                    + D5 * k[4][i]
                    + D6 * k[5][i]
                    + D7 * self.k_new[i]),
                0.0,
                0.0,
                0.0,
            ];
        }
        DenseOutput {
            t0: self.t0,
            h,
            coeff,
        }
    }

    fn dense_output_853<F>(&self, f: &mut F) -> DenseOutput<M>
    where
        F: FnMut(f64, &[f64; M]) -> [f64; M],
    {
        use dp853::*;
        let (t, h, x) = (self.t0, self.h, &self.x0);
        let k = &self.k;
        let k13 = &self.k_new;
        let k14 = f(
            t + C14 * h,
            &combine(
                x,
                h,
                [A141, A147, A148, A149, A1410, A1411, A1412, A1413],
                [&k[0], &k[6], &k[7], &k[8], &k[9], &k[10], &k[11], k13],
            ),
        );
        let k15 = f(
            t + C15 * h,
            &combine(
                x,
                h,
                [A151, A156, A157, A158, A1511, A1512, A1513, A1514],
                [&k[0], &k[5], &k[6], &k[7], &k[10], &k[11], k13, &k14],
            ),
        );
        let k16 = f(
            t + C16 * h,
            &combine(
                x,
                h,
                [A161, A166, A167, A168, A169, A1613, A1614, A1615],
                [&k[0], &k[5], &k[6], &k[7], &k[8], k13, &k14, &k15],
            ),
        );
        let stages = [
            &k[0], &k[5], &k[6], &k[7], &k[8], &k[9], &k[10], &k[11], k13, &k14, &k15, &k16,
        ];
        let mut coeff = [[0.0; DENSE_TERMS]; M];
        for (i, c) in coeff.iter_mut().enumerate() {
            let [x0, diff, r2, r3] = self.hermite(i);
            let row = |d: &[f64; 12]| dense_row(h, d, &stages, i);
            *c = [x0, diff, r2, r3, row(&D4), row(&D5), row(&D6), row(&D7)];
        }
        DenseOutput { t0: t, h, coeff }
    }
}

/// x + h Σ aⱼ kⱼ, with the last stage (the one just evaluated) added last: everything
/// else is ready before it, so a stage waits for one multiply and one add, not four.
#[inline(always)]
fn combine<const K: usize, const M: usize>(
    x: &[f64; M],
    h: f64,
    a: [f64; K],
    k: [&[f64; M]; K],
) -> [f64; M] {
    let mut y = [0.0; M];
    let newest = h * a[K - 1];
    for (i, yi) in y.iter_mut().enumerate() {
        let mut sum = 0.0;
        for j in 0..K - 1 {
            sum += a[j] * k[j][i];
        }
        *yi = (x[i] + h * sum) + newest * k[K - 1][i];
    }
    y
}

/// One step of `method` from (t, x) of size h, where `k1 = f(t, x)`.
pub fn step<F, const M: usize>(
    method: Method,
    f: &mut F,
    t: f64,
    x: &[f64; M],
    k1: &[f64; M],
    h: f64,
) -> StepResult<M>
where
    F: FnMut(f64, &[f64; M]) -> [f64; M],
{
    match method {
        Method::DormandPrince5 => step_5(f, t, x, k1, h),
        Method::DormandPrince853 => step_853(f, t, x, k1, h),
    }
}

/// Right-hand-side evaluations per attempted step (k1 comes from the last step).
pub fn evaluations_per_step(method: Method) -> u64 {
    match method {
        Method::DormandPrince5 => 6,
        Method::DormandPrince853 => 12,
    }
}

fn step_5<F, const M: usize>(
    f: &mut F,
    t: f64,
    x: &[f64; M],
    k1: &[f64; M],
    h: f64,
) -> StepResult<M>
where
    F: FnMut(f64, &[f64; M]) -> [f64; M],
{
    use dp5::*;
    let k2 = f(t + C2 * h, &combine(x, h, [A21], [k1]));
    let k3 = f(t + C3 * h, &combine(x, h, [A31, A32], [k1, &k2]));
    let k4 = f(t + C4 * h, &combine(x, h, [A41, A42, A43], [k1, &k2, &k3]));
    let k5 = f(
        t + C5 * h,
        &combine(x, h, [A51, A52, A53, A54], [k1, &k2, &k3, &k4]),
    );
    let t_new = t + h;
    let k6 = f(
        t_new,
        &combine(x, h, [A61, A62, A63, A64, A65], [k1, &k2, &k3, &k4, &k5]),
    );
    let x_new = combine(x, h, [A71, A73, A74, A75, A76], [k1, &k3, &k4, &k5, &k6]);
    let k7 = f(t_new, &x_new);
    let mut error_high = [0.0; M];
    for (i, e) in error_high.iter_mut().enumerate() {
        *e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
    }
    let mut k = [[0.0; M]; 12];
    k[0] = *k1;
    k[1] = k2;
    k[2] = k3;
    k[3] = k4;
    k[4] = k5;
    k[5] = k6;
    StepResult {
        method: Method::DormandPrince5,
        t0: t,
        h,
        x0: *x,
        x_new,
        k_new: k7,
        error_high,
        error_low: [0.0; M],
        k,
    }
}

fn step_853<F, const M: usize>(
    f: &mut F,
    t: f64,
    x: &[f64; M],
    k1: &[f64; M],
    h: f64,
) -> StepResult<M>
where
    F: FnMut(f64, &[f64; M]) -> [f64; M],
{
    use dp853::*;
    let k2 = f(t + C2 * h, &combine(x, h, [A21], [k1]));
    let k3 = f(t + C3 * h, &combine(x, h, [A31, A32], [k1, &k2]));
    let k4 = f(t + C4 * h, &combine(x, h, [A41, A43], [k1, &k3]));
    let k5 = f(t + C5 * h, &combine(x, h, [A51, A53, A54], [k1, &k3, &k4]));
    let k6 = f(t + C6 * h, &combine(x, h, [A61, A64, A65], [k1, &k4, &k5]));
    let k7 = f(
        t + C7 * h,
        &combine(x, h, [A71, A74, A75, A76], [k1, &k4, &k5, &k6]),
    );
    let k8 = f(
        t + C8 * h,
        &combine(x, h, [A81, A84, A85, A86, A87], [k1, &k4, &k5, &k6, &k7]),
    );
    let k9 = f(
        t + C9 * h,
        &combine(
            x,
            h,
            [A91, A94, A95, A96, A97, A98],
            [k1, &k4, &k5, &k6, &k7, &k8],
        ),
    );
    let k10 = f(
        t + C10 * h,
        &combine(
            x,
            h,
            [A101, A104, A105, A106, A107, A108, A109],
            [k1, &k4, &k5, &k6, &k7, &k8, &k9],
        ),
    );
    let k11 = f(
        t + C11 * h,
        &combine(
            x,
            h,
            [A111, A114, A115, A116, A117, A118, A119, A1110],
            [k1, &k4, &k5, &k6, &k7, &k8, &k9, &k10],
        ),
    );
    let t_new = t + h;
    let k12 = f(
        t_new,
        &combine(
            x,
            h,
            [A121, A124, A125, A126, A127, A128, A129, A1210, A1211],
            [k1, &k4, &k5, &k6, &k7, &k8, &k9, &k10, &k11],
        ),
    );
    let mut increment = [0.0; M];
    let mut x_new = [0.0; M];
    for i in 0..M {
        increment[i] = B1 * k1[i]
            + B6 * k6[i]
            + B7 * k7[i]
            + B8 * k8[i]
            + B9 * k9[i]
            + B10 * k10[i]
            + B11 * k11[i]
            + B12 * k12[i];
        x_new[i] = x[i] + h * increment[i];
    }
    let k13 = f(t_new, &x_new);
    let mut error_high = [0.0; M];
    let mut error_low = [0.0; M];
    for i in 0..M {
        error_high[i] = h
            * (ER1 * k1[i]
                + ER6 * k6[i]
                + ER7 * k7[i]
                + ER8 * k8[i]
                + ER9 * k9[i]
                + ER10 * k10[i]
                + ER11 * k11[i]
                + ER12 * k12[i]);
        error_low[i] = h * (increment[i] - BHH1 * k1[i] - BHH2 * k9[i] - BHH3 * k12[i]);
    }
    StepResult {
        method: Method::DormandPrince853,
        t0: t,
        h,
        x0: *x,
        x_new,
        k_new: k13,
        error_high,
        error_low,
        k: [*k1, k2, k3, k4, k5, k6, k7, k8, k9, k10, k11, k12],
    }
}

/// Dormand–Prince 5(4) and Shampine's continuous extension (as in DOPRI5).
mod dp5 {
    pub(super) const C2: f64 = 1.0 / 5.0;
    pub(super) const C3: f64 = 3.0 / 10.0;
    pub(super) const C4: f64 = 4.0 / 5.0;
    pub(super) const C5: f64 = 8.0 / 9.0;

    pub(super) const A21: f64 = 1.0 / 5.0;
    pub(super) const A31: f64 = 3.0 / 40.0;
    pub(super) const A32: f64 = 9.0 / 40.0;
    pub(super) const A41: f64 = 44.0 / 45.0;
    pub(super) const A42: f64 = -56.0 / 15.0;
    pub(super) const A43: f64 = 32.0 / 9.0;
    pub(super) const A51: f64 = 19372.0 / 6561.0;
    pub(super) const A52: f64 = -25360.0 / 2187.0;
    pub(super) const A53: f64 = 64448.0 / 6561.0;
    pub(super) const A54: f64 = -212.0 / 729.0;
    pub(super) const A61: f64 = 9017.0 / 3168.0;
    pub(super) const A62: f64 = -355.0 / 33.0;
    pub(super) const A63: f64 = 46732.0 / 5247.0;
    pub(super) const A64: f64 = 49.0 / 176.0;
    pub(super) const A65: f64 = -5103.0 / 18656.0;
    pub(super) const A71: f64 = 35.0 / 384.0;
    pub(super) const A73: f64 = 500.0 / 1113.0;
    pub(super) const A74: f64 = 125.0 / 192.0;
    pub(super) const A75: f64 = -2187.0 / 6784.0;
    pub(super) const A76: f64 = 11.0 / 84.0;

    // Difference between the 5th- and 4th-order weights: the local error estimate.
    pub(super) const E1: f64 = 71.0 / 57600.0;
    pub(super) const E3: f64 = -71.0 / 16695.0;
    pub(super) const E4: f64 = 71.0 / 1920.0;
    pub(super) const E5: f64 = -17253.0 / 339200.0;
    pub(super) const E6: f64 = 22.0 / 525.0;
    pub(super) const E7: f64 = -1.0 / 40.0;

    pub(super) const D1: f64 = -12715105075.0 / 11282082432.0;
    pub(super) const D3: f64 = 87487479700.0 / 32700410799.0;
    pub(super) const D4: f64 = -10690763975.0 / 1880347072.0;
    pub(super) const D5: f64 = 701980252875.0 / 199316789632.0;
    pub(super) const D6: f64 = -1453857185.0 / 822651844.0;
    pub(super) const D7: f64 = 69997945.0 / 29380423.0;
}

/// Dormand–Prince 8(5,3) and its 7th-order continuous extension (as in DOP853).
/// Stages are numbered from 1 as in the literature; stage 13 is f at the new point.
#[allow(clippy::excessive_precision)]
mod dp853 {
    pub(super) const C2: f64 = 0.526001519587677318785587544488e-01;
    pub(super) const C3: f64 = 0.789002279381515978178381316732e-01;
    pub(super) const C4: f64 = 0.118350341907227396726757197510e+00;
    pub(super) const C5: f64 = 0.281649658092772603273242802490e+00;
    pub(super) const C6: f64 = 0.333333333333333333333333333333e+00;
    pub(super) const C7: f64 = 0.25e+00;
    pub(super) const C8: f64 = 0.307692307692307692307692307692e+00;
    pub(super) const C9: f64 = 0.651282051282051282051282051282e+00;
    pub(super) const C10: f64 = 0.6e+00;
    pub(super) const C11: f64 = 0.857142857142857142857142857142e+00;
    pub(super) const C14: f64 = 0.1e+00;
    pub(super) const C15: f64 = 0.2e+00;
    pub(super) const C16: f64 = 0.777777777777777777777777777778e+00;

    pub(super) const B1: f64 = 5.42937341165687622380535766363e-2;
    pub(super) const B6: f64 = 4.45031289275240888144113950566e0;
    pub(super) const B7: f64 = 1.89151789931450038304281599044e0;
    pub(super) const B8: f64 = -5.8012039600105847814672114227e0;
    pub(super) const B9: f64 = 3.1116436695781989440891606237e-1;
    pub(super) const B10: f64 = -1.52160949662516078556178806805e-1;
    pub(super) const B11: f64 = 2.01365400804030348374776537501e-1;
    pub(super) const B12: f64 = 4.47106157277725905176885569043e-2;

    // The 3rd-order comparison weights.
    pub(super) const BHH1: f64 = 0.244094488188976377952755905512e+00;
    pub(super) const BHH2: f64 = 0.733846688281611857341361741547e+00;
    pub(super) const BHH3: f64 = 0.220588235294117647058823529412e-01;

    // The 8th- minus the 5th-order weights.
    pub(super) const ER1: f64 = 0.1312004499419488073250102996e-01;
    pub(super) const ER6: f64 = -0.1225156446376204440720569753e+01;
    pub(super) const ER7: f64 = -0.4957589496572501915214079952e+00;
    pub(super) const ER8: f64 = 0.1664377182454986536961530415e+01;
    pub(super) const ER9: f64 = -0.3503288487499736816886487290e+00;
    pub(super) const ER10: f64 = 0.3341791187130174790297318841e+00;
    pub(super) const ER11: f64 = 0.8192320648511571246570742613e-01;
    pub(super) const ER12: f64 = -0.2235530786388629525884427845e-01;

    pub(super) const A21: f64 = 5.26001519587677318785587544488e-2;
    pub(super) const A31: f64 = 1.97250569845378994544595329183e-2;
    pub(super) const A32: f64 = 5.91751709536136983633785987549e-2;
    pub(super) const A41: f64 = 2.95875854768068491816892993775e-2;
    pub(super) const A43: f64 = 8.87627564304205475450678981324e-2;
    pub(super) const A51: f64 = 2.41365134159266685502369798665e-1;
    pub(super) const A53: f64 = -8.84549479328286085344864962717e-1;
    pub(super) const A54: f64 = 9.24834003261792003115737966543e-1;
    pub(super) const A61: f64 = 3.7037037037037037037037037037e-2;
    pub(super) const A64: f64 = 1.70828608729473871279604482173e-1;
    pub(super) const A65: f64 = 1.25467687566822425016691814123e-1;
    pub(super) const A71: f64 = 3.7109375e-2;
    pub(super) const A74: f64 = 1.70252211019544039314978060272e-1;
    pub(super) const A75: f64 = 6.02165389804559606850219397283e-2;
    pub(super) const A76: f64 = -1.7578125e-2;
    pub(super) const A81: f64 = 3.70920001185047927108779319836e-2;
    pub(super) const A84: f64 = 1.70383925712239993810214054705e-1;
    pub(super) const A85: f64 = 1.07262030446373284651809199168e-1;
    pub(super) const A86: f64 = -1.53194377486244017527936158236e-2;
    pub(super) const A87: f64 = 8.27378916381402288758473766002e-3;
    pub(super) const A91: f64 = 6.24110958716075717114429577812e-1;
    pub(super) const A94: f64 = -3.36089262944694129406857109825e0;
    pub(super) const A95: f64 = -8.68219346841726006818189891453e-1;
    pub(super) const A96: f64 = 2.75920996994467083049415600797e1;
    pub(super) const A97: f64 = 2.01540675504778934086186788979e1;
    pub(super) const A98: f64 = -4.34898841810699588477366255144e1;
    pub(super) const A101: f64 = 4.77662536438264365890433908527e-1;
    pub(super) const A104: f64 = -2.48811461997166764192642586468e0;
    pub(super) const A105: f64 = -5.90290826836842996371446475743e-1;
    pub(super) const A106: f64 = 2.12300514481811942347288949897e1;
    pub(super) const A107: f64 = 1.52792336328824235832596922938e1;
    pub(super) const A108: f64 = -3.32882109689848629194453265587e1;
    pub(super) const A109: f64 = -2.03312017085086261358222928593e-2;
    pub(super) const A111: f64 = -9.3714243008598732571704021658e-1;
    pub(super) const A114: f64 = 5.18637242884406370830023853209e0;
    pub(super) const A115: f64 = 1.09143734899672957818500254654e0;
    pub(super) const A116: f64 = -8.14978701074692612513997267357e0;
    pub(super) const A117: f64 = -1.85200656599969598641566180701e1;
    pub(super) const A118: f64 = 2.27394870993505042818970056734e1;
    pub(super) const A119: f64 = 2.49360555267965238987089396762e0;
    pub(super) const A1110: f64 = -3.0467644718982195003823669022e0;
    pub(super) const A121: f64 = 2.27331014751653820792359768449e0;
    pub(super) const A124: f64 = -1.05344954667372501984066689879e1;
    pub(super) const A125: f64 = -2.00087205822486249909675718444e0;
    pub(super) const A126: f64 = -1.79589318631187989172765950534e1;
    pub(super) const A127: f64 = 2.79488845294199600508499808837e1;
    pub(super) const A128: f64 = -2.85899827713502369474065508674e0;
    pub(super) const A129: f64 = -8.87285693353062954433549289258e0;
    pub(super) const A1210: f64 = 1.23605671757943030647266201528e1;
    pub(super) const A1211: f64 = 6.43392746015763530355970484046e-1;

    // Stages 14–16, needed only for the continuous extension.
    pub(super) const A141: f64 = 5.61675022830479523392909219681e-2;
    pub(super) const A147: f64 = 2.53500210216624811088794765333e-1;
    pub(super) const A148: f64 = -2.46239037470802489917441475441e-1;
    pub(super) const A149: f64 = -1.24191423263816360469010140626e-1;
    pub(super) const A1410: f64 = 1.5329179827876569731206322685e-1;
    pub(super) const A1411: f64 = 8.20105229563468988491666602057e-3;
    pub(super) const A1412: f64 = 7.56789766054569976138603589584e-3;
    pub(super) const A1413: f64 = -8.298e-3;
    pub(super) const A151: f64 = 3.18346481635021405060768473261e-2;
    pub(super) const A156: f64 = 2.83009096723667755288322961402e-2;
    pub(super) const A157: f64 = 5.35419883074385676223797384372e-2;
    pub(super) const A158: f64 = -5.49237485713909884646569340306e-2;
    pub(super) const A1511: f64 = -1.08347328697249322858509316994e-4;
    pub(super) const A1512: f64 = 3.82571090835658412954920192323e-4;
    pub(super) const A1513: f64 = -3.40465008687404560802977114492e-4;
    pub(super) const A1514: f64 = 1.41312443674632500278074618366e-1;
    pub(super) const A161: f64 = -4.28896301583791923408573538692e-1;
    pub(super) const A166: f64 = -4.69762141536116384314449447206e0;
    pub(super) const A167: f64 = 7.68342119606259904184240953878e0;
    pub(super) const A168: f64 = 4.06898981839711007970213554331e0;
    pub(super) const A169: f64 = 3.56727187455281109270669543021e-1;
    pub(super) const A1613: f64 = -1.39902416515901462129418009734e-3;
    pub(super) const A1614: f64 = 2.9475147891527723389556272149e0;
    pub(super) const A1615: f64 = -9.15095847217987001081870187138e0;

    // Rows r₄…r₇ of the continuous extension over stages 1, 6–13, 14, 15, 16.
    pub(super) const D4: [f64; 12] = [
        -0.84289382761090128651353491142e+01,
        0.56671495351937776962531783590e+00,
        -0.30689499459498916912797304727e+01,
        0.23846676565120698287728149680e+01,
        0.21170345824450282767155149946e+01,
        -0.87139158377797299206789907490e+00,
        0.22404374302607882758541771650e+01,
        0.63157877876946881815570249290e+00,
        -0.88990336451333310820698117400e-01,
        0.18148505520854727256656404962e+02,
        -0.91946323924783554000451984436e+01,
        -0.44360363875948939664310572000e+01,
    ];
    pub(super) const D5: [f64; 12] = [
        0.10427508642579134603413151009e+02,
        0.24228349177525818288430175319e+03,
        0.16520045171727028198505394887e+03,
        -0.37454675472269020279518312152e+03,
        -0.22113666853125306036270938578e+02,
        0.77334326684722638389603898808e+01,
        -0.30674084731089398182061213626e+02,
        -0.93321305264302278729567221706e+01,
        0.15697238121770843886131091075e+02,
        -0.31139403219565177677282850411e+02,
        -0.93529243588444783865713862664e+01,
        0.35816841486394083752465898540e+02,
    ];
    pub(super) const D6: [f64; 12] = [
        0.19985053242002433820987653617e+02,
        -0.38703730874935176555105901742e+03,
        -0.18917813819516756882830838328e+03,
        0.52780815920542364900561016686e+03,
        -0.11573902539959630126141871134e+02,
        0.68812326946963000169666922661e+01,
        -0.10006050966910838403183860980e+01,
        0.77771377980534432092869265740e+00,
        -0.27782057523535084065932004339e+01,
        -0.60196695231264120758267380846e+02,
        0.84320405506677161018159903784e+02,
        0.11992291136182789328035130030e+02,
    ];
    pub(super) const D7: [f64; 12] = [
        -0.25693933462703749003312586129e+02,
        -0.15418974869023643374053993627e+03,
        -0.23152937917604549567536039109e+03,
        0.35763911791061412378285349910e+03,
        0.93405324183624310003907691704e+02,
        -0.37458323136451633156875139351e+02,
        0.10409964950896230045147246184e+03,
        0.29840293426660503123344363579e+02,
        -0.43533456590011143754432175058e+02,
        0.96324553959188282948394950600e+02,
        -0.39177261675615439165231486172e+02,
        -0.14972683625798562581422125276e+03,
    ];

    /// Abscissae of stages 1…16 (stage 13 is f at the new point).
    #[cfg(test)]
    pub(super) const C: [f64; 16] = [
        0.0, C2, C3, C4, C5, C6, C7, C8, C9, C10, C11, 1.0, 1.0, C14, C15, C16,
    ];

    /// The Butcher matrix of stages 1…16, row by row (for checking the order conditions).
    #[cfg(test)]
    pub(super) fn matrix() -> [[f64; 16]; 16] {
        let mut a = [[0.0; 16]; 16];
        let rows: [&[(usize, f64)]; 16] = [
            &[],
            &[(1, A21)],
            &[(1, A31), (2, A32)],
            &[(1, A41), (3, A43)],
            &[(1, A51), (3, A53), (4, A54)],
            &[(1, A61), (4, A64), (5, A65)],
            &[(1, A71), (4, A74), (5, A75), (6, A76)],
            &[(1, A81), (4, A84), (5, A85), (6, A86), (7, A87)],
            &[(1, A91), (4, A94), (5, A95), (6, A96), (7, A97), (8, A98)],
            &[
                (1, A101),
                (4, A104),
                (5, A105),
                (6, A106),
                (7, A107),
                (8, A108),
                (9, A109),
            ],
            &[
                (1, A111),
                (4, A114),
                (5, A115),
                (6, A116),
                (7, A117),
                (8, A118),
                (9, A119),
                (10, A1110),
            ],
            &[
                (1, A121),
                (4, A124),
                (5, A125),
                (6, A126),
                (7, A127),
                (8, A128),
                (9, A129),
                (10, A1210),
                (11, A1211),
            ],
            &[
                (1, B1),
                (6, B6),
                (7, B7),
                (8, B8),
                (9, B9),
                (10, B10),
                (11, B11),
                (12, B12),
            ],
            &[
                (1, A141),
                (7, A147),
                (8, A148),
                (9, A149),
                (10, A1410),
                (11, A1411),
                (12, A1412),
                (13, A1413),
            ],
            &[
                (1, A151),
                (6, A156),
                (7, A157),
                (8, A158),
                (11, A1511),
                (12, A1512),
                (13, A1513),
                (14, A1514),
            ],
            &[
                (1, A161),
                (6, A166),
                (7, A167),
                (8, A168),
                (9, A169),
                (13, A1613),
                (14, A1614),
                (15, A1615),
            ],
        ];
        for (i, row) in rows.iter().enumerate() {
            for &(j, v) in row.iter() {
                a[i][j - 1] = v;
            }
        }
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // x' = [x1, -x0, 0, 1]: a harmonic oscillator whose exact solution is known.
    fn oscillator(_t: f64, x: &State) -> State {
        [x[1], -x[0], 0.0, 1.0]
    }

    // A nonlinear scalar problem with a known solution, x' = x², x(0) = 1: x = 1/(1 − t).
    // (Linear problems cannot tell all order conditions apart.)
    fn riccati(_t: f64, x: &State) -> State {
        [x[0] * x[0], 0.0, 0.0, 1.0]
    }

    fn integrate_fixed(
        method: Method,
        f: fn(f64, &State) -> State,
        x0: State,
        h: f64,
        t_end: f64,
    ) -> State {
        let mut x = x0;
        let mut t = 0.0;
        let n = (t_end / h).round() as usize;
        let mut f = f;
        for _ in 0..n {
            let k1 = f(t, &x);
            x = step(method, &mut f, t, &x, &k1, h).x_new;
            t += h;
        }
        x
    }

    /// Observed order from halving h: on the oscillator over [0, 2] and on the Riccati
    /// problem over [0, 0.5].
    fn measured_order(method: Method, h_oscillator: f64, h_riccati: f64) -> (f64, f64) {
        let osc = |h: f64| {
            let x = integrate_fixed(method, oscillator, [1.0, 0.0, 0.0, 0.0], h, 2.0);
            ((x[0] - 2f64.cos()).powi(2) + (x[1] + 2f64.sin()).powi(2)).sqrt()
        };
        let ric = |h: f64| {
            let x = integrate_fixed(method, riccati, [1.0, 0.0, 0.0, 0.0], h, 0.5);
            (x[0] - 2.0).abs()
        };
        (
            (osc(h_oscillator) / osc(h_oscillator / 2.0)).log2(),
            (ric(h_riccati) / ric(h_riccati / 2.0)).log2(),
        )
    }

    #[test]
    fn fixed_step_orders_are_five_and_eight() {
        // Step sizes where the error is in the asymptotic range and well above rounding
        // (the 5(4) pair's Riccati error changes sign near h = 0.02 and reaches rounding
        // before its ratio settles, so that pair is measured on the oscillator only).
        let five = Method::DormandPrince5.order() as f64;
        let (osc, _) = measured_order(Method::DormandPrince5, 0.1, 0.1);
        assert!((osc - five).abs() < 0.3, "5(4): oscillator order {osc}");
        let eight = Method::DormandPrince853.order() as f64;
        let (osc, ric) = measured_order(Method::DormandPrince853, 0.4, 0.1);
        assert!((osc - eight).abs() < 0.4, "8(5,3): oscillator order {osc}");
        assert!((ric - eight).abs() < 0.4, "8(5,3): Riccati order {ric}");
    }

    /// Row sums and the quadrature and simplest tree conditions of the 8(5,3) tableau,
    /// from its coefficients alone: a transcription error shows here.
    #[test]
    fn the_853_tableau_satisfies_its_order_conditions() {
        use dp853::*;
        let a = matrix();
        for i in 0..16 {
            let sum: f64 = a[i].iter().sum();
            assert!((sum - C[i]).abs() < 1e-14, "row {} sums to {sum}", i + 1);
        }
        // The weights of the propagated solution are row 13 (stage 13 = x_new).
        let b = a[12];
        for q in 1..=8 {
            let s: f64 = (0..12).map(|i| b[i] * C[i].powi(q - 1)).sum();
            assert!((s - 1.0 / q as f64).abs() < 1e-13, "Σ b c^{} = {s}", q - 1);
        }
        // Σ bᵢ aᵢⱼ cⱼ^(q−1) = 1/(q(q+1)).
        for q in 1..=7 {
            let s: f64 = (0..12)
                .map(|i| b[i] * (0..12).map(|j| a[i][j] * C[j].powi(q - 1)).sum::<f64>())
                .sum();
            let expected = 1.0 / (q * (q + 1)) as f64;
            assert!((s - expected).abs() < 1e-13, "q = {q}: {s} vs {expected}");
        }
        // The error weights are the difference of two solutions of order ≥ 5: they
        // integrate every polynomial up to degree 4 to zero.
        let er = [
            ER1, 0.0, 0.0, 0.0, 0.0, ER6, ER7, ER8, ER9, ER10, ER11, ER12,
        ];
        for q in 1..=5 {
            let s: f64 = (0..12).map(|i| er[i] * C[i].powi(q - 1)).sum();
            assert!(s.abs() < 1e-13, "Σ er c^{} = {s}", q - 1);
        }
    }

    fn dense_error(method: Method, h: f64) -> f64 {
        let mut f = riccati;
        let x = [1.0, 0.0, 0.0, 0.0];
        let k1 = riccati(0.0, &x);
        let r = step(method, &mut f, 0.0, &x, &k1, h);
        let d = r.dense_output(&mut f);
        assert_eq!(d.state(0.0), x);
        assert!((d.component(0, 1.0) - r.x_new[0]).abs() < 1e-14);
        [0.21, 0.5, 0.83]
            .iter()
            .map(|&theta| (d.component(0, theta) - 1.0 / (1.0 - theta * h)).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn dense_outputs_have_orders_four_and_seven() {
        // Local interpolation error of an order-q extension scales as h^(q+1).
        let o5 = (dense_error(Method::DormandPrince5, 0.04)
            / dense_error(Method::DormandPrince5, 0.02))
        .log2();
        assert!(o5 > 4.6, "5(4) dense-output local order {o5}");
        let o8 = (dense_error(Method::DormandPrince853, 0.08)
            / dense_error(Method::DormandPrince853, 0.04))
        .log2();
        assert!(o8 > 7.5, "8(5,3) dense-output local order {o8}");
    }

    #[test]
    fn dense_slope_matches_a_finite_difference() {
        let r = [0.3, -1.2, 0.7, 2.1, -0.4, 0.9, -1.7, 0.25];
        for t in [0.0, 0.42, 0.9] {
            let d = 1e-6;
            let fd = (eval_dense(&r, t + d) - eval_dense(&r, t - d)) / (2.0 * d);
            assert!((fd - eval_dense_slope(&r, t)).abs() < 1e-8, "θ = {t}");
        }
    }

    #[test]
    fn the_short_chain_form_is_the_same_polynomial() {
        // Against the basis expansion written out term by term: r₀ + r₁θ + Σₖ rₖ θ^⌈k/2⌉
        // (1 − θ)^⌊k/2⌋, within rounding of the terms' magnitudes.
        let r = [0.3, -1.2, 0.7, 2.1, -0.4, 0.9, -1.7, 0.25];
        for j in 0..=200 {
            let theta = j as f64 / 200.0;
            let terms: Vec<f64> = (0..DENSE_TERMS)
                .map(|k| {
                    let (a, b) = if k < 2 {
                        (k, 0)
                    } else {
                        (k.div_ceil(2), k / 2)
                    };
                    r[k] * theta.powi(a as i32) * (1.0 - theta).powi(b as i32)
                })
                .collect();
            let expected: f64 = terms.iter().sum();
            let scale: f64 = terms.iter().map(|t| t.abs()).sum();
            for value in [eval_dense_short_chain(&r, theta), eval_dense(&r, theta)] {
                assert!(
                    (value - expected).abs() <= 8.0 * f64::EPSILON * scale,
                    "θ = {theta}: {value} against {expected}"
                );
            }
        }
    }

    #[test]
    fn dense_bounds_contain_the_polynomial() {
        let r = [0.3, -1.2, 0.7, 2.1, -0.4, 0.9, -1.7, 0.25];
        let (lo, hi) = dense_bounds(&r);
        for j in 0..=1000 {
            let v = eval_dense(&r, j as f64 / 1000.0);
            assert!(lo <= v && v <= hi, "{v} outside [{lo}, {hi}]");
        }
    }
}

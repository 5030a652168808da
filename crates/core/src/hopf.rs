//! Hopf points of any system whose right-hand side is written over a [`LawScalar`], for
//! any number of states, with or without a transport delay.
//!
//! A [`System`] is `ẋ = f(x(t), x(t − τ(V)); V)` with the speed V as parameter (τ = 0:
//! an ODE). About an equilibrium it is the linear delay equation
//! `ẋ = A₀x(t) + A₁x(t − τ)` with characteristic matrix Δ(λ) = λI − A₀ − A₁e^{−λτ}; a
//! Hopf point is a speed at which a pair of roots of det Δ crosses the imaginary axis.
//!
//! - A₀ and A₁ are the exact Jacobians of f, by forward-mode automatic differentiation
//!   ([`crate::scalar::Dual64`]) of the system's own right-hand side.
//! - Roots in the right half-plane: the eigenvalues of A₀ without delay (the
//!   Routh–Hurwitz criterion first for three states, which decides without them); with
//!   delay, the argument principle along the imaginary axis, which counts them exactly.
//! - Each change of the count along a speed scan is bracketed, then (V*, ω) refined by
//!   Newton's method on det Δ(iω; V) = 0.
//! - Criticality: the first Lyapunov coefficient from the characteristic-matrix formulas
//!   for delay equations (the ODE formulas when τ = 0), whose second and third
//!   derivatives of f are hyper-dual evaluations of the same right-hand side
//!   ([`crate::scalar::HyperHyperDual64`]).

use crate::params::ParamError;
use crate::scalar::{seeded, Dual64, HyperHyperDual64, Scalar};
use crate::switches;
use crate::tyre::LawScalar;
use nalgebra::{Complex, DMatrix, DVector};
use std::fmt;

pub type C64 = Complex<f64>;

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

/// A dynamical system with the speed as parameter, written once over the scalar.
pub trait System {
    /// Number of states.
    fn dimension(&self) -> usize;

    /// `dx = f(x, delayed; speed)`, where `delayed` is the state [`System::delay`] ago
    /// (ignored by a system without delay).
    fn rhs<S: LawScalar>(&self, speed: f64, x: &[S], delayed: &[S], dx: &mut [S]);

    /// The transport delay in time at `speed` (0: none).
    fn delay(&self, _speed: f64) -> f64 {
        0.0
    }

    /// An equilibrium at `speed`: by default Newton's method from the origin.
    fn equilibrium(&self, speed: f64) -> Result<Vec<f64>, OnsetError>
    where
        Self: Sized,
    {
        equilibrium_by_newton(self, speed, &vec![0.0; self.dimension()])
    }

    /// A₀ and A₁ at `x` and `speed`: by default by automatic differentiation. A system
    /// may reuse what does not change with the speed, but must give the same matrices.
    fn jacobians(&self, speed: f64, x: &[f64]) -> (DMatrix<f64>, DMatrix<f64>)
    where
        Self: Sized,
    {
        jacobians_by_ad(self, speed, x)
    }

    /// [`unstable_count`] of the linearisation at `speed`; a system may decide it
    /// faster, but must give the same count.
    fn unstable_count_at(&self, speed: f64) -> Result<usize, OnsetError>
    where
        Self: Sized,
    {
        Ok(unstable_count(&linearise(self, speed)?))
    }

    /// The count with the frequency near which the critical root lies, as at the ends
    /// of a bracketed crossing ([`count_by_switches`], else [`count_unstable`]); a system
    /// may decide it faster, but must give the same count.
    fn stability_at(&self, speed: f64) -> Result<StabilityCount, OnsetError>
    where
        Self: Sized,
    {
        Ok(stability(&linearise(self, speed)?))
    }
}

/// ∂f/∂x and ∂f/∂x_delayed, a column per dual evaluation. Without delay the two
/// arguments are one state: the first matrix is the whole Jacobian, the second zero.
pub fn jacobians_by_ad<Y: System>(sys: &Y, speed: f64, x: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = sys.dimension();
    let delayed = sys.delay(speed) > 0.0;
    let mut a0 = DMatrix::zeros(n, n);
    let mut a1 = DMatrix::zeros(n, n);
    let plain: Vec<Dual64> = x.iter().map(|&v| Dual64::from_re(v)).collect();
    let mut dx = vec![Dual64::from_re(0.0); n];
    for j in 0..n {
        let mut seeded_x = plain.clone();
        seeded_x[j].eps = 1.0;
        let delayed_x = if delayed { &plain } else { &seeded_x };
        sys.rhs(speed, &seeded_x, delayed_x, &mut dx);
        for i in 0..n {
            a0[(i, j)] = dx[i].eps;
        }
        if delayed {
            sys.rhs(speed, &plain, &seeded_x, &mut dx);
            for i in 0..n {
                a1[(i, j)] = dx[i].eps;
            }
        }
    }
    (a0, a1)
}

/// f(x, x) = 0 by Newton's method from `start`, with the exact Jacobian.
pub fn equilibrium_by_newton<Y: System>(
    sys: &Y,
    speed: f64,
    start: &[f64],
) -> Result<Vec<f64>, OnsetError> {
    let n = sys.dimension();
    let mut x = start.to_vec();
    let residual = |x: &[f64]| {
        let plain: Vec<Dual64> = x.iter().map(|&v| Dual64::from_re(v)).collect();
        let mut dx = vec![Dual64::from_re(0.0); n];
        sys.rhs(speed, &plain, &plain, &mut dx);
        DVector::from_iterator(n, dx.iter().map(|d| d.re))
    };
    for _ in 0..50 {
        let r = residual(&x);
        let scale = 1.0 + x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if r.iter().all(|v| *v == 0.0) {
            return Ok(x);
        }
        let (a0, a1) = jacobians_by_ad(sys, speed, &x);
        let step = match (a0 + a1).lu().solve(&r) {
            Some(s) => s,
            None => break,
        };
        for i in 0..n {
            x[i] -= step[i];
        }
        if !x.iter().all(|v| v.is_finite()) {
            break;
        }
        if step.amax() <= 1e-14 * scale {
            return Ok(x);
        }
    }
    Err(OnsetError::NoEquilibrium(format!(
        "no equilibrium found near the origin at V = {speed} m/s"
    )))
}

/// The linearised system at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Linear {
    pub speed: f64,
    pub equilibrium: Vec<f64>,
    pub a0: DMatrix<f64>,
    pub a1: DMatrix<f64>,
    /// Delay in time (0 without one).
    pub delay: f64,
}

impl Linear {
    pub fn dimension(&self) -> usize {
        self.a0.nrows()
    }

    pub fn has_delay(&self) -> bool {
        self.delay > 0.0 && self.a1.iter().any(|v| *v != 0.0)
    }

    fn delay_factor(&self, lambda: C64) -> C64 {
        if self.has_delay() {
            (-lambda * self.delay).exp()
        } else {
            C64::new(0.0, 0.0)
        }
    }

    /// Δ(λ) = λI − A₀ − A₁ e^{−λτ}.
    pub fn characteristic_matrix(&self, lambda: C64) -> DMatrix<C64> {
        let z = self.delay_factor(lambda);
        let n = self.dimension();
        DMatrix::from_fn(n, n, |i, j| {
            let v = -(C64::new(self.a0[(i, j)], 0.0) + z * self.a1[(i, j)]);
            if i == j {
                v + lambda
            } else {
                v
            }
        })
    }

    /// det Δ(λ).
    pub fn characteristic(&self, lambda: C64) -> C64 {
        self.characteristic_fn()(lambda)
    }

    /// λ ↦ det Δ(λ), with what does not depend on λ worked out once: for the argument
    /// principle's thousands of evaluations. For three states the matrices live on the
    /// stack, and the determinant is the closed form nalgebra's takes for a dynamic
    /// 3×3 matrix (the same bits, without its allocation).
    pub fn characteristic_fn(&self) -> impl Fn(C64) -> C64 + '_ {
        let delayed = self.has_delay();
        let fixed = (self.dimension() == 3).then(|| {
            let a0 = nalgebra::Matrix3::from_fn(|i, j| self.a0[(i, j)]);
            let a1 = nalgebra::Matrix3::from_fn(|i, j| self.a1[(i, j)]);
            (a0, a1)
        });
        move |lambda: C64| {
            let Some((a0, a1)) = &fixed else {
                return self.characteristic_matrix(lambda).determinant();
            };
            let z = if delayed {
                (-lambda * self.delay).exp()
            } else {
                C64::new(0.0, 0.0)
            };
            nalgebra::Matrix3::from_fn(|i, j| {
                let v = -(C64::new(a0[(i, j)], 0.0) + z * a1[(i, j)]);
                if i == j {
                    v + lambda
                } else {
                    v
                }
            })
            .determinant()
        }
    }

    /// Δ′(λ) = I + τA₁e^{−λτ}.
    pub fn characteristic_slope(&self, lambda: C64) -> DMatrix<C64> {
        let z = self.delay_factor(lambda) * self.delay;
        let n = self.dimension();
        DMatrix::from_fn(n, n, |i, j| {
            z * self.a1[(i, j)] + if i == j { 1.0 } else { 0.0 }
        })
    }

    /// Eigenvalues of A₀ (the whole spectrum without delay).
    pub fn eigenvalues(&self) -> Vec<C64> {
        if self.dimension() == 3 {
            // nalgebra's fixed-size path: no heap, a third of the generic one's cost.
            let m = nalgebra::Matrix3::from_fn(|i, j| self.a0[(i, j)]);
            return m.complex_eigenvalues().iter().copied().collect();
        }
        self.a0.complex_eigenvalues().iter().copied().collect()
    }
}

/// A speed the analysis can linearise at: finite and positive.
pub fn check_speed(speed: f64) -> Result<(), OnsetError> {
    if speed.is_finite() && speed > 0.0 {
        Ok(())
    } else {
        Err(OnsetError::InvalidRange(format!(
            "speed must be > 0 m/s, got {speed}"
        )))
    }
}

/// A speed range the scan can cover: 0 < from < to, both finite.
pub fn check_speed_range((lo, hi): (f64, f64)) -> Result<(), OnsetError> {
    if lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo {
        Ok(())
    } else {
        Err(OnsetError::InvalidRange(format!(
            "speed range must satisfy 0 < from < to, got {lo}..{hi} m/s"
        )))
    }
}

/// The linearisation about the system's equilibrium at `speed`.
pub fn linearise<Y: System>(sys: &Y, speed: f64) -> Result<Linear, OnsetError> {
    check_speed(speed)?;
    let equilibrium = sys.equilibrium(speed)?;
    let (a0, a1) = sys.jacobians(speed, &equilibrium);
    let delay = sys.delay(speed);
    Ok(Linear {
        speed,
        equilibrium,
        a0,
        a1,
        delay,
    })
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

/// Coefficients c₀ … c_{N−1} of det(λI − M) = λᴺ + c_{N−1}λᴺ⁻¹ + … + c₀ (Faddeev–
/// LeVerrier; for a bound, where its rounding on large N does not matter).
fn characteristic_coefficients(m: &DMatrix<C64>) -> Vec<C64> {
    let n = m.nrows();
    let mut c = vec![C64::new(0.0, 0.0); n + 1];
    c[n] = C64::new(1.0, 0.0);
    let mut k_mat = DMatrix::<C64>::zeros(n, n);
    for k in 1..=n {
        k_mat = m * &k_mat + DMatrix::identity(n, n) * c[n - k + 1];
        c[n - k] = -(m * &k_mat).trace() / k as f64;
    }
    c.truncate(n);
    c
}

/// A frequency Ω beyond which det Δ(iω) is (iω)ᴺ to within a quarter of its size,
/// whatever the delay's phase. Each coefficient c_k(z) of det(λI − A₀ − zA₁) is a
/// polynomial of degree ≤ N in z, whose coefficients the discrete Fourier transform of
/// its values at N + 1 roots of unity gives; the sum of their moduli bounds |c_k| on
/// |z| ≤ 1, and Ω is where Σ |c_k| / Ωᴺ⁻ᵏ ≤ 1/4.
fn asymptotic_frequency(lin: &Linear) -> f64 {
    let n = lin.dimension();
    let samples = n + 1;
    let at = |z: C64| {
        DMatrix::from_fn(n, n, |i, j| {
            C64::new(lin.a0[(i, j)], 0.0) + z * lin.a1[(i, j)]
        })
    };
    let values: Vec<Vec<C64>> = (0..samples)
        .map(|m| {
            let z = C64::from_polar(1.0, 2.0 * std::f64::consts::PI * m as f64 / samples as f64);
            characteristic_coefficients(&at(z))
        })
        .collect();
    let bounds: Vec<f64> = (0..n)
        .map(|k| {
            (0..samples)
                .map(|j| {
                    let coefficient: C64 = (0..samples)
                        .map(|m| {
                            let angle = -2.0 * std::f64::consts::PI * (j * m) as f64 / samples as f64;
                            values[m][k] * C64::from_polar(1.0, angle)
                        })
                        .sum::<C64>()
                        / samples as f64;
                    coefficient.norm()
                })
                .sum::<f64>()
                // Rounding of the transform: a margin, not a correction.
                * (1.0 + 1e-9)
        })
        .collect();
    let excess = |omega: f64| {
        (0..n)
            .map(|k| bounds[k] / omega.powi((n - k) as i32))
            .sum::<f64>()
    };
    let mut omega = (0..n)
        .map(|k| bounds[k].powf(1.0 / (n - k) as f64))
        .fold(1.0, f64::max);
    while excess(omega) > 0.25 {
        omega *= 1.25;
    }
    omega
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
/// the Routh–Hurwitz criterion where it decides (three states, no delay), and from the
/// crossing frequencies where the delay enters through one channel
/// ([`count_by_switches`]).
pub fn unstable_count(lin: &Linear) -> usize {
    if !lin.has_delay() && lin.dimension() == 3 {
        let a = std::array::from_fn(|i| std::array::from_fn(|j| lin.a0[(i, j)]));
        if let Some(n) = routh_hurwitz_unstable(&a) {
            return n;
        }
    }
    if let Some(count) = count_by_switches(lin) {
        return count.unstable;
    }
    count_unstable(lin).unstable
}

/// The count with its critical frequency: [`count_by_switches`] where it decides, else
/// [`count_unstable`].
pub fn stability(lin: &Linear) -> StabilityCount {
    count_by_switches(lin).unwrap_or_else(|| count_unstable(lin))
}

/// Right-half-plane roots of `m` (its eigenvalues; Routh–Hurwitz first for three states).
fn unstable_eigenvalues(m: &DMatrix<f64>) -> usize {
    if m.nrows() == 3 {
        let a = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
        if let Some(n) = routh_hurwitz_unstable(&a) {
            return n;
        }
    }
    m.complex_eigenvalues()
        .iter()
        .filter(|l| l.re > 0.0)
        .count()
}

/// [`count_unstable`]'s count for a delay that enters through one channel (A₁ of rank
/// one), from the frequencies where roots cross the imaginary axis as the delay grows
/// ([`crate::switches`]): a polynomial's roots instead of the argument principle's
/// thousands of evaluations of det Δ. The critical frequency is the one whose crossing
/// lies nearest the system's delay. None where that method does not decide.
pub fn count_by_switches(lin: &Linear) -> Option<StabilityCount> {
    if !lin.has_delay() || !switches::has_rank_at_most_one(&lin.a1) {
        return None;
    }
    let sum = &lin.a0 + &lin.a1;
    let (unstable, critical_omega) = switches::count_from_characteristic_polynomials(
        &switches::characteristic_polynomial(&lin.a0),
        &switches::characteristic_polynomial(&sum),
        unstable_eigenvalues(&sum),
        lin.delay,
    )?;
    Some(StabilityCount {
        unstable,
        critical_omega,
        max_real: f64::NAN,
    })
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

/// Counts the roots of det Δ in the right half-plane.
pub fn count_unstable(lin: &Linear) -> StabilityCount {
    if !lin.has_delay() {
        let ev = lin.eigenvalues();
        let unstable = ev.iter().filter(|l| l.re > 0.0).count();
        let mut closest = ev.first().copied().unwrap_or_default();
        let mut max_real = f64::NEG_INFINITY;
        for &l in &ev {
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
    // Argument principle: n_R = N/2 − Δ arg det Δ(iω) / π over ω ∈ [0, ∞).
    let n = lin.dimension();
    let big = asymptotic_frequency(lin);
    let d_max = (0.25 / lin.delay).min(big / 400.0);
    let d_min = big * 1e-13;
    let characteristic = lin.characteristic_fn();
    let mut omega = 0.0;
    let f0 = characteristic(C64::new(0.0, 0.0));
    let mut phase = f0.arg();
    let start_phase = phase;
    let mut last = f0;
    let mut step = d_max;
    let mut steepest = (0.0, 0.0);
    while omega < big {
        let next = (omega + step).min(big);
        let f = characteristic(C64::new(0.0, next));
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
    let tail = C64::new(0.0, big).powi(n as i32);
    let end_phase = phase - wrap((last / tail).arg());
    let winding = (end_phase - start_phase) / std::f64::consts::PI;
    let unstable = (0.5 * n as f64 - winding).round().max(0.0) as usize;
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

/// One crossing of the imaginary axis, for a system of any dimension.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    pub speed: f64,
    /// Frequency of the critical pair (rad/s).
    pub omega: f64,
    /// d Re λ / dV at the crossing: positive where stability is lost with speed.
    pub growth_rate_slope: f64,
    /// Normal-form coefficient c₁ (real and imaginary part).
    pub c1: (f64, f64),
    /// First Lyapunov coefficient ℓ₁ = Re c₁ / ω.
    pub first_lyapunov: f64,
    pub criticality: Criticality,
    /// Predicted limit-cycle half-amplitude of each state per √(m/s) of distance from
    /// the Hopf speed, on the side where small cycles exist (NaN if degenerate).
    pub amplitude_coefficients: Vec<f64>,
    /// +1 if the small cycles exist above the Hopf speed, −1 below, 0 if degenerate.
    pub branch_side: i8,
    /// Unstable roots just below and just above the crossing.
    pub unstable_below: usize,
    pub unstable_above: usize,
    /// The critical eigenvector q (Δ(iω)q = 0, normalised as [`null_vector`] says): the
    /// small cycle is x ≈ x_eq + 2 Re(z q e^{iωt}).
    pub mode: Vec<C64>,
}

/// Newton's method on det Δ(iω; V) = 0 for (V, ω).
pub fn refine_crossing<Y: System>(
    sys: &Y,
    speed: f64,
    omega: f64,
) -> Result<(f64, f64), OnsetError> {
    let at = |lin: &Linear, w: f64| lin.characteristic(C64::new(0.0, w));
    let (mut v, mut w) = (speed, omega);
    for _ in 0..60 {
        // One linearisation per speed, its frequencies evaluated on it.
        let lin = linearise(sys, v)?;
        let r = at(&lin, w);
        let dv = 1e-6 * v.max(1.0);
        let dw = 1e-6 * w.abs().max(1.0);
        let rv = (at(&linearise(sys, v + dv)?, w) - at(&linearise(sys, v - dv)?, w)) / (2.0 * dv);
        let rw = (at(&lin, w + dw) - at(&lin, w - dw)) / (2.0 * dw);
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

/// A vector v with M v = 0 for a matrix M of rank N − 1: the column of the adjugate
/// adj M (whose columns all lie in the null space, as M·adj M = det M·I = 0) of largest
/// norm. For three states these are the cross products of M's rows. The normal form's
/// c₁ and ℓ₁ scale with |v|², so this choice is their normalisation.
pub fn null_vector(m: &DMatrix<C64>) -> Option<DVector<C64>> {
    let n = m.nrows();
    if n == 1 {
        return Some(DVector::from_element(1, C64::new(1.0, 0.0)));
    }
    // Row i of the cofactor matrix is column i of the adjugate.
    let cofactor_row = |i: usize| {
        DVector::from_fn(n, |j, _| {
            let skip = |k: usize, gap: usize| if k < gap { k } else { k + 1 };
            let entry = |r: usize, c: usize| m[(skip(r, i), skip(c, j))];
            let sign = if (i + j) & 1 == 0 { 1.0 } else { -1.0 };
            let det = if n == 3 {
                // On the stack, nalgebra's 2×2 closed form (as for a dynamic 2×2).
                nalgebra::Matrix2::from_fn(entry).determinant()
            } else {
                DMatrix::from_fn(n - 1, n - 1, entry).determinant()
            };
            det * sign
        })
    };
    let best = (0..n)
        .map(cofactor_row)
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))?;
    (best.norm() > 0.0 && best.norm().is_finite()).then_some(best)
}

/// The system's second and third derivatives at the equilibrium along real directions,
/// each a present and a delayed part (a mode u·e^{μt} of the linearisation has the
/// delayed part u·e^{−μτ}).
struct Forms<'a, Y: System> {
    sys: &'a Y,
    speed: f64,
    x: &'a [f64],
    delay: f64,
}

/// A real direction: its present and its delayed part.
type Direction = [Vec<f64>; 2];

/// The mixed partials of f along three directions d₁, d₂, d₃:
/// B(d₁,d₂), B(d₁,d₃), B(d₂,d₃) and C(d₁,d₂,d₃), one vector each.
struct Mixed {
    b12: DVector<f64>,
    b13: DVector<f64>,
    b23: DVector<f64>,
    c123: DVector<f64>,
}

impl<Y: System> Forms<'_, Y> {
    /// A mode's real and imaginary part, each as a real direction.
    fn parts(&self, u: &DVector<C64>, mu: C64) -> [Direction; 2] {
        let shift = (-mu * self.delay).exp();
        let delayed: Vec<C64> = u.iter().map(|c| c * shift).collect();
        [
            [
                u.iter().map(|c| c.re).collect(),
                delayed.iter().map(|c| c.re).collect(),
            ],
            [
                u.iter().map(|c| c.im).collect(),
                delayed.iter().map(|c| c.im).collect(),
            ],
        ]
    }

    /// One hyper-dual evaluation of the right-hand side.
    fn mixed(&self, d: [&Direction; 3]) -> Mixed {
        let n = self.x.len();
        // The present state, the delayed one and the rates, in one allocation.
        let mut buffer: Vec<HyperHyperDual64> = (0..2 * n)
            .map(|k| {
                let (part, i) = (k / n, k % n);
                seeded(self.x[i], d[0][part][i], d[1][part][i], d[2][part][i])
            })
            .chain(std::iter::repeat_n(HyperHyperDual64::constant(0.0), n))
            .collect();
        let (states, dx) = buffer.split_at_mut(2 * n);
        let (x, xd) = states.split_at(n);
        self.sys.rhs(self.speed, x, xd, dx);
        let field = |f: fn(&HyperHyperDual64) -> f64| DVector::from_iterator(n, dx.iter().map(f));
        Mixed {
            b12: field(|v| v.eps1eps2),
            b13: field(|v| v.eps1eps3),
            b23: field(|v| v.eps2eps3),
            c123: field(|v| v.eps1eps2eps3),
        }
    }
}

fn complex(re: &DVector<f64>, im: &DVector<f64>) -> DVector<C64> {
    re.zip_map(im, C64::new)
}

fn solve(m: DMatrix<C64>, b: &DVector<C64>) -> Option<DVector<C64>> {
    let x = m.lu().solve(b)?;
    x.iter()
        .all(|c| c.re.is_finite() && c.im.is_finite())
        .then_some(x)
}

/// Normal-form analysis at a refined crossing (V, ω).
pub fn analyse_crossing<Y: System>(
    sys: &Y,
    speed: f64,
    omega: f64,
    below: usize,
    above: usize,
) -> Result<Crossing, OnsetError> {
    let lin = linearise(sys, speed)?;
    let i_omega = C64::new(0.0, omega);
    let delta = lin.characteristic_matrix(i_omega);
    let degenerate_modes = || OnsetError::NoConvergence("degenerate Hopf eigenvectors".into());
    let q = null_vector(&delta).ok_or_else(degenerate_modes)?;
    let mut pl = null_vector(&delta.transpose()).ok_or_else(degenerate_modes)?;
    let norm_factor = pl.dot(&(lin.characteristic_slope(i_omega) * &q));
    if norm_factor.norm() == 0.0 {
        return Err(degenerate_modes());
    }
    pl /= norm_factor;
    let forms = Forms {
        sys,
        speed,
        x: &lin.equilibrium,
        delay: lin.delay,
    };
    // The forms on complex modes by multilinearity over real and imaginary parts, seven
    // hyper-dual evaluations: with q = a + ib (delayed part q·e^{−iωτ}),
    //   B(q, q) = B(a,a) − B(b,b) + 2i B(a,b),   B(q, q̄) = B(a,a) + B(b,b),
    //   C(q, q, q̄) = C(a,a,a) + C(a,b,b) + i [C(a,a,b) + C(b,b,b)];
    // with h₂₀ = c + id (exponent 2iω) and h₁₁ = e real (exponent 0),
    //   B(q̄, h₂₀) = B(a,c) + B(b,d) + i [B(a,d) − B(b,c)],   B(q, h₁₁) = B(a,e) + i B(b,e).
    let zero = C64::new(0.0, 0.0);
    let [qa, qb] = forms.parts(&q, i_omega);
    let aaa = forms.mixed([&qa, &qa, &qa]);
    let abb = forms.mixed([&qa, &qb, &qb]);
    let aab = forms.mixed([&qa, &qa, &qb]);
    let bbb = forms.mixed([&qb, &qb, &qb]);
    let b_qq = complex(&(&aaa.b12 - &bbb.b12), &(&abb.b12 * 2.0));
    let b_qqb = complex(&(&aaa.b12 + &bbb.b12), &DVector::zeros(q.len()));
    let c_qqqb = complex(&(&aaa.c123 + &abb.c123), &(&aab.c123 + &bbb.c123));
    let h20 = solve(lin.characteristic_matrix(2.0 * i_omega), &b_qq)
        .ok_or_else(|| OnsetError::NoConvergence("resonant Hopf point (2iω is a root)".into()))?;
    let h11 = solve(lin.characteristic_matrix(zero), &b_qqb).ok_or_else(|| {
        OnsetError::NoConvergence("a zero root coincides with the Hopf point".into())
    })?;
    let [hc, hd] = forms.parts(&h20, 2.0 * i_omega);
    let [he, _] = forms.parts(&h11, zero);
    let acd = forms.mixed([&qa, &hc, &hd]);
    let bcd = forms.mixed([&qb, &hc, &hd]);
    let abe = forms.mixed([&qa, &qb, &he]);
    let b_qb_h20 = complex(&(&acd.b12 + &bcd.b13), &(&acd.b13 - &bcd.b12));
    let b_q_h11 = complex(&abe.b13, &abe.b23);
    let sum = &c_qqqb + &b_qb_h20 + &b_q_h11 * C64::new(2.0, 0.0);
    let c1 = 0.5 * pl.dot(&sum);

    // dλ/dV = −(∂ det/∂V)/(∂ det/∂λ) at λ = iω.
    let dv = 1e-6 * speed;
    let dd_dv = (linearise(sys, speed + dv)?.characteristic(i_omega)
        - linearise(sys, speed - dv)?.characteristic(i_omega))
        / (2.0 * dv);
    let dl = 1e-6 * omega.max(1.0);
    let dd_dl = (lin.characteristic(i_omega + dl) - lin.characteristic(i_omega - dl)) / (2.0 * dl);
    let slope = (-dd_dv / dd_dl).re;

    let l1 = c1.re / omega;
    // Degenerate where the terms of c₁ vanish or cancel to rounding (a linear model).
    let terms = 0.5 * pl.norm() * (c_qqqb.norm() + b_qb_h20.norm() + 2.0 * b_q_h11.norm());
    let degenerate = terms == 0.0 || c1.re.abs() < 1e-12 * terms;
    let criticality = if degenerate {
        Criticality::Degenerate
    } else if l1 < 0.0 {
        Criticality::Supercritical
    } else {
        Criticality::Subcritical
    };
    let (amplitude_coefficients, branch_side) = if degenerate || slope == 0.0 {
        (vec![f64::NAN; q.len()], 0)
    } else {
        let r_per_sqrt = (slope.abs() / c1.re.abs()).sqrt();
        let side = if -slope / c1.re > 0.0 { 1 } else { -1 };
        (
            q.iter().map(|c| 2.0 * c.norm() * r_per_sqrt).collect(),
            side,
        )
    };
    Ok(Crossing {
        speed,
        omega,
        growth_rate_slope: slope,
        c1: (c1.re, c1.im),
        first_lyapunov: l1,
        criticality,
        amplitude_coefficients,
        branch_side,
        unstable_below: below,
        unstable_above: above,
        mode: q.iter().copied().collect(),
    })
}

/// Points of the speed scan for crossings.
pub const SCAN_POINTS: usize = 240;

/// Every crossing of the imaginary axis by a pair of roots (a Hopf point) for speeds in
/// `range`, in increasing speed. A real root through 0 (a divergence) changes the count
/// of unstable roots by one and is not a Hopf point: it is left out.
pub fn hopf_points<Y: System>(sys: &Y, range: (f64, f64)) -> Result<Vec<Crossing>, OnsetError> {
    check_speed_range(range)?;
    let (lo, hi) = range;
    let count_at = |v: f64| sys.unstable_count_at(v);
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
            let ca = sys.stability_at(a)?;
            let cb = sys.stability_at(b)?;
            if ca.unstable.abs_diff(cb.unstable) % 2 == 1 {
                // A real root through λ = 0 (a divergence), not a pair through ±iω: no
                // Hopf point, and Newton on Δ(iω) would find another crossing's.
                v_prev = v;
                c_prev = c;
                continue;
            }
            let guess_omega = if cb.critical_omega > 0.0 {
                cb.critical_omega
            } else {
                ca.critical_omega
            };
            let (vs, w) = refine_crossing(sys, 0.5 * (a + b), guess_omega)?;
            let vs = if (a - 1e-6 * b..=b + 1e-6 * b).contains(&vs) {
                vs
            } else {
                0.5 * (a + b)
            };
            points.push(analyse_crossing(sys, vs, w, ca.unstable, cb.unstable)?);
        }
        v_prev = v;
        c_prev = c;
    }
    Ok(points)
}

/// A root of det Δ(λ) = 0 near `guess`, by Newton's method.
pub fn root_near(lin: &Linear, guess: C64) -> Result<C64, OnsetError> {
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

//! Roots in the right half-plane of a delay equation with one delayed channel, without
//! following the characteristic function along the imaginary axis.
//!
//! When A₁ has rank one (von Schlippe: the delayed front position enters the yaw
//! equation only) the characteristic function is linear in e^{−λτ}:
//!
//! ```text
//! det(λI − A₀ − A₁e^{−λτ}) = P(λ) + Q(λ) e^{−λτ},   P = det(λI − A₀),
//!                                                    Q = det(λI − A₀ − A₁) − P,
//! ```
//!
//! with P monic of degree N and Q of lower degree (a retarded equation). A root crosses
//! the imaginary axis at λ = iω only where |P(iω)| = |Q(iω)|, that is at a positive root
//! u = ω² of the polynomial F(u) = |P(i√u)|² − |Q(i√u)|², and only at the delays
//! τ = (θ + 2πm)/ω, m = 0, 1, …, where θ ∈ [0, 2π) is the phase of −Q(iω)/P(iω). Every
//! crossing at that frequency goes the same way as τ grows, the way of the sign of
//! F′(ω²) (Cooke and van den Driessche, "On zeroes of some transcendental equations",
//! Funkcialaj Ekvacioj 29, 1986). At τ → 0⁺ the finite roots are the eigenvalues of
//! A₀ + A₁ and the others come from Re λ = −∞. So the count at the system's own delay is
//!
//! ```text
//! n(τ) = n(A₀ + A₁) + 2 Σₖ sign F′(ωₖ²) · #{m ≥ 0 : (θₖ + 2πm)/ωₖ < τ},
//! ```
//!
//! exact, from the roots of a polynomial of degree N, where the argument principle
//! evaluates det Δ(iω) thousands of times. Where a hypothesis fails (A₁ of higher rank,
//! a double root of F, P and Q vanishing together, a root on the axis) the count says
//! so by returning `None`, and the caller counts another way.

use crate::hopf::C64;
use nalgebra::DMatrix;

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// Coefficients c₀ … c_N (c_N = 1) of det(λI − M), lowest first (Faddeev–LeVerrier).
pub fn characteristic_polynomial(m: &DMatrix<f64>) -> Vec<f64> {
    let n = m.nrows();
    let mut c = vec![0.0; n + 1];
    c[n] = 1.0;
    let mut k_mat = DMatrix::<f64>::zeros(n, n);
    for k in 1..=n {
        k_mat = m * &k_mat + DMatrix::identity(n, n) * c[n - k + 1];
        c[n - k] = -(m * &k_mat).trace() / k as f64;
    }
    c
}

/// The same for a 3×3 matrix: λ³ − tr λ² + (sum of the principal 2×2 minors) λ − det.
pub fn characteristic_polynomial3(a: &[[f64; 3]; 3]) -> [f64; 4] {
    let minors = a[0][0] * a[1][1] - a[0][1] * a[1][0] + a[0][0] * a[2][2] - a[0][2] * a[2][0]
        + a[1][1] * a[2][2]
        - a[1][2] * a[2][1];
    let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    [-det, minors, -(a[0][0] + a[1][1] + a[2][2]), 1.0]
}

/// Whether every 2×2 minor of `a` is zero to rounding: rank at most one.
pub fn has_rank_at_most_one(a: &DMatrix<f64>) -> bool {
    let scale = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let tolerance = 64.0 * f64::EPSILON * scale * scale;
    let (rows, cols) = a.shape();
    for i in 0..rows {
        for k in i + 1..rows {
            for j in 0..cols {
                for l in j + 1..cols {
                    let minor = a[(i, j)] * a[(k, l)] - a[(i, l)] * a[(k, j)];
                    if minor.abs() > tolerance {
                        return false;
                    }
                }
            }
        }
    }
    true
}

/// Highest polynomial degree the counts handle (a system of up to this many states):
/// the polynomials live on the stack, as a scan evaluates a count at every speed.
pub const MAX_DEGREE: usize = 10;

/// A real polynomial of degree ≤ [`MAX_DEGREE`], coefficients lowest first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poly {
    c: [f64; MAX_DEGREE + 1],
    len: usize,
}

impl Poly {
    /// None when `coefficients` has more than [`MAX_DEGREE`] + 1 entries.
    pub fn new(coefficients: &[f64]) -> Option<Self> {
        let mut c = [0.0; MAX_DEGREE + 1];
        c.get_mut(..coefficients.len())?
            .copy_from_slice(coefficients);
        Some(Poly {
            c,
            len: coefficients.len(),
        })
    }

    pub fn coefficients(&self) -> &[f64] {
        &self.c[..self.len]
    }

    /// The degree, leading zeros dropped (0 for a constant or zero polynomial).
    fn degree(&self) -> usize {
        self.coefficients()
            .iter()
            .rposition(|&c| c != 0.0)
            .unwrap_or(0)
    }

    fn eval(&self, x: f64) -> f64 {
        self.coefficients()
            .iter()
            .rev()
            .fold(0.0, |acc, &c| acc * x + c)
    }

    /// p(λ) at a complex λ.
    pub fn eval_complex(&self, lambda: C64) -> C64 {
        self.coefficients()
            .iter()
            .rev()
            .fold(C64::new(0.0, 0.0), |acc, &c| acc * lambda + c)
    }

    fn derivative(&self) -> Poly {
        let mut out = Poly {
            c: [0.0; MAX_DEGREE + 1],
            len: self.len.saturating_sub(1),
        };
        for k in 1..self.len {
            out.c[k - 1] = k as f64 * self.c[k];
        }
        out
    }

    /// self + scale·other.
    fn plus_scaled(&self, other: &Poly, scale: f64) -> Poly {
        let mut out = *self;
        out.len = self.len.max(other.len);
        for k in 0..other.len {
            out.c[k] += scale * other.c[k];
        }
        out
    }

    /// |p(i√u)|² as a polynomial in u: p(iω)·p(−iω) = Σ_{k,l} p_k p_l i^k (−i)^l ω^{k+l},
    /// whose terms of odd k + l cancel, and those of k + l = 2m carry (−1)^{m+k} (the
    /// pair k, l the same sign, so each pair counted once, twice over).
    fn squared_modulus_on_axis(&self) -> Poly {
        let degree = self.degree();
        let c = &self.c;
        let mut out = Poly {
            c: [0.0; MAX_DEGREE + 1],
            len: degree + 1,
        };
        for (m, slot) in out.c[..=degree].iter_mut().enumerate() {
            let mut cross = 0.0;
            for k in (2 * m).saturating_sub(degree)..m {
                let term = c[k] * c[2 * m - k];
                cross += if (m + k) % 2 == 0 { term } else { -term };
            }
            *slot = 2.0 * cross + c[m] * c[m];
        }
        out
    }

    /// p(x) and p′(x) together (Horner).
    fn eval_with_slope(&self, x: f64) -> (f64, f64) {
        self.coefficients()
            .iter()
            .rev()
            .fold((0.0, 0.0), |(value, slope), &c| {
                (value * x + c, slope * x + value)
            })
    }

    /// Fujiwara's bound: every root has modulus below 2 max |c_{N−k}/c_N|^{1/k}, far
    /// tighter than Cauchy's when the coefficients span many decades.
    fn root_bound(&self) -> f64 {
        let degree = self.degree();
        let lead = self.c[degree].abs();
        2.0 * (1..=degree)
            .map(|k| (self.c[degree - k].abs() / lead).powf(1.0 / k as f64))
            .fold(0.0_f64, f64::max)
    }

    /// The root in [lo, hi], where the values at the ends have opposite signs: Newton's
    /// method kept inside the shrinking bracket, bisecting when a step would leave it.
    fn root_in(&self, lo: f64, hi: f64) -> f64 {
        let (mut a, mut b) = (lo, hi);
        let positive_at_a = self.eval(a) > 0.0;
        let mut x = 0.5 * (a + b);
        for _ in 0..200 {
            let (f, slope) = self.eval_with_slope(x);
            if f == 0.0 {
                return x;
            }
            if (f > 0.0) == positive_at_a {
                a = x;
            } else {
                b = x;
            }
            let newton = x - f / slope;
            let next = if newton > a && newton < b {
                newton
            } else {
                0.5 * (a + b)
            };
            if (next - x).abs() <= 2.0 * f64::EPSILON * x.abs() || b - a <= f64::EPSILON * b.abs() {
                return next;
            }
            x = next;
        }
        x
    }

    /// [`Poly::real_roots`] of a cubic in closed form (the depressed cubic's
    /// trigonometric or Cardano solution), each root polished by Newton's method on the
    /// cubic itself: a tenth of the bracketing search's work, which the three-state
    /// count does at every speed of a scan. None near a double root (the discriminant
    /// small against its terms), where the bracketing search decides.
    fn cubic_roots(&self, lo: f64, hi: f64, roots: &mut [f64; MAX_DEGREE]) -> Option<usize> {
        let lead = self.c[3];
        let (a, b, c) = (self.c[2] / lead, self.c[1] / lead, self.c[0] / lead);
        let shift = a / 3.0;
        let p = b - a * shift;
        let q = (2.0 * shift * shift - b) * shift + c;
        let (p3, q2) = (4.0 * p * p * p, 27.0 * q * q);
        let discriminant = -(p3 + q2);
        if discriminant.abs() <= 1e-9 * (p3.abs() + q2) {
            return None;
        }
        let mut found = [0.0; 3];
        let n = if discriminant > 0.0 {
            // Three real roots (p < 0).
            let m = 2.0 * (-p / 3.0).sqrt();
            let angle = (3.0 * q / (p * m)).clamp(-1.0, 1.0).acos() / 3.0;
            for (k, root) in found.iter_mut().enumerate() {
                let t = m * (angle - 2.0 * std::f64::consts::PI * k as f64 / 3.0).cos();
                *root = t - shift;
            }
            3
        } else {
            let r = (q * q / 4.0 + p * p * p / 27.0).sqrt();
            let u = (-0.5 * q + if q > 0.0 { -r } else { r }).cbrt();
            let t = if u == 0.0 { 0.0 } else { u - p / (3.0 * u) };
            found[0] = t - shift;
            1
        };
        let found = &mut found[..n];
        for root in found.iter_mut() {
            for _ in 0..3 {
                let (f, slope) = self.eval_with_slope(*root);
                if slope == 0.0 {
                    break;
                }
                let step = f / slope;
                *root -= step;
                if step.abs() <= 2.0 * f64::EPSILON * root.abs() {
                    break;
                }
            }
        }
        found.sort_by(f64::total_cmp);
        let mut count = 0;
        for &root in found.iter() {
            if root > lo && root < hi {
                roots[count] = root;
                count += 1;
            }
        }
        Some(count)
    }

    /// |p(x)| below which its sign is rounding: a few ulps of the sum of its terms.
    fn rounding_at(&self, x: f64) -> f64 {
        let terms = self
            .coefficients()
            .iter()
            .rev()
            .fold(0.0, |acc, c| acc * x.abs() + c.abs());
        64.0 * f64::EPSILON * terms
    }

    /// The simple real roots in (lo, hi), increasing, into `roots`; returns how many.
    /// Between consecutive roots of p′ (found the same way) p is monotone, and has a
    /// root there where it changes sign. None where p is within rounding of zero at one
    /// of them (a double root, or two roots closer than rounding can tell apart), where
    /// the signs cannot say how many roots there are.
    fn real_roots(&self, lo: f64, hi: f64, roots: &mut [f64; MAX_DEGREE]) -> Option<usize> {
        let degree = self.degree();
        if degree == 0 {
            return Some(0);
        }
        if degree == 1 {
            let root = -self.c[0] / self.c[1];
            if root > lo && root < hi {
                roots[0] = root;
                return Some(1);
            }
            return Some(0);
        }
        if degree == 3 {
            if let Some(count) = self.cubic_roots(lo, hi, roots) {
                return Some(count);
            }
        }
        let hi = if hi.is_finite() {
            hi
        } else {
            self.root_bound()
        };
        let mut points = [0.0; MAX_DEGREE + 1];
        points[0] = lo;
        let mut critical = [0.0; MAX_DEGREE];
        let n_critical = self.derivative().real_roots(lo, hi, &mut critical)?;
        for &x in &critical[..n_critical] {
            if self.eval(x).abs() <= self.rounding_at(x) {
                return None;
            }
        }
        points[1..=n_critical].copy_from_slice(&critical[..n_critical]);
        points[n_critical + 1] = hi;
        let mut count = 0;
        for w in points[..n_critical + 2].windows(2) {
            let (a, b) = (self.eval(w[0]), self.eval(w[1]));
            if (a > 0.0) != (b > 0.0) && a != 0.0 && b != 0.0 {
                roots[count] = self.root_in(w[0], w[1]);
                count += 1;
            } else if b == 0.0 && w[1] < hi {
                roots[count] = w[1];
                count += 1;
            }
        }
        Some(count)
    }
}

/// One frequency at which roots cross the imaginary axis as the delay grows.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CrossingFrequency {
    pub omega: f64,
    /// θ ∈ [0, 2π): roots are on the axis at ω for τ = (θ + 2πm)/ω.
    pub phase: f64,
    /// +1 where the pair moves into the right half-plane as τ grows, −1 out of it.
    pub direction: i8,
}

impl CrossingFrequency {
    /// How many of the crossings at this frequency lie below the delay τ.
    pub fn passed(&self, tau: f64) -> usize {
        let turns = (self.omega * tau - self.phase) / TWO_PI;
        if turns > 0.0 {
            turns.floor() as usize + 1
        } else {
            0
        }
    }

    /// How far the delay τ is from the nearest crossing at this frequency, as a phase
    /// (within half a turn).
    pub fn mismatch(&self, tau: f64) -> f64 {
        let x = self.omega * tau - self.phase;
        x - TWO_PI * (x / TWO_PI).round()
    }
}

/// The frequencies at which P(λ) + Q(λ)e^{−λτ} can have roots on the imaginary axis
/// (P monic of degree N, Q of lower degree), with their phases and directions, into
/// `out`; returns how many. None where the count would not be exact: a double root of
/// F, or P and Q both zero at a crossing frequency. A root of F at u = 0 (a real root of
/// det Δ at λ = 0 for every delay) is no crossing of a pair and is left out.
pub fn crossing_frequencies(
    p: &Poly,
    q: &Poly,
    out: &mut [CrossingFrequency; MAX_DEGREE],
) -> Option<usize> {
    let f = p
        .squared_modulus_on_axis()
        .plus_scaled(&q.squared_modulus_on_axis(), -1.0);
    let slope = f.derivative();
    let mut roots = [0.0; MAX_DEGREE];
    let count = f.real_roots(0.0, f64::INFINITY, &mut roots)?;
    for (k, &u) in roots[..count].iter().enumerate() {
        let omega = u.sqrt();
        let i_omega = C64::new(0.0, omega);
        let (pv, qv) = (p.eval_complex(i_omega), q.eval_complex(i_omega));
        let s = slope.eval(u);
        // F′ against its terms' size: a near-double root decides nothing.
        let slope_scale = slope
            .coefficients()
            .iter()
            .rev()
            .fold(0.0, |acc, c| acc * u + c.abs());
        let flat = s.is_nan() || s.abs() <= 1e-6 * slope_scale;
        if flat || pv.norm_sqr() == 0.0 || qv.norm_sqr() == 0.0 {
            return None;
        }
        let phase = (-qv / pv).arg();
        out[k] = CrossingFrequency {
            omega,
            phase: if phase < 0.0 { phase + TWO_PI } else { phase },
            direction: if s > 0.0 { 1 } else { -1 },
        };
    }
    Some(count)
}

/// The count and the critical frequency for P + Q e^{−λτ} at the delay τ, with
/// `at_zero_delay` roots of P + Q in the right half-plane: [`crossing_frequencies`],
/// [`unstable_at`] and [`nearest_crossing`] together, all on the stack.
pub fn count(p: &Poly, q: &Poly, at_zero_delay: usize, tau: f64) -> Option<(usize, f64)> {
    let mut frequencies = [CrossingFrequency::default(); MAX_DEGREE];
    let n = crossing_frequencies(p, q, &mut frequencies)?;
    let frequencies = &frequencies[..n];
    Some((
        unstable_at(at_zero_delay, frequencies, tau)?,
        nearest_crossing(frequencies, tau).unwrap_or(0.0),
    ))
}

/// [`count`] from the characteristic polynomials of A₀ (`of_a0`) and of A₀ + A₁
/// (`of_sum`), coefficients lowest first: P is the first, Q their difference (its top
/// coefficient 1 − 1 = 0). `at_zero_delay` is the count of A₀ + A₁.
pub fn count_from_characteristic_polynomials(
    of_a0: &[f64],
    of_sum: &[f64],
    at_zero_delay: usize,
    tau: f64,
) -> Option<(usize, f64)> {
    let p = Poly::new(of_a0)?;
    let mut q = Poly::new(of_sum)?;
    for (qk, pk) in q.c.iter_mut().zip(of_a0) {
        *qk -= pk;
    }
    count(&p, &q, at_zero_delay, tau)
}

/// Roots of P + Q e^{−λτ} in the open right half-plane, given how many there are at
/// τ → 0⁺ (`at_zero_delay`, the roots of P + Q) and the crossing frequencies. None where
/// a root lies (within rounding) on the imaginary axis at this τ, or the count would go
/// negative (a hypothesis failed).
pub fn unstable_at(
    at_zero_delay: usize,
    frequencies: &[CrossingFrequency],
    tau: f64,
) -> Option<usize> {
    let mut n = at_zero_delay as i64;
    for f in frequencies {
        if f.mismatch(tau).abs() < 1e-9 {
            return None;
        }
        n += 2 * f.direction as i64 * f.passed(tau) as i64;
    }
    usize::try_from(n).ok()
}

/// The crossing frequency whose next crossing lies nearest the delay τ: Newton's first
/// frequency at a bracketed crossing.
pub fn nearest_crossing(frequencies: &[CrossingFrequency], tau: f64) -> Option<f64> {
    frequencies
        .iter()
        .min_by(|a, b| a.mismatch(tau).abs().total_cmp(&b.mismatch(tau).abs()))
        .map(|f| f.omega)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly(c: &[f64]) -> Poly {
        Poly::new(c).unwrap()
    }

    fn roots_of(p: &Poly, lo: f64, hi: f64) -> Vec<f64> {
        let mut roots = [0.0; MAX_DEGREE];
        let n = p.real_roots(lo, hi, &mut roots).unwrap();
        roots[..n].to_vec()
    }

    #[test]
    fn real_roots_are_found_between_the_critical_points() {
        // (x − 1)(x − 2)(x − 5) = x³ − 8x² + 17x − 10
        let p = poly(&[-10.0, 17.0, -8.0, 1.0]);
        let roots = roots_of(&p, 0.0, p.root_bound());
        assert_eq!(roots.len(), 3);
        for (r, e) in roots.iter().zip([1.0, 2.0, 5.0]) {
            assert!((r - e).abs() < 1e-14, "{roots:?}");
        }
        // The closed form and the bracketing search agree, with one real root and three.
        for c in [
            [-10.0, 17.0, -8.0, 1.0],
            [3.0, 1.0, 2.0, 1.0],
            [1e12, -3e8, 2e4, 1.0],
        ] {
            let p = poly(&c);
            let mut by_formula = [0.0; MAX_DEGREE];
            let n = p.cubic_roots(-1e9, 1e9, &mut by_formula).unwrap();
            let mut critical = [0.0; MAX_DEGREE];
            let m = p.derivative().real_roots(-1e9, 1e9, &mut critical).unwrap();
            let mut points = vec![-1e9];
            points.extend(&critical[..m]);
            points.push(1e9);
            let searched: Vec<f64> = points
                .windows(2)
                .filter(|w| (p.eval(w[0]) > 0.0) != (p.eval(w[1]) > 0.0))
                .map(|w| p.root_in(w[0], w[1]))
                .collect();
            assert_eq!(n, searched.len(), "{c:?}");
            for (x, y) in by_formula[..n].iter().zip(&searched) {
                assert!((x - y).abs() <= 1e-12 * y.abs().max(1.0), "{c:?}: {x} {y}");
            }
        }
        // x² + 1 has none; x³ − x has 0 (excluded) and 1 in (0, ∞).
        assert!(roots_of(&poly(&[1.0, 0.0, 1.0]), -10.0, 10.0).is_empty());
        assert_eq!(
            roots_of(&poly(&[0.0, -1.0, 0.0, 1.0]), 0.0, 10.0),
            vec![1.0]
        );
    }

    #[test]
    fn a_double_root_is_undecided_rather_than_miscounted() {
        // (x − 1)²(x − 3)(x − 4): the sign changes see only 3 and 4; 1 is a double root.
        let p = poly(&[12.0, -31.0, 27.0, -9.0, 1.0]);
        let mut roots = [0.0; MAX_DEGREE];
        assert_eq!(p.real_roots(0.0, 10.0, &mut roots), None);
        // Two roots 1e-9 apart are told apart only if rounding allows: never miscounted.
        let q = poly(&[
            (1.0 + 1e-9) * 3.0,
            -(3.0 * (2.0 + 1e-9) + 1.0 + 1e-9),
            3.0 + 2.0 + 1e-9,
            -1.0,
        ]);
        let n = q.real_roots(0.0, 10.0, &mut roots);
        assert!(n.is_none() || n == Some(3), "{n:?}");
    }

    #[test]
    fn the_squared_modulus_polynomial_is_the_modulus_on_the_axis() {
        for c in [
            &[0.3, -1.2, 2.5, 1.0][..],
            &[2.0, 0.5, -1.0, 0.25, 3.0, 1.0][..],
        ] {
            let p = poly(c);
            let f = p.squared_modulus_on_axis();
            for omega in [0.0, 0.4, 1.7, 9.0] {
                let direct = p.eval_complex(C64::new(0.0, omega)).norm_sqr();
                let via_u = f.eval(omega * omega);
                assert!(
                    (direct - via_u).abs() <= 1e-12 * direct.max(1.0),
                    "{c:?} {omega}"
                );
            }
        }
    }

    #[test]
    fn the_faddeev_leverrier_coefficients_match_the_closed_form() {
        let a = [[0.3, -2.0, 1.1], [4.0, 0.7, -0.2], [0.05, 9.0, -3.0]];
        let m = DMatrix::from_fn(3, 3, |i, j| a[i][j]);
        let generic = characteristic_polynomial(&m);
        let closed = characteristic_polynomial3(&a);
        for (g, c) in generic.iter().zip(closed) {
            assert!(
                (g - c).abs() <= 1e-12 * c.abs().max(1.0),
                "{generic:?} {closed:?}"
            );
        }
    }

    /// ẋ = −x(t − τ): P = λ, Q = 1, F = u − 1, ω = 1, θ = π/2 (−Q/P = i at λ = i): stable
    /// for τ < π/2, one more pair in the right half-plane past each 2π/ω (the textbook
    /// result).
    #[test]
    fn the_scalar_delay_equation_loses_stability_at_half_pi() {
        let (p, q) = (poly(&[0.0, 1.0]), poly(&[1.0]));
        let mut frequencies = [CrossingFrequency::default(); MAX_DEGREE];
        assert_eq!(crossing_frequencies(&p, &q, &mut frequencies), Some(1));
        let f = frequencies[0];
        assert!((f.omega - 1.0).abs() < 1e-15);
        assert!((f.phase - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!(f.direction, 1);
        let half_pi = std::f64::consts::FRAC_PI_2;
        assert_eq!(count(&p, &q, 0, half_pi - 1e-3).map(|c| c.0), Some(0));
        assert_eq!(count(&p, &q, 0, half_pi + 1e-3).map(|c| c.0), Some(2));
        assert_eq!(count(&p, &q, 0, 5.0 * half_pi + 1e-3).map(|c| c.0), Some(4));
        assert!((count(&p, &q, 0, 1.6).unwrap().1 - 1.0).abs() < 1e-15);
    }
}

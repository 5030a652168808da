//! The onset of the linear-region Somieski gear (and of any tyre with Somieski's slopes at
//! zero slip) from the Routh–Hurwitz condition of its cubic characteristic polynomial,
//! written out by hand from docs/model.md: a reference that shares no code with `onset.rs`,
//! for crates/core/tests/onset.rs and tests/magic_formula.rs.

use shimmy_core::params::Parameters;

/// Routh–Hurwitz for λ³ + a₂λ² + a₁λ + a₀ of the linear-region Somieski model,
/// coefficients written out by hand from the equations of docs/model.md:
/// a₂ = d + h, a₁ = dh − g(e − a) + k, a₀ = kh − gV with d = (c + κa²c_FαF_z/V)/I_z,
/// h = V/σ, k = b₁/I_z, g = (c_Mα − e c_Fα)F_z/(σ I_z). Hopf where a₂a₁ = a₀, ω² = a₁.
pub fn routh_hurwitz_hopf(p: &Parameters, load: f64) -> (f64, f64) {
    let coefficients = |v: f64| {
        let d = (p.c + p.kappa * p.a * p.a * p.c_f_alpha * load / v) / p.iz;
        let h = v / p.sigma;
        let k = p.b1 / p.iz;
        let g = (p.c_m_alpha - p.e * p.c_f_alpha) * load / (p.sigma * p.iz);
        (d + h, d * h - g * (p.e - p.a) + k, k * h - g * v)
    };
    let margin = |v: f64| {
        let (a2, a1, a0) = coefficients(v);
        a2 * a1 - a0
    };
    let (mut lo, mut hi) = (1.0, 150.0);
    assert!(
        margin(lo) > 0.0 && margin(hi) < 0.0,
        "no single Hopf point in range"
    );
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if margin(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let v = 0.5 * (lo + hi);
    (v, coefficients(v).1.sqrt())
}

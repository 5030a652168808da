//! Somieski's nonlinear tyre: side force linear in the slip angle up to α_F and constant
//! beyond, aligning moment a half sine that vanishes beyond α_M. No memory.

use super::{ContactState, LawInputs, Regime, TyreLoads, TyreModel};
use crate::params::{Parameters, TyreKind};
use crate::scalar::Scalar;
use std::f64::consts::PI;

/// The load laws' constants, worked out from the parameters when they are set, so that
/// an evaluation multiplies where the laws divide.
#[derive(Debug, Clone, Copy, Default)]
pub struct Somieski {
    inverse_sigma: f64,
    /// π/α_M: the sine's phase per radian of slip.
    phase_per_slip: f64,
    /// c_Mα α_M/π: the aligning moment's amplitude per newton of load.
    moment_per_load: f64,
}

// Switching functions, in the order of the regime bits.
const ABOVE_POS_ALPHA_F: usize = 0; // α − α_F
const ABOVE_NEG_ALPHA_F: usize = 1; // α + α_F
const ABOVE_POS_ALPHA_M: usize = 2; // α − α_M
const ABOVE_NEG_ALPHA_M: usize = 3; // α + α_M

fn bit(regime: Regime, i: usize) -> bool {
    regime & (1 << i) != 0
}

impl Somieski {
    pub fn new(p: &Parameters) -> Self {
        let mut tyre = Somieski::default();
        tyre.configure(p);
        tyre
    }

    /// The load laws, with their branches held at `regime`.
    #[inline]
    fn law<S: Scalar>(&self, p: &Parameters, x: &LawInputs<S>, regime: Regime) -> TyreLoads<S> {
        let alpha = x.y1 * self.inverse_sigma;
        TyreLoads {
            fy: Self::side_force(p, alpha, x.fz, regime),
            mz: self.aligning_moment(alpha, x.fz, regime),
        }
    }

    #[inline]
    fn side_force<S: Scalar>(p: &Parameters, alpha: S, fz: S, regime: Regime) -> S {
        let slope = fz * p.c_f_alpha;
        if bit(regime, ABOVE_POS_ALPHA_F) {
            slope * p.alpha_f
        } else if !bit(regime, ABOVE_NEG_ALPHA_F) {
            -slope * p.alpha_f
        } else {
            slope * alpha
        }
    }

    #[inline]
    fn aligning_moment<S: Scalar>(&self, alpha: S, fz: S, regime: Regime) -> S {
        let inside = bit(regime, ABOVE_NEG_ALPHA_M) && !bit(regime, ABOVE_POS_ALPHA_M);
        if inside {
            let phase = alpha * self.phase_per_slip;
            if !phase.re().is_finite() {
                // A (denormal) alphaM so small that a state within the kink tolerance
                // of ±alphaM overflows the phase: the law is bounded by
                // |c_Malpha·Fz·alphaM/π| ≈ 0 there, and 0 is its value at the kink.
                return S::constant(0.0);
            }
            fz * self.moment_per_load
                * phase.apply(sine, |x| {
                    let (s, c) = (libm::sin(x), libm::cos(x));
                    [c, -s, -c]
                })
        } else {
            S::constant(0.0)
        }
    }

    fn slip(&self, x: &ContactState) -> f64 {
        x.y1 * self.inverse_sigma
    }
}

/// sin(x), to within a few units in the last place.
///
/// The aligning moment is evaluated at every stage, and its sine lies on the chain of
/// dependent operations that sets the cost of a stage: libm's general-purpose sine was
/// nearly a third of a simulation's time. Here the phase stays within [−π, π] but for
/// the overshoot of a step held on its branch past a kink, so one reflection,
/// sin x = sin(π − x), with a two-part π brings it to [−π/2, π/2], where the Taylor
/// series to x²¹ is exact to 1.2e-18 ((π/2)²³/23!), evaluated by Estrin's scheme for a
/// short dependency chain. Phases beyond ±3π/2 take a general reduction. Plain
/// multiply-adds, since the baseline x86-64 target has no fused instruction and
/// `mul_add` would call a software fma.
#[inline]
fn sine(x: f64) -> f64 {
    const PI_LO: f64 = 1.2246467991473532e-16; // π − PI
    const HALF_PI: f64 = 0.5 * PI;
    let magnitude = x.abs();
    let r = if magnitude <= HALF_PI {
        x
    } else if magnitude <= 3.0 * HALF_PI {
        // Exact subtraction (Sterbenz), then the rest of π; sin is odd.
        let reflected = (PI - magnitude) + PI_LO;
        if x < 0.0 {
            -reflected
        } else {
            reflected
        }
    } else {
        return sine_reduced(x);
    };
    sine_series(r)
}

/// sin r for |r| ≤ π/2.
#[inline]
fn sine_series(r: f64) -> f64 {
    // sin(r)/r = Σ (−1)ⁿ r²ⁿ/(2n+1)!, n = 0..10, as a polynomial in z = r².
    const C: [f64; 11] = [
        1.0,
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362880.0,
        -1.0 / 39916800.0,
        1.0 / 6227020800.0,
        -1.0 / 1307674368000.0,
        1.0 / 355687428096000.0,
        -1.0 / 121645100408832000.0,
        1.0 / 51090942171709440000.0,
    ];
    let z = r * r;
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let p01 = C[0] + C[1] * z;
    let p23 = C[2] + C[3] * z;
    let p45 = C[4] + C[5] * z;
    let p67 = C[6] + C[7] * z;
    let p89 = C[8] + C[9] * z;
    let p0123 = p01 + p23 * z2;
    let p4567 = p45 + p67 * z2;
    let p8910 = p89 + C[10] * z2;
    r * ((p0123 + p4567 * z4) + p8910 * z8)
}

/// sin x for |x| > 3π/2: reduction by a three-part π (Cody–Waite; each part's product
/// with k is exact) up to 1e6, libm beyond.
#[cold]
fn sine_reduced(x: f64) -> f64 {
    const PI_1: f64 = 3.141592651605606;
    const PI_2: f64 = 1.9841871583270443e-09;
    const PI_3: f64 = 1.034036596358821e-18;
    // Adding and subtracting 1.5·2⁵² rounds to the nearest integer.
    const ROUND: f64 = 6755399441055744.0;
    // NaN and infinities go to libm as well.
    if x.is_nan() || x.abs() >= 1e6 {
        return x.sin();
    }
    let k = (x * std::f64::consts::FRAC_1_PI + ROUND) - ROUND;
    let r = ((x - k * PI_1) - k * PI_2) - k * PI_3;
    // sin(x) = (−1)ᵏ sin(x − kπ).
    let value = sine_series(r);
    if (k as i64) % 2 == 0 {
        value
    } else {
        -value
    }
}

impl TyreModel for Somieski {
    fn kind(&self) -> TyreKind {
        TyreKind::SOMIESKI
    }

    fn configure(&mut self, p: &Parameters) {
        self.inverse_sigma = 1.0 / p.sigma;
        self.phase_per_slip = PI / p.alpha_m;
        self.moment_per_load = p.c_m_alpha * (p.alpha_m / PI);
    }

    fn loads(&self, p: &Parameters, x: &ContactState, regime: Regime) -> TyreLoads {
        self.law(p, &LawInputs::of(x, 0.0), regime)
    }

    crate::tyre_law_entries!();

    fn switching_count(&self) -> usize {
        4
    }

    fn switching(&self, p: &Parameters, x: &ContactState, index: usize) -> f64 {
        let alpha = self.slip(x);
        match index {
            ABOVE_POS_ALPHA_F => alpha - p.alpha_f,
            ABOVE_NEG_ALPHA_F => alpha + p.alpha_f,
            ABOVE_POS_ALPHA_M => alpha - p.alpha_m,
            _ => alpha + p.alpha_m,
        }
    }

    fn may_switch_within(&self, p: &Parameters, y1_low: f64, y1_high: f64) -> bool {
        let (lo, hi) = (y1_low * self.inverse_sigma, y1_high * self.inverse_sigma);
        [p.alpha_f, -p.alpha_f, p.alpha_m, -p.alpha_m]
            .iter()
            .any(|&threshold| lo <= threshold && threshold <= hi)
    }

    fn clone_box(&self) -> Box<dyn TyreModel> {
        Box::new(*self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(y1: f64) -> ContactState {
        ContactState {
            psi: 0.0,
            psi_dot: 0.0,
            y1,
            s: 0.0,
            fz: 9000.0,
            ground_drift: 0.0,
        }
    }

    #[test]
    fn sine_matches_libm_to_rounding() {
        let mut worst: f64 = 0.0;
        for j in -200_000..=200_000 {
            let x = j as f64 * (4.0 * PI / 200_000.0) + 1e-7 * (j % 7) as f64;
            worst = worst.max((sine(x) - x.sin()).abs());
        }
        assert!(worst <= 4.0 * f64::EPSILON, "largest difference {worst:e}");
        // Through the general reduction, up to where libm takes over.
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        let mut reduced: f64 = 0.0;
        for _ in 0..200_000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let x = ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e6;
            reduced = reduced.max((sine(x) - x.sin()).abs());
        }
        assert!(
            reduced <= 4.0 * f64::EPSILON,
            "largest difference {reduced:e}"
        );
        for x in [0.0, -0.0, 1e-300, PI, -PI, 0.5 * PI, 1e5 + 0.3, 2e6, -3e7] {
            assert!((sine(x) - x.sin()).abs() <= 4.0 * f64::EPSILON, "{x}");
        }
        assert_eq!(sine(0.0), 0.0);
        assert!(sine(f64::NAN).is_nan() && sine(f64::INFINITY).is_nan());
    }

    #[test]
    fn loads_follow_the_piecewise_laws() {
        let p = Parameters::default();
        let t = Somieski::new(&p);
        for alpha_deg in [-15.0, -7.0, -3.0, 0.0, 2.0, 5.0, 6.0, 9.9, 12.0] {
            let alpha: f64 = f64::to_radians(alpha_deg);
            let x = at(alpha * p.sigma);
            let l = t.loads(&p, &x, t.regime_of(&p, &x));
            let fy_expected = 20.0 * 9000.0 * alpha.clamp(-p.alpha_f, p.alpha_f);
            let mz_expected = if alpha.abs() <= p.alpha_m {
                -2.0 * 9000.0 * (p.alpha_m / PI) * (PI * alpha / p.alpha_m).sin()
            } else {
                0.0
            };
            assert!((l.fy - fy_expected).abs() < 1e-9, "{alpha_deg}");
            assert!((l.mz - mz_expected).abs() < 1e-9, "{alpha_deg}");
        }
    }

    #[test]
    fn a_held_regime_continues_its_branch_past_the_kink() {
        let p = Parameters::default();
        let t = Somieski::new(&p);
        let linear = t.regime_of(&p, &at(0.0));
        let alpha = 6f64.to_radians();
        let l = t.loads(&p, &at(alpha * p.sigma), linear);
        assert!((l.fy - 20.0 * 9000.0 * alpha).abs() < 1e-9);
    }

    /// The load law in hyper-dual numbers against its derivatives worked out by hand:
    /// M_s = c_Mα F_z (α_M/π) sin(πα/α_M) − e c_Fα F_z α inside both kinks, α = y₁/σ.
    #[test]
    fn dual_numbers_give_the_hand_derived_derivatives_of_the_moment() {
        use crate::scalar::{seeded, HyperHyperDual64 as H};
        let p = Parameters::default();
        let t = Somieski::new(&p);
        let fz = 9000.0;
        for alpha in [0.0, 0.02, -0.05, 0.08] {
            let y1 = alpha * p.sigma;
            let inputs = LawInputs {
                psi: H::constant(0.0),
                psi_dot: H::constant(0.0),
                y1: seeded(y1, 1.0, 1.0, 1.0),
                fz: H::constant(fz),
                delayed_front: H::constant(0.0),
            };
            let regime = t.regime_of(&p, &at(y1));
            let ms = t.law(&p, &inputs, regime).swivel_moment(p.e);
            let w = PI / p.alpha_m;
            let cm = p.c_m_alpha * fz;
            let linear_fy = alpha.abs() <= p.alpha_f;
            let dfy = if linear_fy { p.c_f_alpha * fz } else { 0.0 };
            let s3 = p.sigma.powi(3);
            let d1 = (cm * (w * alpha).cos() - p.e * dfy) / p.sigma;
            let d2 = -cm * w * (w * alpha).sin() / (p.sigma * p.sigma);
            let d3 = -cm * w * w * (w * alpha).cos() / s3;
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
            assert!(close(ms.eps1, d1), "{alpha}: {} vs {d1}", ms.eps1);
            assert!(close(ms.eps1eps2, d2), "{alpha}: {} vs {d2}", ms.eps1eps2);
            assert!(
                close(ms.eps1eps2eps3, d3),
                "{alpha}: {} vs {d3}",
                ms.eps1eps2eps3
            );
        }
    }
}

//! Pacejka's Magic Formula for the side force and the aligning moment, of the relaxed
//! slip angle α = y₁/σ. No memory.
//!
//! The sine version of the formula (H. B. Pacejka, *Tyre and Vehicle Dynamics*, 2nd ed.,
//! Butterworth-Heinemann 2006, § 4.3.2, eq. (4.49), without the shifts S_H and S_V of a
//! straight-running symmetric tyre):
//!
//! ```text
//! y(x) = D sin(C arctan(B x − E (B x − arctan(B x)))),    x = α
//! ```
//!
//! with peak factor D, shape factor C, stiffness factor B = K/(C D) for the slope K at
//! the origin, and curvature factor E (≤ 1). The coefficients are tied to the gear's
//! parameters so that this tyre and Somieski's share their linearisation and their
//! peaks, and differ only in the shape at large slip:
//!
//! - side force: K_y = c_Fα F_z, D_y = c_Fα F_z α_F (Somieski's saturated force),
//!   so B_y = 1/(C_y α_F); C_y and E_y are `mfCy`, `mfEy`;
//! - aligning moment: K_z = c_Mα F_z, D_z = c_Mα F_z α_M/π (Somieski's peak moment),
//!   so B_z = π/(C_z α_M); C_z and E_z are `mfCz`, `mfEz`.

use super::{ContactState, LawInputs, Regime, TyreKind, TyreLoads, TyreModel};
use crate::params::Parameters;
// Its sine and arctangent are libm's, not the C library's: the FMU's results must not
// depend on the platform.
use crate::scalar::Scalar;
use std::f64::consts::PI;

const KIND: TyreKind = TyreKind::registered("magic-formula");

/// One Magic Formula curve per unit of vertical load.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Curve {
    stiffness: f64,
    shape: f64,
    peak_per_load: f64,
    curvature: f64,
}

impl Curve {
    #[inline]
    fn value<S: Scalar>(&self, x: S) -> S {
        let bx = x * self.stiffness;
        // With no curvature (E = 0, the default) the inner arctangent is multiplied by
        // zero: for finite x, bx − 0·(bx − arctan bx) is bx to the bit, so it is not
        // computed (it was a third of the model's time).
        let v = if self.curvature == 0.0 && self.curvature.is_sign_positive() {
            bx
        } else {
            bx - (bx - bx.atan()) * self.curvature
        };
        (v.atan() * self.shape).sin() * self.peak_per_load
    }
}

/// The two curves, worked out from the parameters when they are set.
#[derive(Debug, Clone, Copy, Default)]
pub struct MagicFormula {
    inverse_sigma: f64,
    side_force: Curve,
    aligning_moment: Curve,
}

impl MagicFormula {
    pub fn new(p: &Parameters) -> Self {
        let mut tyre = MagicFormula::default();
        tyre.configure(p);
        tyre
    }

    #[inline]
    fn law<S: Scalar>(&self, _p: &Parameters, x: &LawInputs<S>, _regime: Regime) -> TyreLoads<S> {
        let alpha = x.y1 * self.inverse_sigma;
        TyreLoads {
            fy: x.fz * self.side_force.value(alpha),
            mz: x.fz * self.aligning_moment.value(alpha),
        }
    }
}

impl TyreModel for MagicFormula {
    fn kind(&self) -> TyreKind {
        KIND
    }

    fn configure(&mut self, p: &Parameters) {
        self.inverse_sigma = 1.0 / p.sigma;
        self.side_force = Curve {
            stiffness: 1.0 / (p.mf_cy * p.alpha_f),
            shape: p.mf_cy,
            peak_per_load: p.c_f_alpha * p.alpha_f,
            curvature: p.mf_ey,
        };
        self.aligning_moment = Curve {
            stiffness: PI / (p.mf_cz * p.alpha_m),
            shape: p.mf_cz,
            peak_per_load: p.c_m_alpha * p.alpha_m / PI,
            curvature: p.mf_ez,
        };
    }

    fn loads(&self, p: &Parameters, x: &ContactState, regime: Regime) -> TyreLoads {
        self.law(p, &LawInputs::of(x, 0.0), regime)
    }

    crate::tyre_law_entries!();

    fn clone_box(&self) -> Box<dyn TyreModel> {
        Box::new(*self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dual_numbers_match_finite_differences_of_the_curve() {
        let curve = Curve {
            stiffness: 7.3,
            shape: 1.4,
            peak_per_load: 1.7,
            curvature: -0.6,
        };
        // Central differences, Richardson-extrapolated (error O(h⁴)).
        let central = |x: f64, h: f64| {
            let f = |k: f64| curve.value(x + k * h);
            [
                (f(1.0) - f(-1.0)) / (2.0 * h),
                (f(1.0) - 2.0 * f(0.0) + f(-1.0)) / (h * h),
                (f(2.0) - 2.0 * f(1.0) + 2.0 * f(-1.0) - f(-2.0)) / (2.0 * h * h * h),
            ]
        };
        for x in [-0.3, -0.02, 0.0, 0.05, 0.4] {
            let d = curve.value(crate::scalar::seeded(x, 1.0, 1.0, 1.0));
            let j = [d.re, d.eps1, d.eps1eps2, d.eps1eps2eps3];
            assert_eq!(j[0], curve.value(x));
            let (coarse, fine) = (central(x, 2e-3), central(x, 1e-3));
            for k in 0..3 {
                let d = (4.0 * fine[k] - coarse[k]) / 3.0;
                let scale = 1.0 + d.abs();
                assert!(
                    (j[k + 1] - d).abs() < 1e-4 * scale,
                    "x = {x}, derivative {}: {} against {d}",
                    k + 1,
                    j[k + 1]
                );
            }
        }
    }
}

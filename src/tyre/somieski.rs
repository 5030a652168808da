//! Somieski's nonlinear tyre: side force linear in the slip angle up to α_F and constant
//! beyond, aligning moment a half sine that vanishes beyond α_M. No memory.

use super::{ContactState, MomentExpansion, Regime, TyreLoads, TyreModel};
use crate::params::{Parameters, TyreKind};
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

    fn side_force(p: &Parameters, alpha: f64, fz: f64, regime: Regime) -> f64 {
        let slope = p.c_f_alpha * fz;
        if bit(regime, ABOVE_POS_ALPHA_F) {
            slope * p.alpha_f
        } else if !bit(regime, ABOVE_NEG_ALPHA_F) {
            -slope * p.alpha_f
        } else {
            slope * alpha
        }
    }

    fn aligning_moment(&self, alpha: f64, fz: f64, regime: Regime) -> f64 {
        let inside = bit(regime, ABOVE_NEG_ALPHA_M) && !bit(regime, ABOVE_POS_ALPHA_M);
        if inside {
            let phase = self.phase_per_slip * alpha;
            if !phase.is_finite() {
                // A (denormal) alphaM so small that a state within the kink tolerance
                // of ±alphaM overflows the phase: the law is bounded by
                // |c_Malpha·Fz·alphaM/π| ≈ 0 there, and 0 is its value at the kink.
                return 0.0;
            }
            self.moment_per_load * fz * phase.sin()
        } else {
            0.0
        }
    }

    fn slip(&self, x: &ContactState) -> f64 {
        x.y1 * self.inverse_sigma
    }

    fn regime_at_alpha(p: &Parameters, alpha: f64) -> Regime {
        let g = [
            alpha - p.alpha_f,
            alpha + p.alpha_f,
            alpha - p.alpha_m,
            alpha + p.alpha_m,
        ];
        g.iter()
            .enumerate()
            .filter(|(_, v)| **v > 0.0)
            .fold(0, |r, (i, _)| r | (1 << i))
    }
}

impl TyreModel for Somieski {
    fn kind(&self) -> TyreKind {
        TyreKind::Somieski
    }

    fn configure(&mut self, p: &Parameters) {
        self.inverse_sigma = 1.0 / p.sigma;
        self.phase_per_slip = PI / p.alpha_m;
        self.moment_per_load = p.c_m_alpha * (p.alpha_m / PI);
    }

    fn loads(&self, p: &Parameters, x: &ContactState, regime: Regime) -> TyreLoads {
        let alpha = self.slip(x);
        TyreLoads {
            fy: Self::side_force(p, alpha, x.fz, regime),
            mz: self.aligning_moment(alpha, x.fz, regime),
        }
    }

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

    fn steady_moment(&self, p: &Parameters, psi: f64, fz: f64) -> f64 {
        // Settled string: y₁ = σψ, so α = ψ.
        let regime = Self::regime_at_alpha(p, psi);
        let loads = TyreLoads {
            fy: Self::side_force(p, psi, fz, regime),
            mz: Somieski::new(p).aligning_moment(psi, fz, regime),
        };
        loads.swivel_moment(p.e)
    }

    fn moment_expansion(&self, p: &Parameters, psi_eq: f64, fz: f64) -> MomentExpansion {
        let alpha = psi_eq;
        let regime = Self::regime_at_alpha(p, alpha);
        let linear_fy = bit(regime, ABOVE_NEG_ALPHA_F) && !bit(regime, ABOVE_POS_ALPHA_F);
        let inside_mz = bit(regime, ABOVE_NEG_ALPHA_M) && !bit(regime, ABOVE_POS_ALPHA_M);
        let dfy = if linear_fy { p.c_f_alpha * fz } else { 0.0 };
        // Derivatives of M_z in α; each α-derivative brings 1/σ in y₁.
        let w = PI / p.alpha_m;
        let cm = p.c_m_alpha * fz;
        let (m1, m2, m3) = if inside_mz {
            let (s, c) = (w * alpha).sin_cos();
            (cm * c, -cm * w * s, -cm * w * w * c)
        } else {
            (0.0, 0.0, 0.0)
        };
        let inv = 1.0 / p.sigma;
        MomentExpansion {
            d_psi: 0.0,
            d_y1: (m1 - p.e * dfy) * inv,
            d2_y1: m2 * inv * inv,
            d3_y1: m3 * inv * inv * inv,
            delayed: None,
        }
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
        }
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

    #[test]
    fn expansion_matches_finite_differences() {
        let p = Parameters::default();
        let t = Somieski::new(&p);
        let m = t.moment_expansion(&p, 0.0, 9000.0);
        let ms = |y1: f64| {
            let x = at(y1);
            t.loads(&p, &x, t.regime_of(&p, &x)).swivel_moment(p.e)
        };
        let h = 1e-4;
        let d1 = (ms(h) - ms(-h)) / (2.0 * h);
        let d3 = (ms(2.0 * h) - 2.0 * ms(h) + 2.0 * ms(-h) - ms(-2.0 * h)) / (2.0 * h * h * h);
        assert!((d1 - m.d_y1).abs() < 1e-5 * m.d_y1.abs());
        assert!(
            (d3 - m.d3_y1).abs() < 1e-3 * m.d3_y1.abs(),
            "{d3} {}",
            m.d3_y1
        );
        assert_eq!(m.d2_y1, 0.0);
    }
}

//! The gear's equations of motion: torsional structure and stretched-string lateral
//! tyre deflection, closed by a tyre model.
//!
//! ```text
//! I_z ψ̈ = −k(ψ) − c ψ̇ + M_s + M_d,   M_s = M_z − e F_y,   M_d = −(κ/max(V, V_min)) a² c_Fα F_z ψ̇
//! ẏ₁    = V ψ + (e − a) ψ̇ − (V/σ) y₁
//! ṡ     = V
//! ```

use crate::integrator::State;
use crate::params::Parameters;
use crate::scalar::Scalar;
use crate::tyre::{ContactState, Regime, TyreLoads, TyreModel};

// The state slots: the gear's three (what the analysis linearises) and the travelled
// distance, which the integrator carries as a clock for the tyre's memory.
pub const PSI: usize = 0;
pub const PSI_DOT: usize = 1;
pub const Y1: usize = 2;
pub const DISTANCE: usize = 3;
/// States of the gear's dynamics (ψ, ψ̇, y₁), without the distance.
pub const GEAR_STATES: usize = 3;
/// Names of the gear's states, in slot order.
pub const GEAR_STATE_NAMES: [&str; GEAR_STATES] = ["psi", "psiDot", "y"];

/// Forward speed and vertical load, each a value at `t_ref` and a rate of change:
/// held constant, or ramped as an FMU's input derivatives ask. Both are clipped at 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    pub t_ref: f64,
    pub speed: f64,
    pub speed_rate: f64,
    pub load: f64,
    pub load_rate: f64,
}

impl Inputs {
    pub fn constant(speed: f64, load: f64) -> Self {
        Inputs {
            t_ref: 0.0,
            speed,
            speed_rate: 0.0,
            load,
            load_rate: 0.0,
        }
    }

    pub fn speed_at(&self, t: f64) -> f64 {
        (self.speed + self.speed_rate * (t - self.t_ref)).max(0.0)
    }

    pub fn load_at(&self, t: f64) -> f64 {
        (self.load + self.load_rate * (t - self.t_ref)).max(0.0)
    }

    /// Whether these inputs continue `other` (both referred to the same instant): every
    /// value and rate equal to within a few rounding units.
    pub fn continues(&self, other: &Inputs) -> bool {
        let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
        self.t_ref == other.t_ref
            && close(self.speed, other.speed)
            && close(self.speed_rate, other.speed_rate)
            && close(self.load, other.load)
            && close(self.load_rate, other.load_rate)
    }

    /// Re-expresses the ramps about a new reference time (same functions of time).
    pub fn rebased(&self, t: f64) -> Self {
        Inputs {
            t_ref: t,
            speed: self.speed_at(t),
            speed_rate: self.speed_rate,
            load: self.load_at(t),
            load_rate: self.load_rate,
        }
    }

    /// Distance travelled over [t0, t0 + h].
    pub fn distance(&self, t0: f64, h: f64) -> f64 {
        let v0 = self.speed_at(t0);
        let r = self.speed_rate;
        if r >= 0.0 {
            v0 * h + 0.5 * r * h * h
        } else {
            let stop = v0 / -r;
            let tau = h.min(stop);
            v0 * tau + 0.5 * r * tau * tau
        }
    }

    /// Time from t0 until distance d > 0 has been travelled, if it ever is.
    pub fn time_to_travel(&self, t0: f64, d: f64) -> Option<f64> {
        let v0 = self.speed_at(t0);
        let r = self.speed_rate;
        if r == 0.0 {
            return (v0 > 0.0).then(|| d / v0);
        }
        // ½ r τ² + v0 τ − d = 0, taking the first positive root (stable form).
        let disc = v0 * v0 + 2.0 * r * d;
        if disc < 0.0 {
            return None;
        }
        let tau = 2.0 * d / (v0 + disc.sqrt());
        (tau.is_finite() && tau > 0.0).then_some(tau)
    }
}

fn contact(x: &State, fz: f64) -> ContactState {
    ContactState {
        psi: x[PSI],
        psi_dot: x[PSI_DOT],
        y1: x[Y1],
        s: x[DISTANCE],
        fz,
    }
}

/// Everything the model computes at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Snapshot {
    pub loads: TyreLoads,
    /// Tyre moment about the swivel axis M_s = M_z − e F_y.
    pub swivel_moment: f64,
    /// Tyre damping moment M_d.
    pub damping_moment: f64,
    pub derivative: State,
}

/// The inputs at one instant and the factors of the equations that change only with
/// them. When the inputs are held over a step it is computed once for all the stages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    pub speed: f64,
    pub load: f64,
    /// M_d = −damping_coefficient·ψ̇ (the regularised 1/V factor).
    pub damping_coefficient: f64,
    pub speed_over_sigma: f64,
    pub inverse_inertia: f64,
}

impl Drive {
    pub fn at(p: &Parameters, inputs: &Inputs, t: f64) -> Self {
        Drive::steady(p, inputs.speed_at(t), inputs.load_at(t))
    }

    /// Speed and load held at the given values.
    pub fn steady(p: &Parameters, speed: f64, load: f64) -> Self {
        Drive {
            speed,
            load,
            damping_coefficient: p.tyre_damping_coefficient(speed, load),
            speed_over_sigma: speed / p.sigma,
            inverse_inertia: 1.0 / p.iz,
        }
    }
}

/// Evaluates the equations of motion.
pub fn evaluate(
    p: &Parameters,
    tyre: &dyn TyreModel,
    regime: Regime,
    inputs: &Inputs,
    t: f64,
    x: &State,
) -> Snapshot {
    evaluate_driven(p, tyre, regime, &Drive::at(p, inputs, t), x)
}

/// [`evaluate`] with the inputs' part already worked out.
#[inline]
pub fn evaluate_driven(
    p: &Parameters,
    tyre: &dyn TyreModel,
    regime: Regime,
    drive: &Drive,
    x: &State,
) -> Snapshot {
    let loads = tyre.loads(p, &contact(x, drive.load), regime);
    let swivel_moment = loads.swivel_moment(p.e);
    let (rates, damping_moment) = gear_rates(p, drive, &[x[PSI], x[PSI_DOT], x[Y1]], swivel_moment);
    Snapshot {
        loads,
        swivel_moment,
        damping_moment,
        derivative: [rates[PSI], rates[PSI_DOT], rates[Y1], drive.speed],
    }
}

/// The gear's equations of motion, written once for every scalar: with `f64` the
/// integrator's derivative, with dual numbers the analysis's exact derivatives.
/// Gives the rates of (ψ, ψ̇, y₁) and the tyre damping moment M_d, for the tyre moment
/// about the swivel `swivel_moment` = M_s.
#[inline(always)]
pub fn gear_rates<S: Scalar>(
    p: &Parameters,
    drive: &Drive,
    x: &[S; GEAR_STATES],
    swivel_moment: S,
) -> ([S; GEAR_STATES], S) {
    let (psi, psi_dot, y1) = (x[PSI], x[PSI_DOT], x[Y1]);
    let damping_moment = psi_dot * -drive.damping_coefficient;
    // The tyre's moment is the last to be ready: added last.
    let psi_ddot = ((damping_moment - p.stiffness(psi) - psi_dot * p.c) + swivel_moment)
        * drive.inverse_inertia;
    let y_dot = psi * drive.speed + psi_dot * (p.e - p.a) - y1 * drive.speed_over_sigma;
    ([psi_dot, psi_ddot, y_dot], damping_moment)
}

/// The regime of the tyre's load laws at a state.
pub fn regime_at(
    p: &Parameters,
    tyre: &dyn TyreModel,
    inputs: &Inputs,
    t: f64,
    x: &State,
) -> Regime {
    tyre.regime_of(p, &contact(x, inputs.load_at(t)))
}

/// Value of the tyre's switching function `index` at a state.
pub fn switching_at(
    p: &Parameters,
    tyre: &dyn TyreModel,
    inputs: &Inputs,
    t: f64,
    x: &State,
    index: usize,
) -> f64 {
    tyre.switching(p, &contact(x, inputs.load_at(t)), index)
}

/// The tyre's contact state at (t, x): used to reset its memory.
pub fn contact_at(inputs: &Inputs, t: f64, x: &State) -> ContactState {
    contact(x, inputs.load_at(t))
}

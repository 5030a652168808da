//! The gear's equations of motion: torsional structure and stretched-string lateral
//! tyre deflection, closed by a tyre model.
//!
//! ```text
//! I_z (ψ̈ + ṙ) = −k(ψ − δ) − c (ψ̇ − δ̇) + M_s + M_d + T_s,   M_s = M_z − e F_y,
//! M_d = −(κ/max(V, V_min)) a² c_Fα F_z (ψ̇ + r)
//! ẏ₁  = V ψ − v_P + (e − a)(ψ̇ + r) − (V/σ) y₁
//! ṡ   = V
//! ```
//!
//! ψ is the gear's yaw relative to the airframe, which moves with the coupling inputs
//! ([`Coupling`]): the swivel point's lateral velocity v_P, the yaw rate r, the steering
//! angle δ and an external torque T_s about the swivel axis. With all of them 0 the
//! equations are the gear's on an immovable ground, to the bit: the coupling terms are
//! compiled out of that case ([`gear_rates`]). The gear's translational mass is neglected: its lateral inertia belongs to
//! the airframe model.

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

/// `x + c` where `c` is often 0: then `x` itself, so that a −0 stays −0 (−0 + 0 is +0)
/// and a held input keeps its bits.
#[inline(always)]
pub fn plus<S: Scalar>(x: S, c: f64) -> S {
    if c == 0.0 {
        x
    } else {
        x + c
    }
}

/// An input's value at a reference time and its rate of change (0: held).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Ramp {
    pub value: f64,
    pub rate: f64,
}

impl Ramp {
    pub const fn held(value: f64) -> Self {
        Ramp { value, rate: 0.0 }
    }

    /// The value `dt` after the reference time.
    #[inline]
    pub fn after(&self, dt: f64) -> f64 {
        plus(self.value, self.rate * dt)
    }
}

/// How the airframe moves the gear's attachment, and the steering (MODEL.md, "The gear
/// on a moving airframe"), each ramped like the speed and load. All 0 by default.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Coupling {
    /// v_P: lateral velocity of the swivel point, airframe axes, positive toward the
    /// side a positive ψ turns the wheel's heading (m/s).
    pub lateral_velocity: Ramp,
    /// r: the airframe's yaw rate, positive in the sense of ψ (rad/s); its rate is ṙ.
    pub yaw_rate: Ramp,
    /// δ: steering angle commanded at the collar, relative to the airframe (rad); its
    /// rate is δ̇.
    pub steering_angle: Ramp,
    /// T_s: external torque on the gear about the swivel axis (N·m).
    pub steering_torque: Ramp,
}

/// Whether two input values are equal to within a few rounding units: an input ramped
/// by its derivative and then set to where the ramp had got to continues it.
fn within_rounding(a: f64, b: f64) -> bool {
    (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs())
}

/// How much ψ̇ jumps when the airframe's yaw rate or the steering angle jumps from `before`
/// to `after` at one instant (a master holds its inputs over a communication step and
/// gives no derivatives, so each new value is a jump). ψ is the gear's yaw relative to
/// the airframe, and a jump is an impulse in its yaw equation: integrated across it,
/// I_z (Δψ̇ + Δr) = c Δδ, so the wheel keeps its yaw rate over the ground but for what
/// the damper passes on. Without it a co-simulation would converge, as its step
/// shrinks, to a gear that never feels the airframe's yaw acceleration. Jumps within
/// rounding of the values (an input ramped by its derivative and then set to where the
/// ramp had got to) are none.
pub fn yaw_rate_jump(p: &Parameters, before: &Coupling, after: &Coupling) -> f64 {
    let jump = |a: Ramp, b: Ramp| {
        if within_rounding(a.value, b.value) {
            0.0
        } else {
            b.value - a.value
        }
    };
    let (r, delta) = (
        jump(before.yaw_rate, after.yaw_rate),
        jump(before.steering_angle, after.steering_angle),
    );
    if r == 0.0 && delta == 0.0 {
        0.0
    } else {
        delta * p.c / p.iz - r
    }
}

/// The coupling inputs' names as users see them (INTERFACE.md), in [`Coupling::ramps`]
/// order.
pub const COUPLING_NAMES: [&str; 4] = ["vLat", "yawRate", "steeringAngle", "steeringTorque"];

impl Coupling {
    /// The four ramps, in [`COUPLING_NAMES`] order.
    #[inline]
    pub fn ramps(&self) -> [Ramp; 4] {
        [
            self.lateral_velocity,
            self.yaw_rate,
            self.steering_angle,
            self.steering_torque,
        ]
    }

    /// The ramp of input `index` ([`COUPLING_NAMES`] order), to change it.
    pub fn ramp_mut(&mut self, index: usize) -> Option<&mut Ramp> {
        match index {
            0 => Some(&mut self.lateral_velocity),
            1 => Some(&mut self.yaw_rate),
            2 => Some(&mut self.steering_angle),
            3 => Some(&mut self.steering_torque),
            _ => None,
        }
    }

    /// Whether every input is held (no rate): then their values do not change.
    #[inline]
    pub fn is_held(&self) -> bool {
        self.ramps().iter().all(|r| r.rate == 0.0)
    }

    /// The motion `dt` after the reference time.
    pub fn motion_after(&self, dt: f64) -> Motion<f64> {
        Motion {
            lateral_velocity: self.lateral_velocity.after(dt),
            yaw_rate: self.yaw_rate.after(dt),
            yaw_acceleration: self.yaw_rate.rate,
            steering_angle: self.steering_angle.after(dt),
            steering_rate: self.steering_angle.rate,
            steering_torque: self.steering_torque.after(dt),
        }
    }

    /// ∫₀^dt (v_P − lever·r) dτ: how far an airframe point `lever` behind the swivel
    /// moves sideways over the ground in `dt` after the reference time (the ground under
    /// it moves across the airframe by minus that; exact: the inputs are linear in time).
    pub fn ground_drift_after(&self, lever: f64, dt: f64) -> f64 {
        let (velocity, acceleration) = self.ground_drift_rates(lever);
        (velocity + 0.5 * acceleration * dt) * dt
    }

    /// The rate of [`Coupling::ground_drift_after`] at the reference time and its
    /// (constant) rate of change: v_P − lever·r and v̇_P − lever·ṙ.
    pub fn ground_drift_rates(&self, lever: f64) -> (f64, f64) {
        let (v, r) = (self.lateral_velocity, self.yaw_rate);
        (v.value - lever * r.value, v.rate - lever * r.rate)
    }

    /// The same functions of time about a reference `dt` later.
    pub fn rebased(&self, dt: f64) -> Self {
        let move_by = |r: Ramp| Ramp {
            value: r.after(dt),
            rate: r.rate,
        };
        Coupling {
            lateral_velocity: move_by(self.lateral_velocity),
            yaw_rate: move_by(self.yaw_rate),
            steering_angle: move_by(self.steering_angle),
            steering_torque: move_by(self.steering_torque),
        }
    }
}

/// The coupling at one instant: the airframe's motion at the swivel point and the
/// steering, with the rates the equations need (ṙ, δ̇). Over the scalar, so that a
/// system that couples the gear to a modelled airframe carries their derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion<S> {
    /// v_P.
    pub lateral_velocity: S,
    /// r.
    pub yaw_rate: S,
    /// ṙ.
    pub yaw_acceleration: S,
    /// δ.
    pub steering_angle: S,
    /// δ̇.
    pub steering_rate: S,
    /// T_s.
    pub steering_torque: S,
}

impl Motion<f64> {
    /// The same values as numbers of scalar `S` (without derivatives).
    #[inline(always)]
    pub fn constant<S: Scalar>(&self) -> Motion<S> {
        Motion {
            lateral_velocity: S::constant(self.lateral_velocity),
            yaw_rate: S::constant(self.yaw_rate),
            yaw_acceleration: S::constant(self.yaw_acceleration),
            steering_angle: S::constant(self.steering_angle),
            steering_rate: S::constant(self.steering_rate),
            steering_torque: S::constant(self.steering_torque),
        }
    }

    /// Whether any value is not 0.
    pub fn any(&self) -> bool {
        [
            self.lateral_velocity,
            self.yaw_rate,
            self.yaw_acceleration,
            self.steering_angle,
            self.steering_rate,
            self.steering_torque,
        ]
        .iter()
        .any(|&v| v != 0.0)
    }
}

/// Forward speed and vertical load, each a value at `t_ref` and a rate of change:
/// held constant, or ramped as an FMU's input derivatives ask. Both are clipped at 0.
/// The coupling to the airframe is ramped about the same `t_ref` (not clipped).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    pub t_ref: f64,
    pub speed: f64,
    pub speed_rate: f64,
    pub load: f64,
    pub load_rate: f64,
    pub coupling: Coupling,
}

impl Inputs {
    pub fn constant(speed: f64, load: f64) -> Self {
        Inputs {
            t_ref: 0.0,
            speed,
            speed_rate: 0.0,
            load,
            load_rate: 0.0,
            coupling: Coupling::default(),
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
        let close = within_rounding;
        let ramps_close = self
            .coupling
            .ramps()
            .iter()
            .zip(other.coupling.ramps())
            .all(|(a, b)| close(a.value, b.value) && close(a.rate, b.rate));
        self.t_ref == other.t_ref
            && close(self.speed, other.speed)
            && close(self.speed_rate, other.speed_rate)
            && close(self.load, other.load)
            && close(self.load_rate, other.load_rate)
            && ramps_close
    }

    /// Re-expresses the ramps about a new reference time (same functions of time).
    pub fn rebased(&self, t: f64) -> Self {
        Inputs {
            t_ref: t,
            speed: self.speed_at(t),
            speed_rate: self.speed_rate,
            load: self.load_at(t),
            load_rate: self.load_rate,
            coupling: self.coupling.rebased(t - self.t_ref),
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

fn contact(x: &State, fz: f64, ground_drift: f64) -> ContactState {
    ContactState {
        psi: x[PSI],
        psi_dot: x[PSI_DOT],
        y1: x[Y1],
        s: x[DISTANCE],
        fz,
        ground_drift,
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
    /// Whether any coupling input of `motion` is not 0 (else the gear is on fixed
    /// ground).
    pub coupled: bool,
    /// The coupling inputs at this instant.
    pub motion: Motion<f64>,
    /// How far the ground under the front contact has moved across the airframe
    /// ([`ContactState::ground_drift`]); set by the simulation, which integrates it.
    pub ground_drift: f64,
}

impl Drive {
    pub fn at(p: &Parameters, inputs: &Inputs, t: f64) -> Self {
        let steady = Drive::steady(p, inputs.speed_at(t), inputs.load_at(t));
        steady.coupled(&inputs.coupling, t - inputs.t_ref)
    }

    /// [`Drive::at`] when the inputs couple the gear to a moving airframe, else the steady
    /// drive: on fixed ground the coupling terms are all 0 and the two are the same.
    #[inline(always)]
    pub fn of(p: &Parameters, inputs: &Inputs, t: f64, coupled: bool) -> Self {
        match coupled {
            true => Drive::at(p, inputs, t),
            false => Drive::steady(p, inputs.speed_at(t), inputs.load_at(t)),
        }
    }

    /// Speed and load held at the given values, the airframe at rest.
    pub fn steady(p: &Parameters, speed: f64, load: f64) -> Self {
        Drive {
            speed,
            load,
            damping_coefficient: p.tyre_damping_coefficient(speed, load),
            speed_over_sigma: speed / p.sigma,
            inverse_inertia: 1.0 / p.iz,
            coupled: false,
            motion: Motion::default(),
            ground_drift: 0.0,
        }
    }

    /// This drive with the coupling inputs `dt` after their reference time.
    pub fn coupled(mut self, c: &Coupling, dt: f64) -> Self {
        self.motion = c.motion_after(dt);
        self.coupled = self.motion.any();
        self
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
    match drive.coupled {
        true => evaluate_as::<true>(p, tyre, regime, drive, x),
        false => evaluate_as::<false>(p, tyre, regime, drive, x),
    }
}

/// [`evaluate_driven`] for a drive known to be coupled or not (`COUPLED`; a drive on
/// fixed ground may be evaluated as coupled, with the same result up to the sign of
/// zeros).
#[inline(always)]
pub fn evaluate_as<const COUPLED: bool>(
    p: &Parameters,
    tyre: &dyn TyreModel,
    regime: Regime,
    drive: &Drive,
    x: &State,
) -> Snapshot {
    let loads = tyre.loads(p, &contact(x, drive.load, drive.ground_drift), regime);
    let swivel_moment = loads.swivel_moment(p.e);
    let gear = [x[PSI], x[PSI_DOT], x[Y1]];
    let (rates, damping_moment) =
        rates::<f64, COUPLED>(p, drive, &drive.motion, &gear, swivel_moment);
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
    // On fixed ground the coupling terms are not computed at all, and the result is the
    // uncoupled equations' to the bit.
    let motion = drive.motion.constant::<S>();
    match drive.coupled {
        true => rates::<S, true>(p, drive, &motion, x, swivel_moment),
        false => rates::<S, false>(p, drive, &motion, x, swivel_moment),
    }
}

/// [`gear_rates`] with the coupling terms compiled in (`COUPLED`) or out: the
/// integrator picks one for a whole step, so that its inner loop has no branch on it.
#[inline(always)]
pub fn rates<S: Scalar, const COUPLED: bool>(
    p: &Parameters,
    drive: &Drive,
    motion: &Motion<S>,
    x: &[S; GEAR_STATES],
    swivel_moment: S,
) -> ([S; GEAR_STATES], S) {
    let plus = |x: S, c: S| if COUPLED { x + c } else { x };
    let minus = |x: S, c: S| if COUPLED { x - c } else { x };
    let (psi, psi_dot, y1) = (x[PSI], x[PSI_DOT], x[Y1]);
    // The wheel's yaw rate over the ground, and the structure's twist and its rate.
    let wheel_yaw_rate = plus(psi_dot, motion.yaw_rate);
    let (twist, twist_rate) = (
        minus(psi, motion.steering_angle),
        minus(psi_dot, motion.steering_rate),
    );
    let damping_moment = tyre_damping(drive, wheel_yaw_rate);
    // The tyre's moment is the last to be ready: added last.
    let moments = (damping_moment - p.stiffness(twist) - twist_rate * p.c) + swivel_moment;
    let psi_ddot = minus(
        plus(moments, motion.steering_torque) * drive.inverse_inertia,
        motion.yaw_acceleration,
    );
    let y_dot = minus(psi * drive.speed, motion.lateral_velocity) + wheel_yaw_rate * (p.e - p.a)
        - y1 * drive.speed_over_sigma;
    ([psi_dot, psi_ddot, y_dot], damping_moment)
}

/// M_d for the wheel's yaw rate over the ground.
#[inline(always)]
fn tyre_damping<S: Scalar>(drive: &Drive, wheel_yaw_rate: S) -> S {
    wheel_yaw_rate * -drive.damping_coefficient
}

/// The tyre's loads, M_s and M_d at a state: what the outputs need of the equations,
/// without the rates.
pub fn loads_at(
    p: &Parameters,
    tyre: &dyn TyreModel,
    regime: Regime,
    drive: &Drive,
    x: &State,
) -> (TyreLoads, f64, f64) {
    let loads = tyre.loads(p, &contact(x, drive.load, drive.ground_drift), regime);
    let wheel_yaw_rate = match drive.coupled {
        true => x[PSI_DOT] + drive.motion.yaw_rate,
        false => x[PSI_DOT],
    };
    (
        loads,
        loads.swivel_moment(p.e),
        tyre_damping(drive, wheel_yaw_rate),
    )
}

/// The yaw moment the gear passes to the airframe about the swivel axis,
/// c (ψ̇ − δ̇) + k(ψ − δ) − T_s: the structure's twist and the steering torque's reaction.
/// With the tyre unloaded it is −I_z (ψ̈ + ṙ), so that a rigid airframe driven by it
/// keeps the total yaw momentum.
/// At a gear state (ψ, ψ̇) and coupling `motion`, over the scalar.
#[inline]
pub fn airframe_moment_of<S: Scalar>(p: &Parameters, motion: &Motion<S>, psi: S, psi_dot: S) -> S {
    (psi_dot - motion.steering_rate) * p.c + p.stiffness(psi - motion.steering_angle)
        - motion.steering_torque
}

/// The regime of the tyre's load laws at a state.
pub fn regime_at(
    p: &Parameters,
    tyre: &dyn TyreModel,
    inputs: &Inputs,
    t: f64,
    x: &State,
) -> Regime {
    tyre.regime_of(p, &contact(x, inputs.load_at(t), 0.0))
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
    tyre.switching(p, &contact(x, inputs.load_at(t), 0.0), index)
}

/// The tyre's contact state at (t, x) with the ground drifted by `ground_drift` under
/// the front contact ([`ContactState::ground_drift`]): used to reset its memory.
pub fn contact_at(inputs: &Inputs, t: f64, x: &State, ground_drift: f64) -> ContactState {
    contact(x, inputs.load_at(t), ground_drift)
}

//! Tyre–ground contact models behind one interface.
//!
//! A tyre model turns the gear state into a side force F_y and an aligning moment M_z.
//! The structure and the stretched-string equation are shared ([`crate::model`]); what
//! differs between tyre models is here. Adding a model is one new file implementing
//! [`TyreModel`] plus one row in [`TYRE_MODELS`]; the `tyreModel` parameter, the command
//! line's `--tyre`, the FMU's documentation and the analysis read the registry.

mod magic_formula;
mod registry;
mod somieski;
mod von_schlippe;

pub use magic_formula::MagicFormula;
pub use registry::{Capabilities, LoadDependence, Memory, TyreEntry, TyreKind, TYRE_MODEL_COUNT};
pub use somieski::Somieski;
pub use von_schlippe::{DelayHistory, VonSchlippe};

use crate::codec::{DecodeError, Reader, Writer};
use crate::integrator::{DenseCoefficients, DenseOutput};
use crate::params::Parameters;
use crate::scalar::{Dual64, HyperHyperDual64, Scalar};
use std::fmt;

/// Which branch of each piecewise load law is in force: bit i is set when switching
/// function i is positive. Held fixed over an integration step so that no step
/// straddles a kink of the loads.
pub type Regime = u32;

/// The instantaneous quantities a tyre model may read.
#[derive(Debug, Clone, Copy)]
pub struct ContactState {
    pub psi: f64,
    pub psi_dot: f64,
    /// Front-contact lateral deflection y₁.
    pub y1: f64,
    /// Travelled distance s = ∫V dt.
    pub s: f64,
    pub fz: f64,
    /// How far the airframe point at the front contact has moved sideways over the
    /// ground since the start, D = ∫ (v_P − (e − a) r) dt (0 on fixed ground): a tyre
    /// with a memory of its trace keeps the trace on the ground, so what it laid has
    /// moved by −D (since it was laid) in the gear frame. Read by a memory's loads and
    /// records only (the switching functions see 0).
    pub ground_drift: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TyreLoads<S = f64> {
    pub fy: S,
    pub mz: S,
}

impl<S: Scalar> TyreLoads<S> {
    /// The tyre moment about the swivel axis, M_s = M_z − e·F_y.
    #[inline]
    pub fn swivel_moment(&self, caster: f64) -> S {
        self.mz - self.fy * caster
    }
}

/// What a load law reads, in any scalar: the present state and, for a tyre with a
/// memory, its front contact position [`TyreModel::front_dual`] a travelled
/// distance [`TyreModel::delay_distance`] ago.
#[derive(Debug, Clone, Copy)]
pub struct LawInputs<S> {
    pub psi: S,
    pub psi_dot: S,
    pub y1: S,
    pub fz: S,
    pub delayed_front: S,
}

impl LawInputs<f64> {
    /// A contact state's inputs, with the delayed front position looked up elsewhere.
    #[inline(always)]
    pub fn of(x: &ContactState, delayed_front: f64) -> Self {
        LawInputs {
            psi: x.psi,
            psi_dot: x.psi_dot,
            y1: x.y1,
            fz: x.fz,
            delayed_front,
        }
    }
}

/// The trait's entries for each [`Scalar`] of a tyre whose load law is written once,
/// as `fn law<S: Scalar>(&self, &Parameters, &LawInputs<S>, Regime) -> TyreLoads<S>`,
/// and (for a tyre with memory) `fn front<S: Scalar>(&self, &Parameters, S, S) -> S`
/// giving Y₁ from ψ and y₁. Used inside `impl TyreModel for …`.
#[macro_export]
macro_rules! tyre_law_entries {
    () => {
        fn law_dual(
            &self,
            p: &$crate::params::Parameters,
            x: &$crate::tyre::LawInputs<$crate::scalar::Dual64>,
            regime: $crate::tyre::Regime,
        ) -> $crate::tyre::TyreLoads<$crate::scalar::Dual64> {
            self.law(p, x, regime)
        }
        fn law_hyper(
            &self,
            p: &$crate::params::Parameters,
            x: &$crate::tyre::LawInputs<$crate::scalar::HyperHyperDual64>,
            regime: $crate::tyre::Regime,
        ) -> $crate::tyre::TyreLoads<$crate::scalar::HyperHyperDual64> {
            self.law(p, x, regime)
        }
    };
    (with memory) => {
        $crate::tyre_law_entries!();
        fn front_dual(
            &self,
            p: &$crate::params::Parameters,
            psi: $crate::scalar::Dual64,
            y1: $crate::scalar::Dual64,
        ) -> $crate::scalar::Dual64 {
            self.front(p, psi, y1)
        }
        fn front_hyper(
            &self,
            p: &$crate::params::Parameters,
            psi: $crate::scalar::HyperHyperDual64,
            y1: $crate::scalar::HyperHyperDual64,
        ) -> $crate::scalar::HyperHyperDual64 {
            self.front(p, psi, y1)
        }
    };
}

/// A [`Scalar`] a tyre's load law can be evaluated in: dispatches to the trait entry
/// of that scalar, so that code generic over the scalar reaches a `dyn TyreModel`.
pub trait LawScalar: Scalar {
    fn law(
        tyre: &dyn TyreModel,
        p: &Parameters,
        x: &LawInputs<Self>,
        regime: Regime,
    ) -> TyreLoads<Self>;
    fn front(tyre: &dyn TyreModel, p: &Parameters, psi: Self, y1: Self) -> Self;
}

// Each dual type reaches the trait entries of its own name.
macro_rules! law_scalar {
    ($scalar:ty, $law:ident, $front:ident) => {
        impl LawScalar for $scalar {
            fn law(
                tyre: &dyn TyreModel,
                p: &Parameters,
                x: &LawInputs<Self>,
                regime: Regime,
            ) -> TyreLoads<Self> {
                tyre.$law(p, x, regime)
            }
            fn front(tyre: &dyn TyreModel, p: &Parameters, psi: Self, y1: Self) -> Self {
                tyre.$front(p, psi, y1)
            }
        }
    };
}

law_scalar!(Dual64, law_dual, front_dual);
law_scalar!(HyperHyperDual64, law_hyper, front_hyper);

/// Plain numbers through the dual law's values: a system integrated from the analysis's
/// equations (the gear on an aircraft, as one system) evaluates the same law the
/// analysis differentiates.
impl LawScalar for f64 {
    fn law(tyre: &dyn TyreModel, p: &Parameters, x: &LawInputs<f64>, regime: Regime) -> TyreLoads {
        let c = Dual64::constant;
        let dual = LawInputs {
            psi: c(x.psi),
            psi_dot: c(x.psi_dot),
            y1: c(x.y1),
            fz: c(x.fz),
            delayed_front: c(x.delayed_front),
        };
        let loads = tyre.law_dual(p, &dual, regime);
        TyreLoads {
            fy: loads.fy.re(),
            mz: loads.mz.re(),
        }
    }
    fn front(tyre: &dyn TyreModel, p: &Parameters, psi: f64, y1: f64) -> f64 {
        tyre.front_dual(p, Dual64::constant(psi), Dual64::constant(y1))
            .re()
    }
}

/// The tyre's loads over the scalar at the gear state `x` = (ψ, ψ̇, y₁, …) under the
/// load `fz`, with the front contact's position one delay ago `delayed_front` (0 for a
/// memoryless tyre): the law's branch from the values, its derivatives from the scalar.
/// What the analysis of any system with this tyre evaluates.
pub fn loads_over<S: LawScalar>(
    tyre: &dyn TyreModel,
    p: &Parameters,
    x: &[S],
    fz: f64,
    delayed_front: S,
) -> TyreLoads<S> {
    let (psi, psi_dot, y1) = (x[0], x[1], x[2]);
    let contact = ContactState {
        psi: psi.re(),
        psi_dot: psi_dot.re(),
        y1: y1.re(),
        s: 0.0,
        fz,
        ground_drift: 0.0,
    };
    let inputs = LawInputs {
        psi,
        psi_dot,
        y1,
        fz: S::constant(fz),
        delayed_front,
    };
    S::law(tyre, p, &inputs, tyre.regime_of(p, &contact))
}

/// The interface every tyre model implements.
pub trait TyreModel: Send + Sync + fmt::Debug {
    fn kind(&self) -> TyreKind;

    /// Works out whatever the model keeps derived from the parameters; called when they
    /// are set or changed, before the next [`TyreModel::loads`].
    fn configure(&mut self, _p: &Parameters) {}

    /// Side force and aligning moment with the load-law branches held at `regime`.
    fn loads(&self, p: &Parameters, x: &ContactState, regime: Regime) -> TyreLoads;

    /// How many switching functions mark kinks in the load laws.
    fn switching_count(&self) -> usize {
        0
    }

    /// Switching function `index`; its sign change is a kink of the loads.
    fn switching(&self, _p: &Parameters, _x: &ContactState, _index: usize) -> f64 {
        0.0
    }

    /// False when no switching function can change sign while y₁ stays within
    /// [y1_low, y1_high]: lets the integrator skip searching a step for kinks.
    fn may_switch_within(&self, _p: &Parameters, _y1_low: f64, _y1_high: f64) -> bool {
        self.switching_count() > 0
    }

    /// The regime a state lies in: bit i set where switching function i is positive.
    fn regime_of(&self, p: &Parameters, x: &ContactState) -> Regime {
        let mut r = 0;
        for i in 0..self.switching_count() {
            if self.switching(p, x, i) > 0.0 {
                r |= 1 << i;
            }
        }
        r
    }

    /// Restarts the model's memory for a simulation starting at state `x`.
    fn reset(&mut self, _p: &Parameters, _x: &ContactState) {}

    /// Whether the model keeps the accepted steps' dense outputs (a memory of the past):
    /// the integrator computes a dense output for every step only when it does.
    fn records_steps(&self) -> bool {
        false
    }

    /// Records an accepted step (its dense output) in the model's memory, with the
    /// ground drift ([`ContactState::ground_drift`]) over the step in the same dense
    /// form, `None` when it is 0 throughout.
    fn accept_step(
        &mut self,
        _p: &Parameters,
        _step: &DenseOutput,
        _ground_drift: Option<&DenseCoefficients>,
    ) {
    }

    /// Longest step the model's memory can serve when the speed stays below `v_max`.
    fn max_step(&self, _p: &Parameters, _v_max: f64) -> f64 {
        f64::INFINITY
    }

    /// The next travelled distance after `s` at which the solution is known to have a
    /// derivative jump; a step should end exactly there.
    fn next_breakpoint(&self, _s: f64) -> Option<f64> {
        None
    }

    /// The inputs jumped at distance `s`: the jump will propagate through the memory.
    fn note_discontinuity(&mut self, _p: &Parameters, _s: f64) {}

    /// Number of samples held in memory (bounded for any input history).
    fn memory_len(&self) -> usize {
        0
    }

    /// The load law in dual numbers (see [`tyre_law_entries`]): the analysis's exact
    /// derivatives of the same law [`TyreModel::loads`] evaluates.
    fn law_dual(&self, p: &Parameters, x: &LawInputs<Dual64>, regime: Regime) -> TyreLoads<Dual64>;
    fn law_hyper(
        &self,
        p: &Parameters,
        x: &LawInputs<HyperHyperDual64>,
        regime: Regime,
    ) -> TyreLoads<HyperHyperDual64>;

    /// The travelled distance over which the front contact position is remembered
    /// (None for a tyre without memory).
    fn delay_distance(&self, _p: &Parameters) -> Option<f64> {
        None
    }

    /// The front contact position Y₁ the memory records, from ψ and y₁.
    fn front_dual(&self, _p: &Parameters, _psi: Dual64, _y1: Dual64) -> Dual64 {
        Dual64::constant(0.0)
    }
    fn front_hyper(
        &self,
        _p: &Parameters,
        _psi: HyperHyperDual64,
        _y1: HyperHyperDual64,
    ) -> HyperHyperDual64 {
        HyperHyperDual64::constant(0.0)
    }

    fn write_memory(&self, _w: &mut Writer) {}
    fn read_memory(&mut self, _r: &mut Reader) -> Result<(), DecodeError> {
        Ok(())
    }

    fn clone_box(&self) -> Box<dyn TyreModel>;
}

impl Clone for Box<dyn TyreModel> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// The tyre registry: one row per model, in `tyreModel` code order.
pub static TYRE_MODELS: [TyreEntry; 3] = [
    TyreEntry {
        code: 1,
        cli_name: "somieski",
        aliases: &[],
        display_name: "Somieski",
        summary: "nonlinear",
        description: "saturating side force and half-sine aligning moment of the relaxed slip angle; no memory",
        equations: "F_y = cFalpha Fz alpha for |alpha| ≤ alphaF, else cFalpha Fz sign(alpha) alphaF; \
                    M_z = cMalpha Fz (alphaM/π) sin(π alpha/alphaM) for |alpha| ≤ alphaM, else 0.",
        capabilities: Capabilities {
            memory: Memory::None,
            loads_depend_on: LoadDependence::FrontDeflectionOnly,
            linear_loads: false,
        },
        side_force_parameters: &["cFalpha", "alphaF"],
        aligning_moment_parameters: &["cMalpha", "alphaM"],
        construct: |p| Box::new(Somieski::new(p)),
    },
    TyreEntry {
        code: 2,
        cli_name: "von-schlippe",
        aliases: &["vonschlippe", "von_schlippe"],
        display_name: "von Schlippe",
        summary: "stretched string with delay",
        description: "linear stretched string whose rear contact point follows the front one 2a of travel later",
        equations: "F_y = cvs (a + sigma)(y1 + y2), M_z = cvs (a²/3 + sigma(a + sigma))(y1 - y2), \
                    where the rear contact point follows the front one with a delay of 2a of rolled distance \
                    (not time), so the model stays defined when V varies or reaches 0. vonSchlippeKinematics = 1 \
                    uses the contact-point signs as published, 2 the kinematically consistent ones (points behind \
                    the swivel move as −dψ). On a moving airframe the trace stays on the ground: it drifts \
                    across the gear frame by the integral of vLat − (e − a) yawRate.",
        capabilities: Capabilities {
            memory: Memory::TransportDelay,
            loads_depend_on: LoadDependence::General,
            linear_loads: true,
        },
        side_force_parameters: &["vonSchlippeKinematics", "cvs"],
        aligning_moment_parameters: &["vonSchlippeKinematics", "cvs"],
        construct: |p| Box::new(VonSchlippe::new(p)),
    },
    TyreEntry {
        code: 3,
        cli_name: "magic-formula",
        aliases: &["pacejka", "magic_formula"],
        display_name: "Magic Formula",
        summary: "Pacejka, smooth",
        description: "Pacejka's Magic Formula side force and aligning moment of the relaxed slip angle, with Somieski's slopes and peaks; no memory",
        equations: "F_y = Fz cFalpha alphaF sin(C_y atan(B_y alpha - E_y (B_y alpha - atan(B_y alpha)))), \
                    B_y = 1/(C_y alphaF); M_z = Fz cMalpha (alphaM/π) sin(C_z atan(B_z alpha - E_z (B_z alpha - \
                    atan(B_z alpha)))), B_z = π/(C_z alphaM) (Pacejka, Tyre and Vehicle Dynamics, eq. 4.49): \
                    the slopes at alpha = 0 and the peaks are Somieski's, the shape at large slip is the formula's; \
                    C_y, E_y, C_z, E_z are mfCy, mfEy, mfCz, mfEz.",
        capabilities: Capabilities {
            memory: Memory::None,
            loads_depend_on: LoadDependence::FrontDeflectionOnly,
            linear_loads: false,
        },
        side_force_parameters: &["cFalpha", "alphaF", "mfCy", "mfEy"],
        aligning_moment_parameters: &["cMalpha", "alphaM", "mfCz", "mfEz"],
        construct: |p| Box::new(MagicFormula::new(p)),
    },
];

/// The tyre model selected by the parameters.
pub fn new_tyre(p: &Parameters) -> Box<dyn TyreModel> {
    p.tyre.construct(p)
}

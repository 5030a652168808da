//! A running simulation of the gear: state, inputs, adaptive integration and the tyre's
//! memory, advanced to any time the caller asks for.
//!
//! Steps are adaptive (Dormand–Prince 8(5,3) by default, or 5(4); error per step below
//! the tolerance) and are cut so that each one
//! - ends exactly on the requested time (a communication point),
//! - never reads the von Schlippe memory ahead of what is stored (h·V ≤ 2a),
//! - ends exactly on the distances where the delayed solution has kinks,
//! - ends exactly on a kink of the Somieski load laws (located on the dense output),
//!   with the branch of the law held fixed during the step, so the order is kept.

use crate::codec::{DecodeError, Reader, Writer};
use crate::integrator::{
    self, dense_bounds, DenseCoefficients, DenseOutput, Method, State, StepResult, DENSE_TERMS, N,
};
/// Runs `$body` with `$f` the simulation's right-hand side, monomorphised for the
/// coupled or the uncoupled equations: the choice is made once per call, not per
/// evaluation.
macro_rules! with_rhs {
    ($sim:expr, |$f:ident| $body:expr) => {
        if $sim.coupled() {
            let $f = &mut $sim.rhs::<true>();
            $body
        } else {
            let $f = &mut $sim.rhs::<false>();
            $body
        }
    };
}

use crate::model::{
    self, plus, Coupling, Inputs, Ramp, Snapshot, COUPLING_NAMES, DISTANCE, PSI, PSI_DOT, Y1,
};
use crate::params::{Parameters, TyreKind, PARAMETERS};
use crate::tyre::{new_tyre, Regime, TyreModel};
use std::fmt;

/// Typical relative magnitudes of ψ, ψ̇ and y₁ in an oscillation: each component's
/// allowed error is tolerance × scale × (the state's size in these units).
const ERROR_SCALE: [f64; 3] = [1e-3, 3e-1, 3e-4];
/// The smallest state size the error is measured against, in ERROR_SCALE units: far
/// below any disturbance that matters, and large enough that the weights, squared, stay
/// finite for any error a step that is not grossly wrong can have.
const SMALLEST_MAGNITUDE: f64 = 1e-150;
const INVERSE_ERROR_SCALE: [f64; 3] = [
    1.0 / ERROR_SCALE[0],
    1.0 / ERROR_SCALE[1],
    1.0 / ERROR_SCALE[2],
];
const INITIAL_STEP: f64 = 1e-4;
const MAX_STEP: f64 = 0.05;
const MAX_ATTEMPTS_PER_ADVANCE: u64 = 50_000_000;
/// Samples of the dense output searched for a sign change of a switching function.
const SWITCH_SAMPLES: usize = 4;

/// Whether the inputs couple the gear to a moving airframe at some instant of their
/// ramps (else the equations are evaluated without the coupling terms).
fn couples(inputs: &Inputs) -> bool {
    inputs
        .coupling
        .ramps()
        .iter()
        .any(|r| r.value != 0.0 || r.rate != 0.0)
}

/// The ground's drift under the front contact at `t`
/// ([`crate::tyre::ContactState::ground_drift`]) from its value `at_ref` at the inputs'
/// reference time: constant while the airframe is still.
#[inline(always)]
fn ground_drift(p: &Parameters, inputs: &Inputs, coupled: bool, at_ref: f64, t: f64) -> f64 {
    if coupled {
        let lever = p.e - p.a;
        plus(
            at_ref,
            inputs.coupling.ground_drift_after(lever, t - inputs.t_ref),
        )
    } else {
        at_ref
    }
}

/// Counters for benchmarks and diagnostics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    pub rhs_evaluations: u64,
    pub accepted_steps: u64,
    pub rejected_steps: u64,
    pub kinks_located: u64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum StepFailure {
    /// The step size fell below what floating point can resolve.
    StepTooSmall {
        t: f64,
        h: f64,
    },
    /// The state stopped being finite.
    NonFinite {
        t: f64,
    },
    TooManySteps {
        t: f64,
    },
    /// The caller's work budget ([`Simulation::advance_to_within`]) ran out before
    /// `t_end`: `evaluations` right-hand-side evaluations had been used, at least the
    /// `budget`, and the simulation stopped at the last accepted step, `t`.
    EvaluationBudget {
        t: f64,
        t_end: f64,
        evaluations: u64,
        budget: u64,
    },
    /// The requested time lies before the current one.
    BackwardsInTime {
        t: f64,
        requested: f64,
    },
}

impl fmt::Display for StepFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepFailure::StepTooSmall { t, h } => {
                write!(f, "integration step fell to {h:e} s at t = {t} s")
            }
            StepFailure::NonFinite { t } => write!(f, "state became non-finite at t = {t} s"),
            StepFailure::TooManySteps { t } => {
                write!(f, "too many integration steps at t = {t} s")
            }
            StepFailure::EvaluationBudget {
                t,
                t_end,
                evaluations,
                budget,
            } => write!(
                f,
                "integration needed more than {budget} right-hand-side evaluations \
                 ({evaluations} used) and stopped at t = {t} s, short of {t_end} s \
                 (stiff dynamics or extreme parameters?)"
            ),
            StepFailure::BackwardsInTime { t, requested } => {
                write!(
                    f,
                    "cannot integrate backwards from t = {t} s to {requested} s"
                )
            }
        }
    }
}

impl std::error::Error for StepFailure {}

pub use crate::outputs::Outputs;

/// How steps are chosen. The defaults are what users get; the alternatives exist to
/// measure the integrator (convergence order by step halving, the effect of kinks).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Take steps of exactly this size (still cut at targets, kinks and breakpoints)
    /// instead of controlling the error.
    pub fixed_step: Option<f64>,
    /// Locate the kinks of the load laws and hold the branch over each step.
    pub locate_kinks: bool,
    /// End steps on the distances where the delayed solution has kinks.
    pub step_on_breakpoints: bool,
    /// The Runge–Kutta pair.
    pub method: Method,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            fixed_step: None,
            locate_kinks: true,
            step_on_breakpoints: true,
            method: Method::default(),
        }
    }
}

/// What one call of [`Simulation::advance_to_within`] carries from step to step.
#[derive(Default)]
struct Advance {
    t_end: f64,
    evaluations_at_start: u64,
    records_steps: bool,
    attempts: u64,
    /// A step length imposed on the next attempt (to end on a located kink).
    forced: Option<f64>,
    /// The kink that attempt lands on, whose branch changes when it is accepted.
    landing_on_kink: Option<usize>,
    /// Branch changes in a row without a step (a state on a kink).
    stalled_switches: u32,
    /// The last step ended on a kink (a switch there is not a new one).
    starts_on_kink: bool,
}

/// A step to attempt.
struct StepChoice {
    h: f64,
    /// Shorter than this, a step would not move the time.
    h_min: f64,
    /// It ends exactly on the advance's end.
    lands_on_end: bool,
    /// It is shorter than the controller asked for (the controller's proposal then
    /// only grows the next step).
    clipped: bool,
}

/// What the kink search made of an accurate step.
enum KinkLanding {
    /// A kink was landed on, or the step is to be redone onto one: nothing to accept.
    Handled,
    /// Accept the step; change to the other branch of `flip` at its end.
    Accept { flip: Option<usize> },
}

#[derive(Debug, Clone)]
pub struct Simulation {
    params: Parameters,
    tyre: Box<dyn TyreModel>,
    t: f64,
    x: State,
    regime: Regime,
    inputs: Inputs,
    /// Whether `inputs` couple the gear to a moving airframe ([`couples`]), kept with
    /// them: every step asks.
    coupled: bool,
    /// The ground's drift under the front contact at `inputs.t_ref`
    /// ([`crate::tyre::ContactState::ground_drift`]): the inputs' integral, kept here
    /// because no importer sets it.
    ground_drift_ref: f64,
    h_next: f64,
    /// f(t, x) when still valid (first-same-as-last reuse).
    k1: Option<State>,
    stats: Stats,
    options: SolverOptions,
}

impl Simulation {
    /// A simulation at t = t0 from the parameters' initial state, with the tyre's memory
    /// laid as a straight trace.
    pub fn new(
        params: Parameters,
        inputs: Inputs,
        t0: f64,
    ) -> Result<Self, crate::params::ParamError> {
        let tyre = new_tyre(&params);
        Self::with_tyre(params, tyre, inputs, t0)
    }

    /// As [`Simulation::new`] with a tyre model given (a configured one) instead of the one
    /// the parameters select.
    pub(crate) fn with_tyre(
        params: Parameters,
        tyre: Box<dyn TyreModel>,
        inputs: Inputs,
        t0: f64,
    ) -> Result<Self, crate::params::ParamError> {
        params.validate()?;
        let x = [params.psi0, params.psi_dot0, params.y0, 0.0];
        let mut sim = Simulation {
            tyre,
            t: t0,
            x,
            regime: 0,
            inputs: inputs.rebased(t0),
            coupled: couples(&inputs),
            ground_drift_ref: 0.0,
            h_next: INITIAL_STEP,
            k1: None,
            stats: Stats::default(),
            options: SolverOptions::default(),
            params,
        };
        sim.restart_memory();
        Ok(sim)
    }

    fn restart_memory(&mut self) {
        let c = model::contact_at(&self.inputs, self.t, &self.x, self.ground_drift_at(self.t));
        self.tyre.reset(&self.params, &c);
        self.regime = self.regime_here();
        self.k1 = None;
    }

    /// The ground's drift under the front contact at time `t` (in the inputs' span).
    #[inline]
    fn ground_drift_at(&self, t: f64) -> f64 {
        ground_drift(
            &self.params,
            &self.inputs,
            self.coupled,
            self.ground_drift_ref,
            t,
        )
    }

    /// The inputs' factors of the equations at `t`, the ground's drift included.
    #[inline]
    fn drive_at(&self, t: f64) -> model::Drive {
        let mut drive = model::Drive::of(&self.params, &self.inputs, t, self.coupled);
        drive.ground_drift = self.ground_drift_at(t);
        drive
    }

    /// The load-law branch the current state lies on.
    fn regime_here(&self) -> Regime {
        model::regime_at(
            &self.params,
            self.tyre.as_ref(),
            &self.inputs,
            self.t,
            &self.x,
        )
    }

    pub fn time(&self) -> f64 {
        self.t
    }
    pub fn state(&self) -> State {
        self.x
    }
    pub fn params(&self) -> &Parameters {
        &self.params
    }
    pub fn inputs(&self) -> Inputs {
        self.inputs
    }
    pub fn set_solver_options(&mut self, options: SolverOptions) {
        self.options = options;
        self.regime = self.regime_here();
        self.k1 = None;
    }

    pub fn solver_options(&self) -> SolverOptions {
        self.options
    }

    pub fn stats(&self) -> Stats {
        self.stats
    }
    pub fn tyre_kind(&self) -> TyreKind {
        self.tyre.kind()
    }
    /// Samples held by the tyre's memory (bounded).
    pub fn memory_len(&self) -> usize {
        self.tyre.memory_len()
    }

    /// Changes parameters between steps. Structure-fixing parameters (tyre model, a, σ,
    /// initial state) are refused: they are fixed once a simulation exists.
    pub fn set_params(&mut self, params: Parameters) -> Result<(), crate::params::ParamError> {
        params.validate()?;
        for spec in PARAMETERS {
            if spec.tunability == crate::params::Tunability::Fixed
                && (spec.get)(&params).to_bits() != (spec.get)(&self.params).to_bits()
            {
                return Err(crate::params::ParamError::Inconsistent(format!(
                    "parameter '{}' is fixed once the simulation has started",
                    spec.name
                )));
            }
        }
        if params != self.params {
            // The drift so far was made with the old caster: carry it to now, and go on
            // from here with the new one.
            if self.coupled && params.e != self.params.e {
                self.ground_drift_ref = self.ground_drift_at(self.t);
                self.inputs = self.inputs.rebased(self.t);
            }
            self.params = params;
            self.tyre.configure(&self.params);
            self.k1 = None;
            let s = self.x[DISTANCE];
            self.tyre.note_discontinuity(&self.params, s);
            // The switching thresholds (Somieski alphaF, alphaM) may have moved past the
            // state: the branch must follow, or the loads use the wrong law (NaN for a
            // tiny alphaM) until, or even beyond, the next step.
            self.regime = self.regime_here();
        }
        Ok(())
    }

    /// Replaces the initial state (before any step), resetting the tyre's memory.
    pub fn reinitialise(&mut self, params: Parameters) -> Result<(), crate::params::ParamError> {
        let t0 = self.t;
        *self = Simulation::new(params, self.inputs, t0)?;
        Ok(())
    }

    /// Sets speed and load, and their rates of change, from the current time on. A jump
    /// in value or rate is remembered by the tyre memory as a kink of the solution.
    ///
    /// A change within rounding of the inputs' own continuation is no jump: an importer
    /// that evaluates a ramp V(tₙ) itself gets a value one rounding unit away from the
    /// one this simulation advanced to at about one point in ten, and treating that as
    /// a jump laid new delay breakpoints each time, whose short steps cost work and,
    /// merged in the memory, accuracy. The importer's value is taken all the same.
    pub fn set_inputs(&mut self, speed: f64, speed_rate: f64, load: f64, load_rate: f64) {
        let coupling = self.inputs.coupling.rebased(self.t - self.inputs.t_ref);
        self.set_all_inputs(Inputs {
            t_ref: self.t,
            speed,
            speed_rate,
            load,
            load_rate,
            coupling,
        });
    }

    /// Sets the coupling to the airframe from the current time on (values now, and
    /// rates), as [`Simulation::set_inputs`] sets speed and load.
    pub fn set_coupling(&mut self, coupling: Coupling) {
        let mut new = self.inputs.rebased(self.t);
        new.coupling = coupling;
        self.set_all_inputs(new);
    }

    /// Sets every input from the current time on (`new` is referred to it first).
    pub fn set_all_inputs(&mut self, new: Inputs) {
        let new = if new.t_ref == self.t {
            new
        } else {
            new.rebased(self.t)
        };
        let continued = self.inputs.rebased(self.t);
        if !new.continues(&continued) {
            self.k1 = None;
            let s = self.x[DISTANCE];
            self.tyre.note_discontinuity(&self.params, s);
            let jump = model::yaw_rate_jump(&self.params, &continued.coupling, &new.coupling);
            if jump != 0.0 {
                self.x[PSI_DOT] += jump;
            }
        }
        self.ground_drift_ref = self.ground_drift_at(self.t);
        self.coupled = couples(&new);
        self.inputs = new;
    }

    /// Everything at the current instant.
    pub fn snapshot(&self) -> Snapshot {
        model::evaluate_driven(
            &self.params,
            self.tyre.as_ref(),
            self.regime,
            &self.drive_at(self.t),
            &self.x,
        )
    }

    pub fn outputs(&self) -> Outputs {
        self.outputs_at(self.t, &self.x)
    }

    fn outputs_at(&self, t: f64, x: &State) -> Outputs {
        let p = &self.params;
        let drive = self.drive_at(t);
        let (loads, swivel_moment, damping_moment) =
            model::loads_at(p, self.tyre.as_ref(), self.regime, &drive, x);
        // libm's, not the platform's: the same bits on Linux and Windows.
        let (sin_psi, cos_psi) = libm::sincos(x[PSI]);
        Outputs {
            psi: x[PSI],
            psi_dot: x[PSI_DOT],
            y: x[Y1],
            alpha: x[Y1] / self.params.sigma,
            fy: loads.fy,
            mz: loads.mz,
            swivel_moment,
            damping_moment,
            speed: self.inputs.speed_at(t),
            load: self.inputs.load_at(t),
            distance: x[DISTANCE],
            fx_airframe: -loads.fy * sin_psi,
            fy_airframe: loads.fy * cos_psi,
            mz_airframe: model::airframe_moment_of(p, &drive.motion, x[PSI], x[PSI_DOT]),
        }
    }

    /// Time derivatives of the outputs at the current instant: exact for the states,
    /// a central difference along the trajectory for the loads.
    pub fn output_derivatives(&self) -> Outputs {
        let f = self.snapshot().derivative;
        let delta = 1e-7;
        let mut plus = self.x;
        let mut minus = self.x;
        for i in 0..N {
            plus[i] += delta * f[i];
            minus[i] -= delta * f[i];
        }
        let op = self.outputs_at(self.t + delta, &plus);
        let om = self.outputs_at(self.t - delta, &minus);
        let d = |a: f64, b: f64| (a - b) / (2.0 * delta);
        let load_rate = if self.inputs.load_at(self.t) > 0.0 {
            self.inputs.load_rate
        } else {
            0.0
        };
        let speed_rate = if self.inputs.speed_at(self.t) > 0.0 {
            self.inputs.speed_rate
        } else {
            0.0
        };
        Outputs {
            psi: f[PSI],
            psi_dot: f[PSI_DOT],
            y: f[Y1],
            alpha: f[Y1] / self.params.sigma,
            fy: d(op.fy, om.fy),
            mz: d(op.mz, om.mz),
            swivel_moment: d(op.swivel_moment, om.swivel_moment),
            damping_moment: d(op.damping_moment, om.damping_moment),
            speed: speed_rate,
            load: load_rate,
            distance: f[DISTANCE],
            fx_airframe: d(op.fx_airframe, om.fx_airframe),
            fy_airframe: d(op.fy_airframe, om.fy_airframe),
            mz_airframe: d(op.mz_airframe, om.mz_airframe),
        }
    }

    /// Whether the inputs couple the gear to a moving airframe (any coupling input or
    /// its rate not 0).
    #[inline]
    pub fn coupled(&self) -> bool {
        self.coupled
    }

    /// The right-hand side the integrator calls, the coupling terms compiled in or out.
    fn rhs<const COUPLED: bool>(&mut self) -> impl FnMut(f64, &State) -> State + '_ {
        let p = &self.params;
        let tyre = self.tyre.as_ref();
        let regime = self.regime;
        let inputs = &self.inputs;
        let stats = &mut self.stats;
        let locate_kinks = self.options.locate_kinks;
        let drift_ref = self.ground_drift_ref;
        let drive_at = move |t: f64| {
            let mut drive = model::Drive::of(p, inputs, t, COUPLED);
            drive.ground_drift = ground_drift(p, inputs, COUPLED, drift_ref, t);
            drive
        };
        // Held inputs (no ramp) give the same drive at every stage: work it out once.
        let held =
            (inputs.speed_rate == 0.0 && inputs.load_rate == 0.0 && inputs.coupling.is_held())
                .then(|| drive_at(inputs.t_ref));
        #[inline(always)]
        move |t, x| {
            stats.rhs_evaluations = stats.rhs_evaluations.wrapping_add(1);
            let ramped;
            let drive = match &held {
                // Held inputs on a moving airframe still move the ground under the gear.
                Some(drive) if COUPLED => {
                    let mut drifted = *drive;
                    drifted.ground_drift = ground_drift(p, inputs, true, drift_ref, t);
                    ramped = drifted;
                    &ramped
                }
                Some(drive) => drive,
                None => {
                    ramped = drive_at(t);
                    &ramped
                }
            };
            // Without kink location each evaluation takes the branch its own state lies
            // on, as a plain integrator would.
            let regime = if locate_kinks {
                regime
            } else {
                model::regime_at(p, tyre, inputs, t, x)
            };
            model::evaluate_as::<COUPLED>(p, tyre, regime, drive, x).derivative
        }
    }

    fn error_norm(&self, r: &StepResult) -> f64 {
        // One magnitude for the whole state: ψ, ψ̇ and y₁ pass through zero at different
        // instants of an oscillation, so a per-component relative error would demand
        // needless accuracy at each zero crossing.
        //
        // The error is relative to that magnitude however small it is, with no absolute
        // floor. About straight running the equations are linear, and a disturbance
        // below the onset speed decays to 1e-8 rad and far below (1e-20 rad for von
        // Schlippe through a speed ramp) before the cycle grows out of it above onset:
        // an absolute floor switched error control off there, the steps grew to the
        // communication step, and the phase error the growing cycle inherited made the
        // result depend on the communication step (1.6e-2 rad between 1 and 10 ms).
        let magnitude = (0..3)
            .map(|i| self.x[i].abs().max(r.x_new[i].abs()) / ERROR_SCALE[i])
            .fold(0.0, f64::max);
        let inverse_tol = 1.0 / (self.params.tolerance * magnitude.max(SMALLEST_MAGNITUDE));
        let weights = INVERSE_ERROR_SCALE.map(|w| w * inverse_tol);
        r.error_norm(&weights)
    }

    /// Changes to the other branch of load law `index` at a located kink. The other
    /// functions' bits are taken from the state: where two thresholds coincide (say
    /// alphaF = alphaM) both are crossed at the kink the search found for one of them.
    fn cross_kink(&mut self, index: usize) {
        let bit = 1 << index;
        self.regime = ((self.regime ^ bit) & bit) | (self.regime_here() & !bit);
    }

    /// Whether a kink of the load laws may lie on the step, judged without the dense
    /// output from the cubic Hermite interpolant of y₁ widened by a margin far larger
    /// than its error (the interpolant's error is O(h⁴), its spread over a step O(h)
    /// or, at a turning point, O(h²)). A step that starts on a kink just crossed is not
    /// searched for that kink again when y₁ leaves it without turning back.
    fn kink_possible(&self, r: &StepResult, starts_on_kink: bool) -> bool {
        if self.tyre.switching_count() == 0 || !self.options.locate_kinks {
            return false;
        }
        let (low, high) = r.hermite_bounds(Y1);
        let margin = 0.25 * (high - low) + 1e-12 * low.abs().max(high.abs());
        let (mut low, mut high) = (low - margin, high + margin);
        if starts_on_kink {
            let start = r.x0[Y1];
            let (q_low, q_high) = r.hermite_departure_bounds(Y1);
            let q_margin = 0.25 * (q_high - q_low);
            // Open at the start value: a threshold equal to it has been crossed (the
            // regime holds every function's side, see `cross_kink`), any other is kept.
            if q_low - q_margin > 0.0 {
                low = start.next_up();
            } else if q_high + q_margin < 0.0 {
                high = start.next_down();
            }
        }
        self.tyre.may_switch_within(&self.params, low, high)
    }

    /// Earliest θ ∈ (0, 1] on the step where a switching function leaves the regime.
    fn first_switch(&self, dense: &DenseOutput) -> Option<(f64, usize)> {
        let n = self.tyre.switching_count();
        if n == 0 || !self.options.locate_kinks {
            return None;
        }
        let (y_low, y_high) = dense_bounds(&dense.coeff[Y1]);
        if !self.tyre.may_switch_within(&self.params, y_low, y_high) {
            return None;
        }
        let g = |theta: f64, i: usize| {
            let x = dense.state(theta);
            model::switching_at(
                &self.params,
                self.tyre.as_ref(),
                &self.inputs,
                dense.t0 + theta * dense.h,
                &x,
                i,
            )
        };
        let outside = |i: usize, v: f64| {
            if self.regime & (1 << i) != 0 {
                v <= 0.0
            } else {
                v > 0.0
            }
        };
        let mut lo = 0.0;
        for j in 1..=SWITCH_SAMPLES {
            let theta = j as f64 / SWITCH_SAMPLES as f64;
            let x = dense.state(theta);
            let t = dense.t0 + theta * dense.h;
            let mut best: Option<(f64, usize)> = None;
            for i in 0..n {
                let v =
                    model::switching_at(&self.params, self.tyre.as_ref(), &self.inputs, t, &x, i);
                if !outside(i, v) {
                    continue;
                }
                // Illinois (regula falsi that halves a stale end's value): the switching
                // function is smooth on the step, so this converges in a few evaluations
                // where bisection takes fifty.
                let (mut a, mut b) = (lo, theta);
                let (mut ga, mut gb) = (g(a, i), v);
                let mut last_moved = 0i8;
                for _ in 0..60 {
                    if b - a <= 1e-12 {
                        break;
                    }
                    let mut m = b - gb * (b - a) / (gb - ga);
                    if !(m > a && m < b) {
                        m = 0.5 * (a + b);
                        if m <= a || m >= b {
                            break;
                        }
                    }
                    let gm = g(m, i);
                    if outside(i, gm) {
                        (b, gb) = (m, gm);
                        if last_moved == -1 {
                            ga *= 0.5;
                        }
                        last_moved = -1;
                    } else {
                        (a, ga) = (m, gm);
                        if last_moved == 1 {
                            gb *= 0.5;
                        }
                        last_moved = 1;
                    }
                }
                if best.is_none_or(|(c, _)| b < c) {
                    best = Some((b, i));
                }
            }
            if best.is_some() {
                return best;
            }
            lo = theta;
        }
        None
    }

    /// Integrates to `t_end`. On failure the simulation stays at the last accepted step.
    pub fn advance_to(&mut self, t_end: f64) -> Result<(), StepFailure> {
        // No work budget: only the attempt limit bounds the run (the command line's
        // behaviour, and what every caller had before budgets existed).
        self.advance_to_within(t_end, u64::MAX)
    }

    /// Integrates to `t_end` using at most `max_evaluations` right-hand-side evaluations
    /// (counted from this call, as [`Stats::rhs_evaluations`] counts them), plus the
    /// evaluations of the one attempted step that is under way when the budget runs
    /// out: the budget is checked before each attempt, so the overshoot is at most one
    /// attempt (k1, the stages and the dense output). A run that would need more ends
    /// in [`StepFailure::EvaluationBudget`] with the simulation at its last accepted
    /// step, as every failure leaves it, so the caller can read and save that state.
    /// Evaluations, not wall time, so that where a run stops is deterministic.
    pub fn advance_to_within(
        &mut self,
        t_end: f64,
        max_evaluations: u64,
    ) -> Result<(), StepFailure> {
        if !t_end.is_finite() || t_end < self.t {
            return Err(StepFailure::BackwardsInTime {
                t: self.t,
                requested: t_end,
            });
        }
        let mut advance = Advance {
            t_end,
            evaluations_at_start: self.stats.rhs_evaluations,
            records_steps: self.tyre.records_steps(),
            ..Advance::default()
        };
        while self.t < t_end {
            advance.attempts += 1;
            if advance.attempts > MAX_ATTEMPTS_PER_ADVANCE {
                return Err(StepFailure::TooManySteps { t: self.t });
            }
            let remaining = t_end - self.t;
            if remaining <= 1e-13 * self.t.abs().max(1.0) {
                // A previous step ended a rounding error short of the target.
                self.t = t_end;
                break;
            }
            // After the check above, so that a run that has in effect arrived is never
            // refused. wrapping_sub: the counter is restored from serialized states and
            // may wrap; the difference is still the evaluations of this call.
            let used = self
                .stats
                .rhs_evaluations
                .wrapping_sub(advance.evaluations_at_start);
            if used >= max_evaluations {
                return Err(StepFailure::EvaluationBudget {
                    t: self.t,
                    t_end,
                    evaluations: used,
                    budget: max_evaluations,
                });
            }
            let choice = self.choose_step(remaining, advance.forced.take())?;
            let (t0, x0) = (self.t, self.x);
            let k1 = match self.k1 {
                Some(k) => k,
                None => with_rhs!(self, |f| f(t0, &x0)),
            };
            self.k1 = Some(k1);
            let method = self.options.method;
            let result = with_rhs!(self, |f| integrator::step(
                method, f, t0, &x0, &k1, choice.h
            ));
            let err = self.error_norm(&result);
            let finite = err.is_finite() && result.x_new.iter().all(|v| v.is_finite());
            let err = if self.options.fixed_step.is_some() && finite {
                0.0
            } else {
                err
            };
            if !finite || err > 1.0 {
                advance.landing_on_kink = None;
                self.reject(&choice, err, finite)?;
                continue;
            }
            // A step redone to end on a located kink needs no new search: the search on
            // the longer step found the earliest switch of all functions.
            let mut flip = advance.landing_on_kink.take();
            let search = flip.is_none() && self.kink_possible(&result, advance.starts_on_kink);
            let dense = if search || advance.records_steps {
                Some(with_rhs!(self, |f| result.dense_output(f)))
            } else {
                None
            };
            if let (true, Some(d)) = (search, &dense) {
                match self.locate_kink(&mut advance, choice.h, d) {
                    KinkLanding::Handled => continue,
                    KinkLanding::Accept { flip: at_end } => flip = at_end,
                }
            }
            self.accept(&advance, &choice, &result, err, flip, dense.as_ref());
            advance.stalled_switches = 0;
            advance.starts_on_kink = flip.is_some();
        }
        Ok(())
    }

    /// The step to attempt from here: the controller's (or a forced one), clipped to the
    /// end of the advance, to what the tyre's memory can serve and to the next breakpoint
    /// of the delay; a step a rounding error short of the end is stretched onto it.
    #[inline]
    fn choose_step(&self, remaining: f64, forced: Option<f64>) -> Result<StepChoice, StepFailure> {
        let preferred = self.options.fixed_step.unwrap_or(self.h_next.min(MAX_STEP));
        let was_forced = forced.is_some();
        let mut h = forced.unwrap_or(preferred);
        let mut clipped = was_forced;
        let mut lands_on_end = false;
        if h >= remaining || remaining - h <= 1e-10 * h {
            h = remaining;
            lands_on_end = true;
            clipped = true;
        }
        let v_max = self
            .inputs
            .speed_at(self.t)
            .max(self.inputs.speed_at(self.t + h));
        let h_memory = self.tyre.max_step(&self.params, v_max);
        if h > h_memory {
            h = h_memory;
            lands_on_end = false;
            clipped = true;
        }
        let s = self.x[DISTANCE];
        let breakpoint = if self.options.step_on_breakpoints {
            self.tyre.next_breakpoint(s)
        } else {
            None
        };
        if let Some(b) = breakpoint {
            if self.inputs.distance(self.t, h) > b - s {
                if let Some(tau) = self.inputs.time_to_travel(self.t, b - s) {
                    if tau < h {
                        h = tau;
                        lands_on_end = false;
                        clipped = true;
                    }
                }
            }
        }
        if !lands_on_end && (remaining - h) <= 1e-10 * h {
            h = remaining;
            lands_on_end = true;
        }
        let h_min = 1e-14 * self.t.abs().max(1.0);
        if h < h_min {
            return Err(StepFailure::StepTooSmall { t: self.t, h });
        }
        Ok(StepChoice {
            h,
            h_min,
            lands_on_end,
            clipped,
        })
    }

    /// A step whose error is too large (or not finite): the next one shorter.
    #[cold]
    fn reject(&mut self, choice: &StepChoice, err: f64, finite: bool) -> Result<(), StepFailure> {
        self.stats.rejected_steps = self.stats.rejected_steps.wrapping_add(1);
        let (smallest, _) = self.options.method.step_factor_limits();
        let factor = if finite {
            (0.9 * self.options.method.step_factor(err)).max(smallest)
        } else {
            smallest
        };
        self.h_next = choice.h * factor;
        if !finite && self.h_next < choice.h_min {
            return Err(StepFailure::NonFinite { t: self.t });
        }
        Ok(())
    }

    /// Looks for a kink of the loads within an accurate step of length `h` (its dense
    /// output `dense`). A kink inside it is landed on: by a change of branch where the
    /// state already sits on it, by ending the step there on the continuous extension, or
    /// (for a tyre that records whole steps) by redoing the step to end there
    /// ([`KinkLanding::Handled`]: the step is not accepted as it is). Otherwise the step
    /// is to be accepted, with the branch to change at its end if the kink is there.
    #[inline]
    fn locate_kink(&mut self, advance: &mut Advance, h: f64, dense: &DenseOutput) -> KinkLanding {
        let Some((theta, index)) = self.first_switch(dense) else {
            return KinkLanding::Accept { flip: None };
        };
        if theta >= 1.0 - 1e-9 {
            return KinkLanding::Accept { flip: Some(index) };
        }
        let h_cross = theta * h;
        if h_cross <= 1e-12 * self.t.abs().max(1.0) || advance.stalled_switches > 8 {
            // The state sits on the kink: change branch without stepping.
            advance.starts_on_kink = false;
            self.regime ^= 1 << index;
            self.k1 = None;
            advance.stalled_switches += 1;
            if advance.stalled_switches > 16 {
                self.regime = self.regime_here();
            }
            return KinkLanding::Handled;
        }
        if !advance.records_steps {
            // End the step on the kink with the state of the continuous extension there.
            // Its error, one order below the step's, is made once per kink, not once per
            // step, so the global order stands; redoing the step would cost a whole step
            // per kink.
            self.stats.accepted_steps = self.stats.accepted_steps.wrapping_add(1);
            self.stats.kinks_located = self.stats.kinks_located.wrapping_add(1);
            self.t += h_cross;
            self.x = dense.state(theta);
            self.cross_kink(index);
            self.k1 = None;
            advance.stalled_switches = 0;
            advance.starts_on_kink = true;
            self.h_next = self.h_next.max(h_cross);
            return KinkLanding::Handled;
        }
        // A memory holds whole steps: redo the step so that it ends on the kink, then
        // change branch.
        self.stats.rejected_steps = self.stats.rejected_steps.wrapping_add(1);
        advance.forced = Some(h_cross);
        advance.landing_on_kink = Some(index);
        KinkLanding::Handled
    }

    /// The ground's drift over the step [t0, t0 + h] in the dense-output form
    /// p(θ) = r₀ + θ(r₁ + (1−θ) r₂): exact, as the drift is quadratic in time. None when
    /// it is 0 throughout (the gear on fixed ground).
    #[inline(always)]
    fn ground_drift_over(&self, t0: f64, h: f64) -> Option<DenseCoefficients> {
        if !self.coupled && self.ground_drift_ref == 0.0 {
            return None;
        }
        let start = self.ground_drift_at(t0);
        let end = self.ground_drift_at(t0 + h);
        let acceleration = if self.coupled {
            let lever = self.params.e - self.params.a;
            self.inputs.coupling.ground_drift_rates(lever).1
        } else {
            0.0
        };
        let mut r = [0.0; DENSE_TERMS];
        (r[0], r[1], r[2]) = (start, end - start, -0.5 * acceleration * h * h);
        Some(r)
    }

    /// Takes an accurate step: the state, the memory, the branch change at its end, and
    /// the next step's length.
    #[inline]
    fn accept(
        &mut self,
        advance: &Advance,
        choice: &StepChoice,
        result: &StepResult,
        err: f64,
        flip: Option<usize>,
        dense: Option<&DenseOutput>,
    ) {
        let t0 = self.t;
        self.stats.accepted_steps = self.stats.accepted_steps.wrapping_add(1);
        self.t = if choice.lands_on_end {
            advance.t_end
        } else {
            t0 + choice.h
        };
        self.x = result.x_new;
        if let Some(d) = dense {
            let drift = self.ground_drift_over(d.t0, d.h);
            self.tyre.accept_step(&self.params, d, drift.as_ref());
        }
        self.k1 = Some(result.k_new);
        if let Some(index) = flip {
            self.cross_kink(index);
            self.k1 = None;
            self.stats.kinks_located = self.stats.kinks_located.wrapping_add(1);
        }
        let method = self.options.method;
        let (smallest, largest) = method.step_factor_limits();
        let factor = (0.9 * method.step_factor(err.max(1e-10))).clamp(smallest, largest);
        let proposal = choice.h * factor;
        self.h_next = if choice.clipped && factor >= 1.0 {
            self.h_next.max(proposal)
        } else {
            proposal
        };
    }

    /// Serializes everything the continuation depends on.
    pub fn write_state(&self, w: &mut Writer) {
        w.u64(PARAMETERS.len() as u64);
        for spec in PARAMETERS {
            w.f64((spec.get)(&self.params));
        }
        w.f64(self.t);
        w.f64s(&self.x);
        w.u32(self.regime);
        let i = self.inputs;
        w.f64s(&[i.t_ref, i.speed, i.speed_rate, i.load, i.load_rate]);
        for ramp in i.coupling.ramps() {
            w.f64s(&[ramp.value, ramp.rate]);
        }
        w.f64(self.ground_drift_ref);
        w.f64(self.h_next);
        // k1 is a cache of f(t, x). After a failed step it can hold NaN/inf, which
        // read_state (rightly) refuses: write it only when finite, so that every state
        // this FMU hands out can be read back (it is recomputed when absent).
        let k1 = self.k1.filter(|k| k.iter().all(|v| v.is_finite()));
        w.bool(k1.is_some());
        w.f64s(&k1.unwrap_or([0.0; N]));
        let s = self.stats;
        for v in [
            s.rhs_evaluations,
            s.accepted_steps,
            s.rejected_steps,
            s.kinks_located,
        ] {
            w.u64(v);
        }
        w.bool(self.options.fixed_step.is_some());
        w.f64(self.options.fixed_step.unwrap_or(0.0));
        w.bool(self.options.locate_kinks);
        w.bool(self.options.step_on_breakpoints);
        w.u32(self.options.method.code());
        self.tyre.write_memory(w);
    }

    /// Reads a state written by [`Simulation::write_state`].
    pub fn read_state(r: &mut Reader) -> Result<Simulation, DecodeError> {
        let count = r.u64("parameter count")?;
        if count != PARAMETERS.len() as u64 {
            return Err(DecodeError(format!(
                "state holds {count} parameters, this build has {}",
                PARAMETERS.len()
            )));
        }
        let mut params = Parameters::default();
        for spec in PARAMETERS {
            let v = r.f64(spec.name)?;
            spec.store(&mut params, v)
                .map_err(|e| DecodeError(e.to_string()))?;
        }
        params.validate().map_err(|e| DecodeError(e.to_string()))?;
        let t = r.f64("time")?;
        let x: State = r.f64s("state")?;
        let regime = r.u32("regime")?;
        let [t_ref, speed, speed_rate, load, load_rate] = r.f64s("inputs")?;
        let mut coupling = Coupling::default();
        for index in 0..COUPLING_NAMES.len() {
            let [value, rate] = r.f64s(COUPLING_NAMES[index])?;
            if !(value.is_finite() && rate.is_finite()) {
                return Err(DecodeError(format!(
                    "{} is not finite",
                    COUPLING_NAMES[index]
                )));
            }
            if let Some(ramp) = coupling.ramp_mut(index) {
                *ramp = Ramp { value, rate };
            }
        }
        let inputs = Inputs {
            t_ref,
            speed,
            speed_rate,
            load,
            load_rate,
            coupling,
        };
        let ground_drift_ref = r.f64("ground drift")?;
        let h_next = r.f64("step size")?;
        let has_k1 = r.bool("derivative flag")?;
        let k1: State = r.f64s("derivative")?;
        let stats = Stats {
            rhs_evaluations: r.u64("stats")?,
            accepted_steps: r.u64("stats")?,
            rejected_steps: r.u64("stats")?,
            kinks_located: r.u64("stats")?,
        };
        let has_fixed = r.bool("fixed-step flag")?;
        let fixed = r.f64("fixed step")?;
        let locate_kinks = r.bool("kink flag")?;
        let step_on_breakpoints = r.bool("breakpoint flag")?;
        let method_code = r.u32("integration method")?;
        let method = Method::from_code(method_code)
            .ok_or_else(|| DecodeError(format!("unknown integration method {method_code}")))?;
        if has_fixed && !(fixed.is_finite() && fixed > 0.0) {
            return Err(DecodeError("invalid fixed step in state".into()));
        }
        let options = SolverOptions {
            fixed_step: has_fixed.then_some(fixed),
            locate_kinks,
            step_on_breakpoints,
            method,
        };
        let mut tyre = new_tyre(&params);
        tyre.read_memory(r)?;
        let finite = t.is_finite()
            && x.iter().all(|v| v.is_finite())
            && [t_ref, speed, speed_rate, load, load_rate]
                .iter()
                .all(|v| v.is_finite())
            && ground_drift_ref.is_finite()
            && h_next.is_finite()
            && h_next > 0.0
            && k1.iter().all(|v| v.is_finite());
        let n_switch = tyre.switching_count() as u32;
        let regime_ok = n_switch >= 32 || regime >> n_switch == 0;
        if !finite || !regime_ok {
            return Err(DecodeError(
                "state holds non-finite or inconsistent values".into(),
            ));
        }
        Ok(Simulation {
            params,
            tyre,
            t,
            x,
            regime,
            coupled: couples(&inputs),
            ground_drift_ref,
            inputs,
            h_next,
            k1: has_k1.then_some(k1),
            stats,
            options,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::{Dual64, HyperHyperDual64};
    use crate::tyre::{ContactState, LawInputs, Somieski, TyreLoads};
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Arc;

    /// Somieski's loads behind a tyre that records every step, as a model with both a
    /// memory and load kinks would: the integrator must then redo a step that crosses a
    /// kink instead of ending it on the continuous extension, and hand the memory whole
    /// steps that tile time without gaps or overlaps.
    #[derive(Debug, Clone)]
    struct RecordingSomieski {
        inner: Somieski,
        recorded_until: Option<f64>,
        steps: Arc<AtomicUsize>,
        gaps: Arc<AtomicUsize>,
    }

    impl TyreModel for RecordingSomieski {
        fn kind(&self) -> TyreKind {
            TyreKind::SOMIESKI
        }
        fn configure(&mut self, p: &Parameters) {
            self.inner.configure(p);
        }
        fn loads(&self, p: &Parameters, x: &ContactState, regime: Regime) -> TyreLoads {
            self.inner.loads(p, x, regime)
        }
        fn switching_count(&self) -> usize {
            self.inner.switching_count()
        }
        fn switching(&self, p: &Parameters, x: &ContactState, index: usize) -> f64 {
            self.inner.switching(p, x, index)
        }
        fn may_switch_within(&self, p: &Parameters, low: f64, high: f64) -> bool {
            self.inner.may_switch_within(p, low, high)
        }
        fn records_steps(&self) -> bool {
            true
        }
        fn accept_step(
            &mut self,
            _p: &Parameters,
            step: &DenseOutput,
            _drift: Option<&DenseCoefficients>,
        ) {
            if let Some(end) = self.recorded_until {
                if (step.t0 - end).abs() > 1e-15 * end.abs().max(1.0) {
                    self.gaps.fetch_add(1, Ordering::Relaxed);
                }
            }
            self.recorded_until = Some(step.t0 + step.h);
            self.steps.fetch_add(1, Ordering::Relaxed);
        }
        fn law_dual(
            &self,
            p: &Parameters,
            x: &LawInputs<Dual64>,
            regime: Regime,
        ) -> TyreLoads<Dual64> {
            self.inner.law_dual(p, x, regime)
        }
        fn law_hyper(
            &self,
            p: &Parameters,
            x: &LawInputs<HyperHyperDual64>,
            regime: Regime,
        ) -> TyreLoads<HyperHyperDual64> {
            self.inner.law_hyper(p, x, regime)
        }
        fn clone_box(&self) -> Box<dyn TyreModel> {
            Box::new(self.clone())
        }
    }

    #[test]
    fn a_tyre_with_memory_and_kinks_gets_whole_steps_redone_to_each_kink() {
        let p = Parameters::default();
        let (steps, gaps) = (Arc::new(AtomicUsize::new(0)), Arc::new(AtomicUsize::new(0)));
        let tyre = RecordingSomieski {
            inner: Somieski::new(&p),
            recorded_until: None,
            steps: steps.clone(),
            gaps: gaps.clone(),
        };
        let inputs = Inputs::constant(30.0, 9000.0);
        let mut redone = Simulation::with_tyre(p.clone(), Box::new(tyre), inputs, 0.0).unwrap();
        let mut ended_on_extension = Simulation::new(p, inputs, 0.0).unwrap();
        let mut worst: f64 = 0.0;
        for k in 1..=1000 {
            let t = k as f64 * 1e-3;
            redone.advance_to(t).unwrap();
            ended_on_extension.advance_to(t).unwrap();
            worst = worst.max((redone.outputs().psi - ended_on_extension.outputs().psi).abs());
        }
        let (a, b) = (redone.stats(), ended_on_extension.stats());
        // Both are accurate to about 1e-7 rad (the default-tolerance test): they agree.
        assert!(worst < 5e-7, "max |Δψ| = {worst}");
        assert!(a.kinks_located > 100 && a.kinks_located.abs_diff(b.kinks_located) <= 2);
        // Redoing costs a step per kink; ending on the extension does not.
        assert!(a.rejected_steps >= a.kinks_located, "{a:?}");
        assert_eq!(b.rejected_steps, 0, "{b:?}");
        assert_eq!(gaps.load(Ordering::Relaxed), 0);
        assert_eq!(steps.load(Ordering::Relaxed) as u64, a.accepted_steps);
    }

    /// The step choice, on its own: the end of the advance, a forced step, the tyre
    /// memory's bound 2a/V and the next breakpoint of the delay, each with the length
    /// worked out by hand.
    #[test]
    fn the_step_choice_clips_to_the_end_the_memory_and_the_breakpoints() {
        let p = Parameters::default();
        let sim = Simulation::new(p.clone(), Inputs::constant(30.0, 9000.0), 0.0).unwrap();
        // The controller's first step is INITIAL_STEP = 1e-4 s.
        let c = sim.choose_step(5e-5, None).unwrap();
        assert!(c.h == 5e-5 && c.lands_on_end && c.clipped);
        let nearly = 1e-4 * (1.0 + 1e-11);
        let c = sim.choose_step(nearly, None).unwrap();
        assert!(c.h == nearly && c.lands_on_end, "stretched onto the end");
        let c = sim.choose_step(1.0, Some(2e-5)).unwrap();
        assert!(c.h == 2e-5 && c.clipped && !c.lands_on_end);
        let c = sim.choose_step(1.0, None).unwrap();
        assert!(c.h == 1e-4 && !c.clipped && !c.lands_on_end);

        let vs = Parameters {
            tyre: TyreKind::VON_SCHLIPPE,
            ..p
        };
        let mut sim = Simulation::new(vs.clone(), Inputs::constant(30.0, 9000.0), 0.0).unwrap();
        sim.h_next = MAX_STEP;
        // The memory serves steps up to 2a/V = 0.2/30 s.
        let c = sim.choose_step(1.0, None).unwrap();
        assert!((c.h - 2.0 * vs.a / 30.0).abs() <= 1e-18 && c.clipped && !c.lands_on_end);
        // 0.05 m before the breakpoint at s = 2a the step ends on it: 0.05/30 s.
        sim.x[DISTANCE] = 2.0 * vs.a - 0.05;
        let c = sim.choose_step(1.0, None).unwrap();
        assert!(
            (c.h - 0.05 / 30.0).abs() <= 1e-15 * c.h && c.clipped,
            "{}",
            c.h
        );
        // A step that would not move the time is refused.
        let late =
            Simulation::new(Parameters::default(), Inputs::constant(30.0, 9000.0), 1e3).unwrap();
        assert!(matches!(
            late.choose_step(1.0, Some(1e-12)),
            Err(StepFailure::StepTooSmall { .. })
        ));
    }
}

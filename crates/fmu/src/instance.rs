//! One FMU instance in safe Rust: the model binding between the FMI calls and
//! [`Simulation`].
//!
//! Every method validates all of its arguments before changing anything, so a call that
//! returns `fmi2Error` leaves the instance exactly as it was. Argument and call-sequence
//! errors do not move the instance into the Error state (the importer may carry on or
//! restore a state); a panic caught at the C boundary moves it to Fatal.
//!
//! Inputs and their derivatives (`fmi2SetRealInputDerivatives`, order 1) refer to the
//! start of the next communication step, as FMI 2.0 specifies: over the step the speed
//! and load are ramped as `u(t) = u(tc) + u'(tc)·(t − tc)` (clipped at 0). After the step
//! the input values are advanced to their ramped values at the new communication point
//! (so `fmi2GetReal` on an input returns the value the model used last) and the
//! derivatives are kept until the importer sets them again: an importer that sets values
//! and derivatives at every communication point, as the standard intends, gets exactly
//! what it asks for, and one that sets a ramp once gets that ramp.

#![allow(non_upper_case_globals)]

use super::fmu_state;
use super::logging::{Category, Logger};
use super::state_machine::{allowed, allowed_states, Call, FmuState};
use super::types::*;
use super::variables::{self, Binding, Causality, InputId, VarType, Variability, Variable};
use shimmy_core::model::Inputs;
use shimmy_core::params::{find_param, ParamError, Parameters};
use shimmy_core::simulation::{Outputs, Simulation, StepFailure};
use std::path::PathBuf;

/// The parameter whose value the importer's tolerance (fmi2SetupExperiment) replaces.
const TOLERANCE: &str = "tolerance";

/// Work budget of one `fmi2DoStep`, in right-hand-side evaluations: the least any step
/// gets. With extreme but admissible parameters (b2 = -1e12: finite-time blow-up;
/// b1 or b2 = -1e12 with the smallest Iz) the adaptive step collapses, and without a
/// budget a 1 ms DoStep ran for up to 35 s until the integrator's attempt limit ended
/// it, blocking the importer. Evaluations rather than wall time, so that where a step
/// stops is deterministic (bit-identical reruns, reproducible tests). 2·10⁶
/// evaluations take 0.04–0.1 s (20–50 ns each on the reference machine), so a hopeless
/// short step is refused quickly; that is 8× what the most demanding well-posed
/// admissible corner measured needs for a 1 ms step (2.5·10⁵: von Schlippe, Iz = 1e-6,
/// tolerance 1e-14) and over 10⁵× the default model (about 16 per ms).
pub const DOSTEP_MIN_EVALUATIONS: u64 = 2_000_000;

/// Work budget of one `fmi2DoStep` per simulated second of the step, so that a step is
/// never refused for being long: a 1000 s step of the default model (about 15 500
/// evaluations per simulated second at 30 m/s) uses 0.02 % of its budget. Measured
/// rates: 1.9·10⁵/s for the most demanding realistic case (von Schlippe, 100 m/s,
/// tolerance 1e-14), 2.4·10⁷/s with b1 = +1e12, 3–4.5·10⁷/s with Iz = 1e-6, 7·10⁷/s
/// with Iz = 1e-6 and tolerance 1e-14: all within this budget for any step the attempt
/// limit allows. A model that needs more runs 2–5× slower than real time or worse:
/// c = 1e9 (an eigenvalue of -1e9/s that an explicit method must resolve: 1.9·10⁹/s),
/// or von Schlippe with b1 = +1e12 and tolerance 1e-14 (1.4·10⁸/s). Its long steps end
/// in fmi2Discard and can be retried from a saved FMU state with shorter ones, which
/// the minimum above covers. The price of the generous rate: a hopeless 1 s step is
/// refused after 2–3 s of wall time (1.8–2.9 s measured) rather than about 0.5 s
/// (2·10⁷/s would do that, but would refuse the Iz = 1e-6 and b1 = +1e12 corners at
/// long steps).
pub const DOSTEP_EVALUATIONS_PER_SECOND: f64 = 1e8;

/// The evaluation budget of a DoStep of `step` seconds: max(minimum, rate × step). The
/// integrator's own limit of 5·10⁷ attempted steps per advance still applies above it.
pub fn dostep_evaluation_budget(step: f64) -> u64 {
    // `as` saturates: a huge or non-finite product becomes u64::MAX (no budget), and
    // NaN becomes 0 before max(); do_step only passes finite steps > 0.
    ((DOSTEP_EVALUATIONS_PER_SECOND * step) as u64).max(DOSTEP_MIN_EVALUATIONS)
}

/// Speed and load as last set (values at the current communication point) and their
/// time derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputValues {
    pub speed: f64,
    pub speed_rate: f64,
    pub load: f64,
    pub load_rate: f64,
}

impl Default for InputValues {
    fn default() -> Self {
        InputValues {
            speed: variables::DEFAULT_SPEED,
            speed_rate: 0.0,
            load: variables::DEFAULT_LOAD,
            load_rate: 0.0,
        }
    }
}

impl InputValues {
    fn at(&self, t: f64) -> Inputs {
        Inputs {
            t_ref: t,
            speed: self.speed,
            speed_rate: self.speed_rate,
            load: self.load,
            load_rate: self.load_rate,
        }
    }
    fn get(&self, id: InputId) -> f64 {
        match id {
            InputId::Speed => self.speed,
            InputId::Load => self.load,
        }
    }
    fn set(&mut self, id: InputId, v: f64) {
        match id {
            InputId::Speed => self.speed = v,
            InputId::Load => self.load = v,
        }
    }
    fn set_rate(&mut self, id: InputId, v: f64) {
        match id {
            InputId::Speed => self.speed_rate = v,
            InputId::Load => self.load_rate = v,
        }
    }
}

/// Everything an FMU state snapshot holds: all the instance's data except the logger.
#[derive(Debug, Clone)]
pub struct Core {
    pub state: FmuState,
    /// Parameter values: pending before ExitInitializationMode, the simulation's after.
    pub params: Parameters,
    pub inputs: InputValues,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// Current communication point.
    pub time: f64,
    pub last_successful_time: f64,
    /// Exists from ExitInitializationMode on.
    pub sim: Option<Simulation>,
    /// Whether the importer set the parameter `tolerance` itself: it then wins over the
    /// tolerance of fmi2SetupExperiment, whichever of the two came first.
    pub tolerance_explicit: bool,
}

impl Default for Core {
    fn default() -> Self {
        Core {
            state: FmuState::Instantiated,
            params: Parameters::default(),
            inputs: InputValues::default(),
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            last_successful_time: 0.0,
            sim: None,
            tolerance_explicit: false,
        }
    }
}

const INSTANCE_MAGIC: u64 = 0x4e47_5331_494e_5354; // "NGS1INST"

/// `repr(C)` keeps `magic` at offset 0 (see `api::StateBox`): validating a component
/// pointer reads only its first 8 bytes.
#[repr(C)]
pub struct Instance {
    magic: u64,
    pub name: String,
    pub logger: Logger,
    /// The decoded `fmuResourceLocation` (the FMU needs no resources; kept for logs).
    pub resource_dir: Option<PathBuf>,
    pub core: Core,
}

fn state_name(s: FmuState) -> String {
    format!("{s:?}")
}

/// Relative tolerance for comparing communication points.
fn time_tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

fn type_name(t: VarType) -> &'static str {
    match t {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
    }
}

impl Instance {
    pub fn new(name: &str, logger: Logger, resource_dir: Option<PathBuf>) -> Self {
        Instance {
            magic: INSTANCE_MAGIC,
            name: name.to_string(),
            logger,
            resource_dir,
            core: Core::default(),
        }
    }

    /// Whether this looks like a live instance made by [`Instance::new`].
    pub fn is_valid(&self) -> bool {
        self.magic == INSTANCE_MAGIC
    }

    pub fn invalidate(&mut self) {
        self.magic = 0;
    }

    pub fn state(&self) -> FmuState {
        self.core.state
    }

    pub fn log(&self, status: fmi2Status, message: &str) {
        self.logger
            .log(status, Category::for_status(status), message);
    }

    pub fn event(&self, message: &str) {
        self.logger.log(fmi2OK, Category::Events, message);
    }

    /// Logs an error and returns `fmi2Error`.
    pub fn error(&self, function: &str, message: &str) -> fmi2Status {
        self.log(fmi2Error, &format!("{function}: {message}"));
        fmi2Error
    }

    /// Checks the state machine; logs "illegal call sequence" when the call is refused.
    #[inline]
    pub fn check(&self, call: Call, function: &str) -> Result<(), fmi2Status> {
        if allowed(call, self.core.state) {
            Ok(())
        } else {
            Err(self.refuse_call(call, function))
        }
    }

    #[cold]
    fn refuse_call(&self, call: Call, function: &str) -> fmi2Status {
        let states: Vec<String> = allowed_states(call).into_iter().map(state_name).collect();
        let allowed_in = if states.is_empty() {
            "never (no asynchronous steps)".to_string()
        } else {
            states.join(", ")
        };
        self.error(
            function,
            &format!(
                "illegal call sequence: not allowed in state {} (allowed in: {allowed_in})",
                state_name(self.core.state)
            ),
        )
    }

    pub fn set_debug_logging(&mut self, on: bool, names: &[&str]) -> fmi2Status {
        const F: &str = "fmi2SetDebugLogging";
        if let Err(s) = self.check(Call::SetDebugLogging, F) {
            return s;
        }
        match self.logger.set_debug_logging(on, names) {
            Ok(()) => fmi2OK,
            Err(m) => self.error(F, &m),
        }
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> fmi2Status {
        const F: &str = "fmi2SetupExperiment";
        if let Err(s) = self.check(Call::SetupExperiment, F) {
            return s;
        }
        if !start_time.is_finite() {
            return self.error(F, &format!("startTime = {start_time} must be finite"));
        }
        if let Some(stop) = stop_time {
            if !(stop.is_finite() && stop >= start_time) {
                return self.error(
                    F,
                    &format!("stopTime = {stop} must be finite and >= startTime = {start_time}"),
                );
            }
        }
        // The importer's tolerance is the integrator's, unless the parameter was set;
        // one outside the parameter's range is brought to its nearest bound.
        let mut status = fmi2OK;
        match tolerance {
            Some(tol) if !(tol.is_finite() && tol > 0.0) => {
                return self.error(
                    F,
                    &format!("tolerance {tol} must be a finite number > 0; nothing was changed"),
                );
            }
            Some(tol) if !self.core.tolerance_explicit => {
                let range = find_param(TOLERANCE).map(|p| p.range);
                let used = range.map_or(tol, |r| tol.clamp(r.min, r.max));
                self.core.params.tolerance = used;
                if used == tol {
                    self.event(&format!(
                        "{F}: the integrator's relative tolerance is the importer's, {tol} (the parameter '{TOLERANCE}' now holds it)"
                    ));
                } else {
                    status = fmi2Warning;
                    self.log(
                        fmi2Warning,
                        &format!(
                            "{F}: tolerance {tol} is outside the integrator's range {}; it uses {used} (the parameter '{TOLERANCE}' now holds it)",
                            range.map_or(String::new(), |r| r.to_string())
                        ),
                    );
                }
            }
            Some(tol) => self.event(&format!(
                "{F}: tolerance {tol} not used: the parameter '{TOLERANCE}' = {} was set explicitly and stays in force",
                self.core.params.tolerance
            )),
            None => {}
        }
        self.core.start_time = start_time;
        self.core.time = start_time;
        self.core.last_successful_time = start_time;
        self.core.stop_time = stop_time;
        status
    }

    pub fn enter_initialization_mode(&mut self) -> fmi2Status {
        if let Err(s) = self.check(Call::EnterInitializationMode, "fmi2EnterInitializationMode") {
            return s;
        }
        self.core.state = FmuState::InitializationMode;
        self.event("entered initialization mode");
        fmi2OK
    }

    pub fn exit_initialization_mode(&mut self) -> fmi2Status {
        const F: &str = "fmi2ExitInitializationMode";
        if let Err(s) = self.check(Call::ExitInitializationMode, F) {
            return s;
        }
        let t0 = self.core.start_time;
        match Simulation::new(self.core.params.clone(), self.core.inputs.at(t0), t0) {
            Ok(sim) => {
                self.core.sim = Some(sim);
                self.core.time = t0;
                self.core.last_successful_time = t0;
                self.core.state = FmuState::StepComplete;
                self.event(&format!("initialised at t = {t0} s"));
                fmi2OK
            }
            Err(e) => self.error(F, &format!("cannot initialise: {e}")),
        }
    }

    pub fn terminate(&mut self) -> fmi2Status {
        if let Err(s) = self.check(Call::Terminate, "fmi2Terminate") {
            return s;
        }
        self.core.state = FmuState::Terminated;
        self.event("terminated");
        fmi2OK
    }

    pub fn reset(&mut self) -> fmi2Status {
        if let Err(s) = self.check(Call::Reset, "fmi2Reset") {
            return s;
        }
        self.core = Core::default();
        self.event("reset to the instantiated state");
        fmi2OK
    }

    /// Outputs at the current instant: from the simulation, or during initialisation
    /// from a simulation built from the current parameters and inputs.
    fn current_outputs(&self, function: &str) -> Result<Outputs, fmi2Status> {
        match &self.core.sim {
            Some(sim) => Ok(sim.outputs()),
            None => {
                let t0 = self.core.start_time;
                Simulation::new(self.core.params.clone(), self.core.inputs.at(t0), t0)
                    .map(|s| s.outputs())
                    .map_err(|e| self.error(function, &format!("outputs undefined: {e}")))
            }
        }
    }

    #[inline]
    fn lookup(&self, function: &str, vr: u32, t: VarType) -> Result<&'static Variable, fmi2Status> {
        match variables::lookup(vr) {
            Some(v) if v.var_type == t => Ok(v),
            found => Err(self.lookup_failed(function, vr, t, found)),
        }
    }

    #[cold]
    fn lookup_failed(
        &self,
        function: &str,
        vr: u32,
        t: VarType,
        found: Option<&'static Variable>,
    ) -> fmi2Status {
        match found {
            Some(v) => self.error(
                function,
                &format!(
                    "variable '{}' (vr {vr}) is of type {}, not {}",
                    v.name,
                    type_name(v.var_type),
                    type_name(t)
                ),
            ),
            None => self.error(
                function,
                &format!("unknown value reference {vr} for type {}", type_name(t)),
            ),
        }
    }

    fn get_values(&self, function: &str, vrs: &[u32], out: &mut [f64], t: VarType) -> fmi2Status {
        if let Err(s) = self.check(Call::GetValues, function) {
            return s;
        }
        // What an importer does after every step: read outputs. Every reference is then
        // an output of type Real and indexes the outputs directly, without the general
        // lookup below (which cost as many instructions again as the glue of a step).
        // (A reference that is not an output leaves this path for the general one, which
        // writes every value again, with the outputs computed here.)
        let mut computed = None;
        let reads_outputs = vrs
            .first()
            .is_some_and(|&vr| variables::output_index(vr).is_some());
        if let (VarType::Real, Some(sim), true) = (t, &self.core.sim, reads_outputs) {
            let ordered = sim.outputs().in_order();
            let all_outputs = out.iter_mut().zip(vrs).all(|(value, &vr)| {
                variables::output_index(vr)
                    .map(|i| *value = ordered[i])
                    .is_some()
            });
            if all_outputs {
                return fmi2OK;
            }
            computed = Some(ordered);
        }
        // First pass: every reference valid, before anything is computed or written.
        // The variables found are kept for the second pass (on the stack: no
        // allocation on this hot path) when there are few, as there usually are.
        const KEPT: usize = 8;
        let mut kept: [Option<&'static Variable>; KEPT] = [None; KEPT];
        let mut need_outputs = false;
        for (i, &vr) in vrs.iter().enumerate() {
            match self.lookup(function, vr, t) {
                Ok(v) => {
                    need_outputs |= matches!(v.binding, Binding::Output(_));
                    if let Some(slot) = kept.get_mut(i) {
                        *slot = Some(v);
                    }
                }
                Err(s) => return s,
            }
        }
        let outputs = match (computed, &self.core.sim, need_outputs) {
            (Some(ordered), _, _) => ordered,
            (None, _, false) => Outputs::default().in_order(),
            (None, Some(sim), true) => sim.outputs().in_order(),
            (None, None, true) => match self.current_outputs(function) {
                Ok(o) => o.in_order(),
                Err(s) => return s,
            },
        };
        let params = self.params();
        for (i, (slot, &vr)) in out.iter_mut().zip(vrs).enumerate() {
            let found = match kept.get(i) {
                Some(v) => *v,
                None => variables::lookup(vr),
            };
            if let Some(v) = found {
                *slot = match v.binding {
                    Binding::Input(id) => self.core.inputs.get(id),
                    Binding::Output(id) => outputs[id as usize],
                    Binding::Param(spec) => (spec.get)(params),
                };
            }
        }
        fmi2OK
    }

    fn params(&self) -> &Parameters {
        match &self.core.sim {
            Some(sim) => sim.params(),
            None => &self.core.params,
        }
    }

    pub fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> fmi2Status {
        self.get_values("fmi2GetReal", vrs, out, VarType::Real)
    }

    pub fn get_integer(&self, vrs: &[u32], out: &mut [i32]) -> fmi2Status {
        let mut tmp = vec![0.0; vrs.len()];
        let s = self.get_values("fmi2GetInteger", vrs, &mut tmp, VarType::Integer);
        if s == fmi2OK {
            for (o, v) in out.iter_mut().zip(tmp) {
                *o = v as i32;
            }
        }
        s
    }

    /// Boolean and String: this FMU has no such variables.
    pub fn no_variables_of_type(
        &self,
        function: &str,
        call: Call,
        vrs: &[u32],
        type_name: &str,
    ) -> fmi2Status {
        if let Err(s) = self.check(call, function) {
            return s;
        }
        match vrs.first() {
            None => fmi2OK,
            Some(vr) => self.error(
                function,
                &format!("unknown value reference {vr}: this FMU has no {type_name} variables"),
            ),
        }
    }

    /// Whether `v` may be set in the current state (per causality and variability).
    fn check_settable(&self, function: &str, v: &Variable) -> Result<(), fmi2Status> {
        let state = self.core.state;
        let before_init = matches!(state, FmuState::Instantiated | FmuState::InitializationMode);
        let ok = match v.causality {
            Causality::Output => false,
            Causality::Input => before_init || state == FmuState::StepComplete,
            Causality::Parameter => match v.variability {
                Variability::Fixed => before_init,
                _ => before_init || state == FmuState::StepComplete,
            },
        };
        if ok {
            return Ok(());
        }
        let why = match (v.causality, v.variability) {
            (Causality::Output, _) => "it is an output and can never be set".to_string(),
            (Causality::Parameter, Variability::Fixed) => format!(
                "it is a fixed parameter: settable only before fmi2ExitInitializationMode (state is {})",
                state_name(state)
            ),
            _ => format!("not settable in state {}", state_name(state)),
        };
        Err(self.error(
            function,
            &format!("variable '{}' (vr {}) cannot be set: {why}", v.name, v.vr),
        ))
    }

    fn check_value(&self, function: &str, v: &Variable, value: f64) -> Result<(), fmi2Status> {
        let bad = |extra: String| {
            Err(self.error(
                function,
                &format!(
                    "variable '{}' (vr {}): value {value} is invalid: it must be finite and in {}{extra}; value kept at its previous setting",
                    v.name,
                    v.vr,
                    variables::range_text(v)
                ),
            ))
        };
        if let Binding::Param(spec) = v.binding {
            return match shimmy_core::params::check_value(spec, value) {
                Ok(()) => Ok(()),
                Err(ParamError::NotInteger { .. }) => bad(" (an integer code)".into()),
                Err(_) => bad(String::new()),
            };
        }
        match v.range {
            Some(r) if !r.contains(value) => bad(String::new()),
            _ => Ok(()),
        }
    }

    fn set_values(
        &mut self,
        function: &str,
        vrs: &[u32],
        values: &[f64],
        t: VarType,
    ) -> fmi2Status {
        if let Err(s) = self.check(Call::SetValues, function) {
            return s;
        }
        // Validate everything first: nothing is applied unless all of it is valid.
        let mut params = self.params().clone();
        let mut inputs = self.core.inputs;
        let mut params_changed = false;
        let mut inputs_changed = false;
        let mut tolerance_set = false;
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = match self.lookup(function, vr, t) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if let Err(s) = self.check_settable(function, v) {
                return s;
            }
            if let Err(s) = self.check_value(function, v, value) {
                return s;
            }
            match v.binding {
                Binding::Param(spec) => {
                    if let Err(e) = spec.store(&mut params, value) {
                        return self.error(
                            function,
                            &format!(
                                "variable '{}' (vr {vr}): {e}; value kept at its previous setting",
                                v.name
                            ),
                        );
                    }
                    params_changed = true;
                    tolerance_set |= spec.name == TOLERANCE;
                }
                Binding::Input(id) => {
                    inputs.set(id, value);
                    inputs_changed = true;
                }
                Binding::Output(_) => {}
            }
        }
        if params_changed {
            if let Err(e) = params.validate() {
                return self.error(function, &format!("{e}; nothing was changed"));
            }
        }
        if let Some(sim) = self.core.sim.as_mut() {
            if params_changed {
                if let Err(e) = sim.set_params(params.clone()) {
                    let msg = format!("{e}; nothing was changed");
                    return self.error(function, &msg);
                }
            }
            if inputs_changed {
                sim.set_inputs(
                    inputs.speed,
                    inputs.speed_rate,
                    inputs.load,
                    inputs.load_rate,
                );
            }
        }
        self.core.params = params;
        self.core.inputs = inputs;
        if tolerance_set && !self.core.tolerance_explicit {
            self.core.tolerance_explicit = true;
            self.event(&format!(
                "{function}: the parameter '{TOLERANCE}' = {} is in force (set explicitly; a tolerance given to fmi2SetupExperiment does not replace it)",
                self.core.params.tolerance
            ));
        }
        fmi2OK
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        self.set_values("fmi2SetReal", vrs, values, VarType::Real)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        let v: Vec<f64> = values.iter().map(|&x| x as f64).collect();
        self.set_values("fmi2SetInteger", vrs, &v, VarType::Integer)
    }

    fn derivative_variables(
        &self,
        function: &str,
        vrs: &[u32],
        orders: &[i32],
        want: Causality,
    ) -> Result<Vec<&'static Variable>, fmi2Status> {
        let mut out = Vec::with_capacity(vrs.len());
        for (&vr, &order) in vrs.iter().zip(orders) {
            let v = self.lookup(function, vr, VarType::Real)?;
            if v.causality != want {
                return Err(self.error(
                    function,
                    &format!(
                        "variable '{}' (vr {vr}) is not an {}",
                        v.name,
                        want.as_str()
                    ),
                ));
            }
            if order != 1 {
                return Err(self.error(
                    function,
                    &format!(
                        "variable '{}' (vr {vr}): derivative order {order} is not supported (only 1)",
                        v.name
                    ),
                ));
            }
            out.push(v);
        }
        Ok(out)
    }

    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> fmi2Status {
        const F: &str = "fmi2SetRealInputDerivatives";
        if let Err(s) = self.check(Call::SetRealInputDerivatives, F) {
            return s;
        }
        let vars = match self.derivative_variables(F, vrs, orders, Causality::Input) {
            Ok(v) => v,
            Err(s) => return s,
        };
        let mut inputs = self.core.inputs;
        for (v, &d) in vars.iter().zip(values) {
            if !d.is_finite() {
                return self.error(
                    F,
                    &format!(
                        "derivative of '{}' (vr {}) = {d} must be finite",
                        v.name, v.vr
                    ),
                );
            }
            if let Binding::Input(id) = v.binding {
                inputs.set_rate(id, d);
            }
        }
        if let Some(sim) = self.core.sim.as_mut() {
            if inputs != self.core.inputs {
                sim.set_inputs(
                    inputs.speed,
                    inputs.speed_rate,
                    inputs.load,
                    inputs.load_rate,
                );
            }
        }
        self.core.inputs = inputs;
        fmi2OK
    }

    pub fn get_real_output_derivatives(
        &self,
        vrs: &[u32],
        orders: &[i32],
        out: &mut [f64],
    ) -> fmi2Status {
        const F: &str = "fmi2GetRealOutputDerivatives";
        if let Err(s) = self.check(Call::GetRealOutputDerivatives, F) {
            return s;
        }
        let vars = match self.derivative_variables(F, vrs, orders, Causality::Output) {
            Ok(v) => v,
            Err(s) => return s,
        };
        let d = match &self.core.sim {
            Some(sim) => sim.output_derivatives(),
            None => return self.error(F, "no simulation yet"),
        };
        // Admissible but extreme parameters (e.g. a denormal Iz) can overflow a
        // derivative: refuse rather than hand inf/NaN to the importer with fmi2OK.
        for v in &vars {
            if let Binding::Output(id) = v.binding {
                let x = id.pick(&d);
                if !x.is_finite() {
                    return self.error(
                        F,
                        &format!(
                            "the derivative of '{}' (vr {}) is {x} in the current state (overflow); nothing was written",
                            v.name, v.vr
                        ),
                    );
                }
            }
        }
        for (slot, v) in out.iter_mut().zip(&vars) {
            if let Binding::Output(id) = v.binding {
                *slot = id.pick(&d);
            }
        }
        fmi2OK
    }

    pub fn do_step(&mut self, current: f64, step: f64) -> fmi2Status {
        const F: &str = "fmi2DoStep";
        if let Err(s) = self.check(Call::DoStep, F) {
            return s;
        }
        let t = self.core.time;
        if !(step.is_finite() && step > 0.0) {
            return self.error(F, &format!("communicationStepSize = {step} must be > 0"));
        }
        if !(current.is_finite() && (current - t).abs() <= time_tolerance(t)) {
            return self.error(
                F,
                &format!(
                    "currentCommunicationPoint = {current} s does not match the end of the previous step, {t} s"
                ),
            );
        }
        let end = current + step;
        if end <= t {
            return self.error(
                F,
                &format!("step from {current} s by {step} s does not advance past {t} s"),
            );
        }
        if let Some(stop) = self.core.stop_time {
            if end > stop + time_tolerance(stop) {
                return self.error(
                    F,
                    &format!("step to {end} s would pass the stop time {stop} s set in fmi2SetupExperiment"),
                );
            }
        }
        let Some(sim) = self.core.sim.as_mut() else {
            return self.error(F, "no simulation (internal inconsistency)");
        };
        let budget = dostep_evaluation_budget(step);
        match sim.advance_to_within(end, budget) {
            Ok(()) => {
                let i = sim.inputs();
                self.core.inputs.speed = i.speed_at(end);
                self.core.inputs.load = i.load_at(end);
                self.core.time = end;
                self.core.last_successful_time = end;
                fmi2OK
            }
            Err(failure) => {
                let reached = sim.time();
                self.core.last_successful_time = reached;
                self.core.state = FmuState::StepFailed;
                let why = match failure {
                    StepFailure::EvaluationBudget { evaluations, .. } => format!(
                        "work budget of this DoStep exhausted: integration needed more than \
                         {budget} right-hand-side evaluations for a {step} s step (budget \
                         max({DOSTEP_MIN_EVALUATIONS}, {DOSTEP_EVALUATIONS_PER_SECOND:e} per \
                         simulated second)) and stopped at t = {reached} s after {evaluations} \
                         evaluations (stiff or extreme parameters?); the instance stays at \
                         that last accepted point"
                    ),
                    other => other.to_string(),
                };
                self.log(
                    fmi2Discard,
                    &format!(
                        "{F}: step {current} s -> {end} s could not be completed ({why}); \
                         fmi2GetRealStatus(fmi2LastSuccessfulTime) = {reached} s"
                    ),
                );
                fmi2Discard
            }
        }
    }

    pub fn get_status(
        &self,
        function: &str,
        kind: fmi2StatusKind,
    ) -> Result<StatusValue, fmi2Status> {
        self.check(Call::GetStatus, function)?;
        match kind {
            fmi2LastSuccessfulTime => Ok(StatusValue::Real(self.core.last_successful_time)),
            fmi2Terminated => Ok(StatusValue::Boolean(
                self.core.state == FmuState::StepFailed,
            )),
            fmi2DoStepStatus | fmi2PendingStatus => {
                self.log(
                    fmi2Discard,
                    &format!("{function}: status kind {kind} is only defined for asynchronous steps, which this FMU does not run (canRunAsynchronuously = false)"),
                );
                Err(fmi2Discard)
            }
            _ => {
                self.log(
                    fmi2Discard,
                    &format!("{function}: status kind {kind} is not available from this function"),
                );
                Err(fmi2Discard)
            }
        }
    }

    /// A copy of everything (for fmi2GetFMUstate).
    pub fn snapshot(&self) -> Result<Core, fmi2Status> {
        self.check(Call::FmuState, "fmi2GetFMUstate")?;
        Ok(self.core.clone())
    }

    pub fn restore(&mut self, core: &Core) -> fmi2Status {
        if let Err(s) = self.check(Call::FmuState, "fmi2SetFMUstate") {
            return s;
        }
        self.core = core.clone();
        fmi2OK
    }

    pub fn serialize(&self, function: &str, core: &Core) -> Result<Vec<u8>, fmi2Status> {
        self.check(Call::FmuState, function)?;
        Ok(fmu_state::encode(core))
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<Core, fmi2Status> {
        const F: &str = "fmi2DeSerializeFMUstate";
        self.check(Call::FmuState, F)?;
        fmu_state::decode(bytes)
            .map_err(|e| self.error(F, &format!("invalid serialized state: {e}")))
    }
}

/// Value returned by the status getters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StatusValue {
    Real(f64),
    Boolean(bool),
}

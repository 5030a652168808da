//! One FMU instance in safe Rust, generic over the model ([`FmuModel`]): the rules
//! (state machine, argument checks, value references, communication points, logging)
//! written once for FMI 2.0 and FMI 3.0. What differs between the standards (the
//! state-machine table, function names in messages, the FMU-state tag, how a step that
//! cannot be completed is answered) is selected by the instance's [`Api`]; what FMI 3.0
//! adds (the independent variable, input derivatives as variables) is in
//! [`crate::fmi3::instance`].
//!
//! Every method validates all of its arguments before changing anything, so a call that
//! returns `fmi2Error` leaves the instance exactly as it was. Argument and call-sequence
//! errors do not move the instance into the Error state (the importer may carry on or
//! restore a state); a panic caught at the C boundary moves it to Fatal.

#![allow(non_upper_case_globals, non_snake_case)]

use super::fmu_state;
use super::logging::{Category, Logger};
use super::model::{FmuModel, Notes, StepFailed};
use super::state_machine::{allowed_in, allowed_states_in, Api, Call, FmuState};
use super::types::*;
use super::variables::{self, Binding, Causality, VarType, Variability, Variable};
use std::path::PathBuf;

/// Everything an FMU state snapshot holds: all the instance's data except the logger.
#[derive(Debug, Clone)]
pub struct Core<M> {
    pub(crate) state: FmuState,
    pub(crate) start_time: f64,
    pub(crate) stop_time: Option<f64>,
    /// Current communication point.
    pub(crate) time: f64,
    pub(crate) last_successful_time: f64,
    pub(crate) model: M,
}

impl<M> Core<M> {
    pub fn state(&self) -> FmuState {
        self.state
    }
    pub fn start_time(&self) -> f64 {
        self.start_time
    }
    pub fn stop_time(&self) -> Option<f64> {
        self.stop_time
    }
    /// The current communication point.
    pub fn time(&self) -> f64 {
        self.time
    }
    pub fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }
    pub fn model(&self) -> &M {
        &self.model
    }
}

impl<M: FmuModel> Default for Core<M> {
    fn default() -> Self {
        Core {
            state: FmuState::Instantiated,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            last_successful_time: 0.0,
            model: M::default(),
        }
    }
}

/// The first eight bytes of a live instance of model `M`: its state magic and "INST"
/// (FMI 2.0) or "INS3" (FMI 3.0), so that a component of another model or of the other
/// standard (or anything else) is refused, not misread.
fn instance_magic<M: FmuModel>(api: Api) -> u64 {
    magic::<M>(api, *b"INS")
}

/// Model `M`'s state magic, then `kind` and "T" (FMI 2.0) or "3" (FMI 3.0): the first
/// eight bytes of the live objects the C API hands out.
pub(crate) fn magic<M: FmuModel>(api: Api, kind: [u8; 3]) -> u64 {
    let [a, b, c, d] = M::info().state_magic;
    let last = match api {
        Api::Fmi2 => b'T',
        Api::Fmi3 => b'3',
    };
    u64::from_le_bytes([a, b, c, d, kind[0], kind[1], kind[2], last])
}

/// The names a standard gives the functions and arguments the messages mention.
#[derive(Debug)]
pub(crate) struct Names {
    pub set_debug_logging: &'static str,
    /// Where the tolerance, start and stop time are given.
    pub setup_experiment: &'static str,
    pub enter_initialization_mode: &'static str,
    pub exit_initialization_mode: &'static str,
    pub terminate: &'static str,
    pub reset: &'static str,
    pub get_real: &'static str,
    pub get_integer: &'static str,
    pub set_real: &'static str,
    pub set_integer: &'static str,
    pub get_output_derivatives: &'static str,
    pub do_step: &'static str,
    pub get_fmu_state: &'static str,
    pub set_fmu_state: &'static str,
    pub free_fmu_state: &'static str,
    pub serialized_fmu_state_size: &'static str,
    pub serialize_fmu_state: &'static str,
    pub deserialize_fmu_state: &'static str,
    /// The argument holding an FMU state.
    pub fmu_state: &'static str,
    /// Where the importer reads the time a failed step reached.
    pub last_successful_time: &'static str,
    pub real: &'static str,
    pub integer: &'static str,
}

pub(crate) const FMI2_NAMES: Names = Names {
    set_debug_logging: "fmi2SetDebugLogging",
    setup_experiment: "fmi2SetupExperiment",
    enter_initialization_mode: "fmi2EnterInitializationMode",
    exit_initialization_mode: "fmi2ExitInitializationMode",
    terminate: "fmi2Terminate",
    reset: "fmi2Reset",
    get_real: "fmi2GetReal",
    get_integer: "fmi2GetInteger",
    set_real: "fmi2SetReal",
    set_integer: "fmi2SetInteger",
    get_output_derivatives: "fmi2GetRealOutputDerivatives",
    do_step: "fmi2DoStep",
    get_fmu_state: "fmi2GetFMUstate",
    set_fmu_state: "fmi2SetFMUstate",
    free_fmu_state: "fmi2FreeFMUstate",
    serialized_fmu_state_size: "fmi2SerializedFMUstateSize",
    serialize_fmu_state: "fmi2SerializeFMUstate",
    deserialize_fmu_state: "fmi2DeSerializeFMUstate",
    fmu_state: "FMUstate",
    last_successful_time: "fmi2GetRealStatus(fmi2LastSuccessfulTime)",
    real: "Real",
    integer: "Integer",
};

pub(crate) const FMI3_NAMES: Names = Names {
    set_debug_logging: "fmi3SetDebugLogging",
    setup_experiment: "fmi3EnterInitializationMode",
    enter_initialization_mode: "fmi3EnterInitializationMode",
    exit_initialization_mode: "fmi3ExitInitializationMode",
    terminate: "fmi3Terminate",
    reset: "fmi3Reset",
    get_real: "fmi3GetFloat64",
    get_integer: "fmi3GetInt32",
    set_real: "fmi3SetFloat64",
    set_integer: "fmi3SetInt32",
    get_output_derivatives: "fmi3GetOutputDerivatives",
    do_step: "fmi3DoStep",
    get_fmu_state: "fmi3GetFMUState",
    set_fmu_state: "fmi3SetFMUState",
    free_fmu_state: "fmi3FreeFMUState",
    serialized_fmu_state_size: "fmi3SerializedFMUStateSize",
    serialize_fmu_state: "fmi3SerializeFMUState",
    deserialize_fmu_state: "fmi3DeserializeFMUState",
    fmu_state: "FMUState",
    last_successful_time: "lastSuccessfulTime",
    real: "Float64",
    integer: "Int32",
};

pub(crate) fn names(api: Api) -> &'static Names {
    match api {
        Api::Fmi2 => &FMI2_NAMES,
        Api::Fmi3 => &FMI3_NAMES,
    }
}

/// `repr(C)` keeps `magic` at offset 0 (see `glue::StateBox`): validating a component
/// pointer reads only its first 8 bytes.
#[repr(C)]
pub struct Instance<M> {
    magic: u64,
    api: Api,
    name: String,
    pub(crate) logger: Logger,
    /// The decoded `fmuResourceLocation` (kept for logs).
    pub(crate) resource_dir: Option<PathBuf>,
    pub(crate) core: Core<M>,
    /// FMI 3.0 `earlyReturnAllowed`: a step the model can go on from may end early.
    pub(crate) early_return_allowed: bool,
    /// Whether the last DoStep returned early (FMI 3.0 `earlyReturn`).
    pub(crate) returned_early: bool,
}

/// Relative tolerance for comparing communication points.
fn time_tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

/// Runs `f` with [`Notes`] that log to `logger` under `function`'s name; says whether
/// `f` warned.
fn with_notes<R>(logger: &Logger, function: &str, f: impl FnOnce(&Notes) -> R) -> (R, bool) {
    let log = |warning: bool, message: &str| {
        let text = format!("{function}: {message}");
        if warning {
            logger.log(fmi2Warning, Category::StatusWarning, &text);
        } else {
            logger.log(fmi2OK, Category::Events, &text);
        }
    };
    let notes = Notes::new(&log);
    let result = f(&notes);
    (result, notes.warned())
}

/// Values read before the second pass of a get are kept on the stack (no allocation on
/// this hot path) when there are few, as there usually are.
const KEPT: usize = 8;

impl<M> Instance<M> {
    /// Everything an FMU state of this instance holds (read-only: the FMI calls change it).
    pub fn core(&self) -> &Core<M> {
        &self.core
    }

    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// The standard this instance was created through.
    pub fn api(&self) -> Api {
        self.api
    }

    pub(crate) fn names(&self) -> &'static Names {
        names(self.api)
    }

    fn state_name(&self, s: FmuState) -> String {
        self.api.state_name(s)
    }
}

impl<M: FmuModel> Instance<M> {
    /// An FMI 2.0 instance.
    pub fn new(name: &str, logger: Logger, resource_dir: Option<PathBuf>) -> Self {
        Self::new_for(Api::Fmi2, name, logger, resource_dir)
    }

    /// An instance of `api` (the logger should be of the same standard).
    pub fn new_for(api: Api, name: &str, logger: Logger, resource_dir: Option<PathBuf>) -> Self {
        Instance {
            magic: instance_magic::<M>(api),
            api,
            name: name.to_string(),
            logger,
            resource_dir,
            core: Core::default(),
            early_return_allowed: false,
            returned_early: false,
        }
    }

    /// Whether this looks like a live instance made by [`Instance::new`] (of either
    /// standard).
    pub fn is_valid(&self) -> bool {
        self.is_valid_for(Api::Fmi2) || self.is_valid_for(Api::Fmi3)
    }

    /// Whether this looks like a live instance of `api`.
    pub fn is_valid_for(&self, api: Api) -> bool {
        self.magic == instance_magic::<M>(api)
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
        if allowed_in(self.api, call, self.core.state) {
            Ok(())
        } else {
            Err(self.refuse_call(call, function))
        }
    }

    #[cold]
    fn refuse_call(&self, call: Call, function: &str) -> fmi2Status {
        let states: Vec<String> = allowed_states_in(self.api, call)
            .into_iter()
            .map(|s| self.state_name(s))
            .collect();
        let allowed_in = if states.is_empty() {
            "never (no asynchronous steps)".to_string()
        } else {
            states.join(", ")
        };
        self.error(
            function,
            &format!(
                "illegal call sequence: not allowed in state {} (allowed in: {allowed_in})",
                self.state_name(self.core.state)
            ),
        )
    }

    pub fn set_debug_logging(&mut self, on: bool, names: &[&str]) -> fmi2Status {
        let F = self.names().set_debug_logging;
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
        self.apply_setup(F, tolerance, start_time, stop_time)
    }

    /// FMI 3.0's `fmi3EnterInitializationMode`: FMI 2.0's `fmi2SetupExperiment` and
    /// `fmi2EnterInitializationMode` in one call, all arguments checked before anything
    /// changes.
    pub fn enter_initialization_mode_with(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> fmi2Status {
        let F = self.names().enter_initialization_mode;
        if let Err(s) = self.check(Call::EnterInitializationMode, F) {
            return s;
        }
        let status = self.apply_setup(F, tolerance, start_time, stop_time);
        if status == fmi2Error {
            return status;
        }
        self.core.state = FmuState::InitializationMode;
        self.event("entered initialization mode");
        status
    }

    /// Checks and applies the tolerance, start and stop time (the state was checked).
    fn apply_setup(
        &mut self,
        F: &str,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> fmi2Status {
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
        if let Some(tol) = tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return self.error(
                    F,
                    &format!("tolerance {tol} must be a finite number > 0; nothing was changed"),
                );
            }
        }
        let model = &mut self.core.model;
        let ((), warned) = with_notes(&self.logger, F, |notes| {
            model.setup_experiment(tolerance, notes)
        });
        self.core.start_time = start_time;
        self.core.time = start_time;
        self.core.last_successful_time = start_time;
        self.core.stop_time = stop_time;
        if warned {
            fmi2Warning
        } else {
            fmi2OK
        }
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
        let F = self.names().exit_initialization_mode;
        if let Err(s) = self.check(Call::ExitInitializationMode, F) {
            return s;
        }
        let t0 = self.core.start_time;
        match self.core.model.initialize(t0) {
            Ok(()) => {
                self.core.time = t0;
                self.core.last_successful_time = t0;
                self.core.state = FmuState::StepComplete;
                self.event(&format!("initialised at t = {t0} s"));
                fmi2OK
            }
            Err(e) => self.error(F, &e),
        }
    }

    pub fn terminate(&mut self) -> fmi2Status {
        if let Err(s) = self.check(Call::Terminate, self.names().terminate) {
            return s;
        }
        self.core.state = FmuState::Terminated;
        self.event("terminated");
        fmi2OK
    }

    pub fn reset(&mut self) -> fmi2Status {
        if let Err(s) = self.check(Call::Reset, self.names().reset) {
            return s;
        }
        self.core = Core::default();
        self.event("reset to the instantiated state");
        fmi2OK
    }

    #[inline]
    pub(crate) fn lookup(
        &self,
        function: &str,
        vr: u32,
        t: VarType,
    ) -> Result<&'static Variable, fmi2Status> {
        match variables::find(M::variables(), vr) {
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
                    self.type_name(v.var_type),
                    self.type_name(t)
                ),
            ),
            None => self.error(
                function,
                &format!(
                    "unknown value reference {vr} for type {}",
                    self.type_name(t)
                ),
            ),
        }
    }

    /// The standard's name of a type (Real/Float64, Integer/Int32).
    pub(crate) fn type_name(&self, t: VarType) -> &'static str {
        match t {
            VarType::Real => self.names().real,
            VarType::Integer => self.names().integer,
        }
    }

    fn outputs(&self, function: &str) -> Result<M::Outputs, fmi2Status> {
        match self.core.model.outputs(self.core.start_time) {
            Ok(o) => Ok(o),
            Err(e) => Err(self.refuse_outputs(function, &e)),
        }
    }

    #[cold]
    #[inline(never)]
    fn refuse_outputs(&self, function: &str, why: &str) -> fmi2Status {
        self.error(function, why)
    }

    #[inline]
    pub(crate) fn get_values(
        &self,
        function: &str,
        vrs: &[u32],
        out: &mut [f64],
        t: VarType,
    ) -> fmi2Status {
        if let Err(s) = self.check(Call::GetValues, function) {
            return s;
        }
        // The importer's usual call after a step reads outputs only: this path computes
        // them once and indexes them, without the general lookup (which cost as many
        // instructions again as the glue of a step). A reference that is not an output
        // leaves it for the general path, which writes every value again, with the
        // outputs computed here.
        let reads_outputs = t == VarType::Real
            && self.core.model.initialized()
            && vrs
                .first()
                .is_some_and(|&vr| M::real_output_index(vr).is_some());
        if !reads_outputs {
            return self.get_values_by_lookup(function, vrs, out, t, None);
        }
        let outputs = match self.core.model.outputs(self.core.start_time) {
            Ok(o) => o,
            Err(e) => return self.refuse_outputs(function, &e),
        };
        let ordered = outputs.as_ref();
        let all_outputs = out.iter_mut().zip(vrs).all(|(value, &vr)| {
            M::real_output_index(vr)
                .and_then(|i| ordered.get(i))
                .map(|&x| *value = x)
                .is_some()
        });
        if all_outputs {
            fmi2OK
        } else {
            self.get_values_by_lookup(function, vrs, out, t, Some(outputs))
        }
    }

    /// [`Self::get_values`] through the variable table, for any mix of references.
    #[inline(never)]
    fn get_values_by_lookup(
        &self,
        function: &str,
        vrs: &[u32],
        out: &mut [f64],
        t: VarType,
        computed: Option<M::Outputs>,
    ) -> fmi2Status {
        let table = M::variables();
        // First pass: every reference valid, before anything is computed or written.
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
        let outputs = match (computed, need_outputs) {
            (Some(o), _) => Some(o),
            (None, false) => None,
            (None, true) => match self.outputs(function) {
                Ok(o) => Some(o),
                Err(s) => return s,
            },
        };
        let ordered: &[f64] = outputs.as_ref().map_or(&[], |o| o.as_ref());
        let model = &self.core.model;
        for (i, (slot, &vr)) in out.iter_mut().zip(vrs).enumerate() {
            let found = match kept.get(i) {
                Some(v) => *v,
                None => variables::find(table, vr),
            };
            if let Some(v) = found {
                *slot = match v.binding {
                    Binding::Input(i) => model.input(i),
                    Binding::Output(i) => ordered.get(i).copied().unwrap_or(f64::NAN),
                    Binding::Parameter(i) => model.parameter(i),
                };
            }
        }
        fmi2OK
    }

    #[inline]
    pub fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> fmi2Status {
        self.get_values(self.names().get_real, vrs, out, VarType::Real)
    }

    pub fn get_integer(&self, vrs: &[u32], out: &mut [i32]) -> fmi2Status {
        let mut tmp = vec![0.0; vrs.len()];
        let s = self.get_values(self.names().get_integer, vrs, &mut tmp, VarType::Integer);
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
    pub(crate) fn check_settable(&self, function: &str, v: &Variable) -> Result<(), fmi2Status> {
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
                "it is a fixed parameter: settable only before {} (state is {})",
                self.names().exit_initialization_mode,
                self.state_name(state)
            ),
            _ => format!("not settable in state {}", self.state_name(state)),
        };
        Err(self.error(
            function,
            &format!("variable '{}' (vr {}) cannot be set: {why}", v.name, v.vr),
        ))
    }

    pub(crate) fn check_value(
        &self,
        function: &str,
        v: &Variable,
        value: f64,
    ) -> Result<(), fmi2Status> {
        let in_range = v.range.is_none_or(|r| r.contains(value)) && value.is_finite();
        let integral = v.var_type != VarType::Integer || value.fract() == 0.0;
        if in_range && integral {
            return Ok(());
        }
        let extra = if in_range { " (an integer code)" } else { "" };
        Err(self.error(
            function,
            &format!(
                "variable '{}' (vr {}): value {value} is invalid: it must be finite and in {}{extra}; value kept at its previous setting",
                v.name,
                v.vr,
                variables::range_text(v)
            ),
        ))
    }

    /// Whether `value` may be set to `vr` of type `t` now: the variable exists, has the
    /// type, is settable in this state, and the value is in its range.
    pub(crate) fn validate_set(
        &self,
        function: &str,
        vr: u32,
        value: f64,
        t: VarType,
    ) -> Result<&'static Variable, fmi2Status> {
        let v = self.lookup(function, vr, t)?;
        self.check_settable(function, v)?;
        self.check_value(function, v, value)?;
        Ok(v)
    }

    pub(crate) fn set_values(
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
        for (&vr, &value) in vrs.iter().zip(values) {
            if let Err(s) = self.validate_set(function, vr, value, t) {
                return s;
            }
        }
        // Every reference was found above; found again here rather than kept, so that
        // an importer setting its inputs at every step costs no allocation. The model
        // applies the changes together or not at all (its contract), so it is not
        // copied either.
        let table = M::variables();
        let changes = vrs
            .iter()
            .zip(values)
            .filter_map(|(&vr, &value)| variables::find(table, vr).map(|v| (v, value)));
        let initialized = self.core.model.initialized();
        let model = &mut self.core.model;
        let (result, _) = with_notes(&self.logger, function, |notes| {
            model.set_values(changes, initialized, notes)
        });
        match result {
            Ok(()) => fmi2OK,
            Err(e) => self.error(function, &e),
        }
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        self.set_values(self.names().set_real, vrs, values, VarType::Real)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        let v: Vec<f64> = values.iter().map(|&x| x as f64).collect();
        self.set_values(self.names().set_integer, vrs, &v, VarType::Integer)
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
        }
        let derivatives = vars
            .iter()
            .zip(values)
            .filter_map(|(v, &d)| match v.binding {
                Binding::Input(i) => Some((i, d)),
                _ => None,
            });
        match self.core.model.set_input_derivatives(derivatives) {
            Ok(()) => fmi2OK,
            Err(e) => self.error(F, &e),
        }
    }

    pub fn get_real_output_derivatives(
        &self,
        vrs: &[u32],
        orders: &[i32],
        out: &mut [f64],
    ) -> fmi2Status {
        let F = self.names().get_output_derivatives;
        if let Err(s) = self.check(Call::GetRealOutputDerivatives, F) {
            return s;
        }
        let vars = match self.derivative_variables(F, vrs, orders, Causality::Output) {
            Ok(v) => v,
            Err(s) => return s,
        };
        let d = match self.core.model.output_derivatives() {
            Ok(d) => d,
            Err(e) => return self.error(F, &e),
        };
        let d = d.as_ref();
        let value = |v: &Variable| match v.binding {
            Binding::Output(i) => d.get(i).copied().unwrap_or(f64::NAN),
            _ => f64::NAN,
        };
        // Admissible but extreme parameters (e.g. a denormal Iz) can overflow a
        // derivative: refuse rather than hand inf/NaN to the importer with fmi2OK.
        for v in &vars {
            let x = value(v);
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
        for (slot, v) in out.iter_mut().zip(&vars) {
            *slot = value(v);
        }
        fmi2OK
    }

    #[inline]
    pub fn do_step(&mut self, current: f64, step: f64) -> fmi2Status {
        let F = self.names().do_step;
        // A refused call says nothing of an early return either.
        self.returned_early = false;
        if let Err(s) = self.check(Call::DoStep, F) {
            return s;
        }
        // Every step asks these: one branch here, the message worked out (by the same
        // tests, in the same order) only for a step refused.
        let t = self.core.time;
        let end = current + step;
        // Written as comparisons (NaN fails each; t is finite, so an infinite `current`
        // fails the second): is_finite() compiles to integer bit tests.
        let acceptable = step > 0.0
            && step < f64::INFINITY
            && (current - t).abs() <= time_tolerance(t)
            && end < f64::INFINITY
            && end > t
            && self
                .core
                .stop_time
                .is_none_or(|stop| end <= stop + time_tolerance(stop))
            && self.core.model.initialized();
        if !acceptable {
            return self.refuse_step(current, step);
        }
        match self.core.model.do_step(current, step) {
            Ok(()) => {
                self.core.time = end;
                self.core.last_successful_time = end;
                fmi2OK
            }
            Err(failed) => self.step_failed(current, end, failed),
        }
    }

    /// Whether the last DoStep ended early at `last_successful_time`, the instance
    /// there and ready for the next step (FMI 3.0 `earlyReturn`).
    pub fn returned_early(&self) -> bool {
        self.returned_early
    }

    #[cold]
    #[inline(never)]
    fn refuse_step(&self, current: f64, step: f64) -> fmi2Status {
        let F = self.names().do_step;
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
        if !end.is_finite() {
            return self.error(
                F,
                &format!("step from {current} s by {step} s ends at {end} s, which is not a time"),
            );
        }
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
                    &format!(
                        "step to {end} s would pass the stop time {stop} s set in {}",
                        self.names().setup_experiment
                    ),
                );
            }
        }
        self.error(F, "no simulation (internal inconsistency)")
    }

    #[cold]
    #[inline(never)]
    fn step_failed(&mut self, current: f64, end: f64, failed: StepFailed) -> fmi2Status {
        let F = self.names().do_step;
        let reached = failed.reached;
        // An early return must make progress, or an importer that goes on from it loops.
        if failed.resumable && self.early_return_allowed && reached > self.core.time {
            self.core.time = reached;
            self.core.last_successful_time = reached;
            self.returned_early = true;
            self.event(&format!(
                "{F}: step {current} s -> {end} s returned early at {} = {reached} s ({}); \
                 the next step goes on from there",
                self.names().last_successful_time,
                failed.why
            ));
            return fmi2OK;
        }
        self.core.last_successful_time = reached;
        self.core.state = FmuState::StepFailed;
        // FMI 2.0: fmi2Discard, then the status getters answer. FMI 3.0's
        // fmi3Discard means "in the same state as before the call", which an
        // instance at its last accepted point is not: fmi3Error, after which the
        // standard lets the importer restore a saved FMU state (to retry with
        // shorter steps), reset or free the instance.
        let (status, retry) = match self.api {
            Api::Fmi2 => (fmi2Discard, ""),
            Api::Fmi3 => (
                fmi2Error,
                "; the instance stays there (fmi3SetFMUState of a state saved before the step retries it)",
            ),
        };
        self.log(
            status,
            &format!(
                "{F}: step {current} s -> {end} s could not be completed ({}); \
                 {} = {reached} s{retry}",
                failed.why,
                self.names().last_successful_time
            ),
        );
        status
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
    pub fn snapshot(&self) -> Result<Core<M>, fmi2Status> {
        self.check(Call::FmuState, self.names().get_fmu_state)?;
        Ok(self.core.clone())
    }

    pub fn restore(&mut self, core: &Core<M>) -> fmi2Status {
        if let Err(s) = self.check(Call::FmuState, self.names().set_fmu_state) {
            return s;
        }
        self.core = core.clone();
        fmi2OK
    }

    pub fn serialize(&self, function: &str, core: &Core<M>) -> Result<Vec<u8>, fmi2Status> {
        self.check(Call::FmuState, function)?;
        Ok(fmu_state::encode_for(self.api, core))
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<Core<M>, fmi2Status> {
        let F = self.names().deserialize_fmu_state;
        self.check(Call::FmuState, F)?;
        fmu_state::decode_for(self.api, bytes)
            .map_err(|e| self.error(F, &format!("invalid serialized state: {e}")))
    }
}

/// Value returned by the status getters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StatusValue {
    Real(f64),
    Boolean(bool),
}

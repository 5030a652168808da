//! One FMU instance in safe Rust, generic over the model ([`FmuModel`]): the FMI 2.0
//! rules (state machine, argument checks, value references, communication points,
//! logging) written once.
//!
//! Every method validates all of its arguments before changing anything, so a call that
//! returns `fmi2Error` leaves the instance exactly as it was. Argument and call-sequence
//! errors do not move the instance into the Error state (the importer may carry on or
//! restore a state); a panic caught at the C boundary moves it to Fatal.

#![allow(non_upper_case_globals)]

use super::fmu_state;
use super::logging::{Category, Logger};
use super::model::{FmuModel, Notes};
use super::state_machine::{allowed, allowed_states, Call, FmuState};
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

/// The first eight bytes of a live instance of model `M`: its state magic and "INST",
/// so that a component of another model (or anything else) is refused, not misread.
fn instance_magic<M: FmuModel>() -> u64 {
    let [a, b, c, d] = M::info().state_magic;
    u64::from_le_bytes([a, b, c, d, b'I', b'N', b'S', b'T'])
}

/// `repr(C)` keeps `magic` at offset 0 (see `glue::StateBox`): validating a component
/// pointer reads only its first 8 bytes.
#[repr(C)]
pub struct Instance<M> {
    magic: u64,
    name: String,
    pub(crate) logger: Logger,
    /// The decoded `fmuResourceLocation` (kept for logs).
    pub(crate) resource_dir: Option<PathBuf>,
    pub(crate) core: Core<M>,
}

fn state_name(s: FmuState) -> String {
    format!("{s:?}")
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
}

impl<M: FmuModel> Instance<M> {
    pub fn new(name: &str, logger: Logger, resource_dir: Option<PathBuf>) -> Self {
        Instance {
            magic: instance_magic::<M>(),
            name: name.to_string(),
            logger,
            resource_dir,
            core: Core::default(),
        }
    }

    /// Whether this looks like a live instance made by [`Instance::new`].
    pub fn is_valid(&self) -> bool {
        self.magic == instance_magic::<M>()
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
        const F: &str = "fmi2ExitInitializationMode";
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

    #[inline]
    fn lookup(&self, function: &str, vr: u32, t: VarType) -> Result<&'static Variable, fmi2Status> {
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
                    v.var_type.as_str(),
                    t.as_str()
                ),
            ),
            None => self.error(
                function,
                &format!("unknown value reference {vr} for type {}", t.as_str()),
            ),
        }
    }

    #[inline]
    fn outputs(&self, function: &str) -> Result<M::Outputs, fmi2Status> {
        match self.core.model.outputs(self.core.start_time) {
            Ok(o) => Ok(o),
            Err(e) => Err(self.refuse_outputs(function, &e)),
        }
    }

    #[cold]
    fn refuse_outputs(&self, function: &str, why: &str) -> fmi2Status {
        self.error(function, why)
    }

    fn get_values(&self, function: &str, vrs: &[u32], out: &mut [f64], t: VarType) -> fmi2Status {
        if let Err(s) = self.check(Call::GetValues, function) {
            return s;
        }
        let table = M::variables();
        let output_of = |vr: u32| {
            if t == VarType::Real {
                M::real_output_index(vr)
            } else {
                None
            }
        };
        // The importer's usual call after a step reads outputs only: this path computes
        // them once and indexes them, without the general lookup below (which cost as
        // many instructions again as the glue of a step). (A reference that is not an
        // output leaves this path for the general one, which writes every value again,
        // with the outputs computed here.)
        let mut computed = None;
        if self.core.model.initialized() && vrs.first().is_some_and(|&vr| output_of(vr).is_some()) {
            let outputs = match self.outputs(function) {
                Ok(o) => o,
                Err(s) => return s,
            };
            let ordered = outputs.as_ref();
            let all_outputs = out.iter_mut().zip(vrs).all(|(value, &vr)| {
                output_of(vr)
                    .and_then(|i| ordered.get(i))
                    .map(|&x| *value = x)
                    .is_some()
            });
            if all_outputs {
                return fmi2OK;
            }
            computed = Some(outputs);
        }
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
        const F: &str = "fmi2GetRealOutputDerivatives";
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
                    &format!("step to {end} s would pass the stop time {stop} s set in fmi2SetupExperiment"),
                );
            }
        }
        if !self.core.model.initialized() {
            return self.error(F, "no simulation (internal inconsistency)");
        }
        match self.core.model.do_step(current, step) {
            Ok(()) => {
                self.core.time = end;
                self.core.last_successful_time = end;
                fmi2OK
            }
            Err(failed) => {
                let reached = failed.reached;
                self.core.last_successful_time = reached;
                self.core.state = FmuState::StepFailed;
                self.log(
                    fmi2Discard,
                    &format!(
                        "{F}: step {current} s -> {end} s could not be completed ({}); \
                         fmi2GetRealStatus(fmi2LastSuccessfulTime) = {reached} s",
                        failed.why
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
    pub fn snapshot(&self) -> Result<Core<M>, fmi2Status> {
        self.check(Call::FmuState, "fmi2GetFMUstate")?;
        Ok(self.core.clone())
    }

    pub fn restore(&mut self, core: &Core<M>) -> fmi2Status {
        if let Err(s) = self.check(Call::FmuState, "fmi2SetFMUstate") {
            return s;
        }
        self.core = core.clone();
        fmi2OK
    }

    pub fn serialize(&self, function: &str, core: &Core<M>) -> Result<Vec<u8>, fmi2Status> {
        self.check(Call::FmuState, function)?;
        Ok(fmu_state::encode(core))
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<Core<M>, fmi2Status> {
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

//! Every function of `fmi3Functions.h` (75), generic over the model, with the C ABI of
//! `fmi3FunctionTypes.h`; [`crate::export_fmi3!`] exports them for one model under their
//! C names (next to FMI 2.0's in the same library), and [`Fmi3Functions::of`] gathers
//! them in a table.
//!
//! Each body converts pointers to safe values through the helpers FMI 2.0's functions
//! use ([`crate::glue`]), then calls the same [`Instance`] methods inside
//! `catch_unwind`; what FMI 3.0 adds is the `nValues` check of array getters and
//! setters, the merged `fmi3EnterInitializationMode`, the output arguments of
//! `fmi3DoStep`, the dependency functions (answered from
//! [`super::dependencies`], as the model description's `<ModelStructure>`), and the
//! refusals of what this FMU does not provide.
#![allow(non_snake_case, non_upper_case_globals, clippy::missing_safety_doc)]

use super::types::*;
use crate::glue::{
    array_call, c_str, deserialize_fmu_state, free_fmu_state, free_instance, get_fmu_state,
    guarded_in, in_slice, no_variables, out_slice, output_derivatives, serialize_fmu_state,
    serialized_fmu_state_size, set_debug_logging, set_fmu_state,
};
use crate::instance::Instance;
use crate::logging::{self, Category, Logger};
use crate::model::FmuModel;
use crate::state_machine::{Api, Call, FmuState};
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

const API: Api = Api::Fmi3;

/// The `instantiationToken` of model `M`'s FMI 3.0 model description: derived from its
/// variable table like the FMI 2.0 GUID, and different from it (so that an FMI 2.0 GUID
/// is refused by `fmi3InstantiateCoSimulation`, and the other way round).
pub fn instantiation_token<M: FmuModel>() -> String {
    let identifier = format!("{} FMI 3.0", M::info().identifier);
    crate::variables::table_guid(&identifier, M::variables())
}

pub unsafe extern "C" fn fmi3GetVersion<M: FmuModel>() -> *const c_char {
    c"3.0".as_ptr()
}

pub unsafe extern "C" fn fmi3SetDebugLogging<M: FmuModel>(
    instance: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    set_debug_logging::<M>(API, instance, loggingOn, nCategories, categories)
}

/// Logs a refused instantiation (when there is a logger: FMI 3.0 allows NULL) and
/// returns NULL.
unsafe fn refuse_instantiation<M: FmuModel>(
    log: LogMessage,
    env: fmi3InstanceEnvironment,
    function: &str,
    message: &str,
) -> fmi3Instance {
    if let Some(callback) = log {
        logging::send3(
            callback,
            env,
            fmi3Error,
            M::info().log_categories[Category::StatusError as usize].0,
            &format!("{function}: {message}"),
        );
    }
    std::ptr::null_mut()
}

pub unsafe extern "C" fn fmi3InstantiateModelExchange<M: FmuModel>(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: LogMessage,
) -> fmi3Instance {
    catch_unwind(AssertUnwindSafe(|| {
        refuse_instantiation::<M>(
            logMessage,
            instanceEnvironment,
            "fmi3InstantiateModelExchange",
            "this FMU provides Co-Simulation only (no <ModelExchange> element): use fmi3InstantiateCoSimulation",
        )
    }))
    .unwrap_or(std::ptr::null_mut())
}

pub unsafe extern "C" fn fmi3InstantiateScheduledExecution<M: FmuModel>(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: LogMessage,
    _clockUpdate: ClockUpdate,
    _lockPreemption: LockPreemption,
    _unlockPreemption: UnlockPreemption,
) -> fmi3Instance {
    catch_unwind(AssertUnwindSafe(|| {
        refuse_instantiation::<M>(
            logMessage,
            instanceEnvironment,
            "fmi3InstantiateScheduledExecution",
            "this FMU provides Co-Simulation only (no <ScheduledExecution> element): use fmi3InstantiateCoSimulation",
        )
    }))
    .unwrap_or(std::ptr::null_mut())
}

#[allow(clippy::too_many_arguments)]
unsafe fn instantiate_co_simulation<M: FmuModel>(
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    logging_on: bool,
    event_mode_used: bool,
    early_return_allowed: bool,
    n_required: usize,
    env: fmi3InstanceEnvironment,
    log: LogMessage,
) -> fmi3Instance {
    const F: &str = "fmi3InstantiateCoSimulation";
    let fail = |message: &str| refuse_instantiation::<M>(log, env, F, message);
    let name = c_str(instance_name).unwrap_or_default();
    if name.trim().is_empty() {
        return fail("instanceName is NULL, empty or only white space");
    }
    let expected = instantiation_token::<M>();
    match c_str(token) {
        Some(t) if t == expected => {}
        Some(t) => {
            return fail(&format!(
                "instantiationToken '{t}' does not match this FMU's modelDescription.xml instantiationToken '{expected}'"
            ))
        }
        None => return fail(&format!("instantiationToken is NULL (expected '{expected}')")),
    }
    if event_mode_used {
        return fail(
            "eventModeUsed = fmi3True, but this FMU has no Event Mode (hasEventMode = false): instantiate with eventModeUsed = fmi3False",
        );
    }
    if n_required > 0 {
        return fail(&format!(
            "requiredIntermediateVariables lists {n_required} variables, but this FMU provides no intermediate update (providesIntermediateUpdate = false; no variable has intermediateUpdate = true)"
        ));
    }
    let logger = Logger::new_fmi3(log, env, &name, M::info().log_categories, logging_on);
    // FMI 3.0 passes a native path (with a trailing separator), not a URI.
    let resource_dir = c_str(resource_path).map(PathBuf::from);
    let mut inst = Instance::<M>::new_for(API, &name, logger, resource_dir);
    inst.early_return_allowed = early_return_allowed;
    inst.event(&format!(
        "instantiated (resources: {}; earlyReturnAllowed = {early_return_allowed}: a step that runs out of its work budget {})",
        if early_return_allowed { "returns early" } else { "is not completed" },
        inst.resource_dir
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "none".into())
    ));
    Box::into_raw(Box::new(inst)) as fmi3Instance
}

pub unsafe extern "C" fn fmi3InstantiateCoSimulation<M: FmuModel>(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    earlyReturnAllowed: fmi3Boolean,
    _requiredIntermediateVariables: *const fmi3ValueReference,
    nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: LogMessage,
    _intermediateUpdate: IntermediateUpdate,
) -> fmi3Instance {
    catch_unwind(AssertUnwindSafe(|| {
        instantiate_co_simulation::<M>(
            instanceName,
            instantiationToken,
            resourcePath,
            loggingOn,
            eventModeUsed,
            earlyReturnAllowed,
            nRequiredIntermediateVariables,
            instanceEnvironment,
            logMessage,
        )
    }))
    .unwrap_or(std::ptr::null_mut())
}

pub unsafe extern "C" fn fmi3FreeInstance<M: FmuModel>(instance: fmi3Instance) {
    free_instance::<M>(API, instance)
}

pub unsafe extern "C" fn fmi3EnterInitializationMode<M: FmuModel>(
    instance: fmi3Instance,
    toleranceDefined: fmi3Boolean,
    tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    guarded_in::<M>(API, instance, "fmi3EnterInitializationMode", |inst| {
        inst.enter_initialization_mode_with(
            toleranceDefined.then_some(tolerance),
            startTime,
            stopTimeDefined.then_some(stopTime),
        )
    })
}

pub unsafe extern "C" fn fmi3ExitInitializationMode<M: FmuModel>(
    instance: fmi3Instance,
) -> fmi3Status {
    guarded_in::<M>(API, instance, "fmi3ExitInitializationMode", |i| {
        i.exit_initialization_mode()
    })
}

pub unsafe extern "C" fn fmi3Terminate<M: FmuModel>(instance: fmi3Instance) -> fmi3Status {
    guarded_in::<M>(API, instance, "fmi3Terminate", |i| i.terminate())
}

pub unsafe extern "C" fn fmi3Reset<M: FmuModel>(instance: fmi3Instance) -> fmi3Status {
    guarded_in::<M>(API, instance, "fmi3Reset", |i| i.reset())
}

/// Get or set of a type this FMU has variables of: `$slice` makes the values array,
/// `$method` is the [`Instance`] method.
macro_rules! typed {
    ($fname:ident, $ptr:ty, $slice:ident, $method:ident) => {
        pub unsafe extern "C" fn $fname<M: FmuModel>(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: $ptr,
            nValues: usize,
        ) -> fmi3Status {
            let (f, vr, n) = (stringify!($fname), valueReferences, nValueReferences);
            let slice = |n| $slice(values, n);
            array_call::<M, _>(API, f, instance, vr, n, Some(nValues), slice, |i, v, x| {
                i.$method(v, x)
            })
        }
    };
}

typed!(fmi3GetFloat64, *mut fmi3Float64, out_slice, get_float64);
typed!(fmi3GetInt32, *mut fmi3Int32, out_slice, get_integer);
typed!(fmi3SetFloat64, *const fmi3Float64, in_slice, set_float64);
typed!(fmi3SetInt32, *const fmi3Int32, in_slice, set_integer);

/// Get and set of types this FMU has no variables of (FMI 3.0 signatures, with
/// `nValues`): one line per type, its getter, its setter.
macro_rules! no_variables_of {
    ($($get:ident, $set:ident: $t:ty, $type_name:literal;)*) => {
        $(
            no_variables_of!(@one $get, *mut $t, Call::GetValues, $type_name);
            no_variables_of!(@one $set, *const $t, Call::SetValues, $type_name);
        )*
    };
    (@one $fname:ident, $ptr:ty, $call:expr, $type_name:literal) => {
        pub unsafe extern "C" fn $fname<M: FmuModel>(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: $ptr,
            nValues: usize,
        ) -> fmi3Status {
            let (f, vr, n) = (stringify!($fname), valueReferences, nValueReferences);
            let present = !values.is_null();
            no_variables::<M>(API, f, instance, vr, n, present, Some(nValues), $call, $type_name)
        }
    };
}

#[rustfmt::skip]
no_variables_of! {
    fmi3GetFloat32, fmi3SetFloat32: fmi3Float32, "Float32";
    fmi3GetInt8, fmi3SetInt8: fmi3Int8, "Int8";
    fmi3GetUInt8, fmi3SetUInt8: fmi3UInt8, "UInt8";
    fmi3GetInt16, fmi3SetInt16: fmi3Int16, "Int16";
    fmi3GetUInt16, fmi3SetUInt16: fmi3UInt16, "UInt16";
    fmi3GetUInt32, fmi3SetUInt32: fmi3UInt32, "UInt32";
    fmi3GetInt64, fmi3SetInt64: fmi3Int64, "Int64";
    fmi3GetUInt64, fmi3SetUInt64: fmi3UInt64, "UInt64";
    fmi3GetBoolean, fmi3SetBoolean: fmi3Boolean, "Boolean";
    fmi3GetString, fmi3SetString: fmi3String, "String";
}

/// Get/set of Binary variables (with their sizes): this FMU has none.
macro_rules! no_binaries {
    ($fname:ident, $sizes:ty, $values:ty, $call:expr) => {
        pub unsafe extern "C" fn $fname<M: FmuModel>(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            valueSizes: $sizes,
            values: $values,
            nValues: usize,
        ) -> fmi3Status {
            let (f, vr, n) = (stringify!($fname), valueReferences, nValueReferences);
            let present = !valueSizes.is_null() && !values.is_null();
            no_variables::<M>(
                API,
                f,
                instance,
                vr,
                n,
                present,
                Some(nValues),
                $call,
                "Binary",
            )
        }
    };
}

no_binaries!(fmi3GetBinary, *mut usize, *mut fmi3Binary, Call::GetValues);
no_binaries!(
    fmi3SetBinary,
    *const usize,
    *const fmi3Binary,
    Call::SetValues
);

/// A function on clocks (values, intervals, shifts): this FMU has none, so any value
/// reference given is unknown.
macro_rules! no_clocks {
    ($fname:ident, $call:expr, ($($arg:ident: $t:ty),*)) => {
        pub unsafe extern "C" fn $fname<M: FmuModel>(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            $($arg: $t),*
        ) -> fmi3Status {
            let (f, vr, n) = (stringify!($fname), valueReferences, nValueReferences);
            let present = true $(&& !$arg.is_null())*;
            no_variables::<M>(API, f, instance, vr, n, present, None, $call, "Clock")
        }
    };
}

type Counts = *mut fmi3UInt64;
type CountsIn = *const fmi3UInt64;
type Qualifiers = *mut fmi3IntervalQualifier;

no_clocks!(fmi3GetClock, Call::GetValues, (values: *mut fmi3Clock));
no_clocks!(fmi3SetClock, Call::SetValues, (values: *const fmi3Clock));
no_clocks!(fmi3GetIntervalDecimal, Call::GetValues, (intervals: Out, qualifiers: Qualifiers));
no_clocks!(fmi3GetIntervalFraction, Call::GetValues, (counters: Counts, resolutions: Counts, qualifiers: Qualifiers));
no_clocks!(fmi3GetShiftDecimal, Call::GetValues, (shifts: Out));
no_clocks!(fmi3GetShiftFraction, Call::GetValues, (counters: Counts, resolutions: Counts));
no_clocks!(fmi3SetIntervalDecimal, Call::SetValues, (intervals: *const fmi3Float64));
no_clocks!(fmi3SetIntervalFraction, Call::SetValues, (counters: CountsIn, resolutions: CountsIn));
no_clocks!(fmi3SetShiftDecimal, Call::SetValues, (shifts: *const fmi3Float64));
no_clocks!(fmi3SetShiftFraction, Call::SetValues, (counters: CountsIn, resolutions: CountsIn));

/// Functions that are FMI 2.0's with other names: each forwards to the shared
/// function of [`crate::glue`] with FMI 3.0's [`Api`].
macro_rules! forwarded {
    ($($fname:ident($($arg:ident: $t:ty),*) => $shared:ident;)*) => {
        $(
            pub unsafe extern "C" fn $fname<M: FmuModel>(
                instance: fmi3Instance,
                $($arg: $t),*
            ) -> fmi3Status {
                $shared::<M>(API, instance, $($arg),*)
            }
        )*
    };
}

#[rustfmt::skip]
forwarded! {
    fmi3GetFMUState(state: *mut fmi3FMUState) => get_fmu_state;
    fmi3SetFMUState(state: fmi3FMUState) => set_fmu_state;
    fmi3FreeFMUState(state: *mut fmi3FMUState) => free_fmu_state;
    fmi3SerializedFMUStateSize(state: fmi3FMUState, size: *mut usize) => serialized_fmu_state_size;
    fmi3SerializeFMUState(state: fmi3FMUState, bytes: *mut fmi3Byte, size: usize) => serialize_fmu_state;
    fmi3DeserializeFMUState(bytes: *const fmi3Byte, size: usize, state: *mut fmi3FMUState) => deserialize_fmu_state;
}

pub unsafe extern "C" fn fmi3GetOutputDerivatives<M: FmuModel>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    orders: *const fmi3Int32,
    values: *mut fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    let (vr, n) = (valueReferences, nValueReferences);
    output_derivatives::<M>(API, instance, vr, n, orders, values, Some(nValues))
}

pub unsafe extern "C" fn fmi3DoStep<M: FmuModel>(
    instance: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3DoStep";
    guarded_in::<M>(API, instance, F, |inst| {
        for (p, name) in [
            (eventHandlingNeeded.is_null(), "eventHandlingNeeded"),
            (terminateSimulation.is_null(), "terminateSimulation"),
            (earlyReturn.is_null(), "earlyReturn"),
            (lastSuccessfulTime.is_null(), "lastSuccessfulTime"),
        ] {
            if p {
                return inst.error(F, &format!("argument '{name}' is NULL"));
            }
        }
        let status = inst.do_step(currentCommunicationPoint, communicationStepSize);
        // No events (hasEventMode = false); an early return only where the importer
        // allowed it and the model can go on; a step that could not be completed asks
        // the importer to stop (or to restore a state).
        *eventHandlingNeeded = false;
        *earlyReturn = inst.returned_early();
        *terminateSimulation = inst.state() == FmuState::StepFailed;
        *lastSuccessfulTime = inst.core().last_successful_time();
        status
    })
}

/// `fmi3GetNumberOfVariableDependencies`: how many knowns `valueReference` depends on
/// now (initial dependencies before `fmi3ExitInitializationMode`, runtime ones after),
/// as `<ModelStructure>` lists them.
pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies<M: FmuModel>(
    instance: fmi3Instance,
    valueReference: fmi3ValueReference,
    nDependencies: *mut usize,
) -> fmi3Status {
    const F: &str = "fmi3GetNumberOfVariableDependencies";
    guarded_in::<M>(API, instance, F, |inst| {
        if nDependencies.is_null() {
            return inst.error(F, "argument 'nDependencies' is NULL");
        }
        match inst.variable_dependencies(F, valueReference) {
            Ok(d) => {
                *nDependencies = d.independents.len();
                fmi3OK
            }
            Err(s) => s,
        }
    })
}

/// `fmi3GetVariableDependencies`: the knowns `dependent` depends on now, one entry
/// each: element indices 0 (every variable is a scalar), the known's value reference,
/// `fmi3Dependent` (the model description declares no `dependenciesKind`). The buffers
/// must hold at least as many entries as `fmi3GetNumberOfVariableDependencies` gives;
/// that many are written, and nothing when the call is refused.
pub unsafe extern "C" fn fmi3GetVariableDependencies<M: FmuModel>(
    instance: fmi3Instance,
    dependent: fmi3ValueReference,
    elementIndicesOfDependent: *mut usize,
    independents: *mut fmi3ValueReference,
    elementIndicesOfIndependents: *mut usize,
    dependencyKinds: *mut fmi3DependencyKind,
    nDependencies: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetVariableDependencies";
    guarded_in::<M>(API, instance, F, |inst| {
        if nDependencies > 0 {
            for (null, name) in [
                (
                    elementIndicesOfDependent.is_null(),
                    "elementIndicesOfDependent",
                ),
                (independents.is_null(), "independents"),
                (
                    elementIndicesOfIndependents.is_null(),
                    "elementIndicesOfIndependents",
                ),
                (dependencyKinds.is_null(), "dependencyKinds"),
            ] {
                if null {
                    return inst.error(
                        F,
                        &format!("argument '{name}' is NULL but nDependencies = {nDependencies}"),
                    );
                }
            }
        }
        let d = match inst.variable_dependencies(F, dependent) {
            Ok(d) => d,
            Err(s) => return s,
        };
        let n = d.independents.len();
        if nDependencies < n {
            return inst.error(
                F,
                &format!(
                    "nDependencies = {nDependencies} is too small: variable '{}' (vr {dependent}) has {n} dependencies now (ModelStructure/{}; fmi3GetNumberOfVariableDependencies gives the number); nothing was written",
                    d.variable.name,
                    d.phase.element()
                ),
            );
        }
        // Each buffer holds nDependencies >= n entries and is not NULL when n > 0.
        let (Some(of_dependent), Some(knowns), Some(of_knowns), Some(kinds)) = (
            out_slice(elementIndicesOfDependent, n),
            out_slice(independents, n),
            out_slice(elementIndicesOfIndependents, n),
            out_slice(dependencyKinds, n),
        ) else {
            return inst.error(F, "internal inconsistency: a result buffer is NULL");
        };
        of_dependent.fill(0);
        knowns.copy_from_slice(&d.independents);
        of_knowns.fill(0);
        kinds.fill(fmi3Dependent);
        fmi3OK
    })
}

/// Functions of interface types or capabilities this FMU does not provide: each
/// exists (importers resolve every symbol), logs why and returns fmi3Error.
macro_rules! refused {
    ($($fname:ident($($arg:ident: $t:ty),*) => $why:expr;)*) => {
        $(
            #[allow(unused_variables)]
            pub unsafe extern "C" fn $fname<M: FmuModel>(
                instance: fmi3Instance,
                $($arg: $t),*
            ) -> fmi3Status {
                const F: &str = stringify!($fname);
                guarded_in::<M>(API, instance, F, |inst| inst.error(F, $why))
            }
        )*
    };
}

const NO_EVENT_MODE: &str = "not provided: this FMU has no Event Mode (hasEventMode = false); Step Mode follows fmi3ExitInitializationMode";
const NO_CONFIGURATION: &str =
    "not provided: this FMU has no structural parameters, so no Configuration Mode";
const NO_MODEL_EXCHANGE: &str = "not provided: Model Exchange is not an interface type of this FMU (this is a Co-Simulation instance)";
const NO_DIRECTIONAL: &str = "not provided (providesDirectionalDerivatives = false)";
const NO_ADJOINT: &str = "not provided (providesAdjointDerivatives = false)";

type Vr = fmi3ValueReference;
type Vrs = *const fmi3ValueReference;
type Out = *mut fmi3Float64;
type Flag = *mut fmi3Boolean;

#[rustfmt::skip]
refused! {
    fmi3EnterEventMode() => NO_EVENT_MODE;
    fmi3EnterStepMode() => NO_EVENT_MODE;
    fmi3EvaluateDiscreteStates() => NO_EVENT_MODE;
    fmi3UpdateDiscreteStates(needUpdate: Flag, terminate: Flag, nominalsChanged: Flag, valuesChanged: Flag, nextDefined: Flag, next: Out) => NO_EVENT_MODE;
    fmi3EnterConfigurationMode() => NO_CONFIGURATION;
    fmi3ExitConfigurationMode() => NO_CONFIGURATION;
    fmi3GetDirectionalDerivative(unknowns: Vrs, nUnknowns: usize, knowns: Vrs, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: Out, nSensitivity: usize) => NO_DIRECTIONAL;
    fmi3GetAdjointDerivative(unknowns: Vrs, nUnknowns: usize, knowns: Vrs, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: Out, nSensitivity: usize) => NO_ADJOINT;
    fmi3EnterContinuousTimeMode() => NO_MODEL_EXCHANGE;
    fmi3CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint: fmi3Boolean, enterEventMode: Flag, terminate: Flag) => NO_MODEL_EXCHANGE;
    fmi3SetTime(time: fmi3Float64) => NO_MODEL_EXCHANGE;
    fmi3SetContinuousStates(states: *const fmi3Float64, n: usize) => NO_MODEL_EXCHANGE;
    fmi3GetContinuousStateDerivatives(derivatives: Out, n: usize) => NO_MODEL_EXCHANGE;
    fmi3GetEventIndicators(indicators: Out, n: usize) => NO_MODEL_EXCHANGE;
    fmi3GetContinuousStates(states: Out, n: usize) => NO_MODEL_EXCHANGE;
    fmi3GetNominalsOfContinuousStates(nominals: Out, n: usize) => NO_MODEL_EXCHANGE;
    fmi3GetNumberOfEventIndicators(n: *mut usize) => NO_MODEL_EXCHANGE;
    fmi3GetNumberOfContinuousStates(n: *mut usize) => NO_MODEL_EXCHANGE;
    fmi3ActivateModelPartition(clockReference: Vr, activationTime: fmi3Float64) => "not provided: Scheduled Execution is not an interface type of this FMU";
}

/// Calls `$then!` with the 75 functions' C signatures: the one list that
/// [`crate::export_fmi3!`] and [`Fmi3Functions`] are generated from.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_signatures {
    ($then:path, $($extra:tt)*) => {
        $then! {
            ($($extra)*)
            fmi3GetVersion() -> *const ::std::os::raw::c_char;
            fmi3SetDebugLogging(instance: $crate::fmi3::types::fmi3Instance, loggingOn: $crate::fmi3::types::fmi3Boolean, nCategories: usize, categories: *const $crate::fmi3::types::fmi3String) -> $crate::fmi3::types::fmi3Status;
            fmi3InstantiateModelExchange(instanceName: $crate::fmi3::types::fmi3String, instantiationToken: $crate::fmi3::types::fmi3String, resourcePath: $crate::fmi3::types::fmi3String, visible: $crate::fmi3::types::fmi3Boolean, loggingOn: $crate::fmi3::types::fmi3Boolean, instanceEnvironment: $crate::fmi3::types::fmi3InstanceEnvironment, logMessage: $crate::fmi3::types::LogMessage) -> $crate::fmi3::types::fmi3Instance;
            fmi3InstantiateCoSimulation(instanceName: $crate::fmi3::types::fmi3String, instantiationToken: $crate::fmi3::types::fmi3String, resourcePath: $crate::fmi3::types::fmi3String, visible: $crate::fmi3::types::fmi3Boolean, loggingOn: $crate::fmi3::types::fmi3Boolean, eventModeUsed: $crate::fmi3::types::fmi3Boolean, earlyReturnAllowed: $crate::fmi3::types::fmi3Boolean, requiredIntermediateVariables: *const $crate::fmi3::types::fmi3ValueReference, nRequiredIntermediateVariables: usize, instanceEnvironment: $crate::fmi3::types::fmi3InstanceEnvironment, logMessage: $crate::fmi3::types::LogMessage, intermediateUpdate: $crate::fmi3::types::IntermediateUpdate) -> $crate::fmi3::types::fmi3Instance;
            fmi3InstantiateScheduledExecution(instanceName: $crate::fmi3::types::fmi3String, instantiationToken: $crate::fmi3::types::fmi3String, resourcePath: $crate::fmi3::types::fmi3String, visible: $crate::fmi3::types::fmi3Boolean, loggingOn: $crate::fmi3::types::fmi3Boolean, instanceEnvironment: $crate::fmi3::types::fmi3InstanceEnvironment, logMessage: $crate::fmi3::types::LogMessage, clockUpdate: $crate::fmi3::types::ClockUpdate, lockPreemption: $crate::fmi3::types::LockPreemption, unlockPreemption: $crate::fmi3::types::UnlockPreemption) -> $crate::fmi3::types::fmi3Instance;
            fmi3FreeInstance(instance: $crate::fmi3::types::fmi3Instance) -> ();
            fmi3EnterInitializationMode(instance: $crate::fmi3::types::fmi3Instance, toleranceDefined: $crate::fmi3::types::fmi3Boolean, tolerance: $crate::fmi3::types::fmi3Float64, startTime: $crate::fmi3::types::fmi3Float64, stopTimeDefined: $crate::fmi3::types::fmi3Boolean, stopTime: $crate::fmi3::types::fmi3Float64) -> $crate::fmi3::types::fmi3Status;
            fmi3ExitInitializationMode(instance: $crate::fmi3::types::fmi3Instance) -> $crate::fmi3::types::fmi3Status;
            fmi3EnterEventMode(instance: $crate::fmi3::types::fmi3Instance) -> $crate::fmi3::types::fmi3Status;
            fmi3Terminate(instance: $crate::fmi3::types::fmi3Instance) -> $crate::fmi3::types::fmi3Status;
            fmi3Reset(instance: $crate::fmi3::types::fmi3Instance) -> $crate::fmi3::types::fmi3Status;
            fmi3GetFloat32(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::fmi3::types::fmi3Float32, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetFloat64(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::fmi3::types::fmi3Float64, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetInt8(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::fmi3::types::fmi3Int8, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetUInt8(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::fmi3::types::fmi3UInt8, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetInt16(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::fmi3::types::fmi3Int16, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetUInt16(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::fmi3::types::fmi3UInt16, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetInt32(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::fmi3::types::fmi3Int32, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetUInt32(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::fmi3::types::fmi3UInt32, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetInt64(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::fmi3::types::fmi3Int64, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetUInt64(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::fmi3::types::fmi3UInt64, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetBoolean(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::fmi3::types::fmi3Boolean, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetString(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::fmi3::types::fmi3String, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetBinary(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, valueSizes: *mut usize, values: *mut $crate::fmi3::types::fmi3Binary, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetClock(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::fmi3::types::fmi3Clock) -> $crate::fmi3::types::fmi3Status;
            fmi3SetFloat32(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::fmi3::types::fmi3Float32, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SetFloat64(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::fmi3::types::fmi3Float64, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SetInt8(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::fmi3::types::fmi3Int8, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SetUInt8(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::fmi3::types::fmi3UInt8, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SetInt16(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::fmi3::types::fmi3Int16, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SetUInt16(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::fmi3::types::fmi3UInt16, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SetInt32(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::fmi3::types::fmi3Int32, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SetUInt32(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::fmi3::types::fmi3UInt32, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SetInt64(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::fmi3::types::fmi3Int64, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SetUInt64(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::fmi3::types::fmi3UInt64, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SetBoolean(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::fmi3::types::fmi3Boolean, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SetString(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::fmi3::types::fmi3String, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SetBinary(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, valueSizes: *const usize, values: *const $crate::fmi3::types::fmi3Binary, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SetClock(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, values: *const $crate::fmi3::types::fmi3Clock) -> $crate::fmi3::types::fmi3Status;
            fmi3GetNumberOfVariableDependencies(instance: $crate::fmi3::types::fmi3Instance, valueReference: $crate::fmi3::types::fmi3ValueReference, nDependencies: *mut usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetVariableDependencies(instance: $crate::fmi3::types::fmi3Instance, dependent: $crate::fmi3::types::fmi3ValueReference, elementIndicesOfDependent: *mut usize, independents: *mut $crate::fmi3::types::fmi3ValueReference, elementIndicesOfIndependents: *mut usize, dependencyKinds: *mut $crate::fmi3::types::fmi3DependencyKind, nDependencies: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetFMUState(instance: $crate::fmi3::types::fmi3Instance, FMUState: *mut $crate::fmi3::types::fmi3FMUState) -> $crate::fmi3::types::fmi3Status;
            fmi3SetFMUState(instance: $crate::fmi3::types::fmi3Instance, FMUState: $crate::fmi3::types::fmi3FMUState) -> $crate::fmi3::types::fmi3Status;
            fmi3FreeFMUState(instance: $crate::fmi3::types::fmi3Instance, FMUState: *mut $crate::fmi3::types::fmi3FMUState) -> $crate::fmi3::types::fmi3Status;
            fmi3SerializedFMUStateSize(instance: $crate::fmi3::types::fmi3Instance, FMUState: $crate::fmi3::types::fmi3FMUState, size: *mut usize) -> $crate::fmi3::types::fmi3Status;
            fmi3SerializeFMUState(instance: $crate::fmi3::types::fmi3Instance, FMUState: $crate::fmi3::types::fmi3FMUState, serializedState: *mut $crate::fmi3::types::fmi3Byte, size: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3DeserializeFMUState(instance: $crate::fmi3::types::fmi3Instance, serializedState: *const $crate::fmi3::types::fmi3Byte, size: usize, FMUState: *mut $crate::fmi3::types::fmi3FMUState) -> $crate::fmi3::types::fmi3Status;
            fmi3GetDirectionalDerivative(instance: $crate::fmi3::types::fmi3Instance, unknowns: *const $crate::fmi3::types::fmi3ValueReference, nUnknowns: usize, knowns: *const $crate::fmi3::types::fmi3ValueReference, nKnowns: usize, seed: *const $crate::fmi3::types::fmi3Float64, nSeed: usize, sensitivity: *mut $crate::fmi3::types::fmi3Float64, nSensitivity: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetAdjointDerivative(instance: $crate::fmi3::types::fmi3Instance, unknowns: *const $crate::fmi3::types::fmi3ValueReference, nUnknowns: usize, knowns: *const $crate::fmi3::types::fmi3ValueReference, nKnowns: usize, seed: *const $crate::fmi3::types::fmi3Float64, nSeed: usize, sensitivity: *mut $crate::fmi3::types::fmi3Float64, nSensitivity: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3EnterConfigurationMode(instance: $crate::fmi3::types::fmi3Instance) -> $crate::fmi3::types::fmi3Status;
            fmi3ExitConfigurationMode(instance: $crate::fmi3::types::fmi3Instance) -> $crate::fmi3::types::fmi3Status;
            fmi3GetIntervalDecimal(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, intervals: *mut $crate::fmi3::types::fmi3Float64, qualifiers: *mut $crate::fmi3::types::fmi3IntervalQualifier) -> $crate::fmi3::types::fmi3Status;
            fmi3GetIntervalFraction(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, counters: *mut $crate::fmi3::types::fmi3UInt64, resolutions: *mut $crate::fmi3::types::fmi3UInt64, qualifiers: *mut $crate::fmi3::types::fmi3IntervalQualifier) -> $crate::fmi3::types::fmi3Status;
            fmi3GetShiftDecimal(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, shifts: *mut $crate::fmi3::types::fmi3Float64) -> $crate::fmi3::types::fmi3Status;
            fmi3GetShiftFraction(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, counters: *mut $crate::fmi3::types::fmi3UInt64, resolutions: *mut $crate::fmi3::types::fmi3UInt64) -> $crate::fmi3::types::fmi3Status;
            fmi3SetIntervalDecimal(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, intervals: *const $crate::fmi3::types::fmi3Float64) -> $crate::fmi3::types::fmi3Status;
            fmi3SetIntervalFraction(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, counters: *const $crate::fmi3::types::fmi3UInt64, resolutions: *const $crate::fmi3::types::fmi3UInt64) -> $crate::fmi3::types::fmi3Status;
            fmi3SetShiftDecimal(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, shifts: *const $crate::fmi3::types::fmi3Float64) -> $crate::fmi3::types::fmi3Status;
            fmi3SetShiftFraction(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, counters: *const $crate::fmi3::types::fmi3UInt64, resolutions: *const $crate::fmi3::types::fmi3UInt64) -> $crate::fmi3::types::fmi3Status;
            fmi3EvaluateDiscreteStates(instance: $crate::fmi3::types::fmi3Instance) -> $crate::fmi3::types::fmi3Status;
            fmi3UpdateDiscreteStates(instance: $crate::fmi3::types::fmi3Instance, discreteStatesNeedUpdate: *mut $crate::fmi3::types::fmi3Boolean, terminateSimulation: *mut $crate::fmi3::types::fmi3Boolean, nominalsOfContinuousStatesChanged: *mut $crate::fmi3::types::fmi3Boolean, valuesOfContinuousStatesChanged: *mut $crate::fmi3::types::fmi3Boolean, nextEventTimeDefined: *mut $crate::fmi3::types::fmi3Boolean, nextEventTime: *mut $crate::fmi3::types::fmi3Float64) -> $crate::fmi3::types::fmi3Status;
            fmi3EnterContinuousTimeMode(instance: $crate::fmi3::types::fmi3Instance) -> $crate::fmi3::types::fmi3Status;
            fmi3CompletedIntegratorStep(instance: $crate::fmi3::types::fmi3Instance, noSetFMUStatePriorToCurrentPoint: $crate::fmi3::types::fmi3Boolean, enterEventMode: *mut $crate::fmi3::types::fmi3Boolean, terminateSimulation: *mut $crate::fmi3::types::fmi3Boolean) -> $crate::fmi3::types::fmi3Status;
            fmi3SetTime(instance: $crate::fmi3::types::fmi3Instance, time: $crate::fmi3::types::fmi3Float64) -> $crate::fmi3::types::fmi3Status;
            fmi3SetContinuousStates(instance: $crate::fmi3::types::fmi3Instance, continuousStates: *const $crate::fmi3::types::fmi3Float64, nContinuousStates: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetContinuousStateDerivatives(instance: $crate::fmi3::types::fmi3Instance, derivatives: *mut $crate::fmi3::types::fmi3Float64, nContinuousStates: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetEventIndicators(instance: $crate::fmi3::types::fmi3Instance, eventIndicators: *mut $crate::fmi3::types::fmi3Float64, nEventIndicators: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetContinuousStates(instance: $crate::fmi3::types::fmi3Instance, continuousStates: *mut $crate::fmi3::types::fmi3Float64, nContinuousStates: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetNominalsOfContinuousStates(instance: $crate::fmi3::types::fmi3Instance, nominals: *mut $crate::fmi3::types::fmi3Float64, nContinuousStates: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetNumberOfEventIndicators(instance: $crate::fmi3::types::fmi3Instance, nEventIndicators: *mut usize) -> $crate::fmi3::types::fmi3Status;
            fmi3GetNumberOfContinuousStates(instance: $crate::fmi3::types::fmi3Instance, nContinuousStates: *mut usize) -> $crate::fmi3::types::fmi3Status;
            fmi3EnterStepMode(instance: $crate::fmi3::types::fmi3Instance) -> $crate::fmi3::types::fmi3Status;
            fmi3GetOutputDerivatives(instance: $crate::fmi3::types::fmi3Instance, valueReferences: *const $crate::fmi3::types::fmi3ValueReference, nValueReferences: usize, orders: *const $crate::fmi3::types::fmi3Int32, values: *mut $crate::fmi3::types::fmi3Float64, nValues: usize) -> $crate::fmi3::types::fmi3Status;
            fmi3DoStep(instance: $crate::fmi3::types::fmi3Instance, currentCommunicationPoint: $crate::fmi3::types::fmi3Float64, communicationStepSize: $crate::fmi3::types::fmi3Float64, noSetFMUStatePriorToCurrentPoint: $crate::fmi3::types::fmi3Boolean, eventHandlingNeeded: *mut $crate::fmi3::types::fmi3Boolean, terminateSimulation: *mut $crate::fmi3::types::fmi3Boolean, earlyReturn: *mut $crate::fmi3::types::fmi3Boolean, lastSuccessfulTime: *mut $crate::fmi3::types::fmi3Float64) -> $crate::fmi3::types::fmi3Status;
            fmi3ActivateModelPartition(instance: $crate::fmi3::types::fmi3Instance, clockReference: $crate::fmi3::types::fmi3ValueReference, activationTime: $crate::fmi3::types::fmi3Float64) -> $crate::fmi3::types::fmi3Status;
        }
    };
}

/// Exports the 75 FMI 3.0 functions of `$model` (an
/// [`FmuModel`](crate::model::FmuModel)) under their C names, from the module it is
/// invoked in (the same library may export FMI 2.0's with `export_fmi2!`). (Feature
/// `fmi3`.)
#[cfg(feature = "fmi3")]
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        $crate::fmi3_signatures!(
            $crate::__fmi_export_each,
            $model,
            glue3,
            Fmi3Functions,
            exported_functions3
        );
    };
}

crate::fmi3_signatures!(
    crate::__fmi_table,
    Fmi3Functions,
    "The 75 FMI 3.0 functions of one model, as function pointers: how a master that \
     loads a library sees them, and how the tests drive a model that is not exported."
);

/// The names of the 75 functions of `fmi3Functions.h` [`crate::export_fmi3!`] exports.
pub const FMI3_FUNCTIONS: [&str; 75] = [
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

//! The 34 FMI 2.0 Co-Simulation functions with the C ABI of `fmi2Functions.h`, generic
//! over the model; [`crate::export_fmi2!`] exports them for one model under their C
//! names, and [`Fmi2Functions::of`] gathers them in a table (for a second model in the
//! same process, as the tests have).
//!
//! Each body converts pointers to safe values (refusing NULL where the standard requires
//! a value), then calls [`Instance`] inside `catch_unwind`: a panic never crosses the C
//! boundary; it is logged and answered with `fmi2Fatal` (the instance enters Fatal).
//!
//! The functions are `unsafe extern "C"`: the caller promises the pointers it passes are
//! valid for the given lengths, as the FMI standard requires of importers.
//!
//! The FMI 3.0 functions ([`crate::fmi3::glue`]) are thin wrappers over the same helpers
//! (`guarded_in`, the array checks, the FMU-state functions), passed their [`Api`].
#![allow(non_snake_case, non_upper_case_globals, clippy::missing_safety_doc)]

use super::instance::{Core, Instance, StatusValue};
use super::logging::{self, Logger};
use super::model::FmuModel;
use super::state_machine::{Api, Call, FmuState};
use super::types::*;
use std::ffi::CStr;
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

/// The first eight bytes of a live FMU state of model `M`: its state magic and "STAT"
/// (FMI 2.0) or "STA3" (FMI 3.0).
fn state_magic<M: FmuModel>(api: Api) -> u64 {
    crate::instance::magic::<M>(api, *b"STA")
}

fn other(api: Api) -> Api {
    match api {
        Api::Fmi2 => Api::Fmi3,
        Api::Fmi3 => Api::Fmi2,
    }
}

/// What an `fmi2FMUstate` points to. `repr(C)` keeps `magic` at offset 0, so checking a
/// pointer that is not one of ours reads only its first 8 bytes (with Rust's layout the
/// magic sat after the 600-byte core, and the check read far past a smaller object).
#[repr(C)]
struct StateBox<M> {
    magic: u64,
    core: Core<M>,
}

unsafe fn instance<'a, M: FmuModel>(api: Api, c: fmi2Component) -> Option<&'a mut Instance<M>> {
    if c.is_null() {
        return None;
    }
    let inst = &mut *(c as *mut Instance<M>);
    inst.is_valid_for(api).then_some(inst)
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// Runs `f` on the FMI 2.0 instance behind `c`, guarded against panics.
#[inline(always)]
pub(crate) unsafe fn guarded<M: FmuModel>(
    c: fmi2Component,
    function: &str,
    f: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    guarded_in(Api::Fmi2, c, function, f)
}

/// Runs `f` on the instance of `api` behind `c`, guarded against panics (anything else
/// behind `c`, an instance of the other standard included, is refused with fmi2Error).
/// Inlined into each exported function: one call frame between the importer and the
/// instance, not three.
#[inline(always)]
pub(crate) unsafe fn guarded_in<M: FmuModel>(
    api: Api,
    c: fmi2Component,
    function: &str,
    f: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    let Some(inst) = instance::<M>(api, c) else {
        return fmi2Error;
    };
    let ptr: *mut Instance<M> = inst;
    match catch_unwind(AssertUnwindSafe(|| f(&mut *ptr))) {
        Ok(s) => s,
        Err(payload) => report_panic(ptr, function, payload),
    }
}

#[cold]
#[inline(never)]
unsafe fn report_panic<M: FmuModel>(
    ptr: *mut Instance<M>,
    function: &str,
    payload: Box<dyn std::any::Any + Send>,
) -> fmi2Status {
    let text = panic_text(payload.as_ref());
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let inst = &mut *ptr;
        inst.core.state = FmuState::Fatal;
        inst.log(fmi2Fatal, &format!("{function}: internal error: {text}"));
    }));
    fmi2Fatal
}

pub(crate) unsafe fn in_slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts(p, n))
    }
}

pub(crate) unsafe fn out_slice<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(p, n))
    }
}

pub(crate) fn null_array<M: FmuModel>(
    inst: &Instance<M>,
    function: &str,
    what: &str,
    n: usize,
) -> fmi2Status {
    inst.error(
        function,
        &format!("argument '{what}' is NULL but nvr = {n}"),
    )
}

pub(crate) unsafe fn c_str(p: fmi2String) -> Option<String> {
    if p.is_null() {
        None
    } else {
        Some(CStr::from_ptr(p).to_string_lossy().into_owned())
    }
}

/// Decodes an `fmuResourceLocation` URI (`file:///path`, `file:/path`,
/// `file://localhost/path`, percent-encoded) into a path.
pub fn resource_path(uri: &str) -> Result<PathBuf, String> {
    let (scheme, rest) = uri
        .split_once(':')
        .ok_or_else(|| format!("'{uri}' is not a URI"))?;
    if !scheme.eq_ignore_ascii_case("file") {
        return Err(format!("'{uri}': only file: URIs are supported"));
    }
    let rest = rest.split(['?', '#']).next().unwrap_or("");
    let path = if let Some(after) = rest.strip_prefix("//") {
        let (authority, path) = match after.find('/') {
            Some(i) => after.split_at(i),
            None => (after, ""),
        };
        if !(authority.is_empty() || authority.eq_ignore_ascii_case("localhost")) {
            return Err(format!("'{uri}': host '{authority}' is not local"));
        }
        path
    } else {
        rest
    };
    if !path.starts_with('/') {
        return Err(format!("'{uri}': the path is not absolute"));
    }
    let raw = path.as_bytes();
    let mut bytes = Vec::with_capacity(raw.len());
    let mut i = 0;
    while i < raw.len() {
        if raw[i] == b'%' {
            let hex = raw
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("'{uri}': invalid percent-encoding at byte {i}"))?;
            bytes.push(hex);
            i += 3;
        } else {
            bytes.push(raw[i]);
            i += 1;
        }
    }
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStringExt;
        Ok(PathBuf::from(std::ffi::OsString::from_vec(bytes)))
    }
    #[cfg(not(unix))]
    {
        let text = String::from_utf8(bytes).map_err(|_| format!("'{uri}': path is not UTF-8"))?;
        // file:///C:/dir -> C:/dir
        let text = match text.as_bytes() {
            [b'/', d, b':', ..] if d.is_ascii_alphabetic() => text[1..].to_string(),
            _ => text,
        };
        Ok(PathBuf::from(text))
    }
}

pub unsafe extern "C" fn fmi2GetTypesPlatform<M: FmuModel>() -> *const c_char {
    c"default".as_ptr()
}

pub unsafe extern "C" fn fmi2GetVersion<M: FmuModel>() -> *const c_char {
    c"2.0".as_ptr()
}

pub unsafe extern "C" fn fmi2SetDebugLogging<M: FmuModel>(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    set_debug_logging::<M>(
        Api::Fmi2,
        c,
        loggingOn != fmi2False,
        nCategories,
        categories,
    )
}

/// `fmi2SetDebugLogging` / `fmi3SetDebugLogging`.
pub(crate) unsafe fn set_debug_logging<M: FmuModel>(
    api: Api,
    c: fmi2Component,
    logging_on: bool,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let F = crate::instance::names(api).set_debug_logging;
    guarded_in::<M>(api, c, F, |inst| {
        let Some(cats) = in_slice(categories, nCategories) else {
            return inst.error(
                F,
                &format!("argument 'categories' is NULL but nCategories = {nCategories}"),
            );
        };
        let mut names = Vec::with_capacity(cats.len());
        for (i, &p) in cats.iter().enumerate() {
            match c_str(p) {
                Some(s) => names.push(s),
                None => return inst.error(F, &format!("categories[{i}] is NULL")),
            }
        }
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        inst.set_debug_logging(logging_on, &refs)
    })
}

unsafe fn instantiate<M: FmuModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    let functions = &*functions;
    let Some(callback) = functions.logger else {
        return std::ptr::null_mut();
    };
    let env = functions.componentEnvironment;
    let name = c_str(instance_name).unwrap_or_default();
    let fail = |message: &str| {
        logging::send(
            callback,
            env,
            &logging::c_string(&name),
            fmi2Error,
            M::info().log_categories[logging::Category::StatusError as usize].0,
            &format!("fmi2Instantiate: {message}"),
        );
        std::ptr::null_mut()
    };
    if name.is_empty() {
        return fail("instanceName is NULL or empty");
    }
    if fmu_type != fmi2CoSimulation {
        return fail(&format!(
            "fmuType = {fmu_type} is not supported: this FMU implements only fmi2CoSimulation ({fmi2CoSimulation})"
        ));
    }
    let expected = M::guid();
    match c_str(guid) {
        Some(g) if g == expected => {}
        Some(g) => {
            return fail(&format!(
                "GUID '{g}' does not match this FMU's modelDescription.xml GUID '{expected}'"
            ))
        }
        None => return fail(&format!("fmuGUID is NULL (expected '{expected}')")),
    }
    let logger = Logger::new(
        callback,
        env,
        &name,
        M::info().log_categories,
        logging_on != fmi2False,
    );
    let resource_dir = match c_str(resource_location) {
        None => None,
        Some(uri) => match resource_path(&uri) {
            Ok(p) => Some(p),
            Err(e) => {
                logger.log(
                    fmi2Warning,
                    logging::Category::StatusWarning,
                    &format!("fmi2Instantiate: fmuResourceLocation ignored: {e}"),
                );
                None
            }
        },
    };
    let inst = Instance::<M>::new(&name, logger, resource_dir);
    inst.event(&format!(
        "instantiated (resources: {})",
        inst.resource_dir
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "none".into())
    ));
    Box::into_raw(Box::new(inst)) as fmi2Component
}

pub unsafe extern "C" fn fmi2Instantiate<M: FmuModel>(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    catch_unwind(AssertUnwindSafe(|| {
        instantiate::<M>(
            instanceName,
            fmuType,
            fmuGUID,
            fmuResourceLocation,
            functions,
            loggingOn,
        )
    }))
    .unwrap_or(std::ptr::null_mut())
}

pub unsafe extern "C" fn fmi2FreeInstance<M: FmuModel>(c: fmi2Component) {
    free_instance::<M>(Api::Fmi2, c)
}

/// `fmi2FreeInstance` / `fmi3FreeInstance`: anything but a live instance of `api` is
/// ignored.
pub(crate) unsafe fn free_instance<M: FmuModel>(api: Api, c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if let Some(inst) = instance::<M>(api, c) {
            inst.invalidate();
            drop(Box::from_raw(c as *mut Instance<M>));
        }
    }));
}

pub unsafe extern "C" fn fmi2SetupExperiment<M: FmuModel>(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    guarded::<M>(c, "fmi2SetupExperiment", |inst| {
        inst.setup_experiment(
            (toleranceDefined != fmi2False).then_some(tolerance),
            startTime,
            (stopTimeDefined != fmi2False).then_some(stopTime),
        )
    })
}

pub unsafe extern "C" fn fmi2EnterInitializationMode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    guarded::<M>(c, "fmi2EnterInitializationMode", |i| {
        i.enter_initialization_mode()
    })
}

pub unsafe extern "C" fn fmi2ExitInitializationMode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    guarded::<M>(c, "fmi2ExitInitializationMode", |i| {
        i.exit_initialization_mode()
    })
}

pub unsafe extern "C" fn fmi2Terminate<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    guarded::<M>(c, "fmi2Terminate", |i| i.terminate())
}

pub unsafe extern "C" fn fmi2Reset<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    guarded::<M>(c, "fmi2Reset", |i| i.reset())
}

/// FMI 3.0 passes the length of the values array too: every variable of this FMU is a
/// scalar, so it must equal the number of value references (checked before either
/// array is read).
#[inline]
pub(crate) fn check_n_values<M: FmuModel>(
    inst: &Instance<M>,
    F: &str,
    nvr: usize,
    n_values: Option<usize>,
) -> Result<(), fmi2Status> {
    match n_values {
        Some(n) if n != nvr => Err(refuse_n_values(inst, F, nvr, n)),
        _ => Ok(()),
    }
}

#[cold]
#[inline(never)]
fn refuse_n_values<M: FmuModel>(inst: &Instance<M>, F: &str, nvr: usize, n: usize) -> fmi2Status {
    inst.error(
        F,
        &format!(
            "nValues = {n} but nValueReferences = {nvr}: every variable of this FMU is a scalar, so they must be equal"
        ),
    )
}

/// A get or set of `nvr` values (`n_values`: FMI 3.0's array length): the count and
/// the reference array checked, the values array made by `values` (None: NULL), then
/// `call` on the instance.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) unsafe fn array_call<M: FmuModel, S>(
    api: Api,
    F: &str,
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    n_values: Option<usize>,
    values: impl FnOnce(usize) -> Option<S>,
    call: impl FnOnce(&mut Instance<M>, &[u32], S) -> fmi2Status,
) -> fmi2Status {
    guarded_in::<M>(api, c, F, |inst| {
        if let Err(s) = check_n_values(inst, F, nvr, n_values) {
            return s;
        }
        let Some(vrs) = in_slice(vr, nvr) else {
            return null_array(inst, F, "vr", nvr);
        };
        let Some(values) = values(nvr) else {
            return null_array(inst, F, "value", nvr);
        };
        call(inst, vrs, values)
    })
}

macro_rules! getter {
    ($fname:ident, $t:ty, $method:ident) => {
        #[inline]
        pub unsafe extern "C" fn $fname<M: FmuModel>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $t,
        ) -> fmi2Status {
            let f = stringify!($fname);
            let out = |n| out_slice(value, n);
            array_call::<M, _>(Api::Fmi2, f, c, vr, nvr, None, out, |i, v, o| {
                i.$method(v, o)
            })
        }
    };
}

macro_rules! setter {
    ($fname:ident, $t:ty, $method:ident) => {
        pub unsafe extern "C" fn $fname<M: FmuModel>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $t,
        ) -> fmi2Status {
            let f = stringify!($fname);
            let values = |n| in_slice(value, n);
            array_call::<M, _>(Api::Fmi2, f, c, vr, nvr, None, values, |i, v, x| {
                i.$method(v, x)
            })
        }
    };
}

getter!(fmi2GetReal, fmi2Real, get_real);
getter!(fmi2GetInteger, fmi2Integer, get_integer);
setter!(fmi2SetReal, fmi2Real, set_real);
setter!(fmi2SetInteger, fmi2Integer, set_integer);

/// Get/set of a type this FMU has no variables of: argument checks (`values`: whether
/// the values array is there; `n_values`: FMI 3.0's array length), then "unknown value
/// reference" for any reference given.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn no_variables<M: FmuModel>(
    api: Api,
    F: &str,
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    values: bool,
    n_values: Option<usize>,
    call: Call,
    type_name: &str,
) -> fmi2Status {
    guarded_in::<M>(api, c, F, |inst| {
        if let Err(s) = check_n_values(inst, F, nvr, n_values) {
            return s;
        }
        match (in_slice(vr, nvr), values || nvr == 0) {
            (Some(vrs), true) => inst.no_variables_of_type(F, call, vrs, type_name),
            _ => null_array(inst, F, "vr/value", nvr),
        }
    })
}

macro_rules! no_variables_of {
    ($fname:ident, $ptr:ty, $slice:ident, $call:expr, $type_name:literal) => {
        pub unsafe extern "C" fn $fname<M: FmuModel>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: $ptr,
        ) -> fmi2Status {
            let f = stringify!($fname);
            no_variables::<M>(
                Api::Fmi2,
                f,
                c,
                vr,
                nvr,
                !value.is_null(),
                None,
                $call,
                $type_name,
            )
        }
    };
}

no_variables_of!(
    fmi2GetBoolean,
    *mut fmi2Boolean,
    out_slice,
    Call::GetValues,
    "Boolean"
);
no_variables_of!(
    fmi2GetString,
    *mut fmi2String,
    out_slice,
    Call::GetValues,
    "String"
);
no_variables_of!(
    fmi2SetBoolean,
    *const fmi2Boolean,
    in_slice,
    Call::SetValues,
    "Boolean"
);
no_variables_of!(
    fmi2SetString,
    *const fmi2String,
    in_slice,
    Call::SetValues,
    "String"
);

unsafe fn state_box<'a, M: FmuModel>(api: Api, s: fmi2FMUstate) -> Option<&'a mut StateBox<M>> {
    if s.is_null() {
        return None;
    }
    let b = &mut *(s as *mut StateBox<M>);
    (b.magic == state_magic::<M>(api)).then_some(b)
}

/// Why `s` is not a state of `api` (`what` names it in the message): NULL, a state of
/// the other standard's instances (said so), or anything else.
unsafe fn not_a_state<M: FmuModel>(
    inst: &Instance<M>,
    F: &str,
    what: &str,
    s: fmi2FMUstate,
    null_allowed: bool,
) -> fmi2Status {
    let api = inst.api();
    let message = if state_box::<M>(other(api), s).is_some() {
        format!(
            "{what} is a state of an {} instance (this is an {} instance): the standards' \
             states are not interchangeable",
            other(api).as_str(),
            api.as_str()
        )
    } else if null_allowed {
        format!("{what} is neither NULL nor a state of this FMU")
    } else if what.starts_with('*') {
        format!("{what} is not a state of this FMU")
    } else {
        format!("{what} is NULL or not a state of this FMU")
    };
    inst.error(F, &message)
}

/// Stores `core` in `*slot`: reusing the state it points to, or allocating one.
unsafe fn store_state<M: FmuModel>(
    inst: &Instance<M>,
    function: &str,
    slot: *mut fmi2FMUstate,
    core: Core<M>,
) -> fmi2Status {
    let api = inst.api();
    if (*slot).is_null() {
        *slot = Box::into_raw(Box::new(StateBox {
            magic: state_magic::<M>(api),
            core,
        })) as fmi2FMUstate;
        return fmi2OK;
    }
    match state_box::<M>(api, *slot) {
        Some(b) => {
            b.core = core;
            fmi2OK
        }
        None => not_a_state(
            inst,
            function,
            &format!("*{}", inst.names().fmu_state),
            *slot,
            true,
        ),
    }
}

/// Runs `f` on the instance and the live state `s` of `api` (the function's name
/// picked from the standard's names); anything else as `s` is refused, naming it.
unsafe fn on_state<M: FmuModel>(
    api: Api,
    c: fmi2Component,
    s: fmi2FMUstate,
    function: fn(&crate::instance::Names) -> &'static str,
    f: impl FnOnce(&mut Instance<M>, &'static str, &mut StateBox<M>) -> fmi2Status,
) -> fmi2Status {
    let n = crate::instance::names(api);
    let F = function(n);
    guarded_in::<M>(api, c, F, |inst| match state_box::<M>(api, s) {
        Some(b) => f(inst, F, b),
        None => not_a_state(inst, F, n.fmu_state, s, false),
    })
}

pub unsafe extern "C" fn fmi2GetFMUstate<M: FmuModel>(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    get_fmu_state::<M>(Api::Fmi2, c, FMUstate)
}

/// `fmi2GetFMUstate` / `fmi3GetFMUState`.
pub(crate) unsafe fn get_fmu_state<M: FmuModel>(
    api: Api,
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    let n = crate::instance::names(api);
    let F = n.get_fmu_state;
    guarded_in::<M>(api, c, F, |inst| {
        if FMUstate.is_null() {
            return inst.error(F, &format!("argument '{}' is NULL", n.fmu_state));
        }
        match inst.snapshot() {
            Ok(core) => store_state(inst, F, FMUstate, core),
            Err(s) => s,
        }
    })
}

pub unsafe extern "C" fn fmi2SetFMUstate<M: FmuModel>(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
) -> fmi2Status {
    set_fmu_state::<M>(Api::Fmi2, c, FMUstate)
}

/// `fmi2SetFMUstate` / `fmi3SetFMUState`.
pub(crate) unsafe fn set_fmu_state<M: FmuModel>(
    api: Api,
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
) -> fmi2Status {
    on_state::<M>(
        api,
        c,
        FMUstate,
        |n| n.set_fmu_state,
        |inst, _, b| inst.restore(&b.core),
    )
}

pub unsafe extern "C" fn fmi2FreeFMUstate<M: FmuModel>(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    free_fmu_state::<M>(Api::Fmi2, c, FMUstate)
}

/// `fmi2FreeFMUstate` / `fmi3FreeFMUState`.
pub(crate) unsafe fn free_fmu_state<M: FmuModel>(
    api: Api,
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    let n = crate::instance::names(api);
    let F = n.free_fmu_state;
    guarded_in::<M>(api, c, F, |inst| {
        if let Err(s) = inst.check(Call::FmuState, F) {
            return s;
        }
        if FMUstate.is_null() {
            return inst.error(F, &format!("argument '{}' is NULL", n.fmu_state));
        }
        if (*FMUstate).is_null() {
            return fmi2OK;
        }
        match state_box::<M>(api, *FMUstate) {
            Some(b) => {
                b.magic = 0;
                drop(Box::from_raw(*FMUstate as *mut StateBox<M>));
                *FMUstate = std::ptr::null_mut();
                fmi2OK
            }
            None => not_a_state(inst, F, &format!("*{}", n.fmu_state), *FMUstate, false),
        }
    })
}

pub unsafe extern "C" fn fmi2SerializedFMUstateSize<M: FmuModel>(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    serialized_fmu_state_size::<M>(Api::Fmi2, c, FMUstate, size)
}

/// `fmi2SerializedFMUstateSize` / `fmi3SerializedFMUStateSize`.
pub(crate) unsafe fn serialized_fmu_state_size<M: FmuModel>(
    api: Api,
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let name = |n: &crate::instance::Names| n.serialized_fmu_state_size;
    on_state::<M>(api, c, FMUstate, name, |inst, F, b| {
        if size.is_null() {
            return inst.error(F, "argument 'size' is NULL");
        }
        match inst.serialize(F, &b.core) {
            Ok(bytes) => {
                *size = bytes.len();
                fmi2OK
            }
            Err(s) => s,
        }
    })
}

pub unsafe extern "C" fn fmi2SerializeFMUstate<M: FmuModel>(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    serialize_fmu_state::<M>(Api::Fmi2, c, FMUstate, serializedState as *mut u8, size)
}

/// `fmi2SerializeFMUstate` / `fmi3SerializeFMUState`.
pub(crate) unsafe fn serialize_fmu_state<M: FmuModel>(
    api: Api,
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut u8,
    size: usize,
) -> fmi2Status {
    on_state::<M>(
        api,
        c,
        FMUstate,
        |n| n.serialize_fmu_state,
        |inst, F, b| {
            let bytes = match inst.serialize(F, &b.core) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if size < bytes.len() {
                return inst.error(
                    F,
                    &format!(
                        "buffer of {size} bytes is smaller than the {} bytes needed",
                        bytes.len()
                    ),
                );
            }
            let Some(out) = out_slice(serializedState, bytes.len()) else {
                return inst.error(F, "argument 'serializedState' is NULL");
            };
            out.copy_from_slice(&bytes);
            fmi2OK
        },
    )
}

pub unsafe extern "C" fn fmi2DeSerializeFMUstate<M: FmuModel>(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    deserialize_fmu_state::<M>(Api::Fmi2, c, serializedState as *const u8, size, FMUstate)
}

/// `fmi2DeSerializeFMUstate` / `fmi3DeserializeFMUState`.
pub(crate) unsafe fn deserialize_fmu_state<M: FmuModel>(
    api: Api,
    c: fmi2Component,
    serializedState: *const u8,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    let n = crate::instance::names(api);
    let F = n.deserialize_fmu_state;
    guarded_in::<M>(api, c, F, |inst| {
        if FMUstate.is_null() {
            return inst.error(F, &format!("argument '{}' is NULL", n.fmu_state));
        }
        let Some(bytes) = in_slice(serializedState, size) else {
            return inst.error(
                F,
                &format!("argument 'serializedState' is NULL but size = {size}"),
            );
        };
        match inst.deserialize(bytes) {
            Ok(core) => store_state(inst, F, FMUstate, core),
            Err(s) => s,
        }
    })
}

pub unsafe extern "C" fn fmi2GetDirectionalDerivative<M: FmuModel>(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    guarded::<M>(c, F, |inst| {
        if let Err(s) = inst.check(Call::GetDirectionalDerivative, F) {
            return s;
        }
        inst.error(F, "not supported (providesDirectionalDerivative = false)")
    })
}

pub unsafe extern "C" fn fmi2SetRealInputDerivatives<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    guarded::<M>(c, F, |inst| {
        match (
            in_slice(vr, nvr),
            in_slice(order, nvr),
            in_slice(value, nvr),
        ) {
            (Some(v), Some(o), Some(x)) => inst.set_real_input_derivatives(v, o, x),
            _ => null_array(inst, F, "vr/order/value", nvr),
        }
    })
}

pub unsafe extern "C" fn fmi2GetRealOutputDerivatives<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    output_derivatives::<M>(Api::Fmi2, c, vr, nvr, order, value, None)
}

/// `fmi2GetRealOutputDerivatives` / `fmi3GetOutputDerivatives`.
pub(crate) unsafe fn output_derivatives<M: FmuModel>(
    api: Api,
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
    n_values: Option<usize>,
) -> fmi2Status {
    let F = crate::instance::names(api).get_output_derivatives;
    guarded_in::<M>(api, c, F, |inst| {
        if let Err(s) = check_n_values(inst, F, nvr, n_values) {
            return s;
        }
        match (
            in_slice(vr, nvr),
            in_slice(order, nvr),
            out_slice(value, nvr),
        ) {
            (Some(v), Some(o), Some(x)) => inst.get_real_output_derivatives(v, o, x),
            _ => null_array(inst, F, "vr/order/value", nvr),
        }
    })
}

#[inline]
pub unsafe extern "C" fn fmi2DoStep<M: FmuModel>(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    guarded::<M>(c, "fmi2DoStep", |inst| {
        inst.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

pub unsafe extern "C" fn fmi2CancelStep<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    const F: &str = "fmi2CancelStep";
    guarded::<M>(c, F, |inst| match inst.check(Call::CancelStep, F) {
        Ok(()) => fmi2OK,
        Err(s) => s,
    })
}

unsafe fn status_query<M: FmuModel, T>(
    c: fmi2Component,
    function: &'static str,
    kind: fmi2StatusKind,
    out: *mut T,
    convert: impl FnOnce(StatusValue) -> Option<T>,
) -> fmi2Status {
    guarded::<M>(c, function, |inst| {
        if out.is_null() {
            return inst.error(function, "argument 'value' is NULL");
        }
        match inst.get_status(function, kind) {
            Ok(v) => match convert(v) {
                Some(x) => {
                    *out = x;
                    fmi2OK
                }
                None => {
                    inst.log(
                        fmi2Discard,
                        &format!("{function}: status kind {kind} is not of this function's type"),
                    );
                    fmi2Discard
                }
            },
            Err(s) => s,
        }
    })
}

pub unsafe extern "C" fn fmi2GetStatus<M: FmuModel>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    status_query::<M, _>(c, "fmi2GetStatus", s, value, |_| None::<fmi2Status>)
}

pub unsafe extern "C" fn fmi2GetRealStatus<M: FmuModel>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    status_query::<M, _>(c, "fmi2GetRealStatus", s, value, |v| match v {
        StatusValue::Real(x) => Some(x),
        _ => None,
    })
}

pub unsafe extern "C" fn fmi2GetIntegerStatus<M: FmuModel>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    status_query::<M, _>(c, "fmi2GetIntegerStatus", s, value, |_| None::<fmi2Integer>)
}

pub unsafe extern "C" fn fmi2GetBooleanStatus<M: FmuModel>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    status_query::<M, _>(c, "fmi2GetBooleanStatus", s, value, |v| match v {
        StatusValue::Boolean(b) => Some(b as fmi2Boolean),
        _ => None,
    })
}

pub unsafe extern "C" fn fmi2GetStringStatus<M: FmuModel>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    status_query::<M, _>(c, "fmi2GetStringStatus", s, value, |_| None::<fmi2String>)
}

/// Calls `$then!` with the 34 functions' C signatures: the one list that
/// [`crate::export_fmi2!`] and [`Fmi2Functions`] are generated from.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi2_signatures {
    ($then:path, $($extra:tt)*) => {
        $then! {
            ($($extra)*)
            fmi2GetTypesPlatform() -> *const ::std::os::raw::c_char;
            fmi2GetVersion() -> *const ::std::os::raw::c_char;
            fmi2SetDebugLogging(c: $crate::types::fmi2Component, loggingOn: $crate::types::fmi2Boolean, nCategories: usize, categories: *const $crate::types::fmi2String) -> $crate::types::fmi2Status;
            fmi2Instantiate(instanceName: $crate::types::fmi2String, fmuType: $crate::types::fmi2Type, fmuGUID: $crate::types::fmi2String, fmuResourceLocation: $crate::types::fmi2String, functions: *const $crate::types::fmi2CallbackFunctions, visible: $crate::types::fmi2Boolean, loggingOn: $crate::types::fmi2Boolean) -> $crate::types::fmi2Component;
            fmi2FreeInstance(c: $crate::types::fmi2Component) -> ();
            fmi2SetupExperiment(c: $crate::types::fmi2Component, toleranceDefined: $crate::types::fmi2Boolean, tolerance: $crate::types::fmi2Real, startTime: $crate::types::fmi2Real, stopTimeDefined: $crate::types::fmi2Boolean, stopTime: $crate::types::fmi2Real) -> $crate::types::fmi2Status;
            fmi2EnterInitializationMode(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status;
            fmi2ExitInitializationMode(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status;
            fmi2Terminate(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status;
            fmi2Reset(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status;
            fmi2GetReal(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *mut $crate::types::fmi2Real) -> $crate::types::fmi2Status;
            fmi2GetInteger(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *mut $crate::types::fmi2Integer) -> $crate::types::fmi2Status;
            fmi2GetBoolean(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *mut $crate::types::fmi2Boolean) -> $crate::types::fmi2Status;
            fmi2GetString(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *mut $crate::types::fmi2String) -> $crate::types::fmi2Status;
            fmi2SetReal(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *const $crate::types::fmi2Real) -> $crate::types::fmi2Status;
            fmi2SetInteger(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *const $crate::types::fmi2Integer) -> $crate::types::fmi2Status;
            fmi2SetBoolean(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *const $crate::types::fmi2Boolean) -> $crate::types::fmi2Status;
            fmi2SetString(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, value: *const $crate::types::fmi2String) -> $crate::types::fmi2Status;
            fmi2GetFMUstate(c: $crate::types::fmi2Component, FMUstate: *mut $crate::types::fmi2FMUstate) -> $crate::types::fmi2Status;
            fmi2SetFMUstate(c: $crate::types::fmi2Component, FMUstate: $crate::types::fmi2FMUstate) -> $crate::types::fmi2Status;
            fmi2FreeFMUstate(c: $crate::types::fmi2Component, FMUstate: *mut $crate::types::fmi2FMUstate) -> $crate::types::fmi2Status;
            fmi2SerializedFMUstateSize(c: $crate::types::fmi2Component, FMUstate: $crate::types::fmi2FMUstate, size: *mut usize) -> $crate::types::fmi2Status;
            fmi2SerializeFMUstate(c: $crate::types::fmi2Component, FMUstate: $crate::types::fmi2FMUstate, serializedState: *mut $crate::types::fmi2Byte, size: usize) -> $crate::types::fmi2Status;
            fmi2DeSerializeFMUstate(c: $crate::types::fmi2Component, serializedState: *const $crate::types::fmi2Byte, size: usize, FMUstate: *mut $crate::types::fmi2FMUstate) -> $crate::types::fmi2Status;
            fmi2GetDirectionalDerivative(c: $crate::types::fmi2Component, vUnknown_ref: *const $crate::types::fmi2ValueReference, nUnknown: usize, vKnown_ref: *const $crate::types::fmi2ValueReference, nKnown: usize, dvKnown: *const $crate::types::fmi2Real, dvUnknown: *mut $crate::types::fmi2Real) -> $crate::types::fmi2Status;
            fmi2SetRealInputDerivatives(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, order: *const $crate::types::fmi2Integer, value: *const $crate::types::fmi2Real) -> $crate::types::fmi2Status;
            fmi2GetRealOutputDerivatives(c: $crate::types::fmi2Component, vr: *const $crate::types::fmi2ValueReference, nvr: usize, order: *const $crate::types::fmi2Integer, value: *mut $crate::types::fmi2Real) -> $crate::types::fmi2Status;
            fmi2DoStep(c: $crate::types::fmi2Component, currentCommunicationPoint: $crate::types::fmi2Real, communicationStepSize: $crate::types::fmi2Real, noSetFMUStatePriorToCurrentPoint: $crate::types::fmi2Boolean) -> $crate::types::fmi2Status;
            fmi2CancelStep(c: $crate::types::fmi2Component) -> $crate::types::fmi2Status;
            fmi2GetStatus(c: $crate::types::fmi2Component, s: $crate::types::fmi2StatusKind, value: *mut $crate::types::fmi2Status) -> $crate::types::fmi2Status;
            fmi2GetRealStatus(c: $crate::types::fmi2Component, s: $crate::types::fmi2StatusKind, value: *mut $crate::types::fmi2Real) -> $crate::types::fmi2Status;
            fmi2GetIntegerStatus(c: $crate::types::fmi2Component, s: $crate::types::fmi2StatusKind, value: *mut $crate::types::fmi2Integer) -> $crate::types::fmi2Status;
            fmi2GetBooleanStatus(c: $crate::types::fmi2Component, s: $crate::types::fmi2StatusKind, value: *mut $crate::types::fmi2Boolean) -> $crate::types::fmi2Status;
            fmi2GetStringStatus(c: $crate::types::fmi2Component, s: $crate::types::fmi2StatusKind, value: *mut $crate::types::fmi2String) -> $crate::types::fmi2Status;
        }
    };
}

/// Exports each function of a signature list (FMI 2.0's or FMI 3.0's) for one model,
/// forwarding to the generic function of the same name in the crate's module `$glue`
/// (`glue`, `glue3`), and a function
/// `$getter` returning them as a `$table`.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi_export_each {
    (($model:ty, $glue:ident, $table:ident, $getter:ident) $($name:ident($($arg:ident: $t:ty),*) -> $ret:ty;)*) => {
        $(
            #[no_mangle]
            pub unsafe extern "C" fn $name($($arg: $t),*) -> $ret {
                $crate::$glue::$name::<$model>($($arg),*)
            }
        )*

        /// The exported functions above as a table: what an importer that loads this
        /// library sees.
        pub fn $getter() -> $crate::$glue::$table {
            $crate::$glue::$table { $($name,)* }
        }
    };
}

/// Exports the 34 FMI 2.0 Co-Simulation functions of `$model` (an
/// [`FmuModel`](crate::model::FmuModel)) under their C names, from the module it is
/// invoked in. One per library: the names are the C ABI's. (Feature `fmi2`.)
#[cfg(feature = "fmi2")]
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        $crate::fmi2_signatures!(
            $crate::__fmi_export_each,
            $model,
            glue,
            Fmi2Functions,
            exported_functions
        );
    };
}

/// A table of function pointers, one per function of a signature list, for one model.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi_table {
    (($table:ident, $what:literal) $($name:ident($($arg:ident: $t:ty),*) -> $ret:ty;)*) => {
        #[doc = $what]
        #[allow(non_snake_case)]
        #[derive(Clone, Copy)]
        pub struct $table {
            $(pub $name: unsafe extern "C" fn($($t),*) -> $ret,)*
        }

        impl $table {
            pub fn of<M: $crate::model::FmuModel>() -> Self {
                $table {
                    $($name: $name::<M>,)*
                }
            }
        }
    };
}

crate::fmi2_signatures!(
    crate::__fmi_table,
    Fmi2Functions,
    "The 34 functions of one model, as function pointers: how a master that loads a \
     library sees them, and how the tests drive a model that is not exported."
);

/// The names of the 34 FMI 2.0 Co-Simulation functions [`crate::export_fmi2!`] exports.
pub const FMI2_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

#[cfg(test)]
mod tests {
    use super::*;
    type Model = crate::ode::Ode<crate::example::Oscillator>;
    use std::path::Path;
    use std::sync::Mutex;

    unsafe extern "C" fn record(
        env: fmi2ComponentEnvironment,
        _name: fmi2String,
        status: fmi2Status,
        _category: fmi2String,
        message: fmi2String,
    ) {
        let log = &*(env as *const Mutex<Vec<(fmi2Status, String)>>);
        let text = CStr::from_ptr(message).to_string_lossy().into_owned();
        log.lock().unwrap().push((status, text));
    }

    #[test]
    fn a_panic_is_caught_logged_and_makes_the_instance_fatal() {
        let log: Mutex<Vec<(fmi2Status, String)>> = Mutex::new(Vec::new());
        let cb = fmi2CallbackFunctions {
            logger: Some(fixed_args_logger(record)),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: &log as *const _ as *mut _,
        };
        let name = std::ffi::CString::new("p").unwrap();
        let guid = std::ffi::CString::new(Model::guid()).unwrap();
        unsafe {
            let c = fmi2Instantiate::<Model>(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                0,
            );
            assert!(!c.is_null());
            // Logging is off (loggingOn = fmi2False) until switched on.
            assert_eq!(
                fmi2SetDebugLogging::<Model>(c, 1, 0, std::ptr::null()),
                fmi2OK
            );
            log.lock().unwrap().clear();
            let status = guarded::<Model>(c, "fmi2Test", |_| panic!("boom"));
            assert_eq!(status, fmi2Fatal);
            let msgs = std::mem::take(&mut *log.lock().unwrap());
            assert_eq!(msgs.len(), 1);
            assert_eq!(msgs[0].0, fmi2Fatal);
            assert!(msgs[0].1.contains("internal error: boom"), "{:?}", msgs[0]);
            // Fatal is a sink: only fmi2FreeInstance is allowed.
            assert_eq!(fmi2Reset::<Model>(c), fmi2Error);
            assert!(log.lock().unwrap()[0].1.contains("illegal call sequence"));
            fmi2FreeInstance::<Model>(c);
        }
    }

    #[test]
    fn resource_uris_are_decoded() {
        assert_eq!(
            resource_path("file:///tmp/a%20b/res").unwrap(),
            Path::new("/tmp/a b/res")
        );
        assert_eq!(resource_path("file:/tmp/x").unwrap(), Path::new("/tmp/x"));
        assert_eq!(
            resource_path("file://localhost/tmp/x%25").unwrap(),
            Path::new("/tmp/x%")
        );
        assert_eq!(resource_path("FILE:///r?q#f").unwrap(), Path::new("/r"));
        assert!(resource_path("http://h/x").is_err());
        assert!(resource_path("file://remote/x").is_err());
        assert!(resource_path("file:///x%zz").is_err());
        assert!(resource_path("file:rel/x").is_err());
        assert!(resource_path("/no/scheme").is_err());
    }
}

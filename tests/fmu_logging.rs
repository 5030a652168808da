//! Log categories as FMI 2.0 defines them (section 2.1.5): the logger is called only for
//! categories enabled by `loggingOn = fmi2True` at instantiation or by
//! fmi2SetDebugLogging; named categories restrict, `n = 0` or `logAll` applies to all.
//! Each case provokes one message of each kind it checks and looks at what arrived.

mod common;
use common::{callbacks, Log};
use nose_gear_shimmy::fmi::api::*;
use nose_gear_shimmy::fmi::types::*;
use std::ffi::CString;

struct Instance {
    c: fmi2Component,
    log: Box<Log>,
    _cb: Box<fmi2CallbackFunctions>,
}

impl Instance {
    fn new(logging_on: bool) -> Instance {
        let log = Log::new();
        let cb = callbacks(&log);
        let name = CString::new("logging").unwrap();
        let guid = CString::new(nose_gear_shimmy::fmi::guid()).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &*cb,
                0,
                logging_on as fmi2Boolean,
            )
        };
        assert!(!c.is_null());
        log.take();
        Instance { c, log, _cb: cb }
    }

    fn set_debug_logging(&self, on: bool, names: &[&str]) -> fmi2Status {
        let owned: Vec<CString> = names.iter().map(|n| CString::new(*n).unwrap()).collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|n| n.as_ptr()).collect();
        let arr = if ptrs.is_empty() {
            std::ptr::null()
        } else {
            ptrs.as_ptr()
        };
        unsafe { fmi2SetDebugLogging(self.c, on as fmi2Boolean, ptrs.len(), arr) }
    }

    /// Provokes an informative message (logEvents), a warning (logStatusWarning) and an
    /// error (logStatusError); returns the categories that reached the logger.
    fn provoke(&self) -> Vec<String> {
        self.log.take();
        unsafe {
            // An importer's tolerance: a logEvents message; one out of range: a warning.
            assert_eq!(fmi2SetupExperiment(self.c, 1, 1e-6, 0.0, 0, 0.0), fmi2OK);
            assert_eq!(
                fmi2SetupExperiment(self.c, 1, 0.5, 0.0, 0, 0.0),
                fmi2Warning
            );
            // An unknown value reference: an error.
            let mut x = 0.0;
            assert_eq!(fmi2GetReal(self.c, &4242, 1, &mut x), fmi2Error);
        }
        let mut categories: Vec<String> = self.log.take().into_iter().map(|m| m.2).collect();
        categories.sort();
        categories.dedup();
        categories
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

const EVENTS: &str = "logEvents";
const WARNING: &str = "logStatusWarning";
const ERROR: &str = "logStatusError";

fn sorted(list: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = list.iter().map(|s| s.to_string()).collect();
    v.sort();
    v
}

#[test]
fn logging_off_at_instantiation_logs_nothing_not_even_errors() {
    let i = Instance::new(false);
    assert_eq!(i.provoke(), Vec::<String>::new());
}

#[test]
fn logging_on_at_instantiation_logs_every_category() {
    let i = Instance::new(true);
    assert_eq!(i.provoke(), sorted(&[EVENTS, WARNING, ERROR]));
}

#[test]
fn named_categories_restrict_to_exactly_those() {
    for start in [false, true] {
        let i = Instance::new(start);
        assert_eq!(i.set_debug_logging(true, &[ERROR]), fmi2OK);
        assert_eq!(i.provoke(), sorted(&[ERROR]), "instantiated with {start}");
        assert_eq!(i.set_debug_logging(true, &[EVENTS, WARNING]), fmi2OK);
        assert_eq!(i.provoke(), sorted(&[EVENTS, WARNING]));
    }
}

#[test]
fn switching_named_categories_off_leaves_the_others() {
    let i = Instance::new(true);
    assert_eq!(i.set_debug_logging(false, &[EVENTS]), fmi2OK);
    assert_eq!(i.provoke(), sorted(&[WARNING, ERROR]));
    assert_eq!(i.set_debug_logging(false, &[WARNING, ERROR]), fmi2OK);
    assert_eq!(i.provoke(), Vec::<String>::new());
}

#[test]
fn no_category_or_log_all_applies_to_every_category() {
    let i = Instance::new(false);
    assert_eq!(i.set_debug_logging(true, &[]), fmi2OK);
    assert_eq!(i.provoke(), sorted(&[EVENTS, WARNING, ERROR]));
    assert_eq!(i.set_debug_logging(false, &[]), fmi2OK);
    assert_eq!(i.provoke(), Vec::<String>::new());
    assert_eq!(i.set_debug_logging(true, &["logAll"]), fmi2OK);
    assert_eq!(i.provoke(), sorted(&[EVENTS, WARNING, ERROR]));
    assert_eq!(i.set_debug_logging(false, &[EVENTS, "logAll"]), fmi2OK);
    assert_eq!(i.provoke(), Vec::<String>::new());
}

#[test]
fn an_unknown_category_is_refused_and_changes_no_switch() {
    let i = Instance::new(false);
    assert_eq!(i.set_debug_logging(true, &[ERROR]), fmi2OK);
    i.log.take();
    assert_eq!(
        i.set_debug_logging(true, &[EVENTS, "logEverything"]),
        fmi2Error
    );
    let msgs = i.log.take();
    assert_eq!(msgs.len(), 1);
    assert!(msgs[0].3.contains("unknown log category 'logEverything'"));
    // Still errors only: logEvents, named before the unknown one, was not applied.
    assert_eq!(i.provoke(), sorted(&[ERROR]));
}

#[test]
fn a_refused_instantiation_is_logged_whatever_logging_on_says() {
    let log = Log::new();
    let cb = callbacks(&log);
    let name = CString::new("x").unwrap();
    let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            wrong.as_ptr(),
            std::ptr::null(),
            &*cb,
            0,
            0,
        )
    };
    assert!(c.is_null());
    let msgs = log.take();
    assert_eq!(msgs.len(), 1);
    assert_eq!((msgs[0].1, msgs[0].2.as_str()), (fmi2Error, ERROR));
}

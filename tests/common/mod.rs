//! Helpers for driving the exported FMI functions directly from Rust.
#![allow(dead_code)]

#[path = "../common/status_logging.rs"]
mod status_logging;
use nose_gear_shimmy::fmi::api::*;
use nose_gear_shimmy::fmi::types::*;
use status_logging::enable_status_logging;
use std::ffi::{CStr, CString};
use std::sync::Mutex;

/// Messages received by the logger: (environment pointer, status, category, message).
pub struct Log {
    pub messages: Mutex<Vec<(usize, fmi2Status, String, String)>>,
}

impl Log {
    pub fn new() -> Box<Log> {
        Box::new(Log {
            messages: Mutex::new(Vec::new()),
        })
    }
    pub fn take(&self) -> Vec<(usize, fmi2Status, String, String)> {
        std::mem::take(&mut *self.messages.lock().unwrap())
    }
    /// The messages so far, joined.
    pub fn text(&self) -> String {
        self.take()
            .into_iter()
            .map(|m| m.3)
            .collect::<Vec<_>>()
            .join("\n")
    }
}

unsafe extern "C" fn record(
    env: fmi2ComponentEnvironment,
    _name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
) {
    let log = &*(env as *const Log);
    let s = |p: fmi2String| CStr::from_ptr(p).to_string_lossy().into_owned();
    log.messages
        .lock()
        .unwrap()
        .push((env as usize, status, s(category), s(message)));
}

/// The recording logger as an `fmi2CallbackLogger` (no variadic arguments are ever passed).
pub fn logger() -> fmi2CallbackLogger {
    fixed_args_logger(record)
}

pub fn callbacks(log: &Log) -> Box<fmi2CallbackFunctions> {
    Box::new(fmi2CallbackFunctions {
        logger: Some(logger()),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut _,
    })
}

pub const V: u32 = 0;
pub const FZ: u32 = 1;
pub const PSI: u32 = 2;
pub const OUTPUTS: [u32; 9] = [2, 3, 4, 5, 6, 7, 8, 9, 10];

pub fn vr_of(name: &str) -> u32 {
    nose_gear_shimmy::fmi::gear::by_name(name).unwrap().vr
}

/// An instance with its logger; freed on drop.
pub struct Fmu {
    pub c: fmi2Component,
    pub log: Box<Log>,
    _cb: Box<fmi2CallbackFunctions>,
}

impl Fmu {
    pub fn instantiate(name: &str) -> Fmu {
        let log = Log::new();
        let cb = callbacks(&log);
        let n = CString::new(name).unwrap();
        let g = CString::new(nose_gear_shimmy::fmi::guid()).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                n.as_ptr(),
                fmi2CoSimulation,
                g.as_ptr(),
                std::ptr::null(),
                &*cb,
                0,
                0,
            )
        };
        assert!(!c.is_null());
        // loggingOn = fmi2False logs nothing; these tests read the status messages.
        enable_status_logging(c);
        Fmu { c, log, _cb: cb }
    }

    /// Instantiated, parameters applied, initialised at t = 0.
    pub fn initialised(reals: &[(&str, f64)], ints: &[(&str, i32)]) -> Fmu {
        let f = Fmu::instantiate("test");
        unsafe {
            assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
            for (n, v) in reals {
                assert_eq!(fmi2SetReal(f.c, &vr_of(n), 1, v), fmi2OK, "{n}");
            }
            for (n, v) in ints {
                assert_eq!(fmi2SetInteger(f.c, &vr_of(n), 1, v), fmi2OK, "{n}");
            }
            assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
        }
        f
    }

    pub fn real(&self, vr: u32) -> f64 {
        let mut v = f64::NAN;
        assert_eq!(unsafe { fmi2GetReal(self.c, &vr, 1, &mut v) }, fmi2OK);
        v
    }

    pub fn outputs(&self) -> Vec<u64> {
        let mut v = vec![0.0; OUTPUTS.len()];
        assert_eq!(
            unsafe { fmi2GetReal(self.c, OUTPUTS.as_ptr(), OUTPUTS.len(), v.as_mut_ptr()) },
            fmi2OK
        );
        v.into_iter().map(f64::to_bits).collect()
    }

    /// `n` steps of `h` from `t`; the outputs (as bits) after each.
    pub fn run(&self, t: &mut f64, h: f64, n: usize) -> Vec<Vec<u64>> {
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            assert_eq!(unsafe { fmi2DoStep(self.c, *t, h, 1) }, fmi2OK);
            *t += h;
            out.push(self.outputs());
        }
        out
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

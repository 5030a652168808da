//! Driving one FMI 3.0 instance through a function table (`Fmi3Functions`) with a
//! recording logger; used by the FMI 3.0 tests (`tests/fmi3_*.rs`).
#![allow(dead_code)]

use nose_gear_shimmy::fmi::fmi3::types::*;
use nose_gear_shimmy::fmi::glue3::Fmi3Functions;
use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

/// Every message an instance logged: (status, category, message).
#[derive(Default)]
pub struct Log3 {
    pub all: Mutex<Vec<(fmi3Status, String, String)>>,
}

impl Log3 {
    pub fn take(&self) -> Vec<(fmi3Status, String, String)> {
        std::mem::take(&mut *self.all.lock().unwrap())
    }
    pub fn last(&self) -> String {
        self.all
            .lock()
            .unwrap()
            .last()
            .map(|m| m.2.clone())
            .unwrap_or_default()
    }
}

pub unsafe extern "C" fn log3(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    let log = &*(env as *const Log3);
    let s = |p: fmi3String| {
        if p.is_null() {
            "<NULL>".to_string()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    log.all
        .lock()
        .unwrap()
        .push((status, s(category), s(message)));
}

pub fn token() -> CString {
    CString::new(nose_gear_shimmy::fmi::glue3::instantiation_token::<
        nose_gear_shimmy::fmi::gear::Gear,
    >())
    .unwrap()
}

/// One FMI 3.0 instance with its own logger; freed on drop.
pub struct Unit3 {
    pub f: Fmi3Functions,
    pub c: fmi3Instance,
    pub log: Box<Log3>,
}

pub struct StepResult {
    pub status: fmi3Status,
    pub event_handling_needed: bool,
    pub terminate: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

impl Unit3 {
    pub fn new(f: Fmi3Functions, token: &CStr, logging_on: bool) -> Option<Unit3> {
        Unit3::new_allowing(f, token, logging_on, false)
    }

    /// [`Unit3::new`] with `earlyReturnAllowed` as given.
    pub fn new_allowing(
        f: Fmi3Functions,
        token: &CStr,
        logging_on: bool,
        early_return_allowed: bool,
    ) -> Option<Unit3> {
        let log = Box::new(Log3::default());
        let name = CString::new("u3").unwrap();
        let c = unsafe {
            (f.fmi3InstantiateCoSimulation)(
                name.as_ptr(),
                token.as_ptr(),
                null(),
                false,
                logging_on,
                false,
                early_return_allowed,
                null(),
                0,
                &*log as *const Log3 as *mut _,
                Some(log3),
                None,
            )
        };
        (!c.is_null()).then_some(Unit3 { f, c, log })
    }

    pub fn gear(logging_on: bool) -> Unit3 {
        Unit3::new(
            nose_gear_shimmy::fmi::api::exported_functions3(),
            &token(),
            logging_on,
        )
        .expect("instantiated")
    }

    pub fn enter(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> fmi3Status {
        unsafe {
            (self.f.fmi3EnterInitializationMode)(
                self.c,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn exit(&self) -> fmi3Status {
        unsafe { (self.f.fmi3ExitInitializationMode)(self.c) }
    }

    pub fn set(&self, vrs: &[u32], values: &[f64]) -> fmi3Status {
        unsafe {
            (self.f.fmi3SetFloat64)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }

    pub fn set_int(&self, vrs: &[u32], values: &[i32]) -> fmi3Status {
        unsafe {
            (self.f.fmi3SetInt32)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }

    pub fn get(&self, vrs: &[u32]) -> (fmi3Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe {
            (self.f.fmi3GetFloat64)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len())
        };
        (s, out)
    }

    pub fn step(&self, t: f64, h: f64) -> StepResult {
        let (mut e, mut term, mut early, mut last) = (true, true, true, f64::NAN);
        let status = unsafe {
            (self.f.fmi3DoStep)(
                self.c, t, h, false, &mut e, &mut term, &mut early, &mut last,
            )
        };
        StepResult {
            status,
            event_handling_needed: e,
            terminate: term,
            early_return: early,
            last_successful_time: last,
        }
    }

    pub fn serialize(&self) -> Vec<u8> {
        unsafe {
            let mut s: fmi3FMUState = null_mut();
            assert_eq!((self.f.fmi3GetFMUState)(self.c, &mut s), fmi3OK);
            let mut n = 0usize;
            assert_eq!(
                (self.f.fmi3SerializedFMUStateSize)(self.c, s, &mut n),
                fmi3OK
            );
            let mut bytes = vec![0u8; n];
            assert_eq!(
                (self.f.fmi3SerializeFMUState)(self.c, s, bytes.as_mut_ptr(), n),
                fmi3OK
            );
            assert_eq!((self.f.fmi3FreeFMUState)(self.c, &mut s), fmi3OK);
            assert!(s.is_null());
            bytes
        }
    }

    /// Deserializes `bytes` and sets the state; returns the first status that is not OK.
    pub fn restore(&self, bytes: &[u8]) -> fmi3Status {
        unsafe {
            let mut s: fmi3FMUState = null_mut();
            let st = (self.f.fmi3DeserializeFMUState)(self.c, bytes.as_ptr(), bytes.len(), &mut s);
            if st != fmi3OK {
                return st;
            }
            let st = (self.f.fmi3SetFMUState)(self.c, s);
            (self.f.fmi3FreeFMUState)(self.c, &mut s);
            st
        }
    }
}

impl Drop for Unit3 {
    fn drop(&mut self) {
        unsafe { (self.f.fmi3FreeInstance)(self.c) };
    }
}

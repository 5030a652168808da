//! The generic FMI layer with a second model: the test-only damped oscillator of
//! `tests/support/oscillator.rs`, driven through `Fmi2Functions::of::<Oscillator>()` as
//! a master drives a loaded library. Its lifecycle and state machine, its GUID, FMU
//! states (in memory and serialized, refused across models by their magic), its model
//! description, and its results against the closed-form solutions of the ODE.

#[path = "support/oscillator.rs"]
mod oscillator;
mod reliability_support;

use nose_gear_shimmy::fmi::fmu_state;
use nose_gear_shimmy::fmi::glue::Fmi2Functions;
use nose_gear_shimmy::fmi::model::FmuModel;
use nose_gear_shimmy::fmi::model_description::model_description_xml_of;
use nose_gear_shimmy::fmi::types::*;
use nose_gear_shimmy::fmi::variables::fnv1a64;
use oscillator::{Oscillator, A, DAMPING, F, INTERPOLATION, MASS, STIFFNESS, STROKE, V, X, X0};
use reliability_support::{callbacks, LogSink};
use std::ffi::CString;
use std::ptr::{null, null_mut};

/// One instance of a model behind a function table, logging everything to its sink.
struct Fmu {
    api: Fmi2Functions,
    c: fmi2Component,
    sink: Box<LogSink>,
    _cb: Box<fmi2CallbackFunctions>,
}

/// Instantiates through `api` with `guid`; on refusal, the message logged.
fn instantiate(api: Fmi2Functions, name: &str, guid: &str) -> Result<Fmu, String> {
    let sink = LogSink::new(true);
    let cb = callbacks(&sink);
    let n = CString::new(name).unwrap();
    let g = CString::new(guid).unwrap();
    let c = unsafe {
        (api.fmi2Instantiate)(n.as_ptr(), fmi2CoSimulation, g.as_ptr(), null(), &*cb, 0, 1)
    };
    if c.is_null() {
        return Err(sink.last());
    }
    Ok(Fmu {
        api,
        c,
        sink,
        _cb: cb,
    })
}

fn osc(name: &str) -> Fmu {
    instantiate(Fmi2Functions::of::<Oscillator>(), name, oscillator::guid()).unwrap()
}

impl Fmu {
    fn last(&self) -> String {
        self.sink.last()
    }

    fn ok(&self, what: &str, s: fmi2Status) {
        assert_eq!(s, fmi2OK, "{what}: {}", self.last());
    }

    /// Asserts `s` is fmi2Error and the message logged for it contains `text`.
    fn refused(&self, what: &str, s: fmi2Status, text: &str) {
        assert_eq!(s, fmi2Error, "{what} was not refused");
        let last = self.last();
        assert!(last.contains(text), "{what}: {last:?} lacks {text:?}");
    }

    fn set_real(&self, vr: &[u32], v: &[f64]) -> fmi2Status {
        unsafe { (self.api.fmi2SetReal)(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }

    fn set_integer(&self, vr: u32, v: i32) -> fmi2Status {
        unsafe { (self.api.fmi2SetInteger)(self.c, &vr, 1, &v) }
    }

    fn get_real(&self, vr: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vr.len()];
        let s = unsafe { (self.api.fmi2GetReal)(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        (s, out)
    }

    fn reals(&self, vr: &[u32]) -> Vec<f64> {
        let (s, v) = self.get_real(vr);
        self.ok("fmi2GetReal", s);
        v
    }

    fn get_integer(&self, vr: u32) -> i32 {
        let mut v = -1;
        self.ok("fmi2GetInteger", unsafe {
            (self.api.fmi2GetInteger)(self.c, &vr, 1, &mut v)
        });
        v
    }

    fn set_rate(&self, vr: u32, rate: f64) -> fmi2Status {
        unsafe { (self.api.fmi2SetRealInputDerivatives)(self.c, &vr, 1, &1, &rate) }
    }

    fn output_derivatives(&self, vr: &[u32]) -> Vec<f64> {
        let order = vec![1; vr.len()];
        let mut out = vec![f64::NAN; vr.len()];
        self.ok("fmi2GetRealOutputDerivatives", unsafe {
            (self.api.fmi2GetRealOutputDerivatives)(
                self.c,
                vr.as_ptr(),
                vr.len(),
                order.as_ptr(),
                out.as_mut_ptr(),
            )
        });
        out
    }

    fn setup(&self, start: f64) -> fmi2Status {
        unsafe { (self.api.fmi2SetupExperiment)(self.c, 0, 0.0, start, 0, 0.0) }
    }

    fn enter(&self) -> fmi2Status {
        unsafe { (self.api.fmi2EnterInitializationMode)(self.c) }
    }

    fn exit(&self) -> fmi2Status {
        unsafe { (self.api.fmi2ExitInitializationMode)(self.c) }
    }

    fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { (self.api.fmi2DoStep)(self.c, t, h, fmi2False) }
    }

    /// Setup at t = 0, the given (vr, value) set in initialisation mode, initialised.
    fn initialised(self, values: &[(u32, f64)]) -> Fmu {
        self.ok("setup", self.setup(0.0));
        self.ok("enter", self.enter());
        for &(vr, x) in values {
            self.ok("fmi2SetReal", self.set_real(&[vr], &[x]));
        }
        self.ok("exit", self.exit());
        self
    }

    fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = null_mut();
        self.ok("fmi2GetFMUstate", unsafe {
            (self.api.fmi2GetFMUstate)(self.c, &mut s)
        });
        assert!(!s.is_null());
        s
    }

    fn free_state(&self, mut s: fmi2FMUstate) {
        self.ok("fmi2FreeFMUstate", unsafe {
            (self.api.fmi2FreeFMUstate)(self.c, &mut s)
        });
        assert!(s.is_null());
    }

    fn serialized(&self) -> Vec<u8> {
        let s = self.get_state();
        let mut n = 0usize;
        self.ok("size", unsafe {
            (self.api.fmi2SerializedFMUstateSize)(self.c, s, &mut n)
        });
        let mut buf = vec![0u8; n];
        self.ok("serialize", unsafe {
            (self.api.fmi2SerializeFMUstate)(self.c, s, buf.as_mut_ptr() as *mut fmi2Byte, n)
        });
        self.free_state(s);
        buf
    }

    /// fmi2DeSerializeFMUstate of `bytes`: the state, or the status and message.
    fn deserialize(&self, bytes: &[u8]) -> Result<fmi2FMUstate, (fmi2Status, String)> {
        let mut s: fmi2FMUstate = null_mut();
        let st = unsafe {
            (self.api.fmi2DeSerializeFMUstate)(
                self.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut s,
            )
        };
        if st == fmi2OK {
            Ok(s)
        } else {
            Err((st, self.last()))
        }
    }

    fn restore(&self, bytes: &[u8]) {
        let s = self.deserialize(bytes).unwrap_or_else(|e| panic!("{e:?}"));
        self.ok("fmi2SetFMUstate", unsafe {
            (self.api.fmi2SetFMUstate)(self.c, s)
        });
        self.free_state(s);
    }

    /// `n` steps of `h` from `t`; the bit patterns of x, v, a after each.
    fn run(&self, t: f64, h: f64, n: usize) -> Vec<u64> {
        let mut bits = Vec::new();
        for i in 0..n {
            self.ok("fmi2DoStep", self.step(t + i as f64 * h, h));
            bits.extend(self.reals(&[X, V, A]).iter().map(|x| x.to_bits()));
        }
        bits
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { (self.api.fmi2FreeInstance)(self.c) };
        let problems = self.sink.problems.lock().unwrap();
        assert!(problems.is_empty(), "logger problems: {problems:?}");
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

#[test]
fn the_full_lifecycle_through_the_function_table() {
    let api = Fmi2Functions::of::<Oscillator>();
    let platform = unsafe { std::ffi::CStr::from_ptr((api.fmi2GetTypesPlatform)()) };
    assert_eq!(platform.to_str().unwrap(), "default");
    let version = unsafe { std::ffi::CStr::from_ptr((api.fmi2GetVersion)()) };
    assert_eq!(version.to_str().unwrap(), "2.0");

    let u = osc("lifecycle");
    u.ok("setup", unsafe {
        (u.api.fmi2SetupExperiment)(u.c, 1, 1e-8, 2.0, 1, 3.0)
    });
    assert!(u.last().contains("not used"), "{}", u.last());
    u.ok("enter", u.enter());
    // In initialisation mode the outputs are those of the start values.
    let x0 = 0.25;
    u.ok("set", u.set_real(&[MASS, STIFFNESS, X0], &[2.0, 50.0, x0]));
    u.ok("set interpolation", u.set_integer(INTERPOLATION, 2));
    assert_eq!(u.get_integer(INTERPOLATION), 2);
    assert_eq!(u.reals(&[X, V, A]), vec![x0, 0.0, -50.0 * x0 / 2.0]);
    u.ok("exit", u.exit());
    assert_eq!(u.reals(&[X, V, MASS, STIFFNESS]), vec![x0, 0.0, 2.0, 50.0]);
    let mut t = 2.0;
    for _ in 0..100 {
        u.ok("step", u.step(t, 0.01));
        t += 0.01;
    }
    let mut last = f64::NAN;
    u.ok("last successful time", unsafe {
        (u.api.fmi2GetRealStatus)(u.c, fmi2LastSuccessfulTime, &mut last)
    });
    assert!((last - 3.0).abs() < 1e-12, "{last}");
    // Past the stop time: refused, nothing changed.
    let before = u.reals(&[X, V]);
    u.refused("step past stop", u.step(t, 0.5), "stop time");
    assert_eq!(u.reals(&[X, V]), before);
    u.ok("terminate", unsafe { (u.api.fmi2Terminate)(u.c) });
    // Outputs stay readable after termination.
    assert_eq!(u.reals(&[X, V]), before);
    u.ok("reset", unsafe { (u.api.fmi2Reset)(u.c) });
    // Reset: back to the start values, and a second run from there.
    let u = u.initialised(&[]);
    assert_eq!(u.reals(&[X, V, MASS]), vec![0.1, 0.0, 1.0]);
    assert_eq!(u.get_integer(INTERPOLATION), 1);
    u.ok("step", u.step(0.0, 0.5));
    u.ok("terminate", unsafe { (u.api.fmi2Terminate)(u.c) });
}

#[test]
fn calls_in_the_wrong_state_are_refused_as_illegal_call_sequence() {
    const ILLEGAL: &str = "illegal call sequence";
    let u = osc("states");
    let mut out = [0.0];
    // Instantiated.
    u.refused("DoStep", u.step(0.0, 0.1), ILLEGAL);
    u.refused("Exit", u.exit(), ILLEGAL);
    u.refused("GetReal", u.get_real(&[X]).0, ILLEGAL);
    u.refused("Terminate", unsafe { (u.api.fmi2Terminate)(u.c) }, ILLEGAL);
    u.refused(
        "GetRealStatus",
        unsafe { (u.api.fmi2GetRealStatus)(u.c, fmi2LastSuccessfulTime, out.as_mut_ptr()) },
        ILLEGAL,
    );
    u.refused(
        "GetRealOutputDerivatives",
        unsafe { (u.api.fmi2GetRealOutputDerivatives)(u.c, &X, 1, &1, out.as_mut_ptr()) },
        ILLEGAL,
    );
    u.refused(
        "CancelStep",
        unsafe { (u.api.fmi2CancelStep)(u.c) },
        ILLEGAL,
    );
    // Initialisation mode.
    u.ok("setup", u.setup(0.0));
    u.ok("enter", u.enter());
    u.refused("Setup", u.setup(0.0), ILLEGAL);
    u.refused("Enter", u.enter(), ILLEGAL);
    u.refused("DoStep", u.step(0.0, 0.1), ILLEGAL);
    u.refused("Terminate", unsafe { (u.api.fmi2Terminate)(u.c) }, ILLEGAL);
    // Running: a fixed parameter and an output cannot be set (the message names why).
    u.ok("exit", u.exit());
    u.refused("Exit", u.exit(), ILLEGAL);
    u.refused("set x0", u.set_real(&[X0], &[0.5]), "fixed parameter");
    u.refused("set x", u.set_real(&[X], &[0.5]), "output");
    // Failed or terminated: no steps, no sets.
    u.ok("terminate", unsafe { (u.api.fmi2Terminate)(u.c) });
    u.refused("DoStep", u.step(0.0, 0.1), ILLEGAL);
    u.refused("SetReal", u.set_real(&[F], &[1.0]), ILLEGAL);
    u.refused("Rate", u.set_rate(F, 1.0), ILLEGAL);
    u.refused("Terminate", unsafe { (u.api.fmi2Terminate)(u.c) }, ILLEGAL);
    u.refused("Setup", u.setup(0.0), ILLEGAL);
    // Refusals did not move the instance: it still reads like a terminated one.
    assert_eq!(u.reals(&[X]), vec![0.1]);
}

#[test]
fn invalid_values_are_refused_and_change_nothing() {
    let u = osc("values").initialised(&[]);
    for (vr, bad) in [
        (MASS, 0.0),
        (MASS, -1.0),
        (STIFFNESS, 0.0),
        (DAMPING, -1e-3),
        (F, 2e6),
        (F, f64::NAN),
        (MASS, f64::INFINITY),
    ] {
        u.refused("value", u.set_real(&[vr], &[bad]), "is invalid");
    }
    u.refused(
        "interpolation",
        u.set_integer(INTERPOLATION, 3),
        "is invalid",
    );
    // Together or not at all: a valid mass with an invalid damping changes neither.
    u.refused(
        "pair",
        u.set_real(&[MASS, DAMPING], &[2.0, -1.0]),
        "is invalid",
    );
    assert_eq!(u.reals(&[MASS, DAMPING]), vec![1.0, 0.5]);
    u.refused(
        "unknown",
        u.set_real(&[4], &[1.0]),
        "unknown value reference 4",
    );
    u.refused(
        "type",
        u.set_real(&[INTERPOLATION], &[1.0]),
        "is of type Integer, not Real",
    );
    u.refused("rate of an output", u.set_rate(X, 1.0), "is not an input");
    u.refused("rate", u.set_rate(F, f64::NAN), "must be finite");
    // Mid-run tuning is accepted.
    u.ok(
        "tune",
        u.set_real(&[MASS, DAMPING, STIFFNESS], &[2.0, 1.0, 10.0]),
    );
    u.ok("tune interpolation", u.set_integer(INTERPOLATION, 2));
    assert_eq!(u.reals(&[A]), vec![(-10.0 * 0.1) / 2.0]);
}

#[test]
fn a_wrong_guid_is_refused() {
    let api = Fmi2Functions::of::<Oscillator>();
    assert_ne!(oscillator::guid(), nose_gear_shimmy::fmi::guid());
    assert_eq!(oscillator::guid().len(), 38);
    for wrong in [
        nose_gear_shimmy::fmi::guid(),
        "{00000000-0000-0000-0000-000000000000}",
        "",
    ] {
        let e = instantiate(api, "wrong", wrong)
            .err()
            .expect("instantiated");
        assert!(e.contains("does not match"), "{e}");
        assert!(e.contains(oscillator::guid()), "{e}");
    }
    // And the gear does not take the oscillator's.
    let e = instantiate(
        nose_gear_shimmy::fmi::api::exported_functions(),
        "gear",
        oscillator::guid(),
    )
    .err()
    .expect("instantiated");
    assert!(e.contains("does not match"), "{e}");
    // NULL GUID.
    let sink = LogSink::new(true);
    let cb = callbacks(&sink);
    let c = unsafe {
        (api.fmi2Instantiate)(c"n".as_ptr(), fmi2CoSimulation, null(), null(), &*cb, 0, 1)
    };
    assert!(c.is_null());
    assert!(sink.last().contains("fmuGUID is NULL"), "{}", sink.last());
}

#[test]
fn fmu_states_continue_bit_identically() {
    let u = osc("states").initialised(&[(DAMPING, 0.3), (F, 4.0)]);
    u.ok("rate", u.set_rate(F, -2.0));
    u.run(0.0, 0.01, 50);
    // In memory.
    let s = u.get_state();
    let bytes = u.serialized();
    let reference = u.run(0.5, 0.01, 80);
    u.ok("set", unsafe { (u.api.fmi2SetFMUstate)(u.c, s) });
    assert_eq!(u.run(0.5, 0.01, 80), reference);
    // Serialized, into the same instance and into a fresh one.
    u.restore(&bytes);
    assert_eq!(u.run(0.5, 0.01, 80), reference);
    let fresh = osc("fresh");
    fresh.restore(&bytes);
    assert_eq!(fresh.run(0.5, 0.01, 80), reference);
    fresh.restore(&bytes);
    assert_eq!(fresh.serialized(), bytes);
    // A state of another instance, reused as the target of fmi2GetFMUstate.
    let mut slot = s;
    u.ok("reuse", unsafe { (u.api.fmi2GetFMUstate)(u.c, &mut slot) });
    assert_eq!(slot, s);
    u.free_state(s);
    // The serialized form starts with the oscillator's own magic, and every corruption
    // is refused.
    assert_eq!(&bytes[..4], b"OSC1");
    for i in 0..bytes.len() {
        let mut b = bytes.clone();
        b[i] ^= 0x04;
        assert!(u.deserialize(&b).is_err(), "flip at {i}");
    }
    assert!(u.deserialize(&bytes[..bytes.len() - 1]).is_err());
}

/// Every 8-byte window of a running state's payload set to a hostile value, with length
/// and checksum repaired so that only the value checks stand between the bytes and the
/// model: each is refused, or restores a state whose outputs are finite, whose own
/// serialization the FMU takes back, and that steps (fmi2OK or fmi2Discard).
#[test]
fn crafted_states_are_refused_or_harmless() {
    let u = osc("source").initialised(&[(F, 20.0)]);
    u.ok("rate", u.set_rate(F, 5.0));
    u.run(0.0, 0.01, 10);
    let bytes = u.serialized();
    let target = osc("target");
    let h = fmu_state::HEADER_LEN;
    let (mut refused, mut accepted) = (0, 0);
    for i in h..bytes.len() - 7 {
        for x in [
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            1e308,
            -1e308,
            0.0,
            -1.0,
            5e-324,
            3.0,
        ] {
            let mut b = bytes.clone();
            b[i..i + 8].copy_from_slice(&x.to_le_bytes());
            let sum = fnv1a64(0xcbf2_9ce4_8422_2325, &b[h..]);
            b[16..24].copy_from_slice(&sum.to_le_bytes());
            let Ok(s) = target.deserialize(&b) else {
                refused += 1;
                continue;
            };
            accepted += 1;
            target.ok("set", unsafe { (target.api.fmi2SetFMUstate)(target.c, s) });
            target.free_state(s);
            // The FMU takes back its own state of what it accepted.
            let own = target.serialized();
            target.restore(&own);
            assert_eq!(target.serialized(), own, "offset {i}, {x}");
            let (st, out) = target.get_real(&[X, V, A]);
            if st == fmi2OK {
                assert!(
                    out.iter().all(|v| v.is_finite()),
                    "offset {i}, {x}: {out:?}"
                );
                let mut t = f64::NAN;
                let running = unsafe {
                    (target.api.fmi2GetRealStatus)(target.c, fmi2LastSuccessfulTime, &mut t)
                } == fmi2OK;
                let s = target.step(t, 0.01);
                if running && s != fmi2Error {
                    assert!(s == fmi2OK || s == fmi2Discard, "offset {i}, {x}");
                    let out = target.reals(&[X, V, A]);
                    assert!(
                        out.iter().all(|v| v.is_finite()),
                        "offset {i}, {x}: {out:?}"
                    );
                }
            }
            unsafe { (target.api.fmi2Reset)(target.c) };
        }
    }
    assert!(
        refused > 0 && accepted > 0,
        "{refused} refused, {accepted} accepted"
    );
}

#[test]
fn a_state_of_the_other_model_is_refused() {
    let o = osc("osc").initialised(&[]);
    o.run(0.0, 0.01, 3);
    let gear = instantiate(
        nose_gear_shimmy::fmi::api::exported_functions(),
        "gear",
        nose_gear_shimmy::fmi::guid(),
    )
    .unwrap();
    gear.ok("setup", gear.setup(0.0));
    gear.ok("enter", gear.enter());
    gear.ok("exit", gear.exit());
    gear.run(0.0, 0.01, 3);
    let gear_bytes = gear.serialized();
    let osc_bytes = o.serialized();
    assert_eq!(&gear_bytes[..4], b"NGS1");
    let (s, e) = o.deserialize(&gear_bytes).unwrap_err();
    assert_eq!(s, fmi2Error);
    assert!(e.contains("not a Oscillator FMU state"), "{e}");
    let (s, e) = gear.deserialize(&osc_bytes).unwrap_err();
    assert_eq!(s, fmi2Error);
    assert!(e.contains("not a NoseGearShimmy FMU state"), "{e}");
    // Each takes its own.
    o.restore(&osc_bytes);
    gear.restore(&gear_bytes);
}

/// Free decay, F = 0: x(t) = e^(-ζωt) (x0 cos ωd t + (v0 + ζω x0)/ωd sin ωd t).
#[test]
fn free_decay_follows_the_closed_form() {
    let (m, c, k, x0, v0) = (2.0, 0.8, 50.0, 0.1, -0.3);
    let u = osc("decay").initialised(&[
        (MASS, m),
        (DAMPING, c),
        (STIFFNESS, k),
        (X0, x0),
        (oscillator::V0, v0),
    ]);
    let w = f64::sqrt(k / m);
    let zeta = c / (2.0 * f64::sqrt(k * m));
    let wd = w * f64::sqrt(1.0 - zeta * zeta);
    let sigma = zeta * w;
    let b = (v0 + sigma * x0) / wd;
    let exact = |t: f64| {
        let (s, co) = (wd * t).sin_cos();
        let e = (-sigma * t).exp();
        let x = e * (x0 * co + b * s);
        let v = e * (-sigma * (x0 * co + b * s) + wd * (-x0 * s + b * co));
        (x, v)
    };
    let h = 0.01;
    let mut worst = 0.0f64;
    for i in 0..1000 {
        u.ok("step", u.step(i as f64 * h, h));
        let t = (i + 1) as f64 * h;
        let (x, v) = exact(t);
        let got = u.reals(&[X, V, A]);
        worst = worst.max((got[0] - x).abs()).max((got[1] - v).abs() / w);
        assert!(close(got[0], x, 1e-11), "t {t}: x {} vs {x}", got[0]);
        assert!(close(got[1], v, 1e-10), "t {t}: v {} vs {v}", got[1]);
        assert!(close(got[2], (-c * v - k * x) / m, 1e-9), "t {t}: a");
    }
    assert!(worst < 1e-12, "{worst}");
    // Decayed by e^(-σ·10 s).
    assert!(u.reals(&[X])[0].abs() < 0.12 * (-sigma * 10.0).exp());
}

/// A constant force from rest: x(t) = F/k (1 − e^(-σt)(cos ωd t + σ/ωd sin ωd t)), which
/// settles at the static deflection F/k.
#[test]
fn a_constant_force_settles_at_the_static_deflection() {
    let (m, c, k, force) = (1.0, 8.0, 100.0, 30.0);
    let u = osc("static").initialised(&[(X0, 0.0), (DAMPING, c), (STIFFNESS, k), (F, force)]);
    let w = f64::sqrt(k / m);
    let sigma = c / (2.0 * m);
    let wd = f64::sqrt(w * w - sigma * sigma);
    let h = 0.02;
    for i in 0..500 {
        u.ok("step", u.step(i as f64 * h, h));
        let t = (i + 1) as f64 * h;
        let (s, co) = (wd * t).sin_cos();
        let x = force / k * (1.0 - (-sigma * t).exp() * (co + sigma / wd * s));
        assert!(close(u.reals(&[X])[0], x, 1e-12), "t {t}");
    }
    let got = u.reals(&[X, V, A, F]);
    assert!((got[0] - force / k).abs() < 1e-12, "{got:?}");
    assert!(got[1].abs() < 1e-10 && got[2].abs() < 1e-9, "{got:?}");
    // One long step lands on the same point (exact integration, not a fixed step).
    let v =
        osc("static, one step").initialised(&[(X0, 0.0), (DAMPING, c), (STIFFNESS, k), (F, force)]);
    v.ok("step", v.step(0.0, 10.0));
    assert!(close(v.reals(&[X])[0], got[0], 1e-12));
}

/// A force ramp F = r·t on the undamped oscillator from rest:
/// x(t) = (r/k)(t − sin(ωt)/ω); the input advances along the ramp, the output
/// derivatives are (v, a, (r − k v)/m), with `interpolation` = 2 the force is held, and
/// a ramp that would leave the force's range is discarded.
#[test]
fn a_force_ramp_follows_the_closed_form() {
    let (m, k, r) = (0.5, 8.0, 3.0);
    let u = osc("ramp").initialised(&[
        (X0, 0.0),
        (DAMPING, 0.0),
        (MASS, m),
        (STIFFNESS, k),
        (STROKE, 1e12),
    ]);
    u.ok("rate", u.set_rate(F, r));
    let w = f64::sqrt(k / m);
    let h = 0.05;
    for i in 0..200 {
        u.ok("step", u.step(i as f64 * h, h));
        let t = (i + 1) as f64 * h;
        let x = r / k * (t - (w * t).sin() / w);
        let v = r / k * (1.0 - (w * t).cos());
        let got = u.reals(&[X, V, A, F]);
        assert!(close(got[0], x, 1e-11), "t {t}: {} vs {x}", got[0]);
        assert!(close(got[1], v, 1e-11), "t {t}: {} vs {v}", got[1]);
        assert!(close(got[3], r * t, 1e-12), "t {t}: F {}", got[3]);
        let d = u.output_derivatives(&[X, V, A]);
        assert_eq!(d[0], got[1]);
        assert_eq!(d[1], got[2]);
        assert!(close(d[2], (r - k * got[1]) / m, 1e-12));
    }
    // Held: the force stays at its value and its derivative no longer counts.
    u.ok("hold", u.set_integer(INTERPOLATION, 2));
    let f = u.reals(&[F])[0];
    u.ok("step", u.step(10.0, 1.0));
    assert_eq!(u.reals(&[F])[0], f);
    let d = u.output_derivatives(&[A]);
    let now = u.reals(&[V, A]);
    assert!(close(d[0], -k * now[0] / m, 1e-12));
    // A ramp that would leave the force's range within the step is discarded.
    u.ok("ramp", u.set_integer(INTERPOLATION, 1));
    u.ok("fast rate", u.set_rate(F, 1e9));
    let before = u.reals(&[X, V, F]);
    assert_eq!(u.step(11.0, 0.1), fmi2Discard);
    assert!(u.last().contains("the force would leave"), "{}", u.last());
    assert_eq!(u.reals(&[X, V, F]), before);
}

/// A step that would end past the stroke is discarded: the instance stays at the start
/// of the step (fmi2LastSuccessfulTime), in StepFailed, until a saved state is restored.
#[test]
fn a_step_past_the_stroke_is_discarded() {
    let u = osc("stroke").initialised(&[(X0, 0.0), (F, 50.0), (STROKE, 0.6)]);
    // Static deflection 0.5 m, the first overshoot beyond 0.6 m.
    let saved = u.serialized();
    let mut t = 0.0;
    let h = 0.01;
    let status = loop {
        let s = u.step(t, h);
        if s != fmi2OK {
            break s;
        }
        t += h;
        assert!(t < 1.0, "the stroke was never reached");
    };
    assert_eq!(status, fmi2Discard, "{}", u.last());
    assert!(u.last().contains("past the stroke"), "{}", u.last());
    let x = u.reals(&[X])[0];
    assert!(x.abs() <= 0.6 && x > 0.5, "{x}");
    let mut last = f64::NAN;
    let mut terminated = fmi2False;
    unsafe {
        u.ok(
            "status",
            (u.api.fmi2GetRealStatus)(u.c, fmi2LastSuccessfulTime, &mut last),
        );
        u.ok(
            "status",
            (u.api.fmi2GetBooleanStatus)(u.c, fmi2Terminated, &mut terminated),
        );
    }
    assert_eq!(last, t);
    assert_eq!(terminated, fmi2True);
    u.refused("step in StepFailed", u.step(t, h), "illegal call sequence");
    // Restored, with a longer stroke the same run goes on.
    u.restore(&saved);
    u.ok("stroke", u.set_real(&[STROKE], &[2.0]));
    u.run(0.0, h, 200);
}

#[test]
fn the_model_description_lists_the_variables_with_their_value_references() {
    let xml = model_description_xml_of::<Oscillator>().unwrap();
    assert!(xml.contains(r#"modelName="Oscillator""#), "{xml}");
    assert!(xml.contains(&format!(r#"guid="{}""#, oscillator::guid())));
    assert!(xml.contains(r#"modelIdentifier="Oscillator""#));
    assert!(xml.contains(r#"maxOutputDerivativeOrder="1""#));
    assert_eq!(
        xml.matches("<ScalarVariable ").count(),
        Oscillator::variables().len()
    );
    let mut at = 0;
    for v in Oscillator::variables() {
        let head = format!(
            r#"<ScalarVariable name="{}" valueReference="{}" "#,
            v.name, v.vr
        );
        let i = xml[at..]
            .find(&head)
            .unwrap_or_else(|| panic!("{head} missing or out of order"));
        at += i + head.len();
        let row = &xml[at..at + xml[at..].find("</ScalarVariable>").unwrap()];
        assert!(
            row.contains(&format!(r#"causality="{}""#, v.causality.as_str())),
            "{row}"
        );
        assert!(row.contains(&format!(r#"variability="{}""#, v.variability.as_str())));
    }
    assert!(
        xml.contains(r#"<Integer min="1" max="2" start="1"/>"#),
        "{xml}"
    );
    // a depends directly on F (index 1); x and v on nothing.
    assert!(
        xml.contains(r#"<Unknown index="4" dependencies="1"/>"#),
        "{xml}"
    );
    assert!(
        xml.contains(r#"<Unknown index="2" dependencies=""/>"#),
        "{xml}"
    );
    // The gear's description is a different model.
    let gear = nose_gear_shimmy::fmi::model_description_xml().unwrap();
    assert!(!gear.contains(oscillator::guid()));
}

/// The layer checks a step's end point against the stop time, but not for overflow: at
/// t = stop = f64::MAX, a step of 1e300 s ends at +inf, and `stop + tolerance` is +inf
/// too, so the step is accepted and the instance's time becomes +inf. The FMU then
/// serializes a state its own decoder refuses ("times are not finite"), and every
/// further DoStep is refused. The gear hides it (its integrator fails such a step); the
/// oscillator, which does not depend on absolute time, completes it. Found by the fuzz
/// harness in a long run (`FUZZ_ITERATIONS=20000 FUZZ_CALLS=200 FUZZ_SEED=12345`);
/// replay: `FUZZ_SEED=4611686018427403986 FUZZ_ITERATIONS=1 FUZZ_CALLS=200 cargo test
/// --release --test fuzz_api fuzz_call_sequences_of_the_second_model`. The layer now
/// refuses a step whose end is not finite.
#[test]
fn a_step_whose_end_time_overflows_is_refused() {
    let u = osc("overflow");
    u.ok("setup", unsafe {
        (u.api.fmi2SetupExperiment)(u.c, 0, 0.0, f64::MAX, 1, f64::MAX)
    });
    u.ok("enter", u.enter());
    u.ok("exit", u.exit());
    let saved = u.serialized();
    let s = u.step(f64::MAX, 1e300);
    let state = u.serialized();
    assert!(
        u.deserialize(&state).is_ok(),
        "the FMU refuses its own state after the step ({}): {:?}",
        status_name(s),
        u.deserialize(&state).err()
    );
    assert_eq!(s, fmi2Error, "a step to +inf was accepted");
    assert_eq!(state, saved);
}

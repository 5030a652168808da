//! Randomized call-sequence fuzzing of the FMI 3.0 functions of the gear, judged against
//! a model of the FMI 3.0 Co-Simulation state machine written here from the standard
//! (FMI 3.0 sections 3.2 and 4.2; for an FMU without Event Mode, clocks or structural
//! parameters), independent of the implementation's table.
//!
//! A seeded driver calls the exported `fmi3*` functions the way a careless or hostile
//! importer would: every state, calls of every kind in it, NULL arrays with nValues > 0,
//! nValues that do not match, unknown value references, NaN/Inf/denormals, wrong and
//! huge communication points and steps, `time` and `der(<input>)` variables, random,
//! mutated and FMI 2.0 serialized states, Reset at odd times, functions of interface
//! types the FMU does not provide, dependency queries (of outputs, of other variables,
//! with buffers too small, larger or NULL). Checked after every call:
//! - nothing panics (a panic caught at the boundary would be fmi3Fatal: a failure);
//! - the status is the one the model allows for that call, state and arguments;
//! - the dependencies answered are those the FMI 3.0 model description's
//!   `<ModelStructure>` declares (read here with a scanner of its own): its
//!   `<InitialUnknown>` elements before `fmi3ExitInitializationMode`, its `<Output>`
//!   elements after;
//! - the state-machine state equals the model's;
//! - a call answered with fmi3Error changes nothing observable: the serialized instance
//!   (FMU-state encoding of its core) is the same bytes before and after;
//! - after each call, outputs read with fmi3GetFloat64 where allowed are finite;
//! - every message uses a declared category.
//!
//! `FMI3_FUZZ_ITERATIONS` sequences (default 300) of `FMI3_FUZZ_CALLS` calls (default
//! 80) from `FMI3_FUZZ_SEED`; a failure prints the seed and the trace.

#![allow(non_upper_case_globals)]

#[path = "support/fmi3_unit.rs"]
mod fmi3_unit;
mod reliability_support;

use fmi3_unit::Unit3;
use nose_gear_shimmy::fmi::fmi3::types::*;
use nose_gear_shimmy::fmi::fmu_state;
use nose_gear_shimmy::fmi::gear::{self, Gear};
use nose_gear_shimmy::fmi::instance::Instance;
use nose_gear_shimmy::fmi::state_machine::{Api, FmuState};
use nose_gear_shimmy::fmi::variables::{Causality, VarType, Variability, Variable};
use reliability_support::{env_or, Rng, Unit};
use std::ptr::{null, null_mut};

/// The model's states (FMI 3.0 names).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum S {
    Instantiated,
    Initialization,
    Step,
    /// After a step that could not be completed (this FMU: fmi3Error, instance at its
    /// last accepted point).
    StepFailed,
    Terminated,
}

fn from_impl(s: FmuState) -> Option<S> {
    match s {
        FmuState::Instantiated => Some(S::Instantiated),
        FmuState::InitializationMode => Some(S::Initialization),
        FmuState::StepComplete => Some(S::Step),
        FmuState::StepFailed => Some(S::StepFailed),
        FmuState::Terminated => Some(S::Terminated),
        _ => None,
    }
}

/// What the model knows besides the state.
#[derive(Clone, Copy, Debug)]
struct Model {
    s: S,
    time: f64,
    stop: Option<f64>,
}

const DECLARED: [&str; 5] = [
    "logEvents",
    "logStatusWarning",
    "logStatusDiscard",
    "logStatusError",
    "logStatusFatal",
];

const TIME: u32 = 1000;
const DER: [u32; 2] = [1001, 1002];

fn core_bytes(u: &Unit3) -> Vec<u8> {
    let inst = unsafe { &*(u.c as *const Instance<Gear>) };
    fmu_state::encode_for(Api::Fmi3, inst.core())
}

fn impl_state(u: &Unit3) -> FmuState {
    unsafe { &*(u.c as *const Instance<Gear>) }.state()
}

/// Whether `v` may be set in `s` (FMI 3.0: Instantiated — exact/approx; Initialization
/// — exact and inputs; Step Mode — inputs and tunable parameters).
fn settable(v: &Variable, s: S) -> bool {
    let before = matches!(s, S::Instantiated | S::Initialization);
    match v.causality {
        Causality::Output => false,
        Causality::Input => before || s == S::Step,
        Causality::Parameter => match v.variability {
            Variability::Fixed => before,
            _ => before || s == S::Step,
        },
    }
}

fn value_ok(v: &Variable, x: f64) -> bool {
    x.is_finite()
        && v.range.is_none_or(|r| r.contains(x))
        && (v.var_type != VarType::Integer || x.fract() == 0.0)
}

/// Each dependent of one list of `<ModelStructure>` with what it depends on.
type Declared = Vec<(u32, Vec<u32>)>;

/// The FMI 3.0 model description's `<ModelStructure>`: (Outputs, InitialUnknowns).
fn model_structure() -> (Declared, Declared) {
    let xml =
        nose_gear_shimmy::fmi::model_description_xml_fmi3().expect("the FMI 3.0 model description");
    let structure = xml
        .split("<ModelStructure>")
        .nth(1)
        .expect("ModelStructure");
    // No dependenciesKind: every kind is "dependent" (no particular structure).
    assert!(!structure.contains("dependenciesKind"));
    let list = |tag: &str| -> Declared {
        structure
            .split(&format!("<{tag} "))
            .skip(1)
            .map(|rest| {
                // A space before every attribute, the first one too.
                let head = format!(" {}", rest.split('>').next().unwrap_or(""));
                let attr = |name: &str| {
                    head.split(&format!(" {name}=\""))
                        .nth(1)
                        .and_then(|s| s.split('"').next())
                        .unwrap_or_else(|| panic!("<{tag}{head}>: no {name}"))
                        .to_string()
                };
                let knowns = attr("dependencies")
                    .split_whitespace()
                    .map(|x| x.parse().unwrap())
                    .collect();
                (attr("valueReference").parse().unwrap(), knowns)
            })
            .collect()
    };
    (list("Output"), list("InitialUnknown"))
}

struct Driver {
    rng: Rng,
    trace: Vec<String>,
    saved: Vec<Vec<u8>>,
    fmi2_state: Vec<u8>,
    outputs: Declared,
    initial_unknowns: Declared,
}

impl Driver {
    fn hostile(&mut self) -> f64 {
        *self.rng.pick(&[
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            -1.0,
            0.0,
            5e-324,
            1e300,
            -1e300,
            1e-12,
        ])
    }

    fn value_for(&mut self, v: &Variable) -> f64 {
        if self.rng.chance(0.2) {
            return self.hostile();
        }
        if v.var_type == VarType::Integer {
            return *self.rng.pick(&[1.0, 2.0, 3.0, 1.0, 0.0, 4.0]);
        }
        match v.causality {
            Causality::Input if v.name == "V" => self.rng.uniform(0.0, 60.0),
            Causality::Input => self.rng.uniform(0.0, 20000.0),
            _ => v.start.unwrap_or(0.0) * self.rng.uniform(0.9, 1.1),
        }
    }

    /// A value reference: mostly of `t`, sometimes of the other type, FMI 3.0's own or
    /// unknown.
    fn vr(&mut self, t: VarType) -> u32 {
        let table = gear::all();
        match self.rng.below(10) {
            0 => *self.rng.pick(&[18, 99, 999, 4242, u32::MAX, TIME - 1]),
            1 if t == VarType::Real => TIME,
            2 | 3 if t == VarType::Real => *self.rng.pick(&DER),
            _ => {
                let of_type: Vec<&Variable> = table
                    .iter()
                    .filter(|v| v.var_type == t || self.rng.chance(0.05))
                    .collect();
                self.rng.pick(&of_type).vr
            }
        }
    }
}

/// One call: returns (status, whether the model expects it to succeed, what it is).
fn one_call(d: &mut Driver, u: &Unit3, m: &mut Model) -> (fmi3Status, Vec<fmi3Status>, String) {
    let f = u.f;
    let c = u.c;
    let s = m.s;
    let k = d.rng.below(21);
    unsafe {
        match k {
            0 => {
                let tol = if d.rng.chance(0.5) {
                    Some(d.rng.log_uniform(1e-16, 1.0))
                } else {
                    None
                };
                let tol = if d.rng.chance(0.1) {
                    Some(d.hostile())
                } else {
                    tol
                };
                let start = if d.rng.chance(0.1) {
                    d.hostile()
                } else {
                    d.rng.uniform(-1.0, 1.0)
                };
                let stop = if d.rng.chance(0.5) {
                    Some(start + d.rng.uniform(-0.1, 2.0))
                } else {
                    None
                };
                let st = u.enter(tol, start, stop);
                let args = start.is_finite()
                    && tol.is_none_or(|t| t.is_finite() && t > 0.0)
                    && stop.is_none_or(|p| p.is_finite() && p >= start);
                let expect = if s == S::Instantiated && args {
                    m.s = S::Initialization;
                    m.time = start;
                    m.stop = stop;
                    let clamped = tol.is_some_and(|t| !(1e-14..=1e-2).contains(&t));
                    // Warned when the tolerance is brought into range (unless the
                    // parameter was set explicitly, which the model does not track).
                    if clamped {
                        vec![fmi3Warning, fmi3OK]
                    } else {
                        vec![fmi3OK]
                    }
                } else {
                    vec![fmi3Error]
                };
                (
                    st,
                    expect,
                    format!("EnterInitializationMode({tol:?}, {start}, {stop:?})"),
                )
            }
            1 => {
                let st = u.exit();
                let expect = if s == S::Initialization {
                    m.s = S::Step;
                    vec![fmi3OK, fmi3Error] // Error: parameters without a valid start
                } else {
                    vec![fmi3Error]
                };
                (st, expect, "ExitInitializationMode".into())
            }
            2..=5 => {
                let n = 1 + d.rng.below(4);
                let vrs: Vec<u32> = (0..n).map(|_| d.vr(VarType::Real)).collect();
                let vals: Vec<f64> = vrs
                    .iter()
                    .map(|&vr| match gear::lookup(vr) {
                        Some(v) => d.value_for(v),
                        None if d.rng.chance(0.2) => d.hostile(),
                        None => d.rng.uniform(-10.0, 10.0),
                    })
                    .collect();
                let bad_n = d.rng.chance(0.05);
                let null_values = !bad_n && d.rng.chance(0.03);
                let st = if bad_n {
                    (f.fmi3SetFloat64)(c, vrs.as_ptr(), n, vals.as_ptr(), n + 1)
                } else if null_values {
                    (f.fmi3SetFloat64)(c, vrs.as_ptr(), n, null(), n)
                } else {
                    u.set(&vrs, &vals)
                };
                let table_ok = |vr: u32, x: f64| match gear::lookup(vr) {
                    Some(v) => v.var_type == VarType::Real && settable(v, s) && value_ok(v, x),
                    None if DER.contains(&vr) => {
                        x.is_finite() && matches!(s, S::Instantiated | S::Initialization | S::Step)
                    }
                    None => false,
                };
                let state_ok = matches!(s, S::Instantiated | S::Initialization | S::Step);
                let all_ok = state_ok
                    && !bad_n
                    && !null_values
                    && vrs.iter().zip(&vals).all(|(&vr, &x)| table_ok(vr, x));
                let params = vrs.iter().any(|&vr| {
                    gear::lookup(vr).is_some_and(|v| v.causality == Causality::Parameter)
                });
                let expect = match (all_ok, params) {
                    // The model may refuse a combination of valid parameter values.
                    (true, true) => vec![fmi3OK, fmi3Error],
                    (true, false) => vec![fmi3OK],
                    (false, _) => vec![fmi3Error],
                };
                (
                    st,
                    expect,
                    format!(
                        "SetFloat64({vrs:?}, {vals:?}{})",
                        if bad_n { ", nValues+1" } else { "" }
                    ),
                )
            }
            6 => {
                let vr = d.vr(VarType::Integer);
                let x = *d.rng.pick(&[0, 1, 2, 3, 4, -7]);
                let st = u.set_int(&[vr], &[x]);
                let ok = matches!(s, S::Instantiated | S::Initialization | S::Step)
                    && gear::lookup(vr).is_some_and(|v| {
                        v.var_type == VarType::Integer && settable(v, s) && value_ok(v, x as f64)
                    });
                (
                    st,
                    if ok {
                        vec![fmi3OK, fmi3Error]
                    } else {
                        vec![fmi3Error]
                    },
                    format!("SetInt32([{vr}], [{x}])"),
                )
            }
            7 | 8 => {
                let vrs: Vec<u32> = (0..1 + d.rng.below(3))
                    .map(|_| d.vr(VarType::Real))
                    .collect();
                let (st, _) = u.get(&vrs);
                let known = |vr: u32| {
                    gear::lookup(vr).is_some_and(|v| v.var_type == VarType::Real)
                        || vr == TIME
                        || DER.contains(&vr)
                };
                // Allowed in every state the model has (FMI 3.0: start values may be read
                // in Instantiated).
                let ok = vrs.iter().all(|&vr| known(vr));
                // Before initialisation outputs are computed from the start values,
                // which the set parameters may not allow.
                let expect = match (ok, s) {
                    (true, S::Instantiated | S::Initialization) => vec![fmi3OK, fmi3Error],
                    (true, _) => vec![fmi3OK],
                    (false, _) => vec![fmi3Error],
                };
                (st, expect, format!("GetFloat64({vrs:?})"))
            }
            9..=12 => {
                let good = d.rng.chance(0.85);
                let t = if good {
                    m.time
                } else {
                    *d.rng.pick(&[m.time + 1.0, -1.0, f64::NAN, 1e300])
                };
                let h = if d.rng.chance(0.9) {
                    d.rng.log_uniform(1e-5, 0.05)
                } else {
                    d.hostile()
                };
                // A huge step that the stop time does not forbid integrates for as long
                // as the integrator's attempt limit allows (the budget grows with the
                // step): ask for huge steps only where they must be refused, as the
                // FMI 2.0 harness does.
                let h = if h.is_finite() && h > 5.0 && m.stop.is_none_or(|p| t + h <= p + 1.0) {
                    0.05
                } else {
                    h
                };
                let r = u.step(t, h);
                let end = t + h;
                let good = (t - m.time).abs() <= 1e-9 * m.time.abs().max(1.0);
                let args = good
                    && h.is_finite()
                    && h > 0.0
                    && end.is_finite()
                    && end > t
                    && m.stop.is_none_or(|p| end <= p + 1e-9 * p.abs().max(1.0));
                let expect = if s == S::Step && args {
                    vec![fmi3OK, fmi3Error] // Error: a step the integrator cannot complete
                } else {
                    vec![fmi3Error]
                };
                if r.status == fmi3OK {
                    m.time = end;
                    assert!(!r.event_handling_needed && !r.early_return && !r.terminate);
                    assert_eq!(r.last_successful_time, end);
                } else if s == S::Step && args && r.status == fmi3Error {
                    // Only a failed step is an error with good arguments: then the
                    // instance is at its last accepted point and asks to terminate.
                    assert!(
                        r.terminate,
                        "an error with good arguments must be a failed step: DoStep({t}, {h}) at {m:?}: {}",
                        u.log.last()
                    );
                    m.s = S::StepFailed;
                }
                (r.status, expect, format!("DoStep({t}, {h})"))
            }
            13 => {
                let st = (f.fmi3Terminate)(c);
                let expect = if matches!(s, S::Step | S::StepFailed) {
                    m.s = S::Terminated;
                    vec![fmi3OK]
                } else {
                    vec![fmi3Error]
                };
                (st, expect, "Terminate".into())
            }
            14 => {
                let st = (f.fmi3Reset)(c);
                *m = Model {
                    s: S::Instantiated,
                    time: 0.0,
                    stop: None,
                };
                (st, vec![fmi3OK], "Reset".into())
            }
            15 => {
                // Save, or restore a saved, random, mutated or FMI 2.0 state.
                match d.rng.below(4) {
                    0 => {
                        d.saved.push(u.serialize());
                        (fmi3OK, vec![fmi3OK], "save".into())
                    }
                    1 if !d.saved.is_empty() => {
                        let b = d.rng.pick(&d.saved).clone();
                        let st = u.restore(&b);
                        (st, vec![fmi3OK], "restore saved".into())
                    }
                    2 => {
                        let mut b = d.rng.pick(&[d.fmi2_state.clone(), vec![0u8; 40]]).clone();
                        if !b.is_empty() && d.rng.chance(0.5) {
                            let i = d.rng.below(b.len());
                            b[i] ^= 1 << d.rng.below(8);
                        }
                        let st = u.restore(&b);
                        (st, vec![fmi3Error], "restore foreign/corrupted".into())
                    }
                    _ => {
                        let st = (f.fmi3DeserializeFMUState)(c, null(), 10, &mut null_mut());
                        (st, vec![fmi3Error], "deserialize NULL".into())
                    }
                }
            }
            16 => {
                let vrs = [2u32, 3, d.vr(VarType::Real)];
                let orders = [1, 1, *d.rng.pick(&[1, 1, 0, 2])];
                let mut out = [0.0; 3];
                let st = (f.fmi3GetOutputDerivatives)(
                    c,
                    vrs.as_ptr(),
                    3,
                    orders.as_ptr(),
                    out.as_mut_ptr(),
                    3,
                );
                let outputs = vrs
                    .iter()
                    .all(|&vr| gear::lookup(vr).is_some_and(|v| v.causality == Causality::Output));
                let ok = matches!(s, S::Step | S::StepFailed | S::Terminated)
                    && outputs
                    && orders[2] == 1;
                // Extreme parameters can overflow a derivative: refused.
                (
                    st,
                    if ok {
                        vec![fmi3OK, fmi3Error]
                    } else {
                        vec![fmi3Error]
                    },
                    format!("GetOutputDerivatives({vrs:?}, {orders:?})"),
                )
            }
            17 => {
                let mut b = false;
                let mut x = 0.0;
                let mut n = 0usize;
                let which = d.rng.below(6);
                let st = match which {
                    0 => (f.fmi3EnterEventMode)(c),
                    1 => (f.fmi3EnterConfigurationMode)(c),
                    2 => (f.fmi3UpdateDiscreteStates)(
                        c, &mut b, &mut b, &mut b, &mut b, &mut b, &mut x,
                    ),
                    3 => (f.fmi3GetNumberOfContinuousStates)(c, &mut n),
                    4 => (f.fmi3SetTime)(c, 1.0),
                    _ => (f.fmi3EnterStepMode)(c),
                };
                (st, vec![fmi3Error], format!("not provided #{which}"))
            }
            18 => {
                let vr = d.vr(VarType::Real);
                let x = [true];
                let st = (f.fmi3SetBoolean)(c, &vr, 1, x.as_ptr(), 1);
                (st, vec![fmi3Error], format!("SetBoolean([{vr}])"))
            }
            20 => {
                // Before fmi3ExitInitializationMode the initial unknowns, after it the
                // outputs; allowed in every state the model has.
                let initial = matches!(s, S::Instantiated | S::Initialization);
                let (list, phase) = if initial {
                    (d.initial_unknowns.clone(), "InitialUnknown")
                } else {
                    (d.outputs.clone(), "Output")
                };
                let vr = if d.rng.chance(0.7) {
                    d.rng.pick(&list).0
                } else {
                    let t = *d.rng.pick(&[VarType::Real, VarType::Integer]);
                    d.vr(t)
                };
                let declared = list.iter().find(|(v, _)| *v == vr).map(|(_, k)| k.clone());
                let n = declared.as_ref().map_or(0, Vec::len);
                if d.rng.chance(0.3) {
                    let null = d.rng.chance(0.1);
                    let mut count = usize::MAX;
                    let p: *mut usize = if null { null_mut() } else { &mut count };
                    let st = (f.fmi3GetNumberOfVariableDependencies)(c, vr, p);
                    let mut what = format!(
                        "GetNumberOfVariableDependencies({vr}{}) [{phase}]",
                        if null { ", NULL" } else { "" }
                    );
                    let mut expect = match (&declared, null) {
                        (Some(_), false) => vec![fmi3OK],
                        _ => vec![fmi3Error],
                    };
                    if st == fmi3OK && count != n {
                        what += &format!(": answered {count}, <{phase}> declares {n}");
                        expect.clear();
                    }
                    if st != fmi3OK && count != usize::MAX {
                        what += ": a refused call wrote nDependencies";
                        expect.clear();
                    }
                    (st, expect, what)
                } else {
                    // A buffer of the declared size, too small, larger, or none.
                    let size = match d.rng.below(6) {
                        0 => n.saturating_sub(1),
                        1 => n + 2,
                        2 => 0,
                        _ => n,
                    };
                    let missing = d.rng.chance(0.1).then(|| d.rng.below(4));
                    let mut e = vec![usize::MAX; size];
                    let mut k = vec![u32::MAX; size];
                    let mut ek = vec![usize::MAX; size];
                    let mut kinds = vec![-1; size];
                    let st = (f.fmi3GetVariableDependencies)(
                        c,
                        vr,
                        if missing == Some(0) {
                            null_mut()
                        } else {
                            e.as_mut_ptr()
                        },
                        if missing == Some(1) {
                            null_mut()
                        } else {
                            k.as_mut_ptr()
                        },
                        if missing == Some(2) {
                            null_mut()
                        } else {
                            ek.as_mut_ptr()
                        },
                        if missing == Some(3) {
                            null_mut()
                        } else {
                            kinds.as_mut_ptr()
                        },
                        size,
                    );
                    let args = size >= n && (missing.is_none() || size == 0);
                    let mut what = format!(
                        "GetVariableDependencies({vr}, size {size}{}) [{phase}]",
                        missing.map_or(String::new(), |i| format!(", buffer {i} NULL"))
                    );
                    let mut expect = if declared.is_some() && args {
                        vec![fmi3OK]
                    } else {
                        vec![fmi3Error]
                    };
                    // What was written: the declared entries, then nothing.
                    let written = if st == fmi3OK { n } else { 0 };
                    let entries_ok = declared
                        .as_ref()
                        .is_none_or(|known| written == 0 || k[..written] == known[..written])
                        && e[..written].iter().chain(&ek[..written]).all(|&x| x == 0)
                        && kinds[..written].iter().all(|&x| x == fmi3Dependent);
                    let rest_untouched = e[written..]
                        .iter()
                        .chain(&ek[written..])
                        .all(|&x| x == usize::MAX)
                        && k[written..].iter().all(|&x| x == u32::MAX)
                        && kinds[written..].iter().all(|&x| x == -1);
                    if !(entries_ok && rest_untouched) {
                        what += &format!(
                            ": wrote {k:?} {kinds:?} {e:?} {ek:?}, <{phase}> declares {declared:?}"
                        );
                        expect.clear();
                    }
                    (st, expect, what)
                }
            }
            _ => {
                let names = [std::ffi::CString::new(*d.rng.pick(&[
                    "logEvents",
                    "logAll",
                    "logStatusError",
                    "nope",
                ]))
                .unwrap()];
                let p: Vec<fmi3String> = names.iter().map(|n| n.as_ptr()).collect();
                let on = d.rng.chance(0.7);
                let st = (f.fmi3SetDebugLogging)(c, on, 1, p.as_ptr());
                let ok = names[0].to_str().unwrap() != "nope";
                (
                    st,
                    if ok { vec![fmi3OK] } else { vec![fmi3Error] },
                    format!("SetDebugLogging({on}, {names:?})"),
                )
            }
        }
    }
}

/// What a run reached: calls, successful steps, failed steps, calls made in each state.
#[derive(Default)]
struct Reached {
    calls: usize,
    steps: usize,
    failed_steps: usize,
    in_state: [usize; 5],
}

fn run_sequence(
    seed: u64,
    calls: usize,
    fmi2_state: &[u8],
    structure: &(Declared, Declared),
    reached: &mut Reached,
) -> Result<(), String> {
    let mut d = Driver {
        rng: Rng::new(seed),
        trace: Vec::new(),
        saved: Vec::new(),
        fmi2_state: fmi2_state.to_vec(),
        outputs: structure.0.clone(),
        initial_unknowns: structure.1.clone(),
    };
    let u = Unit3::gear(true);
    let mut m = Model {
        s: S::Instantiated,
        time: 0.0,
        stop: None,
    };
    for _ in 0..calls {
        let before_bytes = core_bytes(&u);
        let before_model = m;
        reached.in_state[m.s as usize] += 1;
        let (st, expect, what) = one_call(&mut d, &u, &mut m);
        reached.calls += 1;
        if what.starts_with("DoStep") {
            reached.steps += usize::from(st == fmi3OK);
            reached.failed_steps +=
                usize::from(st == fmi3Error && m.s == S::StepFailed && before_model.s == S::Step);
        }
        d.trace.push(format!("{what} -> {st}"));
        let fail = |why: String, d: &Driver| {
            Err(format!(
                "seed {seed}: {why}\ntrace:\n  {}",
                d.trace.join("\n  ")
            ))
        };
        if st == fmi3Fatal {
            return fail(format!("{what}: fmi3Fatal ({})", u.log.last()), &d);
        }
        if !expect.contains(&st) {
            return fail(
                format!(
                    "{what}: status {st}, expected one of {expect:?} ({})",
                    u.log.last()
                ),
                &d,
            );
        }
        if st == fmi3Error && what != "restore saved" {
            if !what.starts_with("DoStep") || m.s != S::StepFailed {
                m = before_model;
            }
            if m.s != S::StepFailed && core_bytes(&u) != before_bytes {
                return fail(
                    format!("{what}: refused with fmi3Error but changed the instance"),
                    &d,
                );
            }
        }
        if what == "restore saved" && st == fmi3OK {
            let inst = impl_state(&u);
            m.s = from_impl(inst).ok_or("restored a state the model does not have")?;
            m.time = unsafe { &*(u.c as *const Instance<Gear>) }.core().time();
            m.stop = unsafe { &*(u.c as *const Instance<Gear>) }
                .core()
                .stop_time();
        }
        if (st == fmi3OK || st == fmi3Warning) && what.starts_with("ExitInitializationMode") {
            m.time = unsafe { &*(u.c as *const Instance<Gear>) }.core().time();
        }
        match from_impl(impl_state(&u)) {
            Some(s) if s == m.s => {}
            other => return fail(format!("{what}: state {other:?}, model says {:?}", m.s), &d),
        }
        if matches!(m.s, S::Step | S::StepFailed | S::Terminated) {
            let (gs, out) = u.get(&[2, 3, 4, 5, 6, 7, 8, 9, 10]);
            if gs != fmi3OK || !out.iter().all(|x| x.is_finite()) {
                return fail(format!("after {what}: outputs {gs} {out:?}"), &d);
            }
        }
        for (_, category, message) in u.log.take() {
            if !DECLARED.contains(&category.as_str()) {
                return fail(
                    format!("{what}: undeclared category {category}: {message}"),
                    &d,
                );
            }
        }
    }
    Ok(())
}

#[test]
fn random_call_sequences_follow_the_fmi3_state_machine() {
    let iterations: usize = env_or("FMI3_FUZZ_ITERATIONS", 300);
    let calls: usize = env_or("FMI3_FUZZ_CALLS", 80);
    let base: u64 = env_or("FMI3_FUZZ_SEED", 0x3f3f_0003);
    let fmi2 = Unit::initialised("fmi2", 2, 30.0, 9000.0);
    let fmi2_state = fmi2.serialized();
    let structure = model_structure();
    assert!(!structure.0.is_empty() && !structure.1.is_empty());
    let mut r = Reached::default();
    for i in 0..iterations {
        let seed = base.wrapping_add(i as u64);
        match run_sequence(seed, calls, &fmi2_state, &structure, &mut r) {
            Ok(()) => {}
            Err(e) => panic!(
                "{e}\nreplay: FMI3_FUZZ_SEED={} FMI3_FUZZ_ITERATIONS=1",
                base.wrapping_add(i as u64)
            ),
        }
    }
    eprintln!(
        "fmi3 fuzz: {iterations} sequences, {} calls, all judged by the FMI 3.0 model; {} steps \
         completed, {} failed; calls made in Instantiated/Initialization/Step/StepFailed/\
         Terminated: {:?}",
        r.calls, r.steps, r.failed_steps, r.in_state
    );
    // A run of the default length reaches every state (a failed step takes a few
    // hundred sequences); a shortened one, as under valgrind, need not.
    if iterations >= 300 {
        assert!(
            r.steps > 0 && r.in_state.iter().all(|&n| n > 0),
            "the sequences reach every state"
        );
    }
}

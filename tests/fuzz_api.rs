//! Randomized call-sequence fuzzing of the 34 exported FMI 2.0 functions.
//!
//! The harness is written against a function table (`Fmi2Functions`) and a model's
//! variable table, generic over the model (`World<M: FmuModel>`), and runs twice with
//! the same sequences: for the gear through its exported C functions
//! (`nose_gear_shimmy::fmi::api`, gathered by `api::exported_functions()`), and for
//! the test-only damped oscillator of `tests/support/oscillator.rs` through
//! `Fmi2Functions::of::<Oscillator>()`, the generic functions the exports forward to.
//! What the table does not say (ordinary input values, unknown references, whether a
//! tolerance draws a warning) is the model's `Profile`.
//!
//! A deterministic seeded driver (stable Rust has no libFuzzer/sanitizers) calls the
//! C API the way a careless or hostile master would: random sequences of all 34
//! functions, NULL components and arrays, huge `nvr` with NULL arrays, unknown value
//! references, NaN/Inf/denormals, negative, zero and huge steps, out-of-order
//! communication points, random bytes and mutated real states (also with a repaired
//! checksum, to get past the integrity check into the value checks) as serialized FMU
//! states, calls in every state, Reset and FreeInstance at odd times, FMU states used
//! across instances and after their instance was freed.
//!
//! The expected return code of every call comes from a model of the FMI 2.0 CS state
//! machine written here from the standard (FMI 2.0, section 4.2.4), independent of the
//! implementation's table. Checked after every call:
//! - nothing panics or aborts (a panic caught at the boundary shows as fmi2Fatal,
//!   which is also a failure here);
//! - the return code is one the standard allows for that call, state and arguments;
//! - the instance's state-machine state equals the model's, and is never Fatal;
//! - a call answered with fmi2Error changes nothing observable: the full serialized
//!   instance data (`fmu_state::encode` of the instance core) and the log switches are
//!   bit-identical before and after; no call changes any other instance;
//! - after a successful call, all outputs (via fmi2GetReal) are finite;
//! - every log message uses a declared category and escapes `%`, and a refusal for
//!   call sequence says "illegal call sequence".
//!
//! Run length: `FUZZ_ITERATIONS` sequences (default 1000 in CI) of `FUZZ_CALLS` calls
//! (default 60) from base seed `FUZZ_SEED` (default fixed); every other generated
//! sequence is "guided" (seed bit 62 set: half of its calls move the target on from its
//! state, reaching long stepping runs, failed steps and terminations); seeds in
//! `tests/fuzz_corpus/seeds.txt` always run first, for both models. A failure prints
//! the model, the seed and the call trace; `FUZZ_SEED=<seed> FUZZ_ITERATIONS=1` replays
//! it (with the test's name to replay one model only).

#![allow(non_upper_case_globals)]

mod reliability_support;

#[path = "support/oscillator.rs"]
mod oscillator;

use nose_gear_shimmy::fmi::fmu_state;
use nose_gear_shimmy::fmi::gear::Gear;
use nose_gear_shimmy::fmi::glue::Fmi2Functions;
use nose_gear_shimmy::fmi::instance::Instance;
use nose_gear_shimmy::fmi::logging::Category;
use nose_gear_shimmy::fmi::model::FmuModel;
use nose_gear_shimmy::fmi::state_machine::FmuState;
use nose_gear_shimmy::fmi::types::*;
use nose_gear_shimmy::fmi::variables::{
    self, fnv1a64, Binding, Causality, VarType, Variability, Variable,
};
use oscillator::Oscillator;
use reliability_support::{callbacks, env_or, LogSink, Rng, V};
use std::collections::BTreeMap;
use std::ffi::CString;
use std::marker::PhantomData;
use std::os::raw::c_void;
use std::ptr::{null, null_mut};
use std::time::{Duration, Instant};

// ---------------------------------------------------------------------------
// The model of the standard's state machine.

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum S {
    Instantiated,
    Init,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

fn from_impl(s: FmuState) -> S {
    match s {
        FmuState::Instantiated => S::Instantiated,
        FmuState::InitializationMode => S::Init,
        FmuState::StepComplete => S::StepComplete,
        FmuState::StepFailed => S::StepFailed,
        FmuState::StepCanceled => S::StepCanceled,
        FmuState::Terminated => S::Terminated,
        FmuState::Error => S::Error,
        FmuState::Fatal => S::Fatal,
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Debug, PartialOrd, Ord)]
enum F {
    GetTypesPlatform,
    GetVersion,
    SetDebugLogging,
    Instantiate,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

const ALL_F: [F; 34] = [
    F::GetTypesPlatform,
    F::GetVersion,
    F::SetDebugLogging,
    F::Instantiate,
    F::FreeInstance,
    F::SetupExperiment,
    F::EnterInitializationMode,
    F::ExitInitializationMode,
    F::Terminate,
    F::Reset,
    F::GetReal,
    F::GetInteger,
    F::GetBoolean,
    F::GetString,
    F::SetReal,
    F::SetInteger,
    F::SetBoolean,
    F::SetString,
    F::GetFMUstate,
    F::SetFMUstate,
    F::FreeFMUstate,
    F::SerializedFMUstateSize,
    F::SerializeFMUstate,
    F::DeSerializeFMUstate,
    F::GetDirectionalDerivative,
    F::SetRealInputDerivatives,
    F::GetRealOutputDerivatives,
    F::DoStep,
    F::CancelStep,
    F::GetStatus,
    F::GetRealStatus,
    F::GetIntegerStatus,
    F::GetBooleanStatus,
    F::GetStringStatus,
];

/// FMI 2.0 CS, section 4.2.4.
fn allowed(f: F, s: S) -> bool {
    use S::*;
    let getters = matches!(
        s,
        Init | StepComplete | StepFailed | StepCanceled | Terminated | Error
    );
    let after_step = matches!(s, StepComplete | StepFailed | StepCanceled | Terminated);
    match f {
        F::GetTypesPlatform | F::GetVersion | F::Instantiate => true,
        F::FreeInstance => true,
        F::SetDebugLogging => s != Fatal,
        F::SetupExperiment | F::EnterInitializationMode => s == Instantiated,
        F::ExitInitializationMode => s == Init,
        F::Terminate => matches!(s, StepComplete | StepFailed | StepCanceled),
        F::Reset
        | F::GetFMUstate
        | F::SetFMUstate
        | F::FreeFMUstate
        | F::SerializedFMUstateSize
        | F::SerializeFMUstate
        | F::DeSerializeFMUstate => s != Fatal,
        F::GetReal | F::GetInteger | F::GetBoolean | F::GetString => getters,
        F::GetDirectionalDerivative => getters,
        F::SetReal | F::SetInteger | F::SetBoolean | F::SetString => {
            matches!(s, Instantiated | Init | StepComplete)
        }
        F::SetRealInputDerivatives => matches!(s, Instantiated | Init | StepComplete),
        F::GetRealOutputDerivatives => after_step,
        F::DoStep => s == StepComplete,
        F::CancelStep => false, // only while an asynchronous step runs: never here
        F::GetStatus
        | F::GetRealStatus
        | F::GetIntegerStatus
        | F::GetBooleanStatus
        | F::GetStringStatus => after_step,
    }
}

/// Whether a variable may be set in state `s` (causality and variability rules).
fn settable(v: &variables::Variable, s: S) -> bool {
    let before_init = matches!(s, S::Instantiated | S::Init);
    match v.causality {
        Causality::Output => false,
        Causality::Input => before_init || s == S::StepComplete,
        Causality::Parameter => match v.variability {
            Variability::Fixed => before_init,
            _ => before_init || s == S::StepComplete,
        },
    }
}

fn value_ok(v: &variables::Variable, x: f64) -> bool {
    let in_range = v.range.is_none_or(|r| r.contains(x));
    x.is_finite() && in_range && (v.var_type != VarType::Integer || x.fract() == 0.0)
}

#[derive(Clone, Copy, Debug)]
struct Model {
    s: S,
    t: f64,
    start: f64,
    stop: Option<f64>,
}

impl Model {
    fn fresh() -> Model {
        Model {
            s: S::Instantiated,
            t: 0.0,
            start: 0.0,
            stop: None,
        }
    }
    fn from_core<M>(inst: &Instance<M>) -> Model {
        Model {
            s: from_impl(inst.core().state()),
            t: inst.core().time(),
            start: inst.core().start_time(),
            stop: inst.core().stop_time(),
        }
    }
}

// ---------------------------------------------------------------------------
// The world a sequence runs in.

struct Inst {
    c: fmi2Component,
    sink: Box<LogSink>,
    _cb: Box<fmi2CallbackFunctions>,
    m: Model,
}

struct Handle {
    ptr: fmi2FMUstate,
    /// The model state it holds; None when it came from a mutated buffer.
    meta: Option<Model>,
}

struct Blob {
    bytes: Vec<u8>,
    meta: Option<Model>,
}

#[derive(Default)]
struct Stats {
    sequences: u64,
    calls: u64,
    per_function: BTreeMap<String, u64>,
    per_status: BTreeMap<String, u64>,
    /// Calls per state of the targeted instance (before the call).
    per_state: BTreeMap<String, u64>,
    crafted_accepted: u64,
    slowest_call: Duration,
    slowest_call_what: String,
}

/// What the standard allows as the answer.
#[derive(Clone, Copy, Debug)]
enum Expect {
    /// Refused: must be fmi2Error and change nothing.
    Refuse,
    Ok,
    /// A step the master asked for correctly: fmi2OK or fmi2Discard.
    StepResult,
    /// Discard (unsupported status kind).
    Discard,
    /// Either accepted or refused (mutated state whose validity the model cannot judge,
    /// a communication point at the edge of the tolerance).
    Either,
    /// Accepted, with a warning if the importer's tolerance had to be brought into range
    /// (whether it is used depends on whether the parameter was set: tests/fmu_c_api.rs).
    OkOrWarning,
}

/// What the harness needs to know of a model beyond its variable table: how to pick
/// sensible input values and bad references, and when the model may warn.
#[derive(Clone, Copy)]
struct Profile {
    /// Value references no variable has (a gap, past the last, far off).
    unknown_vrs: &'static [u32],
    /// The interval `value_for` draws an input's ordinary values from.
    input_range: fn(&Variable) -> (f64, f64),
    /// Whether fmi2SetupExperiment may answer fmi2Warning for tolerance `tol` (the
    /// model brings it into its range and says so).
    tolerance_warns: fn(f64) -> bool,
    /// The largest |derivative| the model accepts for an input (refused above).
    max_input_rate: fn(&Variable) -> f64,
}

const GEAR: Profile = Profile {
    unknown_vrs: &[18, 99, 98, 1000, u32::MAX, 100 + 64],
    // V up to 100 m/s, Fz up to 40 kN;
    // the coupling inputs within ±1 of their unit (a strong side-slip, yaw or steering).
    input_range: |v| match v.vr {
        V => (0.0, 100.0),
        1 => (0.0, 40_000.0),
        _ => (-1.0, 1.0),
    },
    // The integrator's range of the parameter 'tolerance'.
    tolerance_warns: |tol| !(1e-14..=1e-2).contains(&tol),
    // V and Fz take any finite rate; the coupling inputs up to MAX_COUPLING_RATE.
    max_input_rate: |v| match v.vr {
        0 | 1 => f64::INFINITY,
        _ => nose_gear_shimmy::fmi::gear::MAX_COUPLING_RATE,
    },
};

const OSCILLATOR: Profile = Profile {
    unknown_vrs: &[4, 99, 98, 1000, u32::MAX, 107],
    input_range: |_| (-50.0, 50.0),
    // Exact integration: the tolerance is noted, never adjusted.
    tolerance_warns: |_| false,
    max_input_rate: |_| f64::INFINITY,
};

fn lookup<M: FmuModel>(vr: u32) -> Option<&'static Variable> {
    variables::find(M::variables(), vr)
}

/// The value references of the table's Real inputs or outputs, in table order.
fn signals<M: FmuModel>(causality: Causality) -> Vec<u32> {
    M::variables()
        .iter()
        .filter(|v| v.causality == causality && v.var_type == VarType::Real)
        .map(|v| v.vr)
        .collect()
}

/// One sequence against one model: `M` says how to read an instance's data (the
/// harness inspects the core it points to), `api` is how the model is called.
struct World<M: FmuModel> {
    api: Fmi2Functions,
    profile: Profile,
    inputs: Vec<u32>,
    outputs: Vec<u32>,
    rng: Rng,
    seed: u64,
    insts: Vec<Inst>,
    handles: Vec<Handle>,
    blobs: Vec<Blob>,
    /// A heap object that is not an FMU state (to be passed where one is expected).
    foreign: Box<[u64; 16]>,
    trace: Vec<String>,
    stats: Stats,
    model: PhantomData<M>,
}

fn observe<M: FmuModel>(c: fmi2Component) -> (Vec<u8>, [bool; 5]) {
    let inst = inst_ref::<M>(c);
    let cats = [
        Category::Events,
        Category::StatusWarning,
        Category::StatusDiscard,
        Category::StatusError,
        Category::StatusFatal,
    ];
    (
        fmu_state::encode(inst.core()),
        cats.map(|c| inst.logger().enabled(c)),
    )
}

fn inst_ref<'a, M: FmuModel>(c: fmi2Component) -> &'a Instance<M> {
    unsafe { &*(c as *const Instance<M>) }
}

fn status_text(s: fmi2Status) -> &'static str {
    status_name(s)
}

/// Seeds with this bit set run the guided generator (see `World::pick_function`).
const GUIDED: u64 = 1 << 62;

impl<M: FmuModel> World<M> {
    fn new(seed: u64, api: Fmi2Functions, profile: Profile) -> World<M> {
        let mut rng = Rng::new(seed);
        let mut foreign = Box::new([0u64; 16]);
        for w in foreign.iter_mut() {
            *w = rng.next_u64();
        }
        World {
            api,
            profile,
            inputs: signals::<M>(Causality::Input),
            outputs: signals::<M>(Causality::Output),
            rng,
            seed,
            insts: Vec::new(),
            handles: Vec::new(),
            blobs: Vec::new(),
            foreign,
            trace: Vec::new(),
            stats: Stats::default(),
            model: PhantomData,
        }
    }

    fn fail(&self, what: &str) -> ! {
        let tail: Vec<&String> = self.trace.iter().rev().take(60).collect();
        let mut text = String::new();
        if std::env::var_os("FUZZ_DUMP").is_some() {
            for (k, i) in self.insts.iter().enumerate() {
                text.push_str(&format!("instance {k}: {:?}\n", inst_ref::<M>(i.c).core()));
            }
        }
        for line in tail.into_iter().rev() {
            text.push_str("  ");
            text.push_str(line);
            text.push('\n');
        }
        panic!(
            "fuzz invariant violated ({}, seed {:#x}; replay with FUZZ_SEED={} FUZZ_ITERATIONS=1 FUZZ_CALLS={}): {what}\nlast calls:\n{text}",
            M::info().identifier,
            self.seed,
            self.seed,
            env_or("FUZZ_CALLS", 60usize)
        );
    }

    fn note(&mut self, text: String) {
        self.trace.push(text);
    }

    fn new_instance(&mut self, logging_on: bool) -> Option<usize> {
        let sink = LogSink::new(false);
        let cb = callbacks(&sink);
        let name = CString::new(format!("fuzz{}", self.insts.len())).unwrap();
        let g = CString::new(M::guid()).unwrap();
        let c = unsafe {
            (self.api.fmi2Instantiate)(
                name.as_ptr(),
                fmi2CoSimulation,
                g.as_ptr(),
                null(),
                &*cb,
                0,
                logging_on as fmi2Boolean,
            )
        };
        if c.is_null() {
            self.fail("valid fmi2Instantiate returned NULL");
        }
        self.insts.push(Inst {
            c,
            sink,
            _cb: cb,
            m: Model::fresh(),
        });
        Some(self.insts.len() - 1)
    }

    fn free_instance(&mut self, i: usize) {
        let inst = self.insts.remove(i);
        unsafe { (self.api.fmi2FreeInstance)(inst.c) };
        self.check_log(&inst);
    }

    fn check_log(&self, inst: &Inst) {
        let p = inst.sink.problems.lock().unwrap();
        if !p.is_empty() {
            self.fail(&format!("logger received malformed calls: {p:?}"));
        }
    }

    // ---- argument generators -------------------------------------------------

    fn hostile_real(&mut self) -> f64 {
        *self.rng.pick(&[
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE / 8.0, // denormal
            5e-324,
            -5e-324,
            -0.0,
            0.0,
            -1.0,
            1e308,
            -1e308,
            f64::MAX,
            1e-300,
            0.5,
            3.0,
        ])
    }

    /// A value for variable `v`: usually sensible, sometimes at or past the edges.
    fn value_for(&mut self, v: &variables::Variable) -> f64 {
        if self.rng.chance(0.25) {
            return self.hostile_real();
        }
        if v.var_type == VarType::Integer {
            return *self.rng.pick(&[1.0, 2.0, 1.0, 2.0, 0.0, 3.0, 1.5]);
        }
        match v.causality {
            Causality::Input => {
                let (lo, hi) = (self.profile.input_range)(v);
                self.rng.uniform(lo, hi)
            }
            _ => {
                let d = v.start.unwrap_or(0.0);
                let x = if d == 0.0 {
                    self.rng.uniform(-0.1, 0.1)
                } else {
                    d * self.rng.uniform(0.5, 2.0)
                };
                if self.rng.chance(0.1) {
                    // Edges of the declared range.
                    if let Some(r) = v.range {
                        return if self.rng.chance(0.5) { r.min } else { r.max };
                    }
                }
                x
            }
        }
    }

    fn vr_pool(&mut self, want: Option<VarType>) -> u32 {
        let all = M::variables();
        if self.rng.chance(0.12) {
            return *self.rng.pick(self.profile.unknown_vrs);
        }
        loop {
            let v = self.rng.pick(all);
            if want.is_none_or(|t| t == v.var_type) || self.rng.chance(0.1) {
                return v.vr;
            }
        }
    }

    fn pick_target(&mut self) -> Option<usize> {
        if self.insts.is_empty() || self.rng.chance(0.03) {
            None
        } else {
            Some(self.rng.below(self.insts.len()))
        }
    }

    fn pick_function(&mut self, state: Option<S>) -> F {
        // Guided seeds (bit 62 set): half of the calls move the target on from its
        // state, so that sequences reach deep StepComplete/StepFailed/Terminated runs.
        if let (true, Some(s)) = (self.seed & GUIDED != 0, state) {
            if self.rng.chance(0.5) {
                let onward: &[F] = match s {
                    S::Instantiated => &[
                        F::SetupExperiment,
                        F::EnterInitializationMode,
                        F::SetReal,
                        F::SetInteger,
                        F::SetRealInputDerivatives,
                    ],
                    S::Init => &[
                        F::ExitInitializationMode,
                        F::ExitInitializationMode,
                        F::SetReal,
                        F::SetInteger,
                        F::GetReal,
                    ],
                    S::StepComplete => &[
                        F::DoStep,
                        F::DoStep,
                        F::DoStep,
                        F::DoStep,
                        F::SetReal,
                        F::GetReal,
                        F::SetRealInputDerivatives,
                        F::GetRealOutputDerivatives,
                        F::GetFMUstate,
                        F::SetFMUstate,
                        F::SerializeFMUstate,
                        F::DeSerializeFMUstate,
                        F::Terminate,
                    ],
                    S::StepFailed => &[
                        F::GetRealStatus,
                        F::GetBooleanStatus,
                        F::GetStatus,
                        F::GetReal,
                        F::GetFMUstate,
                        F::SetFMUstate,
                        F::Terminate,
                        F::DoStep,
                    ],
                    _ => &ALL_F,
                };
                return *self.rng.pick(onward);
            }
        }
        // Weighted: the call-sequence core often, everything else regularly.
        let r = self.rng.below(100);
        match r {
            0..=17 => F::DoStep,
            18..=25 => F::SetReal,
            26..=31 => F::GetReal,
            32..=35 => F::GetFMUstate,
            36..=39 => F::SetFMUstate,
            40..=43 => F::DeSerializeFMUstate,
            44..=46 => F::SerializeFMUstate,
            47..=49 => F::SetRealInputDerivatives,
            50..=52 => F::EnterInitializationMode,
            53..=55 => F::ExitInitializationMode,
            56..=57 => F::SetupExperiment,
            58..=59 => F::SetInteger,
            60..=61 => F::Reset,
            62 => F::FreeInstance,
            63..=64 => F::Instantiate,
            65..=66 => F::Terminate,
            67..=68 => F::FreeFMUstate,
            _ => *self.rng.pick(&ALL_F),
        }
    }

    // ---- one call ------------------------------------------------------------------

    fn step(&mut self) {
        if self.insts.is_empty() && self.rng.chance(0.8) {
            let logging = self.rng.chance(0.3);
            self.new_instance(logging);
            self.note("(setup) fmi2Instantiate".into());
        }
        let target = self.pick_target();
        let f = self.pick_function(target.map(|k| self.insts[k].m.s));
        let state_name = target.map_or("NULL component".to_string(), |k| {
            format!("{:?}", self.insts[k].m.s)
        });
        *self.stats.per_state.entry(state_name).or_default() += 1;
        let before: Vec<(Vec<u8>, [bool; 5])> =
            self.insts.iter().map(|i| observe::<M>(i.c)).collect();
        let count_before: Vec<usize> = self.insts.iter().map(|i| i.sink.count()).collect();
        let t0 = Instant::now();
        let outcome = self.call(f, target);
        let elapsed = t0.elapsed();
        self.stats.calls += 1;
        *self.stats.per_function.entry(format!("{f:?}")).or_default() += 1;
        if elapsed.as_secs_f64() > env_or("FUZZ_SLOW_CALL_SECONDS", f64::INFINITY) {
            let cores: Vec<String> = self
                .insts
                .iter()
                .map(|i| format!("{:?}", inst_ref::<M>(i.c).core()))
                .collect();
            self.fail(&format!("{f:?} took {elapsed:?}; instances: {cores:#?}"));
        }
        if elapsed > self.stats.slowest_call {
            self.stats.slowest_call = elapsed;
            self.stats.slowest_call_what = self.trace.last().cloned().unwrap_or_default();
        }
        let Some((status, expect, args_ok, changed_target)) = outcome else {
            return;
        };
        *self
            .stats
            .per_status
            .entry(status_text(status).to_string())
            .or_default() += 1;
        let ok = match expect {
            Expect::Refuse => status == fmi2Error,
            Expect::Ok => status == fmi2OK,
            Expect::StepResult => status == fmi2OK || status == fmi2Discard,
            Expect::Discard => status == fmi2Discard,
            Expect::Either => status == fmi2OK || status == fmi2Error,
            Expect::OkOrWarning => status == fmi2OK || status == fmi2Warning,
        };
        if !ok {
            let last = changed_target
                .and_then(|c| self.insts.iter().find(|i| i.c == c))
                .map(|i| i.sink.last())
                .unwrap_or_default();
            self.fail(&format!(
                "{f:?} returned {} but the standard requires {expect:?} (last message: {last:?})",
                status_text(status)
            ));
        }
        if status == fmi2Fatal {
            self.fail(&format!(
                "{f:?} returned fmi2Fatal (a panic reached the boundary)"
            ));
        }
        // Nothing observable changes on other instances, nor on the target when refused.
        let target_c = changed_target;
        for (k, inst) in self.insts.iter().enumerate() {
            if k >= before.len() {
                break;
            }
            let same = observe::<M>(inst.c) == before[k];
            let is_target = Some(inst.c) == target_c;
            if !same && (!is_target || status == fmi2Error) {
                self.fail(&format!(
                    "{f:?} -> {} changed instance {k} (target: {is_target})",
                    status_text(status)
                ));
            }
        }
        // States agree with the model; outputs finite; refusals logged by reason.
        for (k, inst) in self.insts.iter().enumerate() {
            let actual = from_impl(inst_ref::<M>(inst.c).core().state());
            if actual == S::Fatal {
                // Only a panic or a restored "Fatal" state could get here: neither may.
                self.fail(&format!("instance {k} entered Fatal (after {f:?})"));
            }
            if actual != inst.m.s {
                self.fail(&format!(
                    "instance {k} is in {actual:?}, the model says {:?} (after {f:?} -> {})",
                    inst.m.s,
                    status_text(status)
                ));
            }
            self.check_log(inst);
        }
        if let Some(c) = target_c {
            if let Some(k) = self.insts.iter().position(|i| i.c == c) {
                let inst = &self.insts[k];
                if status == fmi2Error
                    && !allowed(f, before_state(&before, k))
                    && args_ok
                    && inst_ref::<M>(c).logger().enabled(Category::StatusError)
                {
                    let grew = k < count_before.len() && inst.sink.count() > count_before[k];
                    let last = inst.sink.last();
                    if !grew || !last.contains("illegal call sequence") {
                        self.fail(&format!(
                            "{f:?} refused for its state but logged {last:?} (new message: {grew})"
                        ));
                    }
                }
                if status != fmi2Error && allowed(F::GetReal, inst.m.s) {
                    let mut v = vec![0.0; self.outputs.len()];
                    let s = unsafe {
                        (self.api.fmi2GetReal)(c, self.outputs.as_ptr(), v.len(), v.as_mut_ptr())
                    };
                    if s != fmi2OK {
                        self.fail(&format!("fmi2GetReal(outputs) -> {}", status_text(s)));
                    }
                    if v.iter().any(|x| !x.is_finite()) {
                        self.fail(&format!(
                            "outputs not finite after {f:?} -> {}: {v:?}\nstate: {:?}",
                            status_text(status),
                            inst_ref::<M>(c).core()
                        ));
                    }
                }
            }
        }
    }

    /// Performs call `f`; returns (status, expectation, whether the non-state arguments
    /// were valid, the component the call may change) or None for calls without status.
    fn call(
        &mut self,
        f: F,
        target: Option<usize>,
    ) -> Option<(fmi2Status, Expect, bool, Option<fmi2Component>)> {
        let c = target.map_or(null_mut(), |k| self.insts[k].c);
        let m = target.map(|k| self.insts[k].m);
        let state = m.map(|m| m.s);
        let gate = |args_ok: bool| -> Expect {
            match state {
                Some(s) if allowed(f, s) && args_ok => Expect::Ok,
                _ => Expect::Refuse,
            }
        };
        let tgt = target.map(|_| c);
        unsafe {
            match f {
                F::GetTypesPlatform => {
                    let p = (self.api.fmi2GetTypesPlatform)();
                    let s = std::ffi::CStr::from_ptr(p).to_str().unwrap();
                    self.note("fmi2GetTypesPlatform()".into());
                    if s != "default" {
                        self.fail(&format!("fmi2GetTypesPlatform = {s}"));
                    }
                    None
                }
                F::GetVersion => {
                    let p = (self.api.fmi2GetVersion)();
                    let s = std::ffi::CStr::from_ptr(p).to_str().unwrap();
                    self.note("fmi2GetVersion()".into());
                    if s != "2.0" {
                        self.fail(&format!("fmi2GetVersion = {s}"));
                    }
                    None
                }
                F::Instantiate => {
                    self.instantiate_hostile();
                    None
                }
                F::FreeInstance => {
                    self.note(format!("fmi2FreeInstance({target:?})"));
                    match target {
                        Some(k) => self.free_instance(k),
                        None => (self.api.fmi2FreeInstance)(null_mut()),
                    }
                    None
                }
                F::SetDebugLogging => {
                    let on = self.rng.below(3) as fmi2Boolean;
                    let names = [
                        "logEvents",
                        "logStatusWarning",
                        "logStatusDiscard",
                        "logStatusError",
                        "logStatusFatal",
                        "logAll",
                        "logNothing",
                        "",
                        "logall",
                    ];
                    let n = self.rng.below(4);
                    let mut owned = Vec::new();
                    let mut known = true;
                    for _ in 0..n {
                        let name = *self.rng.pick(&names);
                        known &= !["logNothing", "", "logall"].contains(&name);
                        owned.push(CString::new(name).unwrap());
                    }
                    let mut ptrs: Vec<fmi2String> = owned.iter().map(|s| s.as_ptr()).collect();
                    let mut args_ok = known;
                    let mut n_arg = ptrs.len();
                    let mut arr = ptrs.as_ptr();
                    match self.rng.below(10) {
                        0 if n_arg > 0 => {
                            ptrs[0] = null();
                            arr = ptrs.as_ptr();
                            args_ok = false;
                        }
                        1 => {
                            arr = null();
                            n_arg = *self.rng.pick(&[1, 7, usize::MAX]);
                            args_ok = false;
                        }
                        _ => {}
                    }
                    let st = (self.api.fmi2SetDebugLogging)(c, on, n_arg, arr);
                    self.note(format!(
                        "fmi2SetDebugLogging({target:?}, on={on}, n={n_arg}, {owned:?}) -> {}",
                        status_text(st)
                    ));
                    Some((st, gate(args_ok), args_ok, tgt))
                }
                F::SetupExperiment => {
                    let tol_def = self.rng.below(3) as fmi2Boolean;
                    let tol = if self.rng.chance(0.5) {
                        self.hostile_real()
                    } else {
                        1e-6
                    };
                    let start = match self.rng.below(8) {
                        0 => self.hostile_real(),
                        1 => self.rng.uniform(-100.0, 100.0),
                        2 => 1e6,
                        _ => 0.0,
                    };
                    let stop_def = self.rng.below(2) as fmi2Boolean;
                    let stop = match self.rng.below(6) {
                        0 => self.hostile_real(),
                        1 => start - 1.0,
                        _ => start + self.rng.uniform(0.0, 20.0),
                    };
                    let st = (self.api.fmi2SetupExperiment)(c, tol_def, tol, start, stop_def, stop);
                    self.note(format!(
                        "fmi2SetupExperiment({target:?}, tol={tol_def}:{tol:e}, start={start:e}, stop={stop_def}:{stop:e}) -> {}",
                        status_text(st)
                    ));
                    let tol_ok = tol_def == 0 || (tol.is_finite() && tol > 0.0);
                    let args_ok = tol_ok
                        && start.is_finite()
                        && (stop_def == 0 || (stop.is_finite() && stop >= start));
                    let out_of_range = tol_def != 0 && (self.profile.tolerance_warns)(tol);
                    let e = match gate(args_ok) {
                        Expect::Ok if out_of_range => Expect::OkOrWarning,
                        e => e,
                    };
                    if st == fmi2OK || st == fmi2Warning {
                        if let Some(k) = target {
                            let mm = &mut self.insts[k].m;
                            mm.start = start;
                            mm.t = start;
                            mm.stop = (stop_def != 0).then_some(stop);
                        }
                    }
                    Some((st, e, args_ok, tgt))
                }
                F::EnterInitializationMode => {
                    let st = (self.api.fmi2EnterInitializationMode)(c);
                    self.note(format!(
                        "fmi2EnterInitializationMode({target:?}) -> {}",
                        status_text(st)
                    ));
                    if st == fmi2OK {
                        if let Some(k) = target {
                            self.insts[k].m.s = S::Init;
                        }
                    }
                    Some((st, gate(true), true, tgt))
                }
                F::ExitInitializationMode => {
                    let st = (self.api.fmi2ExitInitializationMode)(c);
                    self.note(format!(
                        "fmi2ExitInitializationMode({target:?}) -> {}",
                        status_text(st)
                    ));
                    if st == fmi2OK {
                        if let Some(k) = target {
                            let mm = &mut self.insts[k].m;
                            mm.s = S::StepComplete;
                            mm.t = mm.start;
                        }
                    }
                    Some((st, gate(true), true, tgt))
                }
                F::Terminate => {
                    let st = (self.api.fmi2Terminate)(c);
                    self.note(format!("fmi2Terminate({target:?}) -> {}", status_text(st)));
                    if st == fmi2OK {
                        if let Some(k) = target {
                            self.insts[k].m.s = S::Terminated;
                        }
                    }
                    Some((st, gate(true), true, tgt))
                }
                F::Reset => {
                    let st = (self.api.fmi2Reset)(c);
                    self.note(format!("fmi2Reset({target:?}) -> {}", status_text(st)));
                    if st == fmi2OK {
                        if let Some(k) = target {
                            self.insts[k].m = Model::fresh();
                        }
                    }
                    Some((st, gate(true), true, tgt))
                }
                F::GetReal | F::GetInteger | F::GetBoolean | F::GetString => {
                    let want = match f {
                        F::GetReal => Some(VarType::Real),
                        F::GetInteger => Some(VarType::Integer),
                        _ => None,
                    };
                    let n = *self.rng.pick(&[0usize, 1, 1, 2, 3, 5, 9, 12, 40]);
                    let vrs: Vec<u32> = (0..n).map(|_| self.vr_pool(want)).collect();
                    let (vr_ptr, nvr, null_args) = self.array_args(&vrs);
                    let mut args_ok = !null_args;
                    match want {
                        Some(t) => {
                            for &vr in &vrs[..nvr.min(vrs.len())] {
                                args_ok &= lookup::<M>(vr).is_some_and(|v| v.var_type == t);
                            }
                        }
                        None => args_ok &= nvr == 0,
                    }
                    let cap = vrs.len().max(8);
                    let mut reals = vec![f64::NAN; cap];
                    let mut ints = vec![0i32; cap];
                    let mut strs = vec![null::<fmi2Char>(); cap];
                    // Arrays shorter than nvr are never passed: NULL instead.
                    let null_value = nvr > cap || (nvr > 0 && self.rng.chance(0.05));
                    if null_value {
                        args_ok = false;
                    }
                    let st = match f {
                        F::GetReal => (self.api.fmi2GetReal)(
                            c,
                            vr_ptr,
                            nvr,
                            if null_value {
                                null_mut()
                            } else {
                                reals.as_mut_ptr()
                            },
                        ),
                        F::GetInteger => (self.api.fmi2GetInteger)(
                            c,
                            vr_ptr,
                            nvr,
                            if null_value {
                                null_mut()
                            } else {
                                ints.as_mut_ptr()
                            },
                        ),
                        F::GetBoolean => (self.api.fmi2GetBoolean)(
                            c,
                            vr_ptr,
                            nvr,
                            if null_value {
                                null_mut()
                            } else {
                                ints.as_mut_ptr()
                            },
                        ),
                        _ => (self.api.fmi2GetString)(
                            c,
                            vr_ptr,
                            nvr,
                            if null_value {
                                null_mut()
                            } else {
                                strs.as_mut_ptr()
                            },
                        ),
                    };
                    self.note(format!(
                        "{f:?}({target:?}, vr={vrs:?}, nvr={nvr}, null_value={null_value}) -> {}",
                        status_text(st)
                    ));
                    if st == fmi2OK
                        && f == F::GetReal
                        && reals[..nvr].iter().any(|x| !x.is_finite())
                    {
                        self.fail(&format!("fmi2GetReal returned non-finite {reals:?}"));
                    }
                    Some((st, gate(args_ok), args_ok, tgt))
                }
                F::SetReal | F::SetInteger | F::SetBoolean | F::SetString => {
                    let want = match f {
                        F::SetReal => Some(VarType::Real),
                        F::SetInteger => Some(VarType::Integer),
                        _ => None,
                    };
                    let n = *self.rng.pick(&[0usize, 1, 1, 1, 2, 2, 3, 6]);
                    let vrs: Vec<u32> = (0..n).map(|_| self.vr_pool(want)).collect();
                    let mut values: Vec<f64> = Vec::with_capacity(n);
                    for &vr in &vrs {
                        let x = match lookup::<M>(vr) {
                            Some(v) => self.value_for(v),
                            None => self.hostile_real(),
                        };
                        values.push(x);
                    }
                    let ints: Vec<i32> = values
                        .iter()
                        .map(|&x| {
                            if x.is_finite() {
                                x as i32
                            } else {
                                *self.rng.pick(&[i32::MIN, -1, 0, i32::MAX])
                            }
                        })
                        .collect();
                    let (vr_ptr, nvr, null_args) = self.array_args(&vrs);
                    let mut args_ok = !null_args;
                    let mut settable_all = true;
                    match want {
                        Some(t) => {
                            for (i, &vr) in vrs.iter().enumerate().take(nvr) {
                                // (values/ints are padded below; only the first n are real)
                                let x = if t == VarType::Integer {
                                    ints[i] as f64
                                } else {
                                    values[i]
                                };
                                match lookup::<M>(vr) {
                                    Some(v) if v.var_type == t => {
                                        args_ok &= value_ok(v, x);
                                        settable_all &= state.is_some_and(|s| settable(v, s));
                                    }
                                    _ => args_ok = false,
                                }
                            }
                        }
                        None => args_ok &= nvr == 0,
                    }
                    values.resize(n.max(8), 1.0);
                    let mut ints = ints;
                    ints.resize(n.max(8), 1);
                    let null_value = nvr > n.max(8) || (nvr > 0 && self.rng.chance(0.05));
                    if null_value {
                        args_ok = false;
                    }
                    let bools = vec![1i32; n.max(8)];
                    let strs = vec![c"x".as_ptr(); n.max(8)];
                    let st = match f {
                        F::SetReal => (self.api.fmi2SetReal)(
                            c,
                            vr_ptr,
                            nvr,
                            if null_value { null() } else { values.as_ptr() },
                        ),
                        F::SetInteger => (self.api.fmi2SetInteger)(
                            c,
                            vr_ptr,
                            nvr,
                            if null_value { null() } else { ints.as_ptr() },
                        ),
                        F::SetBoolean => (self.api.fmi2SetBoolean)(
                            c,
                            vr_ptr,
                            nvr,
                            if null_value { null() } else { bools.as_ptr() },
                        ),
                        _ => (self.api.fmi2SetString)(
                            c,
                            vr_ptr,
                            nvr,
                            if null_value { null() } else { strs.as_ptr() },
                        ),
                    };
                    self.note(format!(
                        "{f:?}({target:?}, vr={vrs:?}, nvr={nvr}, values={values:?} / {ints:?}, null_value={null_value}) -> {}",
                        status_text(st)
                    ));
                    // A variable not settable in this state is also a refusal "for state",
                    // but the message then names the variable: do not demand the phrase.
                    let e = if settable_all {
                        gate(args_ok)
                    } else {
                        Expect::Refuse
                    };
                    Some((st, e, args_ok && settable_all, tgt))
                }
                F::GetFMUstate => {
                    let choice = self.rng.below(10);
                    let mut fresh: fmi2FMUstate = null_mut();
                    let mut foreign_slot: fmi2FMUstate = self.foreign.as_mut_ptr() as *mut c_void;
                    let reuse = (choice >= 6 && !self.handles.is_empty())
                        .then(|| self.rng.below(self.handles.len()));
                    let (slot, args_ok): (*mut fmi2FMUstate, bool) = match (choice, reuse) {
                        (0, _) => (null_mut(), false),
                        (1, _) => (&mut foreign_slot, false),
                        (_, Some(h)) => (&mut self.handles[h].ptr, true),
                        _ => (&mut fresh, true),
                    };
                    let st = (self.api.fmi2GetFMUstate)(c, slot);
                    self.note(format!(
                        "fmi2GetFMUstate({target:?}, choice={choice}, reuse={reuse:?}) -> {}",
                        status_text(st)
                    ));
                    if st == fmi2OK {
                        let meta = m;
                        match reuse {
                            Some(h) if choice >= 6 => self.handles[h].meta = meta,
                            _ => {
                                if fresh.is_null() {
                                    self.fail("fmi2GetFMUstate OK but no state allocated");
                                }
                                self.handles.push(Handle { ptr: fresh, meta });
                            }
                        }
                    }
                    Some((st, gate(args_ok), args_ok, tgt))
                }
                F::SetFMUstate => {
                    let (ptr, h) = self.pick_handle();
                    let st = (self.api.fmi2SetFMUstate)(c, ptr);
                    self.note(format!(
                        "fmi2SetFMUstate({target:?}, handle={h:?}) -> {}",
                        status_text(st)
                    ));
                    let args_ok = h.is_some();
                    if st == fmi2OK {
                        let k = target.unwrap();
                        let meta = self.handles[h.unwrap()].meta;
                        self.insts[k].m =
                            meta.unwrap_or_else(|| Model::from_core(inst_ref::<M>(c)));
                    }
                    Some((st, gate(args_ok), args_ok, tgt))
                }
                F::FreeFMUstate => {
                    let choice = self.rng.below(10);
                    let mut nul: fmi2FMUstate = null_mut();
                    let mut foreign_slot: fmi2FMUstate = self.foreign.as_mut_ptr() as *mut c_void;
                    let h = (choice >= 3 && !self.handles.is_empty())
                        .then(|| self.rng.below(self.handles.len()));
                    let mut hptr: fmi2FMUstate = h.map_or(null_mut(), |h| self.handles[h].ptr);
                    let (slot, args_ok): (*mut fmi2FMUstate, bool) = match (choice, h) {
                        (0, _) => (null_mut(), false),
                        (1, _) => (&mut foreign_slot, false),
                        (_, Some(_)) => (&mut hptr, true),
                        _ => (&mut nul, true),
                    };
                    let st = (self.api.fmi2FreeFMUstate)(c, slot);
                    self.note(format!(
                        "fmi2FreeFMUstate({target:?}, choice={choice}, handle={h:?}) -> {}",
                        status_text(st)
                    ));
                    if st == fmi2OK {
                        if let Some(h) = h {
                            if !hptr.is_null() {
                                self.fail("fmi2FreeFMUstate did not set *FMUstate = NULL");
                            }
                            self.handles.remove(h);
                        }
                    }
                    Some((st, gate(args_ok), args_ok, tgt))
                }
                F::SerializedFMUstateSize => {
                    let (ptr, h) = self.pick_handle();
                    let mut size = 0usize;
                    let null_size = self.rng.chance(0.1);
                    let st = (self.api.fmi2SerializedFMUstateSize)(
                        c,
                        ptr,
                        if null_size { null_mut() } else { &mut size },
                    );
                    self.note(format!("fmi2SerializedFMUstateSize({target:?}, handle={h:?}, null_size={null_size}) -> {} size={size}", status_text(st)));
                    if st == fmi2OK && !(fmu_state::HEADER_LEN..1 << 24).contains(&size) {
                        self.fail(&format!("implausible serialized size {size}"));
                    }
                    let args_ok = h.is_some() && !null_size;
                    Some((st, gate(args_ok), args_ok, tgt))
                }
                F::SerializeFMUstate => {
                    let (ptr, h) = self.pick_handle();
                    let mut needed = 0usize;
                    let size_known = h.is_some()
                        && state.is_some_and(|s| allowed(f, s))
                        && (self.api.fmi2SerializedFMUstateSize)(c, ptr, &mut needed) == fmi2OK;
                    let (cap, null_buf) = match self.rng.below(8) {
                        0 => (needed.saturating_sub(1 + self.rng.below(30)), false),
                        1 => (needed + 17, true),
                        2 => (needed + self.rng.below(100), false),
                        _ => (needed, false),
                    };
                    let mut buf = vec![0xA5u8; cap.max(1)];
                    let st = (self.api.fmi2SerializeFMUstate)(
                        c,
                        ptr,
                        if null_buf {
                            null_mut()
                        } else {
                            buf.as_mut_ptr() as *mut fmi2Byte
                        },
                        cap,
                    );
                    self.note(format!("fmi2SerializeFMUstate({target:?}, handle={h:?}, cap={cap}, needed={needed}, null_buf={null_buf}) -> {}", status_text(st)));
                    let args_ok = size_known && !null_buf && cap >= needed;
                    if st == fmi2OK {
                        buf.truncate(needed);
                        let meta = self.handles[h.unwrap()].meta;
                        self.blobs.push(Blob { bytes: buf, meta });
                        if self.blobs.len() > 12 {
                            self.blobs.remove(0);
                        }
                    }
                    let e = if h.is_some() && state.is_some_and(|s| allowed(f, s)) && !size_known {
                        // The size query itself failed: the model has no opinion.
                        Expect::Either
                    } else {
                        gate(args_ok)
                    };
                    Some((st, e, args_ok, tgt))
                }
                F::DeSerializeFMUstate => self.deserialize(c, target, state),
                F::GetDirectionalDerivative => {
                    let vu = [self.outputs[0], self.outputs[self.outputs.len() - 1]];
                    let vk = [self.inputs[0]];
                    let dv = [1.0f64];
                    let mut out = [0.0f64; 2];
                    let nul = self.rng.chance(0.3);
                    let st = if nul {
                        (self.api.fmi2GetDirectionalDerivative)(
                            c,
                            null(),
                            5,
                            null(),
                            3,
                            null(),
                            null_mut(),
                        )
                    } else {
                        (self.api.fmi2GetDirectionalDerivative)(
                            c,
                            vu.as_ptr(),
                            2,
                            vk.as_ptr(),
                            1,
                            dv.as_ptr(),
                            out.as_mut_ptr(),
                        )
                    };
                    self.note(format!(
                        "fmi2GetDirectionalDerivative({target:?}, null={nul}) -> {}",
                        status_text(st)
                    ));
                    // providesDirectionalDerivative = false: always refused.
                    Some((st, Expect::Refuse, true, tgt))
                }
                F::SetRealInputDerivatives | F::GetRealOutputDerivatives => {
                    let input = f == F::SetRealInputDerivatives;
                    let n = *self.rng.pick(&[0usize, 1, 2, 2, 3]);
                    let vrs: Vec<u32> = (0..n)
                        .map(|_| {
                            if self.rng.chance(0.8) {
                                if input {
                                    *self.rng.pick(&self.inputs)
                                } else {
                                    *self.rng.pick(&self.outputs)
                                }
                            } else {
                                self.vr_pool(None)
                            }
                        })
                        .collect();
                    let orders: Vec<i32> = (0..n)
                        .map(|_| {
                            if self.rng.chance(0.9) {
                                1
                            } else {
                                *self.rng.pick(&[0, 2, -1, i32::MAX])
                            }
                        })
                        .collect();
                    let mut values: Vec<f64> = (0..n)
                        .map(|_| {
                            if self.rng.chance(0.8) {
                                self.rng.uniform(-30.0, 30.0)
                            } else {
                                self.hostile_real()
                            }
                        })
                        .collect();
                    let (vr_ptr, nvr, null_args) = self.array_args(&vrs);
                    let mut orders = orders;
                    orders.resize(n.max(8), 1);
                    values.resize(n.max(8), 0.0);
                    let too_long = nvr > n.max(8);
                    let null_order = too_long || (nvr > 0 && self.rng.chance(0.05));
                    let mut args_ok = !null_args && !null_order;
                    for i in 0..nvr.min(n) {
                        let want = if input {
                            Causality::Input
                        } else {
                            Causality::Output
                        };
                        let variable = lookup::<M>(vrs[i]);
                        args_ok &= variable
                            .is_some_and(|v| v.causality == want && v.var_type == VarType::Real)
                            && orders[i] == 1;
                        if input {
                            args_ok &= values[i].is_finite()
                                && variable.is_none_or(|v| {
                                    values[i].abs() <= (self.profile.max_input_rate)(v)
                                });
                        }
                    }
                    let order_ptr = if null_order { null() } else { orders.as_ptr() };
                    let value_ptr = if too_long {
                        null_mut()
                    } else {
                        values.as_mut_ptr()
                    };
                    let st = if input {
                        (self.api.fmi2SetRealInputDerivatives)(c, vr_ptr, nvr, order_ptr, value_ptr)
                    } else {
                        (self.api.fmi2GetRealOutputDerivatives)(
                            c, vr_ptr, nvr, order_ptr, value_ptr,
                        )
                    };
                    self.note(format!(
                        "{f:?}({target:?}, vr={vrs:?}, nvr={nvr}, order={orders:?}, values={values:?}) -> {}",
                        status_text(st)
                    ));
                    if st == fmi2OK && !input && values.iter().take(nvr).any(|x| !x.is_finite()) {
                        self.fail(&format!("output derivatives not finite: {values:?}"));
                    }
                    // A derivative that overflows at extreme admissible parameters is
                    // refused (and says so) rather than returned as inf; so is any when
                    // the model has none to give.
                    // (Judged from the model itself: the message may be switched off.)
                    let overflow = !input
                        && st == fmi2Error
                        && target.is_some_and(|_| {
                            let Ok(d) = inst_ref::<M>(c).core().model().output_derivatives() else {
                                return true;
                            };
                            let d = d.as_ref();
                            vrs.iter().take(nvr).any(|&vr| {
                                matches!(
                                    lookup::<M>(vr).map(|v| v.binding),
                                    Some(Binding::Output(i)) if !d[i].is_finite()
                                )
                            })
                        });
                    let e = if overflow {
                        Expect::Refuse
                    } else {
                        gate(args_ok)
                    };
                    Some((st, e, args_ok, tgt))
                }
                F::DoStep => self.do_step(c, target, m),
                F::CancelStep => {
                    let st = (self.api.fmi2CancelStep)(c);
                    self.note(format!("fmi2CancelStep({target:?}) -> {}", status_text(st)));
                    Some((st, Expect::Refuse, true, tgt))
                }
                F::GetStatus
                | F::GetRealStatus
                | F::GetIntegerStatus
                | F::GetBooleanStatus
                | F::GetStringStatus => {
                    let kind = *self.rng.pick(&[0, 1, 2, 3, 2, 3, 4, -1, 1000]);
                    let null_value = self.rng.chance(0.1);
                    let mut st_v = Status(-7);
                    let mut r_v = f64::NAN;
                    let mut i_v: fmi2Integer = -7;
                    let mut b_v: fmi2Boolean = -7;
                    let mut s_v: fmi2String = null();
                    let st = match f {
                        F::GetStatus => (self.api.fmi2GetStatus)(
                            c,
                            kind,
                            if null_value { null_mut() } else { &mut st_v },
                        ),
                        F::GetRealStatus => (self.api.fmi2GetRealStatus)(
                            c,
                            kind,
                            if null_value { null_mut() } else { &mut r_v },
                        ),
                        F::GetIntegerStatus => (self.api.fmi2GetIntegerStatus)(
                            c,
                            kind,
                            if null_value { null_mut() } else { &mut i_v },
                        ),
                        F::GetBooleanStatus => (self.api.fmi2GetBooleanStatus)(
                            c,
                            kind,
                            if null_value { null_mut() } else { &mut b_v },
                        ),
                        _ => (self.api.fmi2GetStringStatus)(
                            c,
                            kind,
                            if null_value { null_mut() } else { &mut s_v },
                        ),
                    };
                    self.note(format!("{f:?}({target:?}, kind={kind}, null={null_value}) -> {} (r={r_v}, b={b_v})", status_text(st)));
                    let supported = matches!(
                        (f, kind),
                        (F::GetRealStatus, fmi2LastSuccessfulTime)
                            | (F::GetBooleanStatus, fmi2Terminated)
                    );
                    let e = match state {
                        Some(s) if allowed(f, s) && !null_value => {
                            if supported {
                                Expect::Ok
                            } else {
                                Expect::Discard
                            }
                        }
                        _ => Expect::Refuse,
                    };
                    if st == fmi2OK {
                        if f == F::GetRealStatus && !r_v.is_finite() {
                            self.fail("fmi2LastSuccessfulTime not finite");
                        }
                        if f == F::GetBooleanStatus
                            && b_v != (state == Some(S::StepFailed)) as fmi2Boolean
                        {
                            self.fail(&format!("fmi2Terminated = {b_v} in state {state:?}"));
                        }
                    }
                    Some((st, e, !null_value, tgt))
                }
            }
        }
    }

    /// vr array and nvr: usually consistent, sometimes NULL with nvr > 0 (up to
    /// usize::MAX). Returns (ptr, nvr, whether it is a NULL-with-nvr>0 case).
    fn array_args(&mut self, vrs: &[u32]) -> (*const u32, usize, bool) {
        if self.rng.chance(0.06) {
            let n = *self
                .rng
                .pick(&[1usize, 3, 1 << 20, usize::MAX, usize::MAX / 8]);
            return (null(), n, true);
        }
        if vrs.is_empty() && self.rng.chance(0.5) {
            return (null(), 0, false);
        }
        (vrs.as_ptr(), vrs.len(), false)
    }

    /// A state handle: a live one, NULL, or a pointer to something that is not a state.
    fn pick_handle(&mut self) -> (fmi2FMUstate, Option<usize>) {
        let r = self.rng.below(10);
        if r == 0 {
            (null_mut(), None)
        } else if r == 1 {
            (self.foreign.as_mut_ptr() as fmi2FMUstate, None)
        } else if self.handles.is_empty() {
            (null_mut(), None)
        } else {
            let h = self.rng.below(self.handles.len());
            (self.handles[h].ptr, Some(h))
        }
    }

    fn instantiate_hostile(&mut self) {
        let sink = LogSink::new(false);
        let mut cb = callbacks(&sink);
        let good_guid = CString::new(M::guid()).unwrap();
        let wrong_guid = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
        let long_guid = CString::new(format!("{}x", M::guid())).unwrap();
        let names = ["n", "", "fuzz %s %d %n 100%", "µ-instance ✈", "a b\tc"];
        let name = CString::new(*self.rng.pick(&names)).unwrap();
        let resources = [
            "file:///tmp/res",
            "file:/tmp/a%20b",
            "file://localhost/x",
            "file://remote/x",
            "http://example.com/r",
            "file:///%zz",
            "no uri",
            "file:",
            "%",
            "",
        ];
        let res = CString::new(*self.rng.pick(&resources)).unwrap();
        let mut valid = true;
        let name_p = match self.rng.below(8) {
            0 => {
                valid = false;
                null()
            }
            _ => {
                if name.as_bytes().is_empty() {
                    valid = false;
                }
                name.as_ptr()
            }
        };
        let fmu_type = match self.rng.below(8) {
            0 => {
                valid = false;
                fmi2ModelExchange
            }
            1 => {
                valid = false;
                *self.rng.pick(&[-1, 2, i32::MAX])
            }
            _ => fmi2CoSimulation,
        };
        let guid_p = match self.rng.below(8) {
            0 => {
                valid = false;
                null()
            }
            1 => {
                valid = false;
                wrong_guid.as_ptr()
            }
            2 => {
                valid = false;
                long_guid.as_ptr()
            }
            _ => good_guid.as_ptr(),
        };
        let res_p = if self.rng.chance(0.3) {
            null()
        } else {
            res.as_ptr()
        };
        let functions: *const fmi2CallbackFunctions = match self.rng.below(10) {
            0 => {
                valid = false;
                null()
            }
            1 => {
                valid = false;
                cb.logger = None;
                &*cb
            }
            _ => &*cb,
        };
        let logging_on = self.rng.below(3) as fmi2Boolean;
        let c = unsafe {
            (self.api.fmi2Instantiate)(name_p, fmu_type, guid_p, res_p, functions, 1, logging_on)
        };
        self.note(format!(
            "fmi2Instantiate(valid={valid}, type={fmu_type}, res={res:?}) -> {}",
            if c.is_null() { "NULL" } else { "instance" }
        ));
        if c.is_null() == valid {
            self.fail(&format!(
                "fmi2Instantiate with valid={valid} returned {}",
                if c.is_null() { "NULL" } else { "an instance" }
            ));
        }
        let p = sink.problems.lock().unwrap().clone();
        if !p.is_empty() {
            self.fail(&format!("logger problems at instantiation: {p:?}"));
        }
        if !c.is_null() {
            self.insts.push(Inst {
                c,
                sink,
                _cb: cb,
                m: Model::fresh(),
            });
            if self.insts.len() > 4 {
                self.note("(cap) fmi2FreeInstance(0)".into());
                self.free_instance(0);
            }
        }
    }

    fn mutated_blob(&mut self) -> (Vec<u8>, Option<Model>, bool) {
        // Returns (bytes, meta, definitely_invalid).
        if self.blobs.is_empty() || self.rng.chance(0.15) {
            let n = self.rng.below(300);
            let mut b: Vec<u8> = (0..n).map(|_| self.rng.next_u64() as u8).collect();
            if n >= 4 && self.rng.chance(0.5) {
                b[..4].copy_from_slice(&M::info().state_magic);
            }
            return (b, None, true);
        }
        let k = self.rng.below(self.blobs.len());
        let mut b = self.blobs[k].bytes.clone();
        let meta = self.blobs[k].meta;
        let h = fmu_state::HEADER_LEN;
        match self.rng.below(10) {
            0..=2 => (b, meta, false), // intact
            3 => {
                let n = self.rng.below(b.len());
                b.truncate(n);
                (b, None, true)
            }
            4 => {
                let i = self.rng.below(b.len());
                b[i] ^= 1 << self.rng.below(8);
                (b, None, true)
            }
            5 => {
                b.push(self.rng.next_u64() as u8);
                (b, None, true)
            }
            _ => {
                // Mutate the payload, then repair length and checksum, so that only
                // the value checks of the decoder stand between the bytes and the model.
                let payload_len = b.len() - h;
                if payload_len > 0 {
                    match self.rng.below(6) {
                        0 => {
                            // The state byte.
                            b[h] = self.rng.below(10) as u8;
                        }
                        1 => {
                            // An aligned f64 somewhere: a hostile value.
                            let i = h + 1 + self.rng.below(payload_len.saturating_sub(9).max(1));
                            let x = self.hostile_real();
                            b[i..i + 8].copy_from_slice(&x.to_le_bytes());
                        }
                        2 => {
                            for _ in 0..1 + self.rng.below(4) {
                                let i = h + self.rng.below(payload_len);
                                b[i] = self.rng.next_u64() as u8;
                            }
                        }
                        3 => {
                            let n = h + self.rng.below(payload_len);
                            b.truncate(n);
                        }
                        4 => {
                            for _ in 0..1 + self.rng.below(16) {
                                b.push(self.rng.next_u64() as u8);
                            }
                        }
                        _ => {
                            // A u64 count somewhere set huge.
                            let i = h + 1 + self.rng.below(payload_len.saturating_sub(9).max(1));
                            let x = *self.rng.pick(&[u64::MAX, 1 << 40, 0, 1, 33, 1000]);
                            b[i..i + 8].copy_from_slice(&x.to_le_bytes());
                        }
                    }
                }
                let len = (b.len() - h) as u64;
                b[8..16].copy_from_slice(&len.to_le_bytes());
                let sum = fnv1a64(0xcbf2_9ce4_8422_2325, &b[h..]);
                b[16..24].copy_from_slice(&sum.to_le_bytes());
                (b, None, false)
            }
        }
    }

    fn deserialize(
        &mut self,
        c: fmi2Component,
        target: Option<usize>,
        state: Option<S>,
    ) -> Option<(fmi2Status, Expect, bool, Option<fmi2Component>)> {
        let (bytes, meta, invalid) = self.mutated_blob();
        let intact = meta.is_some() && !invalid;
        let choice = self.rng.below(12);
        let mut fresh: fmi2FMUstate = null_mut();
        let mut foreign_slot: fmi2FMUstate = self.foreign.as_mut_ptr() as *mut c_void;
        let reuse =
            (choice >= 8 && !self.handles.is_empty()).then(|| self.rng.below(self.handles.len()));
        let (slot, slot_ok): (*mut fmi2FMUstate, bool) = match (choice, reuse) {
            (0, _) => (null_mut(), false),
            (1, _) => (&mut foreign_slot, false),
            (_, Some(h)) => (&mut self.handles[h].ptr, true),
            _ => (&mut fresh, true),
        };
        let (buf, size, buf_ok) = match self.rng.below(12) {
            0 => (null(), *self.rng.pick(&[1usize, 100, usize::MAX]), false),
            1 => (bytes.as_ptr(), 0, false),
            _ => (bytes.as_ptr(), bytes.len(), true),
        };
        let st =
            unsafe { (self.api.fmi2DeSerializeFMUstate)(c, buf as *const fmi2Byte, size, slot) };
        self.note(format!(
            "fmi2DeSerializeFMUstate({target:?}, len={size}, intact={intact}, invalid={invalid}, slot={choice}/{reuse:?}) -> {}",
            status_text(st)
        ));
        let allowed_here = state.is_some_and(|s| allowed(F::DeSerializeFMUstate, s));
        let e = if !allowed_here || !slot_ok || !buf_ok || invalid {
            Expect::Refuse
        } else if intact {
            Expect::Ok
        } else {
            Expect::Either
        };
        if st == fmi2OK {
            if !intact {
                self.stats.crafted_accepted += 1;
            }
            let meta = if intact { meta } else { None };
            match reuse {
                Some(h) if choice >= 8 => self.handles[h].meta = meta,
                _ => self.handles.push(Handle { ptr: fresh, meta }),
            }
        }
        let args_ok = slot_ok && buf_ok && !invalid;
        Some((st, e, args_ok && intact, target.map(|_| c)))
    }

    fn do_step(
        &mut self,
        c: fmi2Component,
        target: Option<usize>,
        m: Option<Model>,
    ) -> Option<(fmi2Status, Expect, bool, Option<fmi2Component>)> {
        let t = m.map_or(0.0, |m| m.t);
        let stop = m.and_then(|m| m.stop);
        let h = match self.rng.below(20) {
            0 => self.hostile_real(),
            1 => -self.rng.log_uniform(1e-4, 1.0),
            2 => 0.0,
            3 => match stop {
                Some(s) => s - t, // exactly to the stop time
                None => self.rng.log_uniform(0.1, 2.0),
            },
            4 if stop.is_some() => 1e300,
            5 => self.rng.log_uniform(1e-9, 1e-4),
            _ => self.rng.log_uniform(1e-4, 0.1),
        };
        // A huge step that the stop time does not forbid would integrate ~forever (see
        // docs): keep the fuzz bounded in time by asking for huge steps only where
        // they must be refused.
        let h = if h.is_finite() && h > 5.0 && stop.is_none_or(|s| t + h <= s + 1.0) {
            0.05
        } else {
            h
        };
        let tol = 1e-9 * t.abs().max(1.0);
        let (current, exact) = match self.rng.below(12) {
            0 => (t - self.rng.log_uniform(1e-6, 10.0).max(10.0 * tol), false),
            1 => (t + self.rng.log_uniform(1e-6, 10.0).max(10.0 * tol), false),
            2 => (self.hostile_real(), false),
            3 => (t + 0.01 * tol, true), // within the tolerance
            _ => (t, true),
        };
        let end = current + h;
        let match_ok = current.is_finite() && (current - t).abs() <= tol;
        // A step that ends past the largest double has no end point to report.
        let legal_core = h.is_finite() && h > 0.0 && match_ok && end.is_finite() && end > t;
        let stop_ok = stop.is_none_or(|s| end <= s + 1e-9 * s.abs().max(1.0));
        let edge = stop.is_some_and(|s| (end - s).abs() <= 4e-9 * s.abs().max(1.0));
        let legal = legal_core && stop_ok;
        let st = unsafe { (self.api.fmi2DoStep)(c, current, h, self.rng.below(2) as fmi2Boolean) };
        self.note(format!(
            "fmi2DoStep({target:?}, t={current:e} (model {t:e}, exact={exact}), h={h:e}, stop={stop:?}) -> {}",
            status_text(st)
        ));
        let state_ok = m.is_some_and(|m| allowed(F::DoStep, m.s));
        let e = if !state_ok {
            Expect::Refuse
        } else if legal_core && edge {
            Expect::Either
        } else if legal {
            Expect::StepResult
        } else {
            Expect::Refuse
        };
        let e = match (e, st) {
            (Expect::Either, s) if s == fmi2Discard => Expect::StepResult,
            (e, _) => e,
        };
        if let Some(k) = target {
            if st == fmi2OK {
                self.insts[k].m.t = end;
            } else if st == fmi2Discard {
                self.insts[k].m.s = S::StepFailed;
            }
        }
        Some((st, e, legal, target.map(|_| c)))
    }

    /// Frees every state and instance (states through a live, non-Fatal instance).
    fn teardown(&mut self) {
        if !self.handles.is_empty() {
            let k = match self.insts.iter().position(|i| i.m.s != S::Fatal) {
                Some(k) => k,
                None => self.new_instance(false).unwrap(),
            };
            let c = self.insts[k].c;
            for h in std::mem::take(&mut self.handles) {
                let mut p = h.ptr;
                let st = unsafe { (self.api.fmi2FreeFMUstate)(c, &mut p) };
                if st != fmi2OK || !p.is_null() {
                    self.fail("teardown: fmi2FreeFMUstate failed");
                }
            }
        }
        while !self.insts.is_empty() {
            self.free_instance(self.insts.len() - 1);
        }
    }
}

fn before_state(before: &[(Vec<u8>, [bool; 5])], k: usize) -> S {
    let code = before[k].0[fmu_state::HEADER_LEN];
    from_impl(FmuState::from_code(code).expect("valid state code"))
}

fn run_sequence<M: FmuModel>(
    seed: u64,
    calls: usize,
    total: &mut Stats,
    api: Fmi2Functions,
    profile: Profile,
) {
    let mut w = World::<M>::new(seed, api, profile);
    let n0 = 1 + w.rng.below(2);
    for _ in 0..n0 {
        let logging = w.rng.chance(0.3);
        w.new_instance(logging);
    }
    for _ in 0..calls {
        w.step();
    }
    w.teardown();
    total.sequences += 1;
    total.calls += w.stats.calls;
    total.crafted_accepted += w.stats.crafted_accepted;
    for (k, v) in w.stats.per_function {
        *total.per_function.entry(k).or_default() += v;
    }
    for (k, v) in w.stats.per_status {
        *total.per_status.entry(k).or_default() += v;
    }
    for (k, v) in w.stats.per_state {
        *total.per_state.entry(k).or_default() += v;
    }
    if w.stats.slowest_call > total.slowest_call {
        total.slowest_call = w.stats.slowest_call;
        total.slowest_call_what = format!("seed {seed:#x}: {}", w.stats.slowest_call_what);
    }
}

fn corpus_seeds() -> Vec<u64> {
    let text = include_str!("fuzz_corpus/seeds.txt");
    text.lines()
        .map(|l| l.split('#').next().unwrap().trim())
        .filter(|l| !l.is_empty())
        .map(|l| {
            l.strip_prefix("0x")
                .map(|h| u64::from_str_radix(h, 16).unwrap())
                .unwrap_or_else(|| l.parse().unwrap())
        })
        .collect()
}

/// Runs the corpus and `FUZZ_ITERATIONS` generated sequences against model `M` called
/// through `api`; prints the counts.
fn fuzz<M: FmuModel>(api: Fmi2Functions, profile: Profile) {
    let name = M::info().identifier;
    let iterations: u64 = env_or("FUZZ_ITERATIONS", 1000);
    let calls: usize = env_or("FUZZ_CALLS", 60);
    let base: u64 = env_or("FUZZ_SEED", 0x5eed_0005);
    let mut total = Stats::default();
    let start = Instant::now();
    for seed in corpus_seeds() {
        run_sequence::<M>(seed, calls, &mut total, api, profile);
    }
    for i in 0..iterations {
        // Every other generated sequence is guided; FUZZ_SEED replays either kind.
        let seed = if iterations == 1 {
            base
        } else if i % 2 == 1 {
            base.wrapping_add(i) | GUIDED
        } else {
            base.wrapping_add(i)
        };
        run_sequence::<M>(seed, calls, &mut total, api, profile);
        if (i + 1) % 1000 == 0 {
            eprintln!(
                "fuzz {name}: {} sequences, {} calls, {:.0} s",
                total.sequences,
                total.calls,
                start.elapsed().as_secs_f64()
            );
        }
    }
    eprintln!(
        "fuzz {name}: {} sequences, {} calls in {:.1} s; crafted states accepted: {}; slowest call {:?} ({})",
        total.sequences,
        total.calls,
        start.elapsed().as_secs_f64(),
        total.crafted_accepted,
        total.slowest_call,
        total.slowest_call_what
    );
    eprintln!("fuzz {name}: per status {:?}", total.per_status);
    eprintln!("fuzz {name}: calls per state {:?}", total.per_state);
    eprintln!("fuzz {name}: per function {:?}", total.per_function);
    if iterations >= 200 {
        for f in ALL_F {
            assert!(
                total
                    .per_function
                    .get(&format!("{f:?}"))
                    .copied()
                    .unwrap_or(0)
                    > 0,
                "{name}: {f:?} was never called"
            );
        }
    }
}

/// The gear, through its exported C functions (`nose_gear_shimmy::fmi::api`).
#[test]
fn fuzz_call_sequences_over_all_34_functions() {
    fuzz::<Gear>(nose_gear_shimmy::fmi::api::exported_functions(), GEAR);
}

/// The second, test-only model (`tests/support/oscillator.rs`), through the same
/// generic functions the gear's exports forward to: the same harness, checks and
/// sequence count.
#[test]
fn fuzz_call_sequences_of_the_second_model() {
    fuzz::<Oscillator>(Fmi2Functions::of::<Oscillator>(), OSCILLATOR);
}

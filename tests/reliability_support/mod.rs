//! Shared pieces of the reliability tests (fuzz, soak, concurrency, determinism):
//! a seeded random generator, a C logger that checks what it receives, and thin
//! wrappers over the exported functions.
#![allow(dead_code)]

#[path = "../common/status_logging.rs"]
mod status_logging;
use nose_gear_shimmy::fmi::api::*;
use nose_gear_shimmy::fmi::gear::Gear;
use nose_gear_shimmy::fmi::instance::Instance;
use nose_gear_shimmy::fmi::types::*;
use status_logging::enable_status_logging;
use std::ffi::{CStr, CString};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// SplitMix64: small, fast, and the same on every platform (no dependency).
#[derive(Clone)]
pub struct Rng(pub u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed ^ 0x9e37_79b9_7f4a_7c15)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, n).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// Log-uniform in [lo, hi] (lo > 0).
    pub fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp()
    }
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Environment handed to the FMU's logger: counts messages, keeps the last one and
/// records every malformed one (unescaped `%`, bad category).
pub struct LogSink {
    pub count: AtomicUsize,
    pub last: Mutex<String>,
    pub problems: Mutex<Vec<String>>,
    pub keep_all: bool,
    pub all: Mutex<Vec<String>>,
}

impl LogSink {
    pub fn new(keep_all: bool) -> Box<LogSink> {
        Box::new(LogSink {
            count: AtomicUsize::new(0),
            last: Mutex::new(String::new()),
            problems: Mutex::new(Vec::new()),
            keep_all,
            all: Mutex::new(Vec::new()),
        })
    }
    pub fn last(&self) -> String {
        self.last.lock().unwrap().clone()
    }
    pub fn count(&self) -> usize {
        self.count.load(Ordering::Relaxed)
    }
}

const CATEGORIES: [&str; 5] = [
    "logEvents",
    "logStatusWarning",
    "logStatusDiscard",
    "logStatusError",
    "logStatusFatal",
];

unsafe extern "C" fn sink_logger(
    env: fmi2ComponentEnvironment,
    name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
) {
    let sink = &*(env as *const LogSink);
    let s = |p: fmi2String| {
        if p.is_null() {
            None
        } else {
            Some(CStr::from_ptr(p).to_string_lossy().into_owned())
        }
    };
    let (name, category, message) = (s(name), s(category), s(message));
    let mut problems = Vec::new();
    match &category {
        Some(c) if CATEGORIES.contains(&c.as_str()) => {}
        other => problems.push(format!("undeclared log category {other:?}")),
    }
    if name.is_none() {
        problems.push("instanceName NULL in logger call".into());
    }
    if !(fmi2OK..=fmi2Pending).contains(&status) {
        problems.push(format!("logger status {status}"));
    }
    let msg = message.unwrap_or_else(|| {
        problems.push("message NULL".into());
        String::new()
    });
    if msg.replace("%%", "").contains('%') {
        problems.push(format!("unescaped % in {msg:?}"));
    }
    if !problems.is_empty() {
        sink.problems.lock().unwrap().extend(problems);
    }
    sink.count.fetch_add(1, Ordering::Relaxed);
    if sink.keep_all {
        sink.all.lock().unwrap().push(msg.clone());
    }
    *sink.last.lock().unwrap() = msg;
}

pub fn sink_callback() -> fmi2CallbackLogger {
    fixed_args_logger(sink_logger)
}

pub fn callbacks(sink: &LogSink) -> Box<fmi2CallbackFunctions> {
    Box::new(fmi2CallbackFunctions {
        logger: Some(sink_callback()),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: sink as *const LogSink as *mut _,
    })
}

pub fn guid() -> CString {
    CString::new(nose_gear_shimmy::fmi::guid()).unwrap()
}

/// Value references (from modelDescription.xml).
pub const V: u32 = 0;
pub const FZ: u32 = 1;
pub const OUTPUTS: [u32; 9] = [2, 3, 4, 5, 6, 7, 8, 9, 10];
pub const TYRE_MODEL: u32 = 100;

/// One instance with its own logger; freed on drop.
pub struct Unit {
    pub c: fmi2Component,
    pub sink: Box<LogSink>,
    _cb: Box<fmi2CallbackFunctions>,
}

// The component is used by one thread at a time (moved, never shared).
unsafe impl Send for Unit {}

impl Unit {
    pub fn new(name: &str) -> Unit {
        let sink = LogSink::new(false);
        let cb = callbacks(&sink);
        let n = CString::new(name).unwrap();
        let g = guid();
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
        assert!(!c.is_null(), "fmi2Instantiate returned NULL");
        // loggingOn = fmi2False logs nothing; these tests read the status messages.
        enable_status_logging(c);
        Unit { c, sink, _cb: cb }
    }

    /// Instantiated and initialised at t = 0 with the given `tyreModel` code.
    pub fn initialised(name: &str, tyre: i32, speed: f64, load: f64) -> Unit {
        let u = Unit::new(name);
        unsafe {
            assert_eq!(fmi2SetupExperiment(u.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(u.c), fmi2OK);
            assert_eq!(fmi2SetInteger(u.c, &TYRE_MODEL, 1, &tyre), fmi2OK);
            assert_eq!(fmi2SetReal(u.c, &V, 1, &speed), fmi2OK);
            assert_eq!(fmi2SetReal(u.c, &FZ, 1, &load), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(u.c), fmi2OK);
        }
        u
    }

    pub fn outputs(&self) -> [f64; 9] {
        let mut v = [0.0; 9];
        let s = unsafe { fmi2GetReal(self.c, OUTPUTS.as_ptr(), 9, v.as_mut_ptr()) };
        assert_eq!(s, fmi2OK, "fmi2GetReal outputs: {}", self.sink.last());
        v
    }

    pub fn set_inputs(&self, speed: f64, load: f64) {
        let vr = [V, FZ];
        let val = [speed, load];
        let s = unsafe { fmi2SetReal(self.c, vr.as_ptr(), 2, val.as_ptr()) };
        assert_eq!(s, fmi2OK, "fmi2SetReal inputs: {}", self.sink.last());
    }

    pub fn set_rates(&self, speed_rate: f64, load_rate: f64) {
        let vr = [V, FZ];
        let order = [1, 1];
        let val = [speed_rate, load_rate];
        let s = unsafe {
            fmi2SetRealInputDerivatives(self.c, vr.as_ptr(), 2, order.as_ptr(), val.as_ptr())
        };
        assert_eq!(s, fmi2OK, "{}", self.sink.last());
    }

    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.c, t, h, fmi2False) }
    }

    /// The serialized FMU state, through the C API.
    pub fn serialized(&self) -> Vec<u8> {
        unsafe {
            let mut st: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(self.c, &mut st), fmi2OK);
            let mut n = 0usize;
            assert_eq!(fmi2SerializedFMUstateSize(self.c, st, &mut n), fmi2OK);
            let mut buf = vec![0u8; n];
            assert_eq!(
                fmi2SerializeFMUstate(self.c, st, buf.as_mut_ptr() as *mut fmi2Byte, n),
                fmi2OK
            );
            assert_eq!(fmi2FreeFMUstate(self.c, &mut st), fmi2OK);
            assert!(st.is_null());
            buf
        }
    }

    /// Restores a serialized FMU state through the C API.
    pub fn restore(&self, bytes: &[u8]) {
        unsafe {
            let mut st: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(
                fmi2DeSerializeFMUstate(
                    self.c,
                    bytes.as_ptr() as *const fmi2Byte,
                    bytes.len(),
                    &mut st
                ),
                fmi2OK,
                "{}",
                self.sink.last()
            );
            assert_eq!(fmi2SetFMUstate(self.c, st), fmi2OK);
            assert_eq!(fmi2FreeFMUstate(self.c, &mut st), fmi2OK);
        }
    }

    /// Samples held by the tyre memory (the von Schlippe delay history).
    pub fn memory_len(&self) -> usize {
        let inst = unsafe { &*(self.c as *const Instance<Gear>) };
        inst.core()
            .model()
            .simulation()
            .map_or(0, |s| s.memory_len())
    }
}

impl Drop for Unit {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
        let problems = self.sink.problems.lock().unwrap();
        assert!(problems.is_empty(), "logger problems: {problems:?}");
    }
}

/// FNV-1a over the bit patterns of a sequence of f64 (for output hashes).
pub fn hash_f64s(h: &mut u64, values: &[f64]) {
    for v in values {
        for b in v.to_bits().to_le_bytes() {
            *h ^= b as u64;
            *h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

pub const HASH_SEED: u64 = 0xcbf2_9ce4_8422_2325;

/// `name` from the environment as a number, or `default`.
pub fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(default)
}

/// A random but physically sensible input schedule, shared by soak, concurrency and
/// determinism tests: speed through 0 and up to 100 m/s, load >= 0, communication steps
/// 1e-4..0.1 s, and sometimes ramps through fmi2SetRealInputDerivatives.
#[derive(Clone, Copy, Debug)]
pub struct Segment {
    pub h: f64,
    pub steps: usize,
    pub speed: f64,
    pub load: f64,
    pub speed_rate: f64,
    pub load_rate: f64,
}

pub fn random_segment(rng: &mut Rng, t: f64, horizon: f64) -> Segment {
    let h = if rng.chance(0.15) {
        rng.log_uniform(1e-4, 1e-3)
    } else {
        rng.log_uniform(1e-3, 0.1)
    };
    let duration = rng.uniform(0.05, 3.0).min((horizon - t).max(h));
    let steps = ((duration / h).ceil() as usize).clamp(1, 2000);
    let speed = match rng.below(6) {
        0 => 0.0,
        1 => rng.uniform(0.0, 1.0),
        2 => 100.0,
        _ => rng.uniform(0.0, 100.0),
    };
    let load = match rng.below(6) {
        0 => 0.0,
        _ => rng.uniform(0.0, 40_000.0),
    };
    let (speed_rate, load_rate) = if rng.chance(0.4) {
        // A ramp that may drive the speed through 0 (clipped by the FMU).
        // The speed stays <= 100 m/s over the segment.
        let span = steps as f64 * h;
        let up = ((100.0 - speed) / span).min(20.0);
        (rng.uniform(-40.0, up), rng.uniform(-20_000.0, 20_000.0))
    } else {
        (0.0, 0.0)
    };
    Segment {
        h,
        steps,
        speed,
        load,
        speed_rate,
        load_rate,
    }
}

/// A tyre model of the registry, chosen by `k` in turn: the suites that loop over cases
/// reach every row, and a new tyre model with them.
pub fn tyre_code(k: u64) -> i32 {
    let count = nose_gear_shimmy::tyre::TYRE_MODEL_COUNT as u64;
    1 + (k % count) as i32
}

/// A reproducible co-simulation through the C API: tyre model from the seed, random
/// segments (speed through 0 to 100 m/s, load >= 0, steps 1e-4..0.1 s, ramps), one
/// mid-run serialize/restore. Returns the hash of every output after every step and
/// the number of steps.
pub fn workload(seed: u64, sim_seconds: f64) -> (u64, usize) {
    let mut rng = Rng::new(seed);
    let tyre = tyre_code(seed);
    let u = Unit::initialised(&format!("w{seed}"), tyre, rng.uniform(0.0, 100.0), 9000.0);
    let mut h = HASH_SEED;
    let mut t = 0.0;
    let mut steps = 0;
    let mut saved: Option<Vec<u8>> = None;
    while t < sim_seconds {
        let seg = random_segment(&mut rng, t, sim_seconds);
        u.set_inputs(seg.speed, seg.load);
        u.set_rates(seg.speed_rate, seg.load_rate);
        for _ in 0..seg.steps {
            let s = u.step(t, seg.h);
            assert_eq!(s, fmi2OK, "seed {seed} t {t}: {}", u.sink.last());
            t += seg.h;
            steps += 1;
            hash_f64s(&mut h, &u.outputs());
        }
        if saved.is_none() && t > 0.5 * sim_seconds {
            // Round trip through the serialized form must not perturb the run.
            let bytes = u.serialized();
            u.restore(&bytes);
            saved = Some(bytes);
        }
    }
    hash_f64s(&mut h, &[t]);
    (h, steps)
}

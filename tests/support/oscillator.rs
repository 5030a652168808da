//! A second, test-only model for the generic FMI layer: the damped linear oscillator
//! `m x'' + c x' + k x = F(t)`, driven through `Fmi2Functions::of::<Oscillator>()`, to
//! show that the layer is not written for the gear.
//!
//! Input `F`, with a first derivative: over a step the force is the ramp
//! `F(tc) + F'(tc)·(t − tc)`, or held at `F(tc)` with `interpolation` = 2. Outputs `x`,
//! `v`, `a`; tunable `m`, `c`, `k`, `interpolation` (Integer) and the stroke `xMax`;
//! fixed `x0`, `v0`. A step that would end with |x| > xMax, or with the ramped force
//! outside its range, is discarded (fmi2Discard: the layer's StepFailed path). Each step
//! is exact: `(x, v, F, F')' = A (x, v, F, F')` is advanced by `exp(A h)` (scaling and
//! squaring of a Taylor series), deterministic, independent of the step up to rounding.
#![allow(dead_code)]

use nose_gear_shimmy::codec::{Reader, Writer};
use nose_gear_shimmy::fmi::gear;
use nose_gear_shimmy::fmi::model::{Capabilities, FmuModel, ModelInfo, Notes, StepFailed};
use nose_gear_shimmy::fmi::variables::{
    self, Binding, Causality, Dependencies, Initial, VarType, Variability, Variable,
};
use nose_gear_shimmy::params::{CodeName, Range};

pub const IDENTIFIER: &str = "Oscillator";
pub const STATE_MAGIC: [u8; 4] = *b"OSC1";

/// Value references: the signals from 0, the parameters from 100 (a gap, as the gear has).
pub const F: u32 = 0;
pub const X: u32 = 1;
pub const V: u32 = 2;
pub const A: u32 = 3;
pub const MASS: u32 = 100;
pub const DAMPING: u32 = 101;
pub const STIFFNESS: u32 = 102;
pub const X0: u32 = 103;
pub const V0: u32 = 104;
pub const INTERPOLATION: u32 = 105;
pub const STROKE: u32 = 106;

pub const MAX_FORCE: f64 = 1e6;
pub const FORCE_RANGE: Range = Range::closed(-MAX_FORCE, MAX_FORCE);
/// |x| and |v| never exceed this (a step that would is discarded, a state that does is
/// refused): with every admissible parameter and force, `a` then stays finite.
pub const STATE_BOUND: f64 = 1e280;
/// m, c, k, x0, v0, interpolation, xMax (parameter index = value reference − 100).
pub const DEFAULTS: [f64; 7] = [1.0, 0.5, 100.0, 0.1, 0.0, 1.0, 1.0];
#[rustfmt::skip]
const CODES: &[CodeName] = &[
    CodeName { code: 1, name: "ramp", summary: "linear, from fmi2SetRealInputDerivatives" },
    CodeName { code: 2, name: "hold", summary: "at its value at the start of the step" },
];

/// An input (vr 0) or an output (the others) with its dependencies: direct, and at
/// initialisation.
const fn signal(
    name: &'static str,
    vr: u32,
    unit: Option<&'static str>,
    description: &'static str,
    direct: &'static [&'static str],
    initial: &'static [&'static str],
) -> Variable {
    let input = vr == F;
    let (causality, binding) = match input {
        true => (Causality::Input, Binding::Input(0)),
        false => (Causality::Output, Binding::Output(vr as usize - 1)),
    };
    Variable {
        name,
        vr,
        causality,
        variability: Variability::Continuous,
        initial: [Initial::Calculated, Initial::NotApplicable][input as usize],
        var_type: VarType::Real,
        unit,
        display_unit: None,
        start: [None, Some(0.0)][input as usize],
        description,
        codes: &[],
        range: [None, Some(FORCE_RANGE)][input as usize],
        output_dependencies: direct,
        initial_dependencies: Dependencies::Listed(initial),
        binding,
    }
}

/// Parameter `vr − 100`, starting at its default.
const fn param(
    name: &'static str,
    vr: u32,
    unit: Option<&'static str>,
    range: Range,
    fixed: bool,
    description: &'static str,
) -> Variable {
    let index = (vr - MASS) as usize;
    let mut v = signal(name, vr, unit, description, &[], &[]);
    v.causality = Causality::Parameter;
    v.variability = [Variability::Tunable, Variability::Fixed][fixed as usize];
    v.initial = Initial::Exact;
    v.start = Some(DEFAULTS[index]);
    v.range = Some(range);
    v.binding = Binding::Parameter(index);
    v
}

const fn integer(mut v: Variable) -> Variable {
    v.var_type = VarType::Integer;
    v.codes = CODES;
    v
}

/// The table, in value-reference order.
#[rustfmt::skip]
pub static VARIABLES: [Variable; 11] = [
    signal("F", F, Some("N"), "External force", &[], &[]),
    signal("x", X, Some("m"), "Displacement", &[], &["x0"]),
    signal("v", V, Some("m/s"), "Velocity", &[], &["v0"]),
    signal("a", A, Some("m/s2"), "Acceleration", &["F"], &["F", "m", "c", "k", "x0", "v0"]),
    param("m", MASS, Some("kg"), Range::closed(1e-6, 1e6), false, "Mass"),
    param("c", DAMPING, Some("N.s/m"), Range::closed(0.0, 1e6), false, "Damping"),
    param("k", STIFFNESS, Some("N/m"), Range::closed(1e-6, 1e9), false, "Stiffness"),
    param("x0", X0, Some("m"), Range::closed(-1e3, 1e3), true, "Initial displacement"),
    param("v0", V0, Some("m/s"), Range::closed(-1e3, 1e3), true, "Initial velocity"),
    integer(param("interpolation", INTERPOLATION, None, Range::closed(1.0, 2.0), false,
                  "The force over a step")),
    param("xMax", STROKE, Some("m"), Range::positive(1e12), false, "Stroke (end stop)"),
];

pub fn guid() -> &'static str {
    static GUID: std::sync::OnceLock<([u8; 64], usize)> = std::sync::OnceLock::new();
    let (bytes, len) = GUID.get_or_init(|| {
        let text = variables::table_guid(IDENTIFIER, &VARIABLES);
        let mut bytes = [0u8; 64];
        let len = text.len().min(bytes.len());
        bytes[..len].copy_from_slice(&text.as_bytes()[..len]);
        (bytes, len)
    });
    std::str::from_utf8(&bytes[..*len]).unwrap_or("")
}

#[derive(Debug, Clone, PartialEq)]
pub struct Oscillator {
    /// The parameters, as `DEFAULTS`.
    pub params: [f64; 7],
    /// The force at the current communication point, and its derivative.
    pub force: f64,
    pub force_rate: f64,
    /// (x, v) once initialised.
    pub state: Option<[f64; 2]>,
}

impl Default for Oscillator {
    fn default() -> Self {
        Oscillator {
            params: DEFAULTS,
            force: 0.0,
            force_rate: 0.0,
            state: None,
        }
    }
}

type M4 = [[f64; 4]; 4];

fn mul(a: &M4, b: &M4) -> M4 {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..4).map(|l| a[i][l] * b[l][j]).sum()))
}

/// `exp(a)`: the Taylor series of order 16 of `a / 2^s` (norm <= 1/4), squared `s` times.
fn expm(a: &M4) -> M4 {
    let norm = a
        .iter()
        .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let (mut s, mut scale) = (0, 1.0);
    while norm * scale > 0.25 && s < 2000 {
        (s, scale) = (s + 1, scale * 0.5);
    }
    let b = a.map(|r| r.map(|x| x * scale));
    let mut e = [[0.0; 4]; 4];
    for j in (1..=16).rev() {
        e = mul(&b, &e).map(|r| r.map(|x| x / j as f64));
        (0..4).for_each(|i| e[i][i] += 1.0);
    }
    (0..s).for_each(|_| e = mul(&e, &e));
    e
}

impl Oscillator {
    fn state_or_initial(&self) -> [f64; 2] {
        self.state.unwrap_or([self.params[3], self.params[4]])
    }

    fn acceleration(&self, [x, v]: [f64; 2]) -> f64 {
        let [m, c, k, ..] = self.params;
        (self.force - c * v - k * x) / m
    }

    /// The force's derivative over the next step (0 when held).
    pub fn rate(&self) -> f64 {
        if self.params[5] == 2.0 {
            0.0
        } else {
            self.force_rate
        }
    }
}

fn bounded(z: [f64; 2]) -> bool {
    z.iter().all(|x| x.abs() <= STATE_BOUND)
}

impl FmuModel for Oscillator {
    type Outputs = [f64; 3];

    fn info() -> ModelInfo {
        ModelInfo {
            identifier: IDENTIFIER,
            version: "1.0",
            generation_tool: "the project's tests",
            state_magic: STATE_MAGIC,
            state_version: 1,
            default_experiment: [0.0, 10.0, 1e-6, 1e-2],
            capabilities: Capabilities {
                output_derivatives: true,
                interpolates_inputs: true,
            },
            // Units, their derivatives' and the log categories as the gear declares them.
            units: gear::UNITS,
            display_units: gear::DISPLAY_UNITS,
            derivative_units: gear::DERIVATIVE_UNITS,
            log_categories: &gear::LOG_CATEGORIES,
            terminals: &[],
        }
    }

    fn description() -> String {
        "Damped linear oscillator m x'' + c x' + k x = F(t) (test model)".into()
    }

    fn guid() -> String {
        guid().to_string()
    }

    fn variables() -> &'static [Variable] {
        &VARIABLES
    }

    fn input(&self, _index: usize) -> f64 {
        self.force
    }

    fn parameter(&self, index: usize) -> f64 {
        self.params.get(index).copied().unwrap_or(f64::NAN)
    }

    fn outputs(&self, _start_time: f64) -> Result<[f64; 3], String> {
        let z = self.state_or_initial();
        Ok([z[0], z[1], self.acceleration(z)])
    }

    fn set_values(
        &mut self,
        changes: impl Iterator<Item = (&'static Variable, f64)>,
        _initialized: bool,
        _notes: &Notes,
    ) -> Result<(), String> {
        // On a copy: all of the changes, or none.
        let mut next = self.clone();
        for (v, value) in changes {
            match v.binding {
                Binding::Input(_) => next.force = value,
                Binding::Parameter(i) if i < next.params.len() => next.params[i] = value,
                _ => return Err(format!("variable '{}' cannot be set", v.name)),
            }
        }
        if !next.acceleration(next.state_or_initial()).is_finite() {
            return Err("the acceleration would not be finite; nothing was changed".into());
        }
        *self = next;
        Ok(())
    }

    fn set_input_derivatives(
        &mut self,
        derivatives: impl Iterator<Item = (usize, f64)>,
    ) -> Result<(), String> {
        derivatives.for_each(|(_, d)| self.force_rate = d);
        Ok(())
    }

    fn output_derivatives(&self) -> Result<[f64; 3], String> {
        let z = self.state.ok_or("not initialised")?;
        let [m, c, k, ..] = self.params;
        let a = self.acceleration(z);
        Ok([z[1], a, (self.rate() - c * a - k * z[1]) / m])
    }

    fn setup_experiment(&mut self, tolerance: Option<f64>, notes: &Notes) {
        if let Some(tol) = tolerance {
            notes.event(&format!("tolerance {tol} not used: each step is exact"));
        }
    }

    fn initialize(&mut self, _start_time: f64) -> Result<(), String> {
        if self.state.is_some() {
            return Err("already initialised".into());
        }
        self.state = Some(self.state_or_initial());
        Ok(())
    }

    fn initialized(&self) -> bool {
        self.state.is_some()
    }

    fn do_step(&mut self, current: f64, h: f64) -> Result<(), StepFailed> {
        let fail = |why: String| StepFailed {
            reached: current,
            why,
            resumable: false,
        };
        let [x, v] = self.state.ok_or_else(|| fail("not initialised".into()))?;
        let ([m, c, k, ..], fd) = (self.params, self.rate());
        let force = self.force + fd * h;
        if !FORCE_RANGE.contains(force) {
            return Err(fail(format!(
                "the force would leave {FORCE_RANGE} N (F = {force} N)"
            )));
        }
        let e = expm(&[
            [0.0, h, 0.0, 0.0],
            [-k / m * h, -c / m * h, h / m, 0.0],
            [0.0, 0.0, 0.0, h],
            [0.0; 4],
        ]);
        let z0 = [x, v, self.force, fd];
        let z: [f64; 2] = std::array::from_fn(|i| (0..4).map(|j| e[i][j] * z0[j]).sum());
        if !bounded(z) {
            return Err(fail(format!(
                "the state would leave |x|, |v| <= {STATE_BOUND:e}"
            )));
        }
        if z[0].abs() > self.params[6] {
            let why = format!(
                "x would end at {} m, past the stroke xMax = {} m",
                z[0], self.params[6]
            );
            return Err(fail(why));
        }
        (self.state, self.force) = (Some(z), force);
        Ok(())
    }

    fn encode(&self, w: &mut Writer) {
        w.f64s(&self.params);
        w.f64s(&[self.force, self.force_rate]);
        w.bool(self.state.is_some());
        if let Some(z) = self.state {
            w.f64s(&z);
        }
    }

    fn decode(r: &mut Reader) -> Result<Self, String> {
        let params: [f64; 7] = r.f64s("parameters").map_err(|e| e.0)?;
        for (&p, v) in params.iter().zip(&VARIABLES[4..]) {
            let integral = v.var_type != VarType::Integer || p.fract() == 0.0;
            if !(v.range.is_some_and(|range| range.contains(p)) && integral) {
                return Err(format!(
                    "'{}' = {p} is not in {}",
                    v.name,
                    variables::range_text(v)
                ));
            }
        }
        let [force, force_rate] = r.f64s("force").map_err(|e| e.0)?;
        if !(FORCE_RANGE.contains(force) && force_rate.is_finite()) {
            return Err(format!("force {force} or its rate {force_rate} is invalid"));
        }
        let state = match r.bool("initialised").map_err(|e| e.0)? {
            false => None,
            true => Some(r.f64s("state").map_err(|e| e.0)?),
        };
        if !state.is_none_or(bounded) {
            return Err(format!(
                "state {state:?} is not finite or exceeds {STATE_BOUND:e}"
            ));
        }
        Ok(Oscillator {
            params,
            force,
            force_rate,
            state,
        })
    }
}

//! The nose gear as an FMU model: the one file that binds [`shimmy_core`] to the FMI
//! layer ([`FmuModel`]).
//!
//! The variable table: the inputs V and F_z, the outputs of
//! [`shimmy_core::outputs::OUTPUTS`] and the parameters of
//! [`shimmy_core::params::PARAMETERS`], each with the value reference its declaration
//! gives; a parameter or output added to the core appears in the FMU, its
//! `modelDescription.xml` and its documentation without further edits.
//!
//! Inputs and their derivatives (`fmi2SetRealInputDerivatives`, order 1) refer to the
//! start of the next communication step, as FMI 2.0 specifies: over the step the speed
//! and load are ramped as `u(t) = u(tc) + u'(tc)·(t − tc)` (clipped at 0). After the step
//! the input values are advanced to their ramped values at the new communication point
//! (so `fmi2GetReal` on an input returns the value the model used last) and the
//! derivatives are kept until the importer sets them again: an importer that sets values
//! and derivatives at every communication point, as the standard intends, gets exactly
//! what it asks for, and one that sets a ramp once gets that ramp.

use fmi_layer::logging::Categories;
use fmi_layer::model::{Capabilities, Exponents, FmuModel, ModelInfo, Notes, StepFailed, Terminal};
use fmi_layer::variables::{
    self, Binding, Causality, Dependencies, Initial, VarType, Variability, Variable,
};
use shimmy_core::codec::{DecodeError, Reader, Writer};
use shimmy_core::model::{Coupling, Inputs, Ramp, COUPLING_NAMES};
use shimmy_core::outputs::{InitialDependencies, OutputSpec, OUTPUTS};
use shimmy_core::params::{
    find_param, ParamSpec, ParamType, Parameters, Range, Tunability, TyreKind, PARAMETERS,
    PARAMETER_COUNT,
};
use shimmy_core::simulation::{Simulation, StepFailure};

/// `modelIdentifier` and `modelName`.
pub const MODEL_IDENTIFIER: &str = "NoseGearShimmy";

/// The version of the gear's FMU state ([`ModelInfo::state_version`]). 7: the FMI layer's
/// envelope (state-machine state, start and stop time, communication point) and then
/// the gear's part described at [`Gear::encode`]. Earlier: 6 had no work ceiling; 5 had
/// no ground drift (von
/// Schlippe's trace was kept in the gear frame); 4 had no coupling inputs; 3 stored the
/// parameters twice, before the FMI layer was generic over the model; 2 had no tolerance
/// flag; 1 held 5-coefficient delay segments and no integration method.
pub const STATE_VERSION: u32 = 7;

/// The units the variable table uses, with their SI base-unit exponents (kg, m, s, A, K,
/// mol, cd, rad).
pub const UNITS: &[(&str, Exponents)] = &[
    ("m", [0, 1, 0, 0, 0, 0, 0, 0]),
    ("m/s", [0, 1, -1, 0, 0, 0, 0, 0]),
    ("rad", [0, 0, 0, 0, 0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 0, 0, 0, 0, 1]),
    ("N", [1, 1, -2, 0, 0, 0, 0, 0]),
    ("N.m", [1, 2, -2, 0, 0, 0, 0, 0]),
    ("N.m.s/rad", [1, 2, -1, 0, 0, 0, 0, -1]),
    ("N.m/rad", [1, 2, -2, 0, 0, 0, 0, -1]),
    ("N.m/rad2", [1, 2, -2, 0, 0, 0, 0, -2]),
    ("N.m/rad3", [1, 2, -2, 0, 0, 0, 0, -3]),
    ("N/m2", [1, -1, -2, 0, 0, 0, 0, 0]),
    ("kg.m2", [1, 2, 0, 0, 0, 0, 0, 0]),
    ("1/rad", [0, 0, 0, 0, 0, 0, 0, -1]),
    ("m/rad", [0, 1, 0, 0, 0, 0, 0, -1]),
    ("s", [0, 0, 1, 0, 0, 0, 0, 0]),
    ("kg", [1, 0, 0, 0, 0, 0, 0, 0]),
    ("m/s2", [0, 1, -2, 0, 0, 0, 0, 0]),
    ("N/m", [1, 0, -2, 0, 0, 0, 0, 0]),
    ("N.s/m", [1, 0, -1, 0, 0, 0, 0, 0]),
    ("N/s", [1, 1, -3, 0, 0, 0, 0, 0]),
    ("rad/s2", [0, 0, -2, 0, 0, 0, 0, 1]),
    ("N.m/s", [1, 2, -3, 0, 0, 0, 0, 0]),
];

/// Angles and rates are shown in degrees: (unit, display unit, factor).
pub const DISPLAY_UNITS: &[(&str, &str, f64)] = &[
    ("rad", "deg", 57.29577951308232),
    ("rad/s", "deg/s", 57.29577951308232),
];

/// The units of the inputs' first derivatives (FMI 3.0's `der(V)`, `der(Fz)`, …).
pub const DERIVATIVE_UNITS: &[(&str, &str)] = &[
    ("m", "m/s"),
    ("m/s", "m/s2"),
    ("rad", "rad/s"),
    ("rad/s", "rad/s2"),
    ("N", "N/s"),
    ("N.m", "N.m/s"),
];

/// The log categories, by the layer's `Category`, then the one switching all.
pub const LOG_CATEGORIES: Categories = [
    ("logEvents", "State changes and informative messages"),
    ("logStatusWarning", "Messages with status fmi2Warning"),
    (
        "logStatusDiscard",
        "Messages with status fmi2Discard (a step that could not be completed)",
    ),
    (
        "logStatusError",
        "Messages with status fmi2Error (invalid arguments, illegal call sequence)",
    ),
    (
        "logStatusFatal",
        "Messages with status fmi2Fatal (internal errors)",
    ),
    ("logAll", "All of the above"),
];

/// The gear's attachment to the airframe as one FMI 3.0 terminal: what the airframe
/// gives the gear (V, Fz and the coupling inputs) and the loads it gets back. Matched as
/// a bus, by member name: an airframe's terminal with the same names, causalities
/// reversed, connects in one step.
pub const TERMINALS: [Terminal; 1] = [Terminal {
    name: "airframe",
    matching_rule: "bus",
    kind: None,
    description: "The gear's attachment to the airframe: its motion and the steering in, the loads at the swivel point out",
    members: &[
        "V",
        "Fz",
        COUPLING_NAMES[0],
        COUPLING_NAMES[1],
        COUPLING_NAMES[2],
        COUPLING_NAMES[3],
        "FxAirframe",
        "FyAirframe",
        "MzAirframe",
    ],
}];

/// The gear's FMI 3.0 `terminalsAndIcons/terminalsAndIcons.xml`.
pub fn terminals_and_icons_xml() -> Result<Option<String>, String> {
    fmi_layer::fmi3::terminals::terminals_and_icons_xml_of::<Gear>()
}

/// The gear's FMI 2.0 `modelDescription.xml`.
pub fn model_description_xml() -> Result<String, String> {
    fmi_layer::model_description::model_description_xml_of::<Gear>()
}

/// The gear's FMI 3.0 `modelDescription.xml`.
pub fn model_description_xml_fmi3() -> Result<String, String> {
    fmi_layer::fmi3::model_description::model_description_xml_of::<Gear>()
}

/// The parameter whose value the importer's tolerance (fmi2SetupExperiment) replaces.
const TOLERANCE: &str = "tolerance";

/// Work budget of one `fmi2DoStep`, in right-hand-side evaluations: the least any step
/// gets. With extreme but admissible parameters (b2 = -1e12: finite-time blow-up;
/// b1 or b2 = -1e12 with the smallest Iz) the adaptive step collapses, and without a
/// budget a 1 ms DoStep ran for up to 35 s until the integrator's attempt limit ended
/// it, blocking the importer. Evaluations rather than wall time, so that where a step
/// stops is deterministic (bit-identical reruns, reproducible tests). 2·10⁶
/// evaluations take 0.04–0.1 s (20–50 ns each on the reference machine), so a hopeless
/// short step is refused quickly; that is 8× what the most demanding well-posed
/// admissible corner measured needs for a 1 ms step (2.5·10⁵: von Schlippe, Iz = 1e-6,
/// tolerance 1e-14) and over 10⁵× the default model (about 16 per ms).
pub const DOSTEP_MIN_EVALUATIONS: u64 = 2_000_000;

/// Work budget of one `fmi2DoStep` per simulated second of the step, so that a step is
/// never refused for being long: a 1000 s step of the default model (about 15 500
/// evaluations per simulated second at 30 m/s) uses 0.02 % of its budget. Measured
/// rates: 1.9·10⁵/s for the most demanding realistic case (von Schlippe, 100 m/s,
/// tolerance 1e-14), 2.4·10⁷/s with b1 = +1e12, 3–4.5·10⁷/s with Iz = 1e-6, 7·10⁷/s
/// with Iz = 1e-6 and tolerance 1e-14: all within this budget for any step the attempt
/// limit allows. A model that needs more runs 2–5× slower than real time or worse:
/// c = 1e9 (an eigenvalue of -1e9/s that an explicit method must resolve: 1.9·10⁹/s),
/// or von Schlippe with b1 = +1e12 and tolerance 1e-14 (1.4·10⁸/s). Its long steps end
/// in fmi2Discard and can be retried from a saved FMU state with shorter ones, which
/// the minimum above covers. The price of the generous rate: a hopeless 1 s step is
/// refused after 2–3 s of wall time (1.8–2.9 s measured) rather than about 0.5 s
/// (2·10⁷/s would do that, but would refuse the Iz = 1e-6 and b1 = +1e12 corners at
/// long steps).
pub const DOSTEP_EVALUATIONS_PER_SECOND: f64 = 1e8;

/// The default of [`WORK_CEILING_NAME`]: the most evaluations any one DoStep may use,
/// however long the step. At 20–50 ns per evaluation on the reference machine (the
/// stiffest admissible corners cost the most) 4·10⁷ of them take 0.8–2 s, so no call
/// blocks its importer for longer than about 2 s; the default model needs 15 500 per
/// simulated second, so steps up to about 2500 s are unaffected.
pub const DEFAULT_WORK_CEILING: f64 = 4e7;

/// The parameter that sets the per-call work ceiling (value reference
/// [`WORK_CEILING_VR`]): an FMU setting, not a part of the gear's model, so it lives here
/// and not in `PARAMETERS` (changing it changes nothing of the solution, only where a
/// step that needs more than it stops).
pub const WORK_CEILING_NAME: &str = "maxEvaluationsPerStep";
pub const WORK_CEILING_VR: u32 = 126;
const WORK_CEILING_RANGE: Range = Range::closed(1e3, 1e15);

/// The evaluation budget of a DoStep of `step` seconds: max(minimum, rate × step), at
/// most `ceiling`. The integrator's own limit of 5·10⁷ attempted steps per advance
/// still applies above it.
pub fn dostep_evaluation_budget(step: f64, ceiling: f64) -> u64 {
    // `as` saturates: a huge or non-finite product becomes u64::MAX, and NaN becomes 0
    // before max(); do_step only passes finite steps > 0 and the ceiling is in range.
    ((DOSTEP_EVALUATIONS_PER_SECOND * step) as u64)
        .max(DOSTEP_MIN_EVALUATIONS)
        .min(ceiling as u64)
}

/// What a DoStep the integrator could not complete tells the importer.
#[cold]
#[inline(never)]
fn step_failure(
    failure: StepFailure,
    reached: f64,
    step: f64,
    budget: u64,
    ceiling: f64,
) -> StepFailed {
    let resumable = matches!(failure, StepFailure::EvaluationBudget { .. });
    let why = match failure {
        StepFailure::EvaluationBudget { evaluations, .. } => format!(
            "work budget of this DoStep exhausted: integration needed more than \
             {budget} right-hand-side evaluations for a {step} s step (budget \
             max({DOSTEP_MIN_EVALUATIONS}, {DOSTEP_EVALUATIONS_PER_SECOND:e} per \
             simulated second), at most {WORK_CEILING_NAME} = {ceiling:e}) and \
             stopped at t = {reached} s after {evaluations} evaluations (a long step, \
             or stiff or extreme parameters); the instance stays at that last \
             accepted point"
        ),
        other => other.to_string(),
    };
    StepFailed {
        reached,
        why,
        resumable,
    }
}

/// Default forward speed: above both tyre models' onset speeds, so the default experiment
/// shows shimmy developing from the 1° initial disturbance.
pub const DEFAULT_SPEED: f64 = 30.0;
/// Default vertical load on the wheel (N).
pub const DEFAULT_LOAD: f64 = shimmy_core::time_history::DEFAULT_LOAD;

const SPEED_RANGE: Range = Range {
    min: 0.0,
    max: f64::INFINITY,
    min_inclusive: true,
    max_inclusive: false,
};

/// Admissible vertical load: 10 MN is far above any nose-gear load, and keeps
/// `cFalpha·Fz` and `cMalpha·Fz` finite for every admissible coefficient (up to 1e6): an
/// unbounded load let the Somieski side force overflow to inf·0 = NaN.
pub const MAX_LOAD: f64 = 1e7;
const LOAD_RANGE: Range = Range {
    min: 0.0,
    max: MAX_LOAD,
    min_inclusive: true,
    max_inclusive: true,
};

/// Input indices (the bindings of V and Fz, and of the first coupling input).
const SPEED: usize = 0;
const LOAD: usize = 1;
const COUPLING: usize = 2;

/// The coupling inputs (MODEL.md, "The gear on a moving airframe"): name, value
/// reference, unit, admissible values, description; binding `COUPLING + i`. The ranges
/// only keep the equations finite: 1 km/s of side-slip, 100 rad/s of yaw, a half turn
/// of steering, 1 GN·m of torque are beyond any airframe.
/// The largest first derivative of a coupling input, in its unit per second: δ̇ and ṙ
/// enter the yaw equation and δ̇ the airframe moment directly, and with every admissible
/// parameter this keeps them finite (c·δ̇ ≤ 1e15 N·m); far beyond any steering system.
pub const MAX_COUPLING_RATE: f64 = 1e6;

#[rustfmt::skip]
const COUPLING_INPUTS: [(&str, u32, &str, Range, &str); 4] = [
    (COUPLING_NAMES[0], 14, "m/s", Range::closed(-1e3, 1e3),
     "Lateral velocity of the swivel point, airframe axes, positive toward the side a positive psi turns the wheel's heading"),
    (COUPLING_NAMES[1], 15, "rad/s", Range::closed(-100.0, 100.0),
     "Airframe yaw rate, positive in the sense of psi"),
    (COUPLING_NAMES[2], 16, "rad", Range::closed(-std::f64::consts::PI, std::f64::consts::PI),
     "Steering angle commanded at the steering collar, relative to the airframe"),
    (COUPLING_NAMES[3], 17, "N.m", Range::closed(-1e9, 1e9),
     "External torque on the gear about the swivel axis (steering actuator, shimmy damper)"),
];

/// What every tyre's loads depend on at t = start, whichever model: the load, the
/// model choice, the contact geometry and the initial state.
const CONTACT_DEPENDENCIES: &[&str] = &["Fz", "tyreModel", "a", "sigma", "e", "psi0", "y0"];

/// The initial dependencies of output `v`, as its declaration in the core states them;
/// for the tyre loads, over every model of the tyre registry.
fn output_initial_dependencies(v: &Variable) -> Vec<&'static str> {
    let Binding::Output(i) = v.binding else {
        return Vec::new();
    };
    let Some(spec) = OUTPUTS.get(i) else {
        return Vec::new();
    };
    match spec.initial_dependencies {
        InitialDependencies::Listed(names) => names.to_vec(),
        InitialDependencies::TyreLoads {
            side_force,
            aligning_moment,
        } => {
            let read_by_a_tyre = |name: &str| {
                TyreKind::all().any(|t| {
                    let e = t.entry();
                    (side_force && e.side_force_parameters.contains(&name))
                        || (aligning_moment && e.aligning_moment_parameters.contains(&name))
                })
            };
            all()
                .iter()
                .filter(|v| v.causality != Causality::Output)
                .map(|v| v.name)
                .filter(|&name| CONTACT_DEPENDENCIES.contains(&name) || read_by_a_tyre(name))
                .collect()
        }
    }
}

const fn input(
    name: &'static str,
    vr: u32,
    index: usize,
    unit: &'static str,
    start: f64,
    range: Range,
    description: &'static str,
) -> Variable {
    Variable::input(name, vr, index, Some(unit), start, range, description)
}

const fn output(index: usize, spec: &'static OutputSpec) -> Variable {
    Variable {
        name: spec.name,
        vr: spec.value_reference,
        causality: Causality::Output,
        variability: Variability::Continuous,
        initial: Initial::Calculated,
        var_type: VarType::Real,
        unit: Some(spec.unit),
        display_unit: spec.display_unit,
        start: None,
        description: spec.description,
        codes: &[],
        range: None,
        output_dependencies: spec.feedthrough,
        initial_dependencies: Dependencies::Derived(output_initial_dependencies),
        binding: Binding::Output(index),
    }
}

fn parameter(index: usize, spec: &'static ParamSpec) -> Variable {
    let unit = match spec.unit {
        "" | "1" => None,
        u => Some(u),
    };
    Variable {
        name: spec.name,
        vr: spec.value_reference,
        causality: Causality::Parameter,
        variability: match spec.tunability {
            Tunability::Fixed => Variability::Fixed,
            Tunability::Tunable => Variability::Tunable,
        },
        initial: Initial::Exact,
        var_type: match spec.value_type {
            ParamType::Real => VarType::Real,
            ParamType::Integer => VarType::Integer,
        },
        unit,
        display_unit: spec.display_unit,
        start: Some(spec.default_value()),
        description: spec.description,
        codes: spec.codes,
        range: Some(spec.range),
        output_dependencies: &[],
        initial_dependencies: Dependencies::Listed(&[]),
        binding: Binding::Parameter(index),
    }
}

const SIGNAL_COUNT: usize = 2 + OUTPUTS.len() + COUPLING_INPUTS.len();
const VARIABLE_COUNT: usize = SIGNAL_COUNT + PARAMETER_COUNT + 1;

/// The binding index of [`WORK_CEILING_NAME`]: after the model's parameters.
const WORK_CEILING: usize = PARAMETER_COUNT;

/// The FMU's own parameter, after the model's (value references rise with the table).
const WORK_CEILING_VARIABLE: Variable = Variable {
    name: WORK_CEILING_NAME,
    vr: WORK_CEILING_VR,
    causality: Causality::Parameter,
    variability: Variability::Tunable,
    initial: Initial::Exact,
    var_type: VarType::Real,
    unit: None,
    display_unit: None,
    start: Some(DEFAULT_WORK_CEILING),
    description: "Most right-hand-side evaluations one DoStep may use, however long the step: the per-call work ceiling (the default is about 2 s of work on the reference machine); a step that needs more ends early (FMI 3.0 with earlyReturnAllowed) or is discarded",
    codes: &[],
    range: Some(WORK_CEILING_RANGE),
    output_dependencies: &[],
    initial_dependencies: Dependencies::Listed(&[]),
    binding: Binding::Parameter(WORK_CEILING),
};

/// Inputs and outputs, in value-reference order.
const SIGNALS: [Variable; SIGNAL_COUNT] = {
    let speed = input(
        "V",
        0,
        SPEED,
        "m/s",
        DEFAULT_SPEED,
        SPEED_RANGE,
        "Forward (taxi) speed, >= 0",
    );
    let mut table = [speed; SIGNAL_COUNT];
    table[1] = input(
        "Fz",
        1,
        LOAD,
        "N",
        DEFAULT_LOAD,
        LOAD_RANGE,
        "Vertical load on the wheel, >= 0",
    );
    let mut i = 0;
    while i < OUTPUTS.len() {
        table[2 + i] = output(i, &OUTPUTS[i]);
        i += 1;
    }
    let mut j = 0;
    while j < COUPLING_INPUTS.len() {
        let (name, vr, unit, range, description) = COUPLING_INPUTS[j];
        table[2 + OUTPUTS.len() + j] = input(name, vr, COUPLING + j, unit, 0.0, range, description);
        j += 1;
    }
    table
};

// Signals are found by indexing (value reference = position): the hot path of an
// importer reading its outputs after every step.
const _: () = {
    let mut i = 0;
    while i < SIGNAL_COUNT {
        assert!(SIGNALS[i].vr as usize == i);
        i += 1;
    }
};

/// For each signal's value reference, its output index, or `u8::MAX` for an input:
/// [`FmuModel::real_output_index`] without a search.
const OUTPUT_OF_SIGNAL: [u8; SIGNAL_COUNT] = {
    let mut table = [u8::MAX; SIGNAL_COUNT];
    let mut vr = 0;
    while vr < SIGNAL_COUNT {
        if let Binding::Output(i) = SIGNALS[vr].binding {
            table[vr] = i as u8;
        }
        vr += 1;
    }
    table
};

/// Every variable, in value-reference order. Built once (the parameters' start values
/// are computed), in static memory rather than on the heap, so that unloading the
/// library frees it.
pub fn all() -> &'static [Variable] {
    static TABLE: std::sync::OnceLock<[Variable; VARIABLE_COUNT]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        std::array::from_fn(|i| match i.checked_sub(SIGNAL_COUNT) {
            None => SIGNALS[i],
            Some(WORK_CEILING) => WORK_CEILING_VARIABLE,
            Some(p) => parameter(p, &PARAMETERS[p]),
        })
    })
}

/// The variable with value reference `vr`, if any.
#[inline]
pub fn lookup(vr: u32) -> Option<&'static Variable> {
    variables::find(all(), vr)
}

pub fn by_name(name: &str) -> Option<&'static Variable> {
    variables::find_by_name(all(), name)
}

/// The GUID of this build's variable table.
pub fn guid() -> &'static str {
    // Kept in a fixed-size static rather than a heap `String`: Rust never frees statics,
    // so each dlopen/dlclose of the library by an importer (FMPy does one per FMU load)
    // leaked the String (valgrind: "48 bytes definitely lost").
    static GUID: std::sync::OnceLock<([u8; 64], usize)> = std::sync::OnceLock::new();
    let (bytes, len) = GUID.get_or_init(|| {
        let text = variables::table_guid(MODEL_IDENTIFIER, all());
        let mut bytes = [0u8; 64];
        let len = text.len().min(bytes.len());
        bytes[..len].copy_from_slice(&text.as_bytes()[..len]);
        (bytes, len)
    });
    std::str::from_utf8(&bytes[..*len]).unwrap_or("")
}

/// The inputs as last set (values at the current communication point) and their time
/// derivatives: speed and load (indices 0 and 1), then the coupling to the airframe
/// (indices 2 to 5, in [`COUPLING_NAMES`] order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputValues {
    pub speed: f64,
    pub speed_rate: f64,
    pub load: f64,
    pub load_rate: f64,
    pub coupling: Coupling,
}

impl Default for InputValues {
    fn default() -> Self {
        InputValues {
            speed: DEFAULT_SPEED,
            speed_rate: 0.0,
            load: DEFAULT_LOAD,
            load_rate: 0.0,
            coupling: Coupling::default(),
        }
    }
}

impl InputValues {
    fn at(&self, t: f64) -> Inputs {
        Inputs {
            t_ref: t,
            speed: self.speed,
            speed_rate: self.speed_rate,
            load: self.load,
            load_rate: self.load_rate,
            coupling: self.coupling,
        }
    }

    fn ramp(&self, index: usize) -> Ramp {
        match index {
            SPEED => Ramp {
                value: self.speed,
                rate: self.speed_rate,
            },
            LOAD => Ramp {
                value: self.load,
                rate: self.load_rate,
            },
            i => self
                .coupling
                .ramps()
                .get(i - COUPLING)
                .copied()
                .unwrap_or(Ramp {
                    value: f64::NAN,
                    rate: f64::NAN,
                }),
        }
    }

    fn ramp_mut(&mut self, index: usize) -> Option<(&mut f64, &mut f64)> {
        match index {
            SPEED => Some((&mut self.speed, &mut self.speed_rate)),
            LOAD => Some((&mut self.load, &mut self.load_rate)),
            i => {
                let r = self.coupling.ramp_mut(i.checked_sub(COUPLING)?)?;
                Some((&mut r.value, &mut r.rate))
            }
        }
    }

    fn value(&self, index: usize) -> f64 {
        self.ramp(index).value
    }

    fn set(&mut self, index: usize, v: f64) {
        if let Some((value, _)) = self.ramp_mut(index) {
            *value = v;
        }
    }

    fn set_rate(&mut self, index: usize, v: f64) {
        if let Some((_, rate)) = self.ramp_mut(index) {
            *rate = v;
        }
    }

    fn apply_to(&self, sim: &mut Simulation) {
        sim.set_all_inputs(self.at(sim.time()));
    }
}

/// Where the gear is: being set up (the parameters alone), or running (the simulation,
/// which holds the parameters): they are stored once.
// A gear is in one phase or the other for its whole life, and in Running for all of its
// steps: boxing the simulation would only add an indirection to each.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Phase {
    Setup(Parameters),
    Running(Simulation),
}

/// The gear behind one FMU instance.
#[derive(Debug, Clone)]
pub struct Gear {
    pub(crate) phase: Phase,
    pub(crate) inputs: InputValues,
    /// Whether the importer set the parameter `tolerance` itself: it then wins over the
    /// tolerance of fmi2SetupExperiment, whichever of the two came first.
    pub(crate) tolerance_explicit: bool,
    /// [`WORK_CEILING_NAME`].
    pub(crate) work_ceiling: f64,
}

impl Default for Gear {
    fn default() -> Self {
        Gear {
            phase: Phase::Setup(Parameters::default()),
            inputs: InputValues::default(),
            tolerance_explicit: false,
            work_ceiling: DEFAULT_WORK_CEILING,
        }
    }
}

impl Gear {
    pub fn params(&self) -> &Parameters {
        match &self.phase {
            Phase::Setup(p) => p,
            Phase::Running(sim) => sim.params(),
        }
    }

    pub fn simulation(&self) -> Option<&Simulation> {
        match &self.phase {
            Phase::Running(sim) => Some(sim),
            Phase::Setup(_) => None,
        }
    }
}

fn decode_error(e: DecodeError) -> String {
    e.0
}

impl FmuModel for Gear {
    type Outputs = [f64; OUTPUTS.len()];

    fn info() -> ModelInfo {
        ModelInfo {
            identifier: MODEL_IDENTIFIER,
            version: env!("CARGO_PKG_VERSION"),
            generation_tool: concat!("nose-gear-shimmy ", env!("CARGO_PKG_VERSION")),
            state_magic: *b"NGS1",
            state_version: STATE_VERSION,
            default_experiment: [0.0, 10.0, Parameters::default().tolerance, 1e-3],
            capabilities: Capabilities {
                output_derivatives: true,
                interpolates_inputs: true,
            },
            units: UNITS,
            display_units: DISPLAY_UNITS,
            derivative_units: DERIVATIVE_UNITS,
            log_categories: &LOG_CATEGORIES,
            terminals: &TERMINALS,
        }
    }

    fn description() -> String {
        format!(
            "Aircraft nose-landing-gear shimmy: torsional gear with {} tyre",
            TyreKind::list_text(|t| t.display_name)
        )
    }

    fn guid() -> String {
        guid().to_string()
    }

    #[inline]
    fn variables() -> &'static [Variable] {
        all()
    }

    #[inline]
    fn real_output_index(vr: u32) -> Option<usize> {
        match OUTPUT_OF_SIGNAL.get(vr as usize) {
            Some(&i) if i != u8::MAX => Some(i as usize),
            _ => None,
        }
    }

    fn input(&self, index: usize) -> f64 {
        self.inputs.value(index)
    }

    fn parameter(&self, index: usize) -> f64 {
        if index == WORK_CEILING {
            return self.work_ceiling;
        }
        PARAMETERS
            .get(index)
            .map_or(f64::NAN, |spec| (spec.get)(self.params()))
    }

    #[inline]
    fn outputs(&self, start_time: f64) -> Result<Self::Outputs, String> {
        match &self.phase {
            Phase::Running(sim) => Ok(sim.outputs().in_order()),
            Phase::Setup(p) => Simulation::new(p.clone(), self.inputs.at(start_time), start_time)
                .map(|s| s.outputs().in_order())
                .map_err(|e| format!("outputs undefined: {e}")),
        }
    }

    fn set_values(
        &mut self,
        changes: impl Iterator<Item = (&'static Variable, f64)>,
        _initialized: bool,
        notes: &Notes,
    ) -> Result<(), String> {
        let mut params = self.params().clone();
        let mut inputs = self.inputs;
        let mut params_changed = false;
        let mut inputs_changed = false;
        let mut tolerance_set = false;
        let mut work_ceiling = self.work_ceiling;
        for (v, value) in changes {
            match v.binding {
                // In range: the layer checked it against the variable's.
                Binding::Parameter(WORK_CEILING) => work_ceiling = value,
                Binding::Parameter(i) => {
                    let Some(spec) = PARAMETERS.get(i) else {
                        return Err(format!("variable '{}' has no parameter", v.name));
                    };
                    spec.store(&mut params, value).map_err(|e| {
                        format!(
                            "variable '{}' (vr {}): {e}; value kept at its previous setting",
                            v.name, v.vr
                        )
                    })?;
                    params_changed = true;
                    tolerance_set |= spec.name == TOLERANCE;
                }
                Binding::Input(i) => {
                    inputs.set(i, value);
                    inputs_changed = true;
                }
                Binding::Output(_) => {}
            }
        }
        if params_changed {
            params
                .validate()
                .map_err(|e| format!("{e}; nothing was changed"))?;
        }
        match &mut self.phase {
            Phase::Running(sim) => {
                if params_changed {
                    sim.set_params(params)
                        .map_err(|e| format!("{e}; nothing was changed"))?;
                }
                if inputs_changed {
                    inputs.apply_to(sim);
                }
            }
            Phase::Setup(p) => *p = params,
        }
        self.inputs = inputs;
        self.work_ceiling = work_ceiling;
        if tolerance_set && !self.tolerance_explicit {
            self.tolerance_explicit = true;
            notes.event(&format!(
                "the parameter '{TOLERANCE}' = {} is in force (set explicitly; a tolerance given to fmi2SetupExperiment does not replace it)",
                self.params().tolerance
            ));
        }
        Ok(())
    }

    fn set_input_derivatives(
        &mut self,
        derivatives: impl Iterator<Item = (usize, f64)>,
    ) -> Result<(), String> {
        let mut inputs = self.inputs;
        for (i, d) in derivatives {
            if let Some((name, _, unit, ..)) =
                i.checked_sub(COUPLING).and_then(|j| COUPLING_INPUTS.get(j))
            {
                if d.abs() > MAX_COUPLING_RATE {
                    return Err(format!(
                        "der({name}) = {d} {unit}/s is outside [-{MAX_COUPLING_RATE:e}, {MAX_COUPLING_RATE:e}]; nothing was changed"
                    ));
                }
            }
            inputs.set_rate(i, d);
        }
        if let Phase::Running(sim) = &mut self.phase {
            if inputs != self.inputs {
                inputs.apply_to(sim);
            }
        }
        self.inputs = inputs;
        Ok(())
    }

    fn input_derivative(&self, index: usize) -> Option<f64> {
        Some(self.inputs.ramp(index).rate)
    }

    fn output_derivatives(&self) -> Result<Self::Outputs, String> {
        match &self.phase {
            Phase::Running(sim) => Ok(sim.output_derivatives().in_order()),
            Phase::Setup(_) => Err("no simulation yet".into()),
        }
    }

    fn setup_experiment(&mut self, tolerance: Option<f64>, notes: &Notes) {
        // The importer's tolerance is the integrator's, unless the parameter was set;
        // one outside the parameter's range is brought to its nearest bound.
        let Some(tol) = tolerance else {
            return;
        };
        let Phase::Setup(params) = &mut self.phase else {
            return;
        };
        if self.tolerance_explicit {
            notes.event(&format!(
                "tolerance {tol} not used: the parameter '{TOLERANCE}' = {} was set explicitly and stays in force",
                params.tolerance
            ));
            return;
        }
        let range = find_param(TOLERANCE).map(|p| p.range);
        let used = range.map_or(tol, |r| tol.clamp(r.min, r.max));
        params.tolerance = used;
        if used == tol {
            notes.event(&format!(
                "the integrator's relative tolerance is the importer's, {tol} (the parameter '{TOLERANCE}' now holds it)"
            ));
        } else {
            notes.warning(&format!(
                "tolerance {tol} is outside the integrator's range {}; it uses {used} (the parameter '{TOLERANCE}' now holds it)",
                range.map_or(String::new(), |r| r.to_string())
            ));
        }
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        let Phase::Setup(params) = &self.phase else {
            return Err("already initialised".into());
        };
        let sim = Simulation::new(params.clone(), self.inputs.at(start_time), start_time)
            .map_err(|e| format!("cannot initialise: {e}"))?;
        self.phase = Phase::Running(sim);
        Ok(())
    }

    fn initialized(&self) -> bool {
        matches!(self.phase, Phase::Running(_))
    }

    #[inline]
    fn do_step(&mut self, current: f64, step: f64) -> Result<(), StepFailed> {
        let Phase::Running(sim) = &mut self.phase else {
            return Err(StepFailed {
                reached: f64::NAN,
                why: "no simulation (internal inconsistency)".into(),
                resumable: false,
            });
        };
        let end = current + step;
        let budget = dostep_evaluation_budget(step, self.work_ceiling);
        let result = sim.advance_to_within(end, budget);
        // The inputs' values where the simulation now is (the end, or where a step that
        // ran out of work stopped, from which the importer may go on).
        let (i, reached) = (sim.inputs(), sim.time());
        self.inputs.speed = i.speed_at(reached);
        self.inputs.load = i.load_at(reached);
        // Held coupling inputs (the usual case) keep their values.
        if sim.coupled() && !i.coupling.is_held() {
            self.inputs.coupling = i.coupling.rebased(reached - i.t_ref);
        }
        result.map_err(|failure| step_failure(failure, reached, step, budget, self.work_ceiling))
    }

    /// Simulation flag (u8), then either every parameter of `PARAMETERS` (count u64,
    /// values f64) or the simulation (`Simulation::write_state`, which holds the
    /// parameters: state, integrator step size, FSAL derivative, solver options incl. the
    /// integration method, tyre memory incl. the von Schlippe delay history of
    /// 8-coefficient segments); speed, speed rate, load, load rate (f64); whether the
    /// parameter `tolerance` was set explicitly (u8).
    /// After the load rate: value and rate (f64) of each coupling input (since version 5);
    /// after the tolerance flag, the work ceiling (f64, since version 7).
    fn encode(&self, w: &mut Writer) {
        match &self.phase {
            Phase::Setup(params) => {
                w.bool(false);
                w.u64(PARAMETERS.len() as u64);
                for spec in PARAMETERS {
                    w.f64((spec.get)(params));
                }
            }
            Phase::Running(sim) => {
                w.bool(true);
                sim.write_state(w);
            }
        }
        let i = self.inputs;
        w.f64s(&[i.speed, i.speed_rate, i.load, i.load_rate]);
        for ramp in i.coupling.ramps() {
            w.f64s(&[ramp.value, ramp.rate]);
        }
        w.bool(self.tolerance_explicit);
        w.f64(self.work_ceiling);
    }

    fn decode(r: &mut Reader) -> Result<Self, String> {
        let running = r.bool("simulation flag").map_err(decode_error)?;
        let phase = if running {
            Phase::Running(Simulation::read_state(r).map_err(decode_error)?)
        } else {
            let count = r.u64("parameter count").map_err(decode_error)?;
            if count != PARAMETERS.len() as u64 {
                return Err(format!(
                    "state holds {count} parameters, this build has {}",
                    PARAMETERS.len()
                ));
            }
            let mut params = Parameters::default();
            for spec in PARAMETERS {
                let v = r.f64(spec.name).map_err(decode_error)?;
                spec.store(&mut params, v).map_err(|x| x.to_string())?;
            }
            params.validate().map_err(|x| x.to_string())?;
            Phase::Setup(params)
        };
        let [speed, speed_rate, load, load_rate] = r.f64s("inputs").map_err(decode_error)?;
        let mut inputs = InputValues {
            speed,
            speed_rate,
            load,
            load_rate,
            coupling: Coupling::default(),
        };
        let valid = SPEED_RANGE.contains(speed)
            && LOAD_RANGE.contains(load)
            && speed_rate.is_finite()
            && load_rate.is_finite();
        if !valid {
            return Err("inputs are not finite and >= 0, or the load exceeds its maximum".into());
        }
        for (j, (name, ..)) in COUPLING_INPUTS.iter().enumerate() {
            let [value, rate] = r.f64s(name).map_err(decode_error)?;
            if !(value.is_finite() && rate.is_finite()) {
                return Err(format!("input '{name}' is not finite"));
            }
            inputs.set(COUPLING + j, value);
            inputs.set_rate(COUPLING + j, rate);
        }
        let tolerance_explicit = r.bool("tolerance flag").map_err(decode_error)?;
        let work_ceiling = r.f64(WORK_CEILING_NAME).map_err(decode_error)?;
        if !WORK_CEILING_RANGE.contains(work_ceiling) {
            return Err(format!(
                "{WORK_CEILING_NAME} = {work_ceiling} is out of range"
            ));
        }
        if let Phase::Running(sim) = &phase {
            let i = sim.inputs();
            if !(i.load.abs() <= MAX_LOAD && i.load_rate.is_finite()) {
                return Err("the simulation's load exceeds its maximum".into());
            }
            // Individually valid values can still be inconsistent (e.g. a branch of the
            // tyre law that does not match the state): never accept a state whose
            // outputs are not finite.
            let o = sim.outputs();
            let all = o.in_order().into_iter().chain([o.speed, o.load]);
            if !all.into_iter().all(f64::is_finite) {
                return Err("the state's outputs are not finite (inconsistent state)".into());
            }
        }
        Ok(Gear {
            phase,
            inputs,
            tolerance_explicit,
            work_ceiling,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_references_are_unique_and_lookup_agrees() {
        let all = all();
        for (i, v) in all.iter().enumerate() {
            assert_eq!(lookup(v.vr).map(|l| l.name), Some(v.name));
            for w in &all[i + 1..] {
                assert_ne!(v.vr, w.vr);
                assert_ne!(v.name, w.name);
            }
        }
        assert!(lookup(SIGNAL_COUNT as u32).is_none());
        let past_the_last = WORK_CEILING_VR + 1;
        assert!(PARAMETERS
            .iter()
            .all(|p| p.value_reference < WORK_CEILING_VR));
        assert!(lookup(past_the_last).is_none());
        assert!(lookup(99).is_none());
    }

    #[test]
    fn dependencies_name_inputs_or_exact_parameters() {
        for v in all() {
            for d in v.output_dependencies {
                let k = by_name(d).unwrap_or_else(|| panic!("{d}"));
                assert_eq!(k.causality, Causality::Input, "{} -> {d}", v.name);
            }
            for d in v.initial_dependency_names() {
                let k = by_name(d).unwrap_or_else(|| panic!("{d}"));
                assert!(
                    k.causality == Causality::Input || k.initial == Initial::Exact,
                    "{} -> {d}",
                    v.name
                );
            }
        }
    }

    #[test]
    fn guid_has_the_registry_format_and_is_stable() {
        let g = guid();
        assert_eq!(g.len(), 38);
        assert_eq!(g, variables::table_guid(MODEL_IDENTIFIER, all()));
        let parts: Vec<usize> = g
            .trim_matches(|c| c == '{' || c == '}')
            .split('-')
            .map(str::len)
            .collect();
        assert_eq!(parts, vec![8, 4, 4, 4, 12]);
    }
}

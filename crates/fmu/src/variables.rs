//! The one table of FMU variables.
//!
//! Inputs and outputs are listed here; every parameter comes from
//! [`shimmy_core::params::PARAMETERS`] (name, unit, range, fixed/tunable, type, accessors), so a
//! parameter added to the physics core appears in the FMU, its `modelDescription.xml` and
//! its documentation without further edits.
//!
//! Value references: inputs 0–1, outputs 2–10, parameters 100 + their index in
//! `PARAMETERS`. They are unique across all types.

use shimmy_core::outputs::OutputSpec;
pub use shimmy_core::outputs::{InitialDependencies, OutputId, OUTPUTS};
use shimmy_core::params::{
    ParamSpec, ParamType, Range, Tunability, TyreKind, PARAMETERS, PARAMETER_COUNT,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

impl Causality {
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Continuous,
}

impl Variability {
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Continuous => "continuous",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    /// Parameters: the start value is the value.
    Exact,
    /// Outputs: computed from parameters and inputs during initialisation.
    Calculated,
    /// Inputs carry no `initial` attribute.
    NotApplicable,
}

impl Initial {
    pub fn as_str(self) -> Option<&'static str> {
        match self {
            Initial::Exact => Some("exact"),
            Initial::Calculated => Some("calculated"),
            Initial::NotApplicable => None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputId {
    Speed,
    Load,
}

/// What a variable is bound to in the model.
#[derive(Debug, Clone, Copy)]
pub enum Binding {
    Input(InputId),
    Output(OutputId),
    Param(&'static ParamSpec),
}

/// One row of the table.
#[derive(Debug, Clone, Copy)]
pub struct Variable {
    pub name: &'static str,
    pub vr: u32,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Initial,
    pub var_type: VarType,
    /// SI unit (None for dimensionless).
    pub unit: Option<&'static str>,
    pub display_unit: Option<&'static str>,
    pub start: Option<f64>,
    pub description: &'static str,
    /// Admissible values (inputs and parameters); `None` for outputs.
    pub range: Option<Range>,
    /// Names of the inputs an output depends on directly (ModelStructure/Outputs).
    pub output_dependencies: &'static [&'static str],
    /// Names of the inputs and exact parameters an output depends on during
    /// initialisation (ModelStructure/InitialUnknowns).
    pub initial_dependencies: InitialDependencies,
    pub binding: Binding,
}

impl Variable {
    /// The description as the model description and the documentation show it (with
    /// the meaning of each code of an integer code).
    pub fn full_description(&self) -> String {
        match self.binding {
            Binding::Param(spec) => spec.full_description(),
            _ => self.description.to_string(),
        }
    }
}

/// Default forward speed: above both tyre models' onset speeds, so the default experiment
/// shows shimmy developing from the 1° initial disturbance.
pub const DEFAULT_SPEED: f64 = 30.0;
/// Default vertical load on the wheel (N).
pub const DEFAULT_LOAD: f64 = shimmy_core::time_history::DEFAULT_LOAD;

const INPUT_RANGE: Range = Range {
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

/// What every tyre's loads depend on at t = start, whichever model: the load, the
/// model choice, the contact geometry and the initial state.
const CONTACT_DEPENDENCIES: &[&str] = &["Fz", "tyreModel", "a", "sigma", "e", "psi0", "y0"];

/// The names of what an output depends on during initialisation, in value-reference
/// order for the tyre loads.
pub fn initial_dependency_names(dependencies: &InitialDependencies) -> Vec<&'static str> {
    match *dependencies {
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
            SIGNALS
                .iter()
                .map(|v| v.name)
                .chain(PARAMETERS.iter().map(|p| p.name))
                .filter(|&name| CONTACT_DEPENDENCIES.contains(&name) || read_by_a_tyre(name))
                .collect()
        }
    }
}

const fn input(
    name: &'static str,
    vr: u32,
    id: InputId,
    unit: &'static str,
    start: f64,
    description: &'static str,
) -> Variable {
    Variable {
        name,
        vr,
        causality: Causality::Input,
        variability: Variability::Continuous,
        initial: Initial::NotApplicable,
        var_type: VarType::Real,
        unit: Some(unit),
        display_unit: None,
        start: Some(start),
        description,
        range: Some(match id {
            InputId::Load => LOAD_RANGE,
            InputId::Speed => INPUT_RANGE,
        }),
        output_dependencies: &[],
        initial_dependencies: InitialDependencies::Listed(&[]),
        binding: Binding::Input(id),
    }
}

const fn output(spec: &'static OutputSpec) -> Variable {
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
        range: None,
        output_dependencies: spec.feedthrough,
        initial_dependencies: spec.initial_dependencies,
        binding: Binding::Output(spec.id),
    }
}

const SIGNAL_COUNT: usize = 2 + OUTPUTS.len();

/// Inputs and outputs, in value-reference order.
static SIGNALS: [Variable; SIGNAL_COUNT] = SIGNALS_TABLE;
const SIGNALS_TABLE: [Variable; SIGNAL_COUNT] = {
    let speed = input(
        "V",
        0,
        InputId::Speed,
        "m/s",
        DEFAULT_SPEED,
        "Forward (taxi) speed, >= 0",
    );
    let mut table = [speed; SIGNAL_COUNT];
    table[1] = input(
        "Fz",
        1,
        InputId::Load,
        "N",
        DEFAULT_LOAD,
        "Vertical load on the wheel, >= 0",
    );
    let mut i = 0;
    while i < OUTPUTS.len() {
        table[2 + i] = output(&OUTPUTS[i]);
        i += 1;
    }
    table
};

fn param_variable(spec: &'static ParamSpec) -> Variable {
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
        range: Some(spec.range),
        output_dependencies: &[],
        initial_dependencies: InitialDependencies::Listed(&[]),
        binding: Binding::Param(spec),
    }
}

// lookup() and OUTPUT_OF_SIGNAL index the signals by value reference.
const _: () = {
    let mut i = 0;
    while i < SIGNALS_TABLE.len() {
        assert!(SIGNALS_TABLE[i].vr as usize == i);
        i += 1;
    }
};

/// For each signal's value reference, the index of the output it reads in
/// [`Outputs::in_order`], or `u8::MAX` for an input.
const OUTPUT_OF_SIGNAL: [u8; SIGNALS_TABLE.len()] = {
    let mut table = [u8::MAX; SIGNALS_TABLE.len()];
    let mut vr = 0;
    while vr < table.len() {
        if let Binding::Output(id) = SIGNALS_TABLE[vr].binding {
            table[vr] = id as u8;
        }
        vr += 1;
    }
    table
};

/// Where output `vr` is in [`Outputs::in_order`], when `vr` is an output: the hot path
/// of an importer reading its outputs after every step.
#[inline]
pub fn output_index(vr: u32) -> Option<usize> {
    match OUTPUT_OF_SIGNAL.get(vr as usize) {
        Some(&i) if i != u8::MAX => Some(i as usize),
        _ => None,
    }
}

/// The variable with value reference `vr`, if any.
#[inline]
pub fn lookup(vr: u32) -> Option<&'static Variable> {
    if (vr as usize) < SIGNALS.len() {
        return SIGNALS.get(vr as usize);
    }
    let parameters = parameter_variables();
    // The parameters' value references rise with the table (checked in shimmy-core).
    let index = parameters.binary_search_by_key(&vr, |v| v.vr).ok()?;
    parameters.get(index)
}

/// The parameters' rows, built once from `PARAMETERS` (an immutable table: looking a
/// variable up on every get/set must not rebuild it). Held in static memory, not on the
/// heap, so that unloading the library frees it.
fn parameter_variables() -> &'static [Variable] {
    static TABLE: std::sync::OnceLock<[Variable; PARAMETER_COUNT]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|i| param_variable(&PARAMETERS[i])))
}

/// Every variable, in value-reference order (the order of `<ModelVariables>`).
pub fn all() -> Vec<Variable> {
    let mut v: Vec<Variable> = SIGNALS.to_vec();
    v.extend_from_slice(parameter_variables());
    v
}

pub fn by_name(name: &str) -> Option<Variable> {
    all().into_iter().find(|v| v.name == name)
}

/// Human-readable valid range of a variable, e.g. `[0, inf) m/s`.
pub fn range_text(v: &Variable) -> String {
    match v.range {
        Some(r) => match v.unit {
            Some(u) => format!("{r} {u}"),
            None => format!("{r}"),
        },
        None => "any".into(),
    }
}

/// Tolerant 64-bit FNV-1a.
pub fn fnv1a64(seed: u64, bytes: &[u8]) -> u64 {
    let mut h = seed;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// A GUID derived from everything the table says, formatted `{8-4-4-4-12}`.
pub fn table_guid() -> String {
    let mut text = String::from(super::MODEL_IDENTIFIER);
    for v in all() {
        text.push_str(&format!(
            "|{}:{}:{:?}:{:?}:{:?}:{:?}:{:?}:{:?}:{:?}:{:?}:{:?}:{:?}",
            v.name,
            v.vr,
            v.causality,
            v.variability,
            v.initial,
            v.var_type,
            v.unit,
            v.display_unit,
            v.start.map(f64::to_bits),
            v.range.map(|r| (
                r.min.to_bits(),
                r.max.to_bits(),
                r.min_inclusive,
                r.max_inclusive
            )),
            v.output_dependencies,
            initial_dependency_names(&v.initial_dependencies),
        ));
    }
    let a = fnv1a64(0xcbf2_9ce4_8422_2325, text.as_bytes());
    let b = fnv1a64(0x6c62_272e_07bb_0142, text.as_bytes());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        (a >> 32) as u32,
        (a >> 16) as u16,
        a as u16,
        (b >> 48) as u16,
        b & 0xffff_ffff_ffff
    )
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
        assert!(lookup(11).is_none());
        let past_the_last = PARAMETERS.iter().map(|p| p.value_reference).max().unwrap() + 1;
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
            for d in initial_dependency_names(&v.initial_dependencies) {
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
        let g = table_guid();
        assert_eq!(g.len(), 38);
        assert_eq!(g, table_guid());
        let parts: Vec<usize> = g
            .trim_matches(|c| c == '{' || c == '}')
            .split('-')
            .map(str::len)
            .collect();
        assert_eq!(parts, vec![8, 4, 4, 4, 12]);
    }
}

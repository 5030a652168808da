//! The variable table's row type and what the FMI layer does with any table: lookup by
//! value reference, range text, the GUID. A model provides its table through
//! [`crate::model::FmuModel::variables`].

use model_values::{describe_codes, CodeName, Range};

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

impl VarType {
    pub fn as_str(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
        }
    }
}

/// What a variable is in the model: its input, output or parameter index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Binding {
    Input(usize),
    Output(usize),
    Parameter(usize),
}

/// The inputs and exact parameters an output depends on during initialisation
/// (ModelStructure/InitialUnknowns).
#[derive(Debug, Clone, Copy)]
pub enum Dependencies {
    Listed(&'static [&'static str]),
    /// Worked out by the model from the variable's binding (for example from a
    /// registry of alternatives that each read other parameters).
    Derived(fn(&Variable) -> Vec<&'static str>),
}

/// One row of a table.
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
    /// For an integer code, what is coded; [`Variable::full_description`] lists the codes.
    pub description: &'static str,
    /// The meaning of each value of an integer code (empty otherwise).
    pub codes: &'static [CodeName],
    /// Admissible values (inputs and parameters); `None` for outputs.
    pub range: Option<Range>,
    /// Names of the inputs an output depends on directly (ModelStructure/Outputs).
    pub output_dependencies: &'static [&'static str],
    pub initial_dependencies: Dependencies,
    pub binding: Binding,
}

impl Variable {
    /// Real input number `index` (continuous, with a start value and admissible values).
    pub const fn input(
        name: &'static str,
        vr: u32,
        index: usize,
        unit: Option<&'static str>,
        start: f64,
        range: Range,
        description: &'static str,
    ) -> Variable {
        Variable {
            name,
            vr,
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: Initial::NotApplicable,
            var_type: VarType::Real,
            unit,
            display_unit: None,
            start: Some(start),
            description,
            codes: &[],
            range: Some(range),
            output_dependencies: &[],
            initial_dependencies: Dependencies::Listed(&[]),
            binding: Binding::Input(index),
        }
    }

    /// Real output number `index` (continuous, calculated), with the inputs it depends
    /// on directly and what it depends on during initialisation.
    pub const fn output(
        name: &'static str,
        vr: u32,
        index: usize,
        unit: Option<&'static str>,
        description: &'static str,
        direct: &'static [&'static str],
        initial: &'static [&'static str],
    ) -> Variable {
        let mut v = Variable::input(name, vr, index, unit, 0.0, Range::any(), description);
        v.causality = Causality::Output;
        v.initial = Initial::Calculated;
        v.start = None;
        v.range = None;
        v.output_dependencies = direct;
        v.initial_dependencies = Dependencies::Listed(initial);
        v.binding = Binding::Output(index);
        v
    }

    /// Real parameter number `index`, tunable, starting at `start`.
    pub const fn parameter(
        name: &'static str,
        vr: u32,
        index: usize,
        unit: Option<&'static str>,
        start: f64,
        range: Range,
        description: &'static str,
    ) -> Variable {
        let mut v = Variable::input(name, vr, index, unit, start, range, description);
        v.causality = Causality::Parameter;
        v.variability = Variability::Tunable;
        v.initial = Initial::Exact;
        v.binding = Binding::Parameter(index);
        v
    }

    /// The same parameter, fixed after initialisation.
    pub const fn fixed(mut self) -> Variable {
        self.variability = Variability::Fixed;
        self
    }

    /// The description as the model description and the documentation show it (with
    /// the meaning of each code of an integer code).
    pub fn full_description(&self) -> String {
        describe_codes(self.description, self.codes)
    }

    /// The names of what this variable depends on during initialisation.
    pub fn initial_dependency_names(&self) -> Vec<&'static str> {
        match self.initial_dependencies {
            Dependencies::Listed(names) => names.to_vec(),
            Dependencies::Derived(derive) => derive(self),
        }
    }
}

/// The row of `table` with value reference `vr`. Tables list their variables in
/// value-reference order, usually from 0 without gaps at the start (the inputs and
/// outputs an importer reads at every step): those are found by indexing.
#[inline]
pub fn find(table: &'static [Variable], vr: u32) -> Option<&'static Variable> {
    match table.get(vr as usize) {
        Some(v) if v.vr == vr => Some(v),
        _ => table
            .binary_search_by_key(&vr, |v| v.vr)
            .ok()
            .and_then(|i| table.get(i)),
    }
}

/// Why a table cannot serve [`find`], if it cannot: its value references must rise
/// strictly from row to row (the lookup is a binary search), and its names be unique.
pub fn check_table(table: &[Variable]) -> Result<(), String> {
    for pair in table.windows(2) {
        if pair[1].vr <= pair[0].vr {
            return Err(format!(
                "the variable table is not in rising value-reference order: '{}' ({}) follows '{}' ({}), so '{}' could not be found by its value reference",
                pair[1].name, pair[1].vr, pair[0].name, pair[0].vr, pair[1].name
            ));
        }
    }
    for (i, v) in table.iter().enumerate() {
        if table[..i].iter().any(|w| w.name == v.name) {
            return Err(format!("the variable '{}' is in the table twice", v.name));
        }
    }
    Ok(())
}

/// The row named `name`.
pub fn find_by_name(table: &'static [Variable], name: &str) -> Option<&'static Variable> {
    table.iter().find(|v| v.name == name)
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

/// A GUID derived from the model identifier and everything the table says, formatted
/// `{8-4-4-4-12}`: stable as long as the table is unchanged.
pub fn table_guid(identifier: &str, table: &[Variable]) -> String {
    let mut text = String::from(identifier);
    for v in table {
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
            v.initial_dependency_names(),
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

    fn input(name: &'static str, vr: u32) -> Variable {
        Variable::input(name, vr, 0, None, 0.0, Range::closed(0.0, 1.0), "")
    }

    #[test]
    fn a_table_out_of_value_reference_order_or_with_a_name_twice_is_refused() {
        assert!(check_table(&[input("a", 1), input("b", 2), input("c", 7)]).is_ok());
        let unsorted = check_table(&[input("late", 4), input("a", 1), input("b", 2)]);
        assert!(unsorted.unwrap_err().contains("'a' (1) follows 'late' (4)"));
        assert!(check_table(&[input("a", 1), input("b", 1)]).is_err());
        let twice = check_table(&[input("a", 1), input("a", 2)]);
        assert!(twice.unwrap_err().contains("'a' is in the table twice"));
    }
}

//! The machinery of the tyre registry: what one row says ([`TyreEntry`]) and the handle
//! to a row ([`TyreKind`]). The rows themselves are [`super::TYRE_MODELS`].
//!
//! A [`TyreKind`] can only be obtained from the registry, so an unknown tyre code or
//! name cannot be represented: every lookup returns `Option` and every caller decides.

use super::{TyreModel, TYRE_MODELS};
use crate::params::Parameters;
use std::fmt;
use std::hash::{Hash, Hasher};

/// Whether the tyre's loads depend on the past.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Memory {
    /// The loads are functions of the present state: the gear is an ODE, and periodic
    /// orbits are found by shooting.
    None,
    /// The loads read the state a travelled distance ago: the gear is a delay equation,
    /// and periodic orbits are found by harmonic balance.
    TransportDelay,
}

/// Which states the loads F_y and M_z are functions of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadDependence {
    /// Of the front deflection y₁ (and the load F_z) only. The divergence of the
    /// vector field is then −(c + c_d)/I_z − V/σ whatever the state, which fixes the
    /// product of the Floquet multipliers (Liouville's formula).
    FrontDeflectionOnly,
    /// Of any state, present or past: no such shortcut holds.
    General,
}

/// What the analysis needs to know of a tyre model to choose its methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capabilities {
    pub memory: Memory,
    pub loads_depend_on: LoadDependence,
    /// F_y and M_z are linear in the states at constant speed and load (the gear's
    /// only nonlinearity is then its polynomial stiffness, which harmonic balance
    /// with a few harmonics resolves exactly).
    pub linear_loads: bool,
}

/// One row of the tyre registry.
pub struct TyreEntry {
    /// The `tyreModel` code of the FMU; codes are 1, 2, … in the order of the rows.
    pub code: i64,
    /// The name on the command line and in JSON output.
    pub cli_name: &'static str,
    /// Other spellings the command line accepts.
    pub aliases: &'static [&'static str],
    /// The name in text for people.
    pub display_name: &'static str,
    /// A few words, shown after the name in the `tyreModel` description.
    pub summary: &'static str,
    /// One line, for help texts and the FMU's documentation.
    pub description: &'static str,
    /// The load laws, as the FMU's documentation states them (plain text).
    pub equations: &'static str,
    pub capabilities: Capabilities,
    /// The parameters of its own that F_y and M_z read (beyond the contact geometry
    /// every tyre shares: a, σ, e and the initial state).
    pub side_force_parameters: &'static [&'static str],
    pub aligning_moment_parameters: &'static [&'static str],
    /// A configured model for the parameters.
    pub construct: fn(&Parameters) -> Box<dyn TyreModel>,
}

impl fmt::Debug for TyreEntry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "TyreEntry({})", self.cli_name)
    }
}

// The `tyreModel` range is derived from the row count: that holds only while the codes
// count 1, 2, … in row order. Checked when the crate compiles.
const _: () = {
    let mut i = 0;
    while i < TYRE_MODELS.len() {
        assert!(TYRE_MODELS[i].code == i as i64 + 1);
        i += 1;
    }
    assert!(!TYRE_MODELS.is_empty());
};

/// Number of tyre models in the registry.
pub const TYRE_MODEL_COUNT: usize = TYRE_MODELS.len();

/// A tyre model of the registry.
#[derive(Clone, Copy)]
pub struct TyreKind(&'static TyreEntry);

const fn same_text(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

impl TyreKind {
    /// The row named `cli_name`; a name not in the registry fails the build (this is
    /// only for constants).
    pub(crate) const fn registered(cli_name: &str) -> TyreKind {
        let mut i = 0;
        while i < TYRE_MODELS.len() {
            if same_text(TYRE_MODELS[i].cli_name, cli_name) {
                return TyreKind(&TYRE_MODELS[i]);
            }
            i += 1;
        }
        panic!("tyre model not in the registry");
    }

    pub const SOMIESKI: TyreKind = TyreKind::registered("somieski");
    pub const VON_SCHLIPPE: TyreKind = TyreKind::registered("von-schlippe");

    /// Every tyre model, in registry (code) order.
    pub fn all() -> impl ExactSizeIterator<Item = TyreKind> + Clone {
        TYRE_MODELS.iter().map(TyreKind)
    }

    pub fn from_code(code: i64) -> Option<Self> {
        TYRE_MODELS.iter().find(|t| t.code == code).map(TyreKind)
    }

    pub fn from_cli_name(name: &str) -> Option<Self> {
        TYRE_MODELS
            .iter()
            .find(|t| t.cli_name == name || t.aliases.contains(&name))
            .map(TyreKind)
    }

    /// `somieski or von-schlippe`: the names the command line accepts, for messages.
    pub fn cli_names_text() -> String {
        Self::list_text(|t| t.cli_name)
    }

    /// `Somieski or von Schlippe`: one field of every row, joined for a sentence.
    pub fn list_text(field: fn(&TyreEntry) -> &str) -> String {
        let names: Vec<&str> = TYRE_MODELS.iter().map(field).collect();
        match names.split_last() {
            Some((last, [])) => (*last).to_string(),
            Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
            None => String::new(),
        }
    }

    pub fn entry(self) -> &'static TyreEntry {
        self.0
    }

    pub fn code(self) -> i64 {
        self.0.code
    }

    pub fn cli_name(self) -> &'static str {
        self.0.cli_name
    }

    pub fn capabilities(self) -> Capabilities {
        self.0.capabilities
    }

    /// A configured tyre model of this kind.
    pub fn construct(self, p: &Parameters) -> Box<dyn TyreModel> {
        (self.0.construct)(p)
    }
}

impl PartialEq for TyreKind {
    fn eq(&self, other: &Self) -> bool {
        self.0.code == other.0.code
    }
}

impl Eq for TyreKind {}

impl Hash for TyreKind {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.0.code.hash(state)
    }
}

impl fmt::Debug for TyreKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "TyreKind({})", self.0.cli_name)
    }
}

impl fmt::Display for TyreKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0.display_name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_is_found_by_its_code_and_names() {
        for kind in TyreKind::all() {
            let e = kind.entry();
            assert_eq!(TyreKind::from_code(e.code), Some(kind));
            assert_eq!(TyreKind::from_cli_name(e.cli_name), Some(kind));
            for alias in e.aliases {
                assert_eq!(TyreKind::from_cli_name(alias), Some(kind));
            }
            let model = kind.construct(&Parameters::default());
            assert_eq!(
                model.kind(),
                kind,
                "{} constructs another model",
                e.cli_name
            );
        }
        assert_eq!(TyreKind::from_code(0), None);
        assert_eq!(TyreKind::from_code(TYRE_MODEL_COUNT as i64 + 1), None);
        assert_eq!(TyreKind::from_cli_name("pacejka-2002"), None);
    }

    #[test]
    fn the_parameters_a_row_names_exist() {
        for t in &TYRE_MODELS {
            for name in t
                .side_force_parameters
                .iter()
                .chain(t.aligning_moment_parameters)
            {
                assert!(
                    crate::params::find_param(name).is_some(),
                    "{}: no parameter {name}",
                    t.cli_name
                );
            }
        }
    }

    /// The capabilities the analysis relies on hold for every row that declares them:
    /// a tyre without memory keeps none, and loads declared to depend on y1 alone do not
    /// move when psi, its rate or the distance do (Liouville's determinant rests on it).
    #[test]
    fn declared_capabilities_hold() {
        let p = Parameters::default();
        for kind in TyreKind::all() {
            let tyre = kind.construct(&p);
            let caps = kind.capabilities();
            if caps.memory == Memory::None {
                assert!(!tyre.records_steps(), "{kind}");
                assert_eq!(tyre.memory_len(), 0, "{kind}");
                assert!(tyre.delay_distance(&p).is_none(), "{kind}");
            }
            if caps.loads_depend_on != LoadDependence::FrontDeflectionOnly {
                continue;
            }
            for y1 in [-0.2, -0.01, 0.0, 0.003, 0.05, 0.4] {
                let at = |psi: f64, psi_dot: f64, s: f64| {
                    let x = super::super::ContactState {
                        psi,
                        psi_dot,
                        y1,
                        s,
                        fz: 9000.0,
                        ground_drift: 0.0,
                    };
                    tyre.loads(&p, &x, tyre.regime_of(&p, &x))
                };
                let reference = at(0.0, 0.0, 0.0);
                for (psi, psi_dot, s) in [(0.3, 0.0, 0.0), (0.0, -40.0, 0.0), (-0.2, 7.0, 123.0)] {
                    assert_eq!(at(psi, psi_dot, s), reference, "{kind}: y1 = {y1}");
                }
            }
        }
    }

    #[test]
    fn names_and_aliases_are_unique() {
        let mut names: Vec<&str> = TYRE_MODELS
            .iter()
            .flat_map(|t| std::iter::once(t.cli_name).chain(t.aliases.iter().copied()))
            .collect();
        let n = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), n);
    }

    #[test]
    fn constants_name_their_rows() {
        assert_eq!(TyreKind::SOMIESKI.cli_name(), "somieski");
        assert_eq!(TyreKind::VON_SCHLIPPE.cli_name(), "von-schlippe");
        assert_eq!(TyreKind::SOMIESKI.to_string(), "Somieski");
        assert_eq!(TyreKind::VON_SCHLIPPE.to_string(), "von Schlippe");
    }
}

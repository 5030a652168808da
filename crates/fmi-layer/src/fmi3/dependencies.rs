//! The dependency information of FMI 3.0's `<ModelStructure>`, worked out once from the
//! model's variable table: the `<Output>` and `<InitialUnknown>` elements of the model
//! description ([`super::model_description`]) and the answers of
//! `fmi3GetNumberOfVariableDependencies` and `fmi3GetVariableDependencies`
//! ([`super::glue`]) are both [`dependencies`], so they cannot differ.
//!
//! What the standard asks of the two functions (FMI 3.0, "Dependencies of Variables"):
//! called before `fmi3ExitInitializationMode` they return the initial dependencies
//! (`<InitialUnknown>`), after it the runtime ones (`<Output>`). Every variable of this
//! layer is a scalar, so both element indices are 0 ("all elements of the variable");
//! the model description declares no `dependenciesKind`, which means the unknown
//! depends on its knowns "without a particular structure": every kind is
//! `fmi3Dependent`. The dependencies do not depend on the operating point or the
//! parameter values: an output's initial dependencies are those of every alternative
//! its table row allows (for a model with alternatives, every alternative), as the model description
//! lists them.

use super::instance::{extra, Extra};
use crate::instance::Instance;
use crate::model::FmuModel;
use crate::state_machine::{Call, FmuState};
use crate::types::fmi2Status;
use crate::variables::{self, Causality, Initial, Variable};

/// Which list of `<ModelStructure>` a call is answered from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Before `fmi3ExitInitializationMode`: `<InitialUnknown>` (its knowns are the
    /// inputs, the variables with `initial = exact` and the independent variable).
    Initialization,
    /// From `fmi3ExitInitializationMode` on: `<Output>` (its knowns at communication
    /// points are the inputs, the parameters, the states and the independent variable).
    Simulation,
}

impl Phase {
    /// The phase an instance in `state` answers for.
    pub fn of(state: FmuState) -> Phase {
        match state {
            FmuState::Instantiated | FmuState::InitializationMode => Phase::Initialization,
            _ => Phase::Simulation,
        }
    }

    /// The `<ModelStructure>` element that lists the dependents of this phase.
    pub fn element(self) -> &'static str {
        match self {
            Phase::Initialization => "InitialUnknown",
            Phase::Simulation => "Output",
        }
    }

    /// The dependents of this phase, in words.
    fn dependents(self) -> &'static str {
        match self {
            Phase::Initialization => {
                "before fmi3ExitInitializationMode the dependents are the initial unknowns (the outputs with initial = calculated; ModelStructure/InitialUnknown)"
            }
            Phase::Simulation => {
                "after fmi3ExitInitializationMode the dependents are the outputs (ModelStructure/Output)"
            }
        }
    }
}

/// Whether `v` is a dependent in `phase`: an output after initialisation, an output
/// that initialisation calculates before.
pub fn is_dependent(v: &Variable, phase: Phase) -> bool {
    v.causality == Causality::Output
        && (phase == Phase::Simulation || v.initial == Initial::Calculated)
}

/// The value references of the variables of `table` named `names`, ascending; a name
/// that is not a variable is an error naming it.
fn value_references(table: &'static [Variable], names: &[&str]) -> Result<Vec<u32>, String> {
    let mut vrs = names
        .iter()
        .map(|n| {
            variables::find_by_name(table, n)
                .map(|v| v.vr)
                .ok_or_else(|| format!("dependency '{n}' is not a variable"))
        })
        .collect::<Result<Vec<u32>, String>>()?;
    vrs.sort_unstable();
    Ok(vrs)
}

/// What `v` depends on in `phase` (value references, ascending), as the table states
/// it: `None` when `v` is not a dependent of `phase`.
pub fn dependencies<M: FmuModel>(v: &Variable, phase: Phase) -> Option<Result<Vec<u32>, String>> {
    if !is_dependent(v, phase) {
        return None;
    }
    let names = match phase {
        Phase::Initialization => v.initial_dependency_names(),
        Phase::Simulation => v.output_dependencies.to_vec(),
    };
    Some(value_references(M::variables(), &names))
}

/// Every dependent of `phase`, in the table's (value-reference) order, with its
/// dependencies: the list of `<ModelStructure>` for `phase`.
pub fn unknowns<M: FmuModel>(phase: Phase) -> Result<Vec<(u32, Vec<u32>)>, String> {
    M::variables()
        .iter()
        .filter_map(|v| dependencies::<M>(v, phase).map(|d| d.map(|d| (v.vr, d))))
        .collect()
}

/// A dependent found for a call: the variable and what it depends on now.
pub struct Dependent {
    pub variable: &'static Variable,
    pub phase: Phase,
    pub independents: Vec<u32>,
}

impl<M: FmuModel> Instance<M> {
    /// The dependencies of `vr` for `function` in the instance's current phase, after
    /// the state machine: a reference that is unknown or not a dependent now is refused
    /// (logged, fmi3Error). Changes nothing.
    pub fn variable_dependencies(&self, function: &str, vr: u32) -> Result<Dependent, fmi2Status> {
        self.check(Call::GetVariableDependencies, function)?;
        let state = self.core.state;
        let phase = Phase::of(state);
        let not_a_dependent = |what: &str, name: &str| {
            self.error(
                function,
                &format!(
                    "variable '{name}' (vr {vr}) {what}, not a dependent: in state {}, {}",
                    self.api().state_name(state),
                    phase.dependents()
                ),
            )
        };
        let Some(v) = variables::find(M::variables(), vr) else {
            return Err(match extra::<M>(vr) {
                Some(Extra::Time) => not_a_dependent("is the independent variable", "time"),
                Some(Extra::Derivative(input)) => {
                    not_a_dependent("is an input", &super::instance::derivative_name(input))
                }
                None => self.error(function, &format!("unknown value reference {vr}")),
            });
        };
        match dependencies::<M>(v, phase) {
            Some(Ok(independents)) => Ok(Dependent {
                variable: v,
                phase,
                independents,
            }),
            Some(Err(e)) => Err(self.error(
                function,
                &format!("internal inconsistency of the variable table: {e}"),
            )),
            None => {
                let what = match (v.causality, v.initial.as_str()) {
                    (Causality::Output, Some(initial)) => {
                        format!("is an output with initial = {initial}")
                    }
                    (c, _) => format!("is {} {}", article(c.as_str()), c.as_str()),
                };
                Err(not_a_dependent(&what, v.name))
            }
        }
    }
}

fn article(word: &str) -> &'static str {
    match word.chars().next() {
        Some('a' | 'e' | 'i' | 'o' | 'u') => "an",
        _ => "a",
    }
}

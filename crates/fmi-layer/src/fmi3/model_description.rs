//! The FMI 3.0 `modelDescription.xml` (fmi3ModelDescription.xsd), generated from the
//! same variable table as FMI 2.0's: the same names, value references, units, display
//! units, ranges, causality and variability, plus the variables only FMI 3.0 has
//! ([`super::instance`]). Units, log categories, the default experiment and the XML
//! writing are FMI 2.0's ([`crate::model_description`]).
//!
//! What the schema does differently: typed variable elements (`<Float64>`, `<Int32>`)
//! instead of `<ScalarVariable>`, an `instantiationToken` instead of a `guid`, the
//! Co-Simulation capability flags of FMI 3.0, and `ModelStructure` entries that name
//! variables by value reference instead of by index.
// Without the feature the writer is not built; the parts the other standard shares stay.
#![cfg_attr(not(feature = "fmi3"), allow(dead_code, unused_imports))]

use super::dependencies::{unknowns, Phase};
use super::glue::instantiation_token;
use super::instance::{derivative_name, derivatives, time_vr};
use crate::model::FmuModel;
use crate::model_description::{
    attributes, log_categories, to_xml, unit_definitions, Common, DefaultExperiment, Document,
    Header, IntegerAttributes, RealAttributes,
};
use crate::variables::Variable;
use serde::Serialize;

#[derive(Serialize)]
struct Token {
    #[serde(rename = "@instantiationToken")]
    instantiation_token: String,
}

/// FMI 3.0 has no attributes after the common ones.
#[derive(Serialize)]
struct NoAttributes {}

/// The capability flags: exactly what the FMI 3.0 functions provide.
#[derive(Serialize)]
struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canGetAndSetFMUState")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUState")]
    can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivatives")]
    provides_directional_derivatives: bool,
    #[serde(rename = "@providesAdjointDerivatives")]
    provides_adjoint_derivatives: bool,
    #[serde(rename = "@providesPerElementDependencies")]
    provides_per_element_dependencies: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@providesIntermediateUpdate")]
    provides_intermediate_update: bool,
    #[serde(rename = "@mightReturnEarlyFromDoStep")]
    might_return_early_from_do_step: bool,
    #[serde(rename = "@canReturnEarlyAfterIntermediateUpdate")]
    can_return_early_after_intermediate_update: bool,
    #[serde(rename = "@hasEventMode")]
    has_event_mode: bool,
    #[serde(rename = "@providesEvaluateDiscreteStates")]
    provides_evaluate_discrete_states: bool,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "$value")]
    variables: Vec<TypedVariable>,
}

#[derive(Serialize)]
enum TypedVariable {
    Float64(Float64),
    Int32(Int32),
}

#[derive(Serialize)]
struct Float64 {
    #[serde(flatten)]
    common: Common,
    #[serde(flatten)]
    attributes: RealAttributes,
    #[serde(rename = "@derivative", skip_serializing_if = "Option::is_none")]
    derivative: Option<u32>,
}

#[derive(Serialize)]
struct Int32 {
    #[serde(flatten)]
    common: Common,
    #[serde(flatten)]
    attributes: IntegerAttributes,
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Output")]
    outputs: Vec<Unknown>,
    #[serde(rename = "InitialUnknown")]
    initial_unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@dependencies")]
    dependencies: String,
}

fn typed(v: &Variable) -> TypedVariable {
    match attributes(v) {
        (Some(attributes), _) => TypedVariable::Float64(Float64 {
            common: Common::of(v),
            attributes,
            derivative: None,
        }),
        (None, Some(attributes)) => TypedVariable::Int32(Int32 {
            common: Common::of(v),
            attributes,
        }),
        (None, None) => unreachable!("a variable is Real or Integer"),
    }
}

/// The elements of `phase`'s list of `<ModelStructure>`: each dependent with its
/// dependencies (value references, ascending, space separated), as
/// [`super::dependencies`] gives them to `fmi3GetVariableDependencies` too.
fn model_structure_list<M: FmuModel>(phase: Phase) -> Result<Vec<Unknown>, String> {
    Ok(unknowns::<M>(phase)?
        .into_iter()
        .map(|(vr, dependencies)| Unknown {
            value_reference: vr,
            dependencies: dependencies
                .iter()
                .map(u32::to_string)
                .collect::<Vec<_>>()
                .join(" "),
        })
        .collect())
}

/// The unit of the derivative of a variable in `unit`.
pub fn derivative_unit<M: FmuModel>(
    name: &str,
    unit: Option<&str>,
) -> Result<Option<&'static str>, String> {
    match unit {
        None => Err(format!(
            "'{name}' has no unit, so its derivative has none this FMU declares"
        )),
        Some(u) => M::info()
            .derivative_units
            .iter()
            .find(|(base, _)| *base == u)
            .map(|(_, d)| Some(*d))
            .ok_or_else(|| format!("the derivative of '{name}' ({u}) has no declared unit")),
    }
}

/// The complete FMI 3.0 `modelDescription.xml` text of model `M` (feature `fmi3`).
#[cfg(feature = "fmi3")]
pub fn model_description_xml_of<M: FmuModel>() -> Result<String, String> {
    let info = M::info();
    let vars = M::variables();
    crate::variables::check_table(vars)?;
    let from = time_vr::<M>();
    if let Some(v) = vars.iter().find(|v| v.vr >= from) {
        return Err(format!(
            "variable '{}' has value reference {}, but FMI 3.0's own variables start at {from}",
            v.name, v.vr
        ));
    }
    let mut variables = vec![TypedVariable::Float64(Float64 {
        common: Common {
            name: "time".into(),
            value_reference: from,
            description: "Simulation time (the independent variable)".into(),
            causality: "independent",
            variability: "continuous",
            initial: None,
        },
        attributes: RealAttributes {
            unit: Some("s"),
            display_unit: None,
            min: None,
            max: None,
            start: None,
        },
        derivative: None,
    })];
    variables.extend(vars.iter().map(typed));
    let mut units: Vec<(String, Option<&'static str>, Option<&'static str>)> =
        vec![("time".into(), Some("s"), None)];
    units.extend(
        vars.iter()
            .map(|v| (v.name.to_string(), v.unit, v.display_unit)),
    );
    for (input, vr) in derivatives::<M>() {
        let name = derivative_name(input);
        let unit = derivative_unit::<M>(input.name, input.unit)?;
        units.push((name.clone(), unit, None));
        variables.push(TypedVariable::Float64(Float64 {
            common: Common {
                name,
                value_reference: vr,
                description: format!(
                    "First time derivative of the input '{}' at the start of the next communication step (FMI 2.0: fmi2SetRealInputDerivatives); kept until set again",
                    input.name
                ),
                causality: "input",
                variability: "continuous",
                initial: None,
            },
            attributes: RealAttributes {
                unit,
                display_unit: None,
                min: None,
                max: None,
                start: Some(0.0),
            },
            derivative: Some(input.vr),
        }));
    }
    let outputs = model_structure_list::<M>(Phase::Simulation)?;
    let initial_unknowns = model_structure_list::<M>(Phase::Initialization)?;
    let md = Document {
        fmi_version: "3.0",
        model_name: info.identifier,
        id: Token {
            instantiation_token: instantiation_token::<M>(),
        },
        header: Header::of::<M>(),
        tail: NoAttributes {},
        co_simulation: CoSimulation {
            model_identifier: info.identifier,
            needs_execution_tool: false,
            can_be_instantiated_only_once_per_process: false,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivatives: false,
            provides_adjoint_derivatives: false,
            provides_per_element_dependencies: false,
            can_handle_variable_communication_step_size: true,
            max_output_derivative_order: u32::from(info.capabilities.output_derivatives),
            provides_intermediate_update: false,
            might_return_early_from_do_step: false,
            can_return_early_after_intermediate_update: false,
            has_event_mode: false,
            provides_evaluate_discrete_states: false,
        },
        unit_definitions: unit_definitions(
            &info,
            units.iter().map(|(n, u, d)| (n.as_str(), *u, *d)),
        )?,
        log_categories: log_categories(&info),
        default_experiment: DefaultExperiment::of(&info),
        model_variables: ModelVariables { variables },
        model_structure: ModelStructure {
            outputs,
            initial_unknowns,
        },
    };
    to_xml(&md)
}

//! `modelDescription.xml`, generated from the variable table with serde + quick-xml.
//!
//! Struct field order is the XSD element order (fmi2ModelDescription.xsd):
//! CoSimulation, UnitDefinitions, TypeDefinitions, LogCategories, DefaultExperiment,
//! VendorAnnotations, ModelVariables, ModelStructure.
//!
//! The parts FMI 3.0's model description has in the same form (units with their SI
//! base units and display units, log categories, the default experiment, the XML
//! writing) are shared with [`crate::fmi3::model_description`].
// Without the feature the writer is not built; the parts the other standard shares stay.
#![cfg_attr(not(feature = "fmi2"), allow(dead_code, unused_imports))]

use super::model::{FmuModel, ModelInfo};
use super::variables::{Causality, Initial, VarType, Variable};
use serde::Serialize;

/// Fixed so that the file is reproducible (xs:dateTime).
pub const GENERATION_DATE_AND_TIME: &str = "2026-01-01T00:00:00Z";

fn is_zero(v: &i32) -> bool {
    *v == 0
}

/// `<fmiModelDescription>` of either standard: `Id` is the GUID (FMI 2.0) or the
/// instantiation token (FMI 3.0), `Tail` the attributes only one standard has after the
/// common ones; the elements are the standard's.
#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
pub(crate) struct Document<Id, Tail, Cs, Vars, Structure> {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    pub model_name: &'static str,
    #[serde(flatten)]
    pub id: Id,
    #[serde(flatten)]
    pub header: Header,
    #[serde(flatten)]
    pub tail: Tail,
    #[serde(rename = "CoSimulation")]
    pub co_simulation: Cs,
    #[serde(rename = "UnitDefinitions")]
    pub unit_definitions: UnitDefinitions,
    #[serde(rename = "LogCategories")]
    pub log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    pub default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    pub model_variables: Vars,
    #[serde(rename = "ModelStructure")]
    pub model_structure: Structure,
}

#[derive(Serialize)]
struct Guid {
    #[serde(rename = "@guid")]
    guid: String,
}

#[derive(Serialize)]
struct EventIndicators {
    #[serde(rename = "@numberOfEventIndicators")]
    number_of_event_indicators: u32,
}

/// The attributes of `<fmiModelDescription>` both standards have, after the version,
/// the name and the GUID or instantiation token.
#[derive(Serialize)]
pub(crate) struct Header {
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: &'static str,
    #[serde(rename = "@generationDateAndTime")]
    generation_date_and_time: &'static str,
    #[serde(rename = "@variableNamingConvention")]
    variable_naming_convention: &'static str,
}

impl Header {
    pub(crate) fn of<M: FmuModel>() -> Self {
        Header {
            description: M::description(),
            version: M::info().version,
            generation_tool: M::info().generation_tool,
            generation_date_and_time: GENERATION_DATE_AND_TIME,
            variable_naming_convention: "flat",
        }
    }
}

#[derive(Serialize)]
struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@canInterpolateInputs")]
    can_interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    can_run_asynchronuously: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: bool,
}

#[derive(Serialize)]
pub(crate) struct UnitDefinitions {
    #[serde(rename = "Unit")]
    units: Vec<Unit>,
}

#[derive(Serialize)]
pub(crate) struct Unit {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "BaseUnit")]
    base_unit: BaseUnit,
    #[serde(rename = "DisplayUnit", skip_serializing_if = "Vec::is_empty")]
    display_units: Vec<DisplayUnit>,
}

#[derive(Serialize)]
pub(crate) struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "is_zero")]
    kg: i32,
    #[serde(rename = "@m", skip_serializing_if = "is_zero")]
    m: i32,
    #[serde(rename = "@s", skip_serializing_if = "is_zero")]
    s: i32,
    #[serde(rename = "@A", skip_serializing_if = "is_zero")]
    a: i32,
    #[serde(rename = "@K", skip_serializing_if = "is_zero")]
    k: i32,
    #[serde(rename = "@mol", skip_serializing_if = "is_zero")]
    mol: i32,
    #[serde(rename = "@cd", skip_serializing_if = "is_zero")]
    cd: i32,
    #[serde(rename = "@rad", skip_serializing_if = "is_zero")]
    rad: i32,
}

#[derive(Serialize)]
pub(crate) struct DisplayUnit {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@factor")]
    factor: f64,
}

#[derive(Serialize)]
pub(crate) struct LogCategories {
    #[serde(rename = "Category")]
    categories: Vec<LogCategory>,
}

#[derive(Serialize)]
pub(crate) struct LogCategory {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
pub(crate) struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: f64,
    #[serde(rename = "@stopTime")]
    stop_time: f64,
    #[serde(rename = "@tolerance")]
    tolerance: f64,
    #[serde(rename = "@stepSize")]
    step_size: f64,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable")]
    variables: Vec<ScalarVariable>,
}

/// The attributes every variable has, in both standards.
#[derive(Serialize)]
pub(crate) struct Common {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(rename = "@description")]
    pub description: String,
    #[serde(rename = "@causality")]
    pub causality: &'static str,
    #[serde(rename = "@variability")]
    pub variability: &'static str,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    pub initial: Option<&'static str>,
}

impl Common {
    pub(crate) fn of(v: &Variable) -> Self {
        Common {
            name: v.name.to_string(),
            value_reference: v.vr,
            description: v.full_description(),
            causality: v.causality.as_str(),
            variability: v.variability.as_str(),
            initial: v.initial.as_str(),
        }
    }
}

#[derive(Serialize)]
struct ScalarVariable {
    #[serde(flatten)]
    common: Common,
    #[serde(rename = "Real", skip_serializing_if = "Option::is_none")]
    real: Option<RealAttributes>,
    #[serde(rename = "Integer", skip_serializing_if = "Option::is_none")]
    integer: Option<IntegerAttributes>,
}

#[derive(Serialize)]
pub(crate) struct RealAttributes {
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    pub(crate) unit: Option<&'static str>,
    #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
    pub(crate) display_unit: Option<&'static str>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    pub(crate) min: Option<f64>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    pub(crate) max: Option<f64>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    pub(crate) start: Option<f64>,
}

#[derive(Serialize)]
pub(crate) struct IntegerAttributes {
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<i64>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<i64>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<i64>,
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Outputs")]
    outputs: UnknownList,
    #[serde(rename = "InitialUnknowns")]
    initial_unknowns: UnknownList,
}

#[derive(Serialize)]
struct UnknownList {
    #[serde(rename = "Unknown")]
    unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: usize,
    #[serde(rename = "@dependencies")]
    dependencies: String,
}

pub(crate) fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The type-specific attributes of `v`: Real (FMI 3.0: Float64) or Integer (Int32).
pub(crate) fn attributes(v: &Variable) -> (Option<RealAttributes>, Option<IntegerAttributes>) {
    let (min, max) = match v.range {
        Some(r) => (finite(r.min), finite(r.max)),
        None => (None, None),
    };
    match v.var_type {
        VarType::Real => (
            Some(RealAttributes {
                unit: v.unit,
                display_unit: v.display_unit,
                min,
                max,
                start: v.start,
            }),
            None,
        ),
        VarType::Integer => (
            None,
            Some(IntegerAttributes {
                min: min.map(|x| x as i64),
                max: max.map(|x| x as i64),
                start: v.start.map(|x| x as i64),
            }),
        ),
    }
}

fn scalar_variable(v: &Variable) -> ScalarVariable {
    let (real, integer) = attributes(v);
    ScalarVariable {
        common: Common::of(v),
        real,
        integer,
    }
}

/// 1-based indices of `names` in `vars`, space separated.
fn indices(vars: &[Variable], names: &[&str]) -> Result<String, String> {
    dependency_list(vars, names, |i, _| i + 1)
}

/// `names` as `key` (position, variable) gives each in `vars`: ascending, space
/// separated (FMI 2.0: 1-based indices; FMI 3.0: value references).
pub(crate) fn dependency_list(
    vars: &[Variable],
    names: &[&str],
    key: impl Fn(usize, &Variable) -> usize,
) -> Result<String, String> {
    let mut idx = Vec::with_capacity(names.len());
    for n in names {
        let i = vars
            .iter()
            .position(|v| v.name == *n)
            .ok_or_else(|| format!("dependency '{n}' is not a variable"))?;
        idx.push(key(i, &vars[i]));
    }
    idx.sort_unstable();
    Ok(idx
        .iter()
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(" "))
}

/// `<UnitDefinitions>` for the units of `rows` (variable name, unit, display unit):
/// each unit once, with its SI base units and its declared display units; a unit or
/// display unit that is not declared is an error naming the variable.
pub(crate) fn unit_definitions<'a>(
    info: &ModelInfo,
    rows: impl IntoIterator<Item = (&'a str, Option<&'a str>, Option<&'a str>)>,
) -> Result<UnitDefinitions, String> {
    let rows: Vec<_> = rows.into_iter().collect();
    let mut units: Vec<Unit> = Vec::new();
    for &(name, unit, _) in &rows {
        let Some(u) = unit else { continue };
        if units.iter().any(|x| x.name == u) {
            continue;
        }
        let (name, e) = info
            .units
            .iter()
            .find(|(n, _)| *n == u)
            .ok_or_else(|| format!("unit '{u}' of '{name}' has no UnitDefinition"))?;
        units.push(Unit {
            name,
            base_unit: BaseUnit {
                kg: e[0],
                m: e[1],
                s: e[2],
                a: e[3],
                k: e[4],
                mol: e[5],
                cd: e[6],
                rad: e[7],
            },
            display_units: info
                .display_units
                .iter()
                .filter(|(base, _, _)| base == name)
                .map(|(_, d, f)| DisplayUnit {
                    name: d,
                    factor: *f,
                })
                .collect(),
        });
    }
    for &(name, unit, display) in &rows {
        if let (Some(u), Some(d)) = (unit, display) {
            if !info
                .display_units
                .iter()
                .any(|(b, n, _)| *b == u && *n == d)
            {
                return Err(format!(
                    "display unit '{d}' of '{name}' is not declared for '{u}'"
                ));
            }
        }
    }
    Ok(UnitDefinitions { units })
}

/// `<LogCategories>`: the model's categories, the one that switches all last.
pub(crate) fn log_categories(info: &ModelInfo) -> LogCategories {
    LogCategories {
        categories: info
            .log_categories
            .iter()
            .map(|(n, d)| LogCategory {
                name: n,
                description: d,
            })
            .collect(),
    }
}

impl DefaultExperiment {
    pub(crate) fn of(info: &crate::model::ModelInfo) -> Self {
        DefaultExperiment {
            start_time: info.default_experiment[0],
            stop_time: info.default_experiment[1],
            tolerance: info.default_experiment[2],
            step_size: info.default_experiment[3],
        }
    }
}

/// The XML text of a model description (declaration, two-space indentation).
pub(crate) fn to_xml(md: &impl Serialize) -> Result<String, String> {
    to_xml_named(md, "fmiModelDescription")
}

/// An XML file whose root element is `root`.
pub(crate) fn to_xml_named(md: &impl Serialize, root: &str) -> Result<String, String> {
    let mut body = String::new();
    // Named here: a document with flattened attributes serializes as a map.
    let mut ser = quick_xml::se::Serializer::with_root(&mut body, Some(root))
        .map_err(|e| format!("XML serialisation failed: {e}"))?;
    ser.indent(' ', 2);
    md.serialize(ser)
        .map_err(|e| format!("XML serialisation failed: {e}"))?;
    Ok(format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n"
    ))
}

/// The complete FMI 2.0 `modelDescription.xml` text of model `M` (feature `fmi2`).
#[cfg(feature = "fmi2")]
pub fn model_description_xml_of<M: FmuModel>() -> Result<String, String> {
    let info = M::info();
    let vars = M::variables();
    crate::variables::check_table(vars)?;
    let unit_definitions =
        unit_definitions(&info, vars.iter().map(|v| (v.name, v.unit, v.display_unit)))?;
    let mut outputs = Vec::new();
    let mut initial_unknowns = Vec::new();
    for (i, v) in vars.iter().enumerate() {
        if v.causality == Causality::Output {
            outputs.push(Unknown {
                index: i + 1,
                dependencies: indices(vars, v.output_dependencies)?,
            });
            if matches!(v.initial, Initial::Calculated) {
                initial_unknowns.push(Unknown {
                    index: i + 1,
                    dependencies: indices(vars, &v.initial_dependency_names())?,
                });
            }
        }
    }
    let md = Document {
        fmi_version: "2.0",
        model_name: info.identifier,
        id: Guid {
            guid: M::guid().to_string(),
        },
        header: Header::of::<M>(),
        tail: EventIndicators {
            number_of_event_indicators: 0,
        },
        co_simulation: CoSimulation {
            model_identifier: info.identifier,
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: info.capabilities.interpolates_inputs,
            max_output_derivative_order: u32::from(info.capabilities.output_derivatives),
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        },
        unit_definitions,
        log_categories: log_categories(&info),
        default_experiment: DefaultExperiment::of(&info),
        model_variables: ModelVariables {
            variables: vars.iter().map(scalar_variable).collect(),
        },
        model_structure: ModelStructure {
            outputs: UnknownList { unknowns: outputs },
            initial_unknowns: UnknownList {
                unknowns: initial_unknowns,
            },
        },
    };
    to_xml(&md)
}

//! `terminalsAndIcons/terminalsAndIcons.xml` (FMI 3.0, section 2.4.9): the model's
//! terminals ([`ModelInfo::terminals`](crate::model::ModelInfo::terminals)), so that a
//! graphical tool connects a group of inputs and outputs as one connector. Every member is
//! a causal signal (`variableKind="signal"`) and must be a variable of the table.
#![cfg_attr(not(feature = "fmi3"), allow(dead_code, unused_imports))]

use crate::model::FmuModel;
use crate::model_description::to_xml_named;
use crate::variables::find_by_name;
use serde::Serialize;

#[derive(Serialize)]
struct TerminalsAndIcons {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "Terminals")]
    terminals: Terminals,
}

#[derive(Serialize)]
struct Terminals {
    #[serde(rename = "Terminal")]
    terminals: Vec<Terminal>,
}

#[derive(Serialize)]
struct Terminal {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@matchingRule")]
    matching_rule: &'static str,
    #[serde(rename = "@terminalKind", skip_serializing_if = "Option::is_none")]
    kind: Option<&'static str>,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "TerminalMemberVariable")]
    members: Vec<Member>,
}

#[derive(Serialize)]
struct Member {
    #[serde(rename = "@variableName")]
    variable_name: &'static str,
    #[serde(rename = "@memberName")]
    member_name: &'static str,
    #[serde(rename = "@variableKind")]
    variable_kind: &'static str,
}

/// The file's text, or None for a model without terminals. A member that is not a
/// variable, or a terminal without members, is an error naming it.
#[cfg(feature = "fmi3")]
pub fn terminals_and_icons_xml_of<M: FmuModel>() -> Result<Option<String>, String> {
    let declared = M::info().terminals;
    if declared.is_empty() {
        return Ok(None);
    }
    let mut terminals = Vec::new();
    for t in declared {
        if t.members.is_empty() {
            return Err(format!("terminal '{}' has no members", t.name));
        }
        let mut members = Vec::new();
        for &name in t.members {
            if find_by_name(M::variables(), name).is_none() {
                return Err(format!("terminal '{}': '{name}' is not a variable", t.name));
            }
            members.push(Member {
                variable_name: name,
                member_name: name,
                variable_kind: "signal",
            });
        }
        terminals.push(Terminal {
            name: t.name,
            matching_rule: t.matching_rule,
            kind: t.kind,
            description: t.description,
            members,
        });
    }
    let file = TerminalsAndIcons {
        fmi_version: "3.0",
        terminals: Terminals { terminals },
    };
    to_xml_named(&file, "fmiTerminalsAndIcons").map(Some)
}

//! Fragments of parameters: how a `tuned.toml` reaches a scenario (`dzctl compare --params`).

use crate::scenario::{Scenario, ScenarioError};

/// Merges `fragment` into `base` table by table: a key of the fragment replaces the base's, a
/// table of both is merged recursively (how a `tuned.toml` fragment reaches a scenario).
pub fn merge_tables(base: &mut toml::Table, fragment: &toml::Table) {
    for (k, v) in fragment {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(f)) => merge_tables(b, f),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// A scenario's text with the tables of a parameter fragment (`tuned.toml` of `dzctl tune`)
/// merged in ([`merge_tables`]), as TOML text (comments are not kept).
///
/// # Errors
/// Either text is not TOML (field `scenario` or `params`).
pub fn merge_text(text: &str, fragment: &str) -> Result<String, ScenarioError> {
    let parse = |t: &str, what: &str| {
        t.parse::<toml::Table>().map_err(|e| ScenarioError {
            file: None,
            field: what.to_string(),
            message: format!("not TOML: {}", e.message()),
        })
    };
    let mut base = parse(text, "scenario")?;
    let frag = parse(fragment, "params")?;
    merge_tables(&mut base, &frag);
    toml::to_string(&base).map_err(|e| ScenarioError {
        file: None,
        field: "params".into(),
        message: e.to_string(),
    })
}

/// The scenario of a merged text ([`merge_text`]), validated from its value tree: errors name the
/// dotted field, without a line number (the merged text is not a file the user has, so a line
/// of it would point nowhere).
///
/// # Errors
/// Not TOML, or any validation error of the scenario.
pub fn merged_scenario(text: &str) -> Result<Scenario, ScenarioError> {
    let table = text.parse::<toml::Table>().map_err(|e| ScenarioError {
        file: None,
        field: "params".into(),
        message: format!("not TOML: {}", e.message()),
    })?;
    Scenario::from_file(crate::scenario::file_from_value(toml::Value::Table(table))?)
}

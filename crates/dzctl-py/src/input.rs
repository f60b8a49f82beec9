//! What a user passes as a scenario or a sweep: a path, TOML text, or a `dict`.

use std::path::{Path, PathBuf};

use dzctl_sim::scenario::{Scenario, ScenarioError as SimError};
use dzctl_sim::sweep::{Sweep, SweepError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::errors;

/// The three forms of input.
pub enum Source {
    /// A file.
    Path(PathBuf),
    /// TOML text.
    Text(String),
    /// A value tree from a `dict`.
    Tree(toml::Value),
}

fn bad_type(what: &str, obj: &Bound<'_, PyAny>) -> SimError {
    let ty = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    SimError {
        file: None,
        field: String::new(),
        message: format!(
            "a {what} is a path, a TOML string or a dict, got an object of type `{ty}`"
        ),
    }
}

/// Tells the form of `obj`: a `dict` is a tree; a `str` that names no file but looks like TOML
/// (it has a newline or an `=`) is text; any other `str` or `os.PathLike` is a path.
pub fn classify(obj: &Bound<'_, PyAny>, what: &str) -> Result<Source, SimError> {
    if let Ok(d) = obj.cast::<PyDict>() {
        let v: serde_json::Value = pythonize::depythonize(d.as_any()).map_err(|e| SimError {
            file: None,
            field: String::new(),
            message: format!("the {what} dict cannot be read: {e}"),
        })?;
        return to_toml(v, "").map(|v| Source::Tree(v.unwrap_or(toml::Value::Boolean(false))));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_string();
        if !Path::new(&s).is_file() && (s.contains('\n') || s.contains('=')) {
            return Ok(Source::Text(s));
        }
        return Ok(Source::Path(PathBuf::from(s)));
    }
    obj.extract::<PathBuf>()
        .map(Source::Path)
        .map_err(|_| bad_type(what, obj))
}

/// A JSON-like tree (what a dict becomes) as TOML values. `None` in a dict means "absent" (as
/// `load_scenario` writes optional fields that are not set); `None` in a list is an error.
fn to_toml(v: serde_json::Value, path: &str) -> Result<Option<toml::Value>, SimError> {
    use serde_json::Value as J;
    let bad = |msg: String| SimError {
        file: None,
        field: path.to_string(),
        message: msg,
    };
    Ok(Some(match v {
        J::Null => return Ok(None),
        J::Bool(b) => toml::Value::Boolean(b),
        J::String(s) => toml::Value::String(s),
        J::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) => toml::Value::Integer(i),
            (None, Some(f)) if n.is_f64() => toml::Value::Float(f),
            _ => return Err(bad(format!("the integer {n} is out of range"))),
        },
        J::Array(items) => {
            let mut out = Vec::with_capacity(items.len());
            for (i, x) in items.into_iter().enumerate() {
                let p = format!("{path}[{i}]");
                match to_toml(x, &p)? {
                    Some(t) => out.push(t),
                    None => {
                        return Err(SimError {
                            file: None,
                            field: p,
                            message: "None is not a value in a list".into(),
                        })
                    }
                }
            }
            toml::Value::Array(out)
        }
        J::Object(map) => {
            let mut t = toml::Table::new();
            for (k, x) in map {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                if let Some(x) = to_toml(x, &p)? {
                    t.insert(k, x);
                }
            }
            toml::Value::Table(t)
        }
    }))
}

/// Loads a scenario from a path, TOML text or a dict.
pub fn scenario(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    let py = obj.py();
    let res = classify(obj, "scenario").and_then(|src| match src {
        Source::Path(p) => Scenario::load(&p),
        Source::Text(t) => Scenario::from_toml_str(&t),
        Source::Tree(v) => Scenario::from_value(v),
    });
    res.map_err(|e| errors::scenario(py, &e))
}

/// Loads a sweep from a path, TOML text or a dict; a text's or a dict's `base` is resolved from
/// the current folder.
pub fn sweep(obj: &Bound<'_, PyAny>) -> PyResult<Sweep> {
    let py = obj.py();
    let here = Path::new(".");
    let res = classify(obj, "sweep")
        .map_err(SweepError::from)
        .and_then(|src| match src {
            Source::Path(p) => Sweep::load(&p),
            Source::Text(t) => Sweep::from_toml_str(&t, here, "sweep"),
            Source::Tree(v) => Sweep::from_value(v, here, "sweep"),
        });
    res.map_err(|e| errors::sweep(py, &e))
}

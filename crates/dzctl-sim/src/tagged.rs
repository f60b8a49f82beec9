//! Tables tagged by `kind = "..."` (plants, signals, commands), deserialised so that every error
//! names the full dotted path of the field and unknown keys are errors in every variant.
//!
//! serde's internally tagged enums (`#[serde(tag = "kind")]`) buffer the table before choosing
//! the variant, so an error inside a variant loses its path (the error points at the table header)
//! and `deny_unknown_fields` is not applied to unit variants. Here the table is buffered once as a
//! [`toml::Value`], re-shaped as the externally tagged `{ <kind> = { … } }`, and deserialised with
//! a path tracker by a mirror of the enum (`#[serde(remote = …)]`, which the compiler keeps in step
//! with the real enum). Serialisation is unchanged (`kind = "…"` beside the fields).
//!
//! An error from inside travels through the outer deserialiser as a custom message carrying its
//! inner path; [`split`] recovers it, so nested tagged tables (a signal inside a plant) still give
//! `plant.delta_1a.amplitude`.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer};
use toml::Value;

/// Separates an inner path from its message inside a custom error text.
const MARK: char = '\u{1f}';

/// Deserialises a tagged table with `inner`, the mirror's deserialiser applied to the
/// externally tagged form.
///
/// # Errors
/// The deserialiser's error, carrying the path inside the table (see [`split`]).
pub(crate) fn deserialize<'de, D, T>(
    d: D,
    what: &str,
    inner: impl FnOnce(Value, &mut serde_path_to_error::Track) -> Result<T, toml::de::Error>,
) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
{
    let v = Value::deserialize(d)?;
    let Value::Table(mut table) = v else {
        return Err(D::Error::custom(format!(
            "expected a table with `kind = \"…\"` ({what}), found {}",
            describe(&v)
        )));
    };
    let kind = match table.remove("kind") {
        Some(Value::String(s)) => s,
        Some(other) => {
            return Err(D::Error::custom(encode(
                "kind",
                &format!(
                    "must be a string naming the {what}, found {}",
                    describe(&other)
                ),
            )))
        }
        None => {
            return Err(D::Error::custom(format!(
                "missing field `kind` (the {what}'s kind)"
            )))
        }
    };
    let mut outer = toml::Table::new();
    let first_key = table.keys().next().cloned();
    outer.insert(kind.clone(), Value::Table(table));
    let mut track = serde_path_to_error::Track::new();
    let result = inner(Value::Table(outer), &mut track);
    result.map_err(|e| {
        let path = track.path().to_string();
        let (nested_path, msg) = split(e.message());
        // the tracker's path starts with the variant name (or is empty for an unknown variant)
        let rest = path
            .strip_prefix(kind.as_str())
            .map(|r| r.trim_start_matches('.'))
            .unwrap_or("");
        let unknown_variant = nested_path.is_none() && msg.starts_with("unknown variant");
        let mut full = if unknown_variant {
            "kind".to_string()
        } else {
            rest.to_string()
        };
        if let Some(n) = nested_path {
            if !full.is_empty() {
                full.push('.');
            }
            full.push_str(n);
        }
        let msg = if let (true, Some(key)) = (msg == "expected empty table", &first_key) {
            format!("unknown field `{key}`: kind = \"{kind}\" takes no other fields")
        } else {
            msg.to_string()
        };
        D::Error::custom(encode(&full, &msg))
    })
}

/// Runs a mirror deserialiser on `value` with a path tracker.
///
/// # Errors
/// The mirror's error; the path is left in `track`.
pub(crate) fn with_track<T>(
    value: Value,
    track: &mut serde_path_to_error::Track,
    f: impl FnOnce(serde_path_to_error::Deserializer<'_, '_, Value>) -> Result<T, toml::de::Error>,
) -> Result<T, toml::de::Error> {
    f(serde_path_to_error::Deserializer::new(value, track))
}

fn encode(path: &str, msg: &str) -> String {
    if path.is_empty() {
        msg.to_string()
    } else {
        format!("{MARK}{path}{MARK}{msg}")
    }
}

/// Splits an error text into the inner path it carries (if any) and the message proper, first
/// line only (the TOML value deserialiser appends "in `key`" lines).
#[must_use]
pub(crate) fn split(text: &str) -> (Option<&str>, &str) {
    let (path, msg) = match text.strip_prefix(MARK) {
        Some(rest) => match rest.split_once(MARK) {
            Some((p, m)) => (Some(p), m),
            None => (None, rest),
        },
        None => (None, text),
    };
    (path, msg.lines().next().unwrap_or(""))
}

/// True when the error text came from inside a tagged table.
#[must_use]
pub(crate) fn is_nested(text: &str) -> bool {
    text.starts_with(MARK)
}

/// Joins an outer path (from the file's tracker) and the inner path of an error text.
#[must_use]
pub(crate) fn join(outer: &str, text: &str) -> (String, String) {
    let (inner, msg) = split(text);
    let outer = if outer == "." { "" } else { outer };
    let path = match (outer.is_empty(), inner) {
        (_, None) => outer.to_string(),
        (true, Some(i)) => i.to_string(),
        (false, Some(i)) => format!("{outer}.{i}"),
    };
    (path, msg.to_string())
}

fn describe(v: &Value) -> String {
    match v {
        Value::String(s) => format!("string \"{s}\""),
        Value::Integer(i) => format!("integer {i}"),
        Value::Float(f) => format!("float {f}"),
        Value::Boolean(b) => format!("boolean {b}"),
        Value::Datetime(d) => format!("datetime {d}"),
        Value::Array(_) => "an array".into(),
        Value::Table(_) => "a table".into(),
    }
}

/// Implements `Deserialize` for a tagged enum through its `remote` mirror.
macro_rules! tagged_deserialize {
    ($ty:ty, $mirror:ty, $what:expr) => {
        impl<'de> serde::Deserialize<'de> for $ty {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                $crate::tagged::deserialize(d, $what, |v, track| {
                    $crate::tagged::with_track(v, track, |de| <$mirror>::deserialize(de))
                })
            }
        }
    };
}
pub(crate) use tagged_deserialize;

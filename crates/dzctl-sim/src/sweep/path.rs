//! Dotted field paths into a scenario's TOML tree: `plant.a_cbi`, `observer.theta_hat0[1]`,
//! `command.steps[0][1]`.

use toml::Value;

use super::{Boxed, FieldError};
use crate::scenario::{ScenarioError, ScenarioFile};

/// One step of a path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Seg {
    /// A key of a table.
    Key(String),
    /// An index into an array (0-based).
    Index(usize),
}

/// A parsed field path with its text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct FieldPath {
    /// As written.
    pub text: String,
    /// Parsed.
    pub segs: Vec<Seg>,
}

fn not_a_path(path: &str) -> FieldError {
    FieldError::NotAPath {
        path: path.to_string(),
    }
}

impl FieldPath {
    /// Parses `a.b[1].c`.
    pub(crate) fn parse(path: &str) -> Result<Self, FieldError> {
        let mut segs = Vec::new();
        for part in path.split('.') {
            let (key, mut rest) = match part.find('[') {
                Some(p) => (&part[..p], &part[p..]),
                None => (part, ""),
            };
            if key.is_empty()
                || !key
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(not_a_path(path));
            }
            segs.push(Seg::Key(key.to_string()));
            while !rest.is_empty() {
                let close = rest.find(']').ok_or_else(|| not_a_path(path))?;
                if !rest.starts_with('[') {
                    return Err(not_a_path(path));
                }
                let idx: usize = rest[1..close].parse().map_err(|_| not_a_path(path))?;
                segs.push(Seg::Index(idx));
                rest = &rest[close + 1..];
            }
        }
        Ok(Self {
            text: path.to_string(),
            segs,
        })
    }

    /// The text of the first `n` segments.
    fn prefix(&self, n: usize) -> String {
        let mut s = String::new();
        for seg in &self.segs[..n] {
            match seg {
                Seg::Key(k) => {
                    if !s.is_empty() {
                        s.push('.');
                    }
                    s.push_str(k);
                }
                Seg::Index(i) => s.push_str(&format!("[{i}]")),
            }
        }
        s
    }
}

/// What a path points at in a tree.
#[derive(Debug)]
pub(crate) enum Lookup<'a> {
    /// An existing value.
    Found(&'a Value),
    /// The parent table exists, the last key does not (an optional field left out, or an
    /// unknown field).
    MissingLeaf,
    /// The path cannot be followed; the error says where.
    Broken(FieldError),
}

/// Follows `path` in `root`.
pub(crate) fn lookup<'a>(root: &'a Value, path: &FieldPath) -> Lookup<'a> {
    let mut cur = root;
    let n = path.segs.len();
    for (k, seg) in path.segs.iter().enumerate() {
        let last = k + 1 == n;
        match (seg, cur) {
            (Seg::Key(key), Value::Table(t)) => match t.get(key) {
                Some(v) => cur = v,
                None if last => return Lookup::MissingLeaf,
                None => {
                    return Lookup::Broken(FieldError::NoTable {
                        path: path.text.clone(),
                        table: path.prefix(k + 1),
                    })
                }
            },
            (Seg::Index(i), Value::Array(a)) => match a.get(*i) {
                Some(v) => cur = v,
                None => {
                    return Lookup::Broken(FieldError::OutOfRange {
                        path: path.text.clone(),
                        index: *i,
                        array: path.prefix(k),
                        len: a.len(),
                    })
                }
            },
            (Seg::Key(_), v) => {
                return Lookup::Broken(FieldError::WrongKind {
                    path: path.text.clone(),
                    at: path.prefix(k),
                    found: v.type_str(),
                    expected: "a table",
                })
            }
            (Seg::Index(_), v) => {
                return Lookup::Broken(FieldError::WrongKind {
                    path: path.text.clone(),
                    at: path.prefix(k),
                    found: v.type_str(),
                    expected: "an array",
                })
            }
        }
    }
    Lookup::Found(cur)
}

/// Sets `path` in `root` to `value`, inserting the last key when it is missing.
///
/// # Errors
/// As [`lookup`] for a path that cannot be followed.
pub(crate) fn set(root: &mut Value, path: &FieldPath, value: Value) -> Result<(), FieldError> {
    if let Lookup::Broken(m) = lookup(root, path) {
        return Err(m);
    }
    let mut cur = root;
    let n = path.segs.len();
    for (k, seg) in path.segs.iter().enumerate() {
        let last = k + 1 == n;
        cur = match (seg, cur) {
            (Seg::Key(key), Value::Table(t)) => {
                if last {
                    t.insert(key.clone(), value);
                    return Ok(());
                }
                t.get_mut(key).ok_or_else(|| not_a_path(&path.text))?
            }
            (Seg::Index(i), Value::Array(a)) => {
                let slot = a.get_mut(*i).ok_or_else(|| not_a_path(&path.text))?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            _ => return Err(not_a_path(&path.text)),
        };
    }
    Ok(())
}

/// Deserialises a tree into a scenario file.
pub(crate) fn to_file(v: Value) -> Result<ScenarioFile, ScenarioError> {
    crate::scenario::file_from_value(v)
}

/// Checks that `path` can be set to `sample` in `base`: the path exists, or its last key is an
/// optional field of the schema. `numeric` also requires an existing value to be a float.
pub(crate) fn check(
    base: &Value,
    path: &FieldPath,
    sample: &Value,
    numeric: bool,
) -> Result<(), FieldError> {
    match lookup(base, path) {
        Lookup::Broken(m) => Err(m),
        Lookup::Found(Value::Float(_)) => Ok(()),
        Lookup::Found(Value::Integer(_)) if numeric => Err(FieldError::Integer {
            path: path.text.clone(),
        }),
        Lookup::Found(v) if numeric => Err(FieldError::NotANumber {
            path: path.text.clone(),
            found: v.type_str(),
            value: v.to_string(),
        }),
        Lookup::Found(_) => Ok(()),
        Lookup::MissingLeaf => {
            let mut trial = base.clone();
            set(&mut trial, path, sample.clone())?;
            match to_file(trial) {
                Ok(file) => {
                    // A key the schema ignores (e.g. a parameter of a `zero` signal) parses
                    // but is dropped: setting it would silently change nothing.
                    let back = Value::try_from(&file)?;
                    match lookup(&back, path) {
                        Lookup::Found(_) => Ok(()),
                        _ => Err(FieldError::Dropped {
                            path: path.text.clone(),
                        }),
                    }
                }
                Err(e) if e.to_string().contains("unknown field") => Err(FieldError::Unknown {
                    path: path.text.clone(),
                    source: Boxed::new(e),
                }),
                Err(e) => Err(FieldError::Rejected {
                    path: path.text.clone(),
                    value: sample.to_string(),
                    source: Boxed::new(e),
                }),
            }
        }
    }
}

/// Flattens a table of overrides (`[set]`) into leaf paths: non-empty tables are walked,
/// everything else (numbers, strings, arrays, booleans, empty tables) is a leaf.
pub(crate) fn leaves(prefix: &str, t: &toml::Table, out: &mut Vec<(String, Value)>) {
    for (k, v) in t {
        let p = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            // an empty table sets nothing: it is a leaf, so that it is checked (and refused
            // where the field is not a table) instead of silently dropped
            Value::Table(inner) if !inner.is_empty() => leaves(&p, inner, out),
            _ => out.push((p, v.clone())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_keys_and_indices() {
        let p = FieldPath::parse("command.steps[0][1]").unwrap();
        assert_eq!(
            p.segs,
            vec![
                Seg::Key("command".into()),
                Seg::Key("steps".into()),
                Seg::Index(0),
                Seg::Index(1)
            ]
        );
        for bad in ["", "a..b", "a.", "a[x]", "a[1", "a]1[", "a b", "a[1]x"] {
            assert!(FieldPath::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn sets_nested_values() {
        let mut v: Value = toml::from_str("[a]\nb = 1.0\nc = [1.0, 2.0]\n").unwrap();
        set(
            &mut v,
            &FieldPath::parse("a.c[1]").unwrap(),
            Value::Float(5.0),
        )
        .unwrap();
        set(&mut v, &FieldPath::parse("a.d").unwrap(), Value::Float(6.0)).unwrap();
        assert_eq!(v["a"]["c"][1].as_float(), Some(5.0));
        assert_eq!(v["a"]["d"].as_float(), Some(6.0));
        assert!(set(
            &mut v,
            &FieldPath::parse("a.c[2]").unwrap(),
            Value::Float(0.0)
        )
        .is_err());
        assert!(set(&mut v, &FieldPath::parse("x.y").unwrap(), Value::Float(0.0)).is_err());
        assert!(set(
            &mut v,
            &FieldPath::parse("a.b.c").unwrap(),
            Value::Float(0.0)
        )
        .is_err());
    }
}

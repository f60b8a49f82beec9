//! Sweep files: schema, validation, and the scenario of each run.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::Value;

use super::dist::{fnv1a, run_seed, standard_normal_mass, stream, Dist, MIN_TRUNCATED_MASS};
use super::path::{self, FieldPath};
use super::{Boxed, FieldError, SweepError};
use crate::claims::evaluate;
use crate::metrics::Metrics;
use crate::scenario::Scenario;

/// Most runs one sweep may have.
pub const MAX_RUNS: u64 = 100_000_000;

/// The sweep file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    name: Option<String>,
    #[serde(default)]
    description: String,
    base: String,
    runs: i64,
    seed: u64,
    #[serde(default)]
    grid: bool,
    output_dt: Option<f64>,
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    vary: Vec<RawVary>,
}

/// One `[[vary]]` entry as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVary {
    field: String,
    dist: String,
    low: Option<f64>,
    high: Option<f64>,
    mean: Option<f64>,
    std: Option<f64>,
    values: Option<Vec<f64>>,
}

/// One varied field, validated.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Vary {
    /// Dotted path into the scenario (`plant.a_cbi`).
    pub field: String,
    /// Its distribution.
    #[serde(flatten)]
    pub dist: Dist,
    #[serde(skip)]
    path: FieldPath,
    #[serde(skip)]
    slot: u64,
}

/// How list entries map run indices to values: entry `pos` takes
/// `values[(g / stride) % len]` with `g = index % period`.
#[derive(Clone, Debug, PartialEq)]
struct ListLayout {
    period: usize,
    /// (position in `vary`, stride, length)
    entries: Vec<(usize, usize, usize)>,
}

/// A validated sweep.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The sweep file, when loaded from one.
    pub file: Option<PathBuf>,
    /// Name (the file's `name`, or its stem).
    pub name: String,
    /// Free text.
    pub description: String,
    /// Number of runs N.
    pub runs: usize,
    /// Master seed.
    pub seed: u64,
    /// List entries form a Cartesian grid (true) or are zipped (false).
    pub grid: bool,
    /// Varied fields, in file order.
    pub vary: Vec<Vary>,
    /// The base scenario with `output_dt` and `[set]` applied (validated).
    pub base: Scenario,
    /// Fingerprint of everything that determines the runs (hex FNV-1a of the canonical JSON
    /// of the base tree after overrides, the vary entries, runs, seed and grid).
    pub fingerprint: String,
    /// Claim identifiers, in report order.
    pub claim_ids: Vec<String>,
    base_value: Value,
    lists: ListLayout,
}

/// The drawn values of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct Draw {
    /// Run index (0-based).
    pub index: usize,
    /// The run's sensor seed (`sensor.seed`).
    pub seed: u64,
    /// One value per vary entry.
    pub values: Vec<f64>,
}

fn err(field: impl Into<String>, message: impl Into<String>) -> SweepError {
    SweepError::spec(field, message)
}

/// A field path of sweep field `who` that cannot be set.
fn path_err(who: &str) -> impl FnOnce(FieldError) -> SweepError + '_ {
    move |source| SweepError::Path {
        file: None,
        field: who.to_string(),
        source: Boxed::new(source),
    }
}

/// A TOML syntax or schema error, with the line number of its span.
fn toml_error(text: &str, e: toml::de::Error) -> SweepError {
    let line = e
        .span()
        .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
    SweepError::Syntax {
        file: None,
        line,
        source: Boxed::new(e),
    }
}

fn finite_param(who: &str, name: &str, v: Option<f64>, dist: &str) -> Result<f64, SweepError> {
    let v = v.ok_or_else(|| err(who, format!("distribution `{dist}` needs `{name}`")))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(err(who, format!("{name} = {v} is not a finite number")))
    }
}

fn forbid(who: &str, name: &str, given: bool, dist: &str) -> Result<(), SweepError> {
    if given {
        Err(err(
            who,
            format!("`{name}` is not a parameter of distribution `{dist}`"),
        ))
    } else {
        Ok(())
    }
}

fn ordered(who: &str, low: f64, high: f64) -> Result<(), SweepError> {
    if low > high {
        Err(err(who, format!("low = {low} is above high = {high}")))
    } else {
        Ok(())
    }
}

fn build_dist(who: &str, r: &RawVary) -> Result<Dist, SweepError> {
    let d = r.dist.as_str();
    match d {
        "uniform" | "log_uniform" => {
            forbid(who, "mean", r.mean.is_some(), d)?;
            forbid(who, "std", r.std.is_some(), d)?;
            forbid(who, "values", r.values.is_some(), d)?;
            let low = finite_param(who, "low", r.low, d)?;
            let high = finite_param(who, "high", r.high, d)?;
            ordered(who, low, high)?;
            if d == "uniform" {
                Ok(Dist::Uniform { low, high })
            } else {
                if low <= 0.0 {
                    return Err(err(
                        who,
                        format!("low = {low} must be > 0 for a log-uniform distribution"),
                    ));
                }
                Ok(Dist::LogUniform { low, high })
            }
        }
        "normal" => {
            forbid(who, "values", r.values.is_some(), d)?;
            let mean = finite_param(who, "mean", r.mean, d)?;
            let std = finite_param(who, "std", r.std, d)?;
            if std < 0.0 {
                return Err(err(who, format!("std = {std} must be >= 0")));
            }
            let low = r
                .low
                .map(|v| finite_param(who, "low", Some(v), d))
                .transpose()?;
            let high = r
                .high
                .map(|v| finite_param(who, "high", Some(v), d))
                .transpose()?;
            let lo = low.unwrap_or(f64::NEG_INFINITY);
            let hi = high.unwrap_or(f64::INFINITY);
            ordered(who, lo, hi)?;
            let mass = if std > 0.0 {
                standard_normal_mass((lo - mean) / std, (hi - mean) / std)
            } else if mean >= lo && mean <= hi {
                1.0
            } else {
                0.0
            };
            if mass < MIN_TRUNCATED_MASS {
                return Err(err(
                    who,
                    format!(
                        "the truncation interval [{lo}, {hi}] keeps only {mass:.2e} of the normal \
                         distribution (mean {mean}, std {std}); it must keep at least \
                         {MIN_TRUNCATED_MASS:e}"
                    ),
                ));
            }
            Ok(Dist::Normal {
                mean,
                std,
                low,
                high,
            })
        }
        "list" => {
            forbid(who, "low", r.low.is_some(), d)?;
            forbid(who, "high", r.high.is_some(), d)?;
            forbid(who, "mean", r.mean.is_some(), d)?;
            forbid(who, "std", r.std.is_some(), d)?;
            let values = r
                .values
                .clone()
                .ok_or_else(|| err(who, "distribution `list` needs `values`"))?;
            if values.is_empty() {
                return Err(err(who, "values = [] is empty; give at least one value"));
            }
            if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                return Err(err(
                    who,
                    format!("values contains {v}, not a finite number"),
                ));
            }
            Ok(Dist::List { values })
        }
        other => Err(err(
            who,
            format!(
                "unknown distribution `{other}`; expected one of uniform, normal, log_uniform, list"
            ),
        )),
    }
}

const SENSOR_SEED: &str = "sensor.seed";

/// How an override is named in errors: `set.<path>`, or `output_dt` for the shorthand.
fn set_name(path: &str, shorthand: bool) -> String {
    if shorthand && path == "simulation.output_dt" {
        "output_dt".into()
    } else {
        format!("set.{path}")
    }
}

/// Whether scenario field `field` lies in or contains the override `path`.
fn overlaps(field: &str, path: &str) -> bool {
    let inside = |a: &str, b: &str| {
        a == b || (a.starts_with(b) && matches!(a.as_bytes().get(b.len()), Some(b'.' | b'[')))
    };
    !field.is_empty() && (inside(field, path) || inside(path, field))
}

/// The override to blame for an invalid base-with-overrides: the one whose path overlaps the
/// scenario's error field; otherwise the first one whose addition (in order) makes the
/// scenario fail to parse or validate; otherwise `set`.
fn blame_set(
    base: &Value,
    overrides: &[(String, FieldPath, Value)],
    field: &str,
    shorthand: bool,
) -> String {
    if let Some((p, _, _)) = overrides
        .iter()
        .filter(|(p, _, _)| overlaps(field, p))
        .max_by_key(|(p, _, _)| p.len())
    {
        return set_name(p, shorthand);
    }
    let mut v = base.clone();
    for (p, fp, val) in overrides {
        if path::set(&mut v, fp, val.clone()).is_err() {
            return set_name(p, shorthand);
        }
        let ok = path::to_file(v.clone())
            .ok()
            .is_some_and(|f| Scenario::from_file(f).is_ok());
        if !ok {
            return set_name(p, shorthand);
        }
    }
    "set".into()
}

impl Sweep {
    /// Reads and validates a sweep file; `base` is resolved relative to the file's folder.
    ///
    /// # Errors
    /// A [`SweepError`] naming the file, the field and the value.
    pub fn load(path: &Path) -> Result<Self, SweepError> {
        let name = path.display().to_string();
        let with_file = |e: SweepError| e.with_file(&name);
        let text = std::fs::read_to_string(path).map_err(|source| SweepError::Read {
            file: name.clone(),
            source,
        })?;
        let dir = path.parent().unwrap_or_else(|| Path::new("."));
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "sweep".into());
        let mut s = Self::from_toml_str(&text, dir, &stem).map_err(with_file)?;
        s.file = Some(path.to_path_buf());
        Ok(s)
    }

    /// Parses and validates sweep text; `base` is resolved relative to `dir`, and `default_name`
    /// is used when the file has no `name`.
    ///
    /// # Errors
    /// A [`SweepError`] naming the field and the value (without the file).
    pub fn from_toml_str(text: &str, dir: &Path, default_name: &str) -> Result<Self, SweepError> {
        let raw: RawSweep = toml::from_str(text).map_err(|e| toml_error(text, e))?;
        Self::from_raw(raw, dir, default_name)
    }

    /// Parses and validates a sweep given as a value tree (e.g. converted from a Python `dict`)
    /// with the structure of a file; `base` is resolved relative to `dir`, and `default_name`
    /// is used when it has no `name`.
    ///
    /// # Errors
    /// A [`SweepError`] naming the field (its dotted path for a wrong type or an unknown key,
    /// like `vary[0].dist`) and the value.
    pub fn from_value(value: Value, dir: &Path, default_name: &str) -> Result<Self, SweepError> {
        if !value.is_table() {
            return Err(err(
                "",
                format!("a sweep is a table, got a {}", value.type_str()),
            ));
        }
        let raw: RawSweep = crate::scenario::from_value_with_path(value)?;
        Self::from_raw(raw, dir, default_name)
    }

    fn from_raw(raw: RawSweep, dir: &Path, default_name: &str) -> Result<Self, SweepError> {
        if raw.runs < 1 {
            return Err(err(
                "runs",
                format!("runs = {}: a sweep needs at least 1 run", raw.runs),
            ));
        }
        if raw.runs as u64 > MAX_RUNS {
            return Err(err(
                "runs",
                format!(
                    "runs = {} is above the limit {MAX_RUNS}; split the sweep",
                    raw.runs
                ),
            ));
        }
        let runs = raw.runs as usize;
        let base_path = dir.join(&raw.base);
        let base0 = Scenario::load(&base_path).map_err(|source| SweepError::Base {
            file: None,
            source: Boxed::new(source),
        })?;
        let mut base_value =
            Value::try_from(base0.file()).map_err(|e| path_err("base")(FieldError::from(e)))?;

        // fixed overrides
        let mut fixed: Vec<(String, Value)> = Vec::new();
        path::leaves("", &raw.set, &mut fixed);
        if let Some(dt) = raw.output_dt {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(err(
                    "output_dt",
                    format!("output_dt = {dt} must be a finite number > 0"),
                ));
            }
            if fixed.iter().any(|(p, _)| p == "simulation.output_dt") {
                return Err(err(
                    "set.simulation.output_dt",
                    "output_dt is given twice (top-level `output_dt` and in [set]); keep one",
                ));
            }
            fixed.insert(0, ("simulation.output_dt".into(), Value::Float(dt)));
        }
        let mut fixed_paths = BTreeSet::new();
        let base_before = base_value.clone();
        let mut parsed: Vec<(String, FieldPath, Value)> = Vec::new();
        for (p, v) in &fixed {
            let who = set_name(p, raw.output_dt.is_some());
            let fp = FieldPath::parse(p).map_err(path_err(&who))?;
            if p == SENSOR_SEED {
                return Err(err(
                    &who,
                    "sensor.seed is derived for each run from the sweep seed and the run index; \
                     remove it",
                ));
            }
            // checked against the base alone, so that an earlier override cannot make this one
            // look wrong
            path::check(&base_before, &fp, v, false).map_err(path_err(&who))?;
            path::set(&mut base_value, &fp, v.clone()).map_err(path_err(&who))?;
            fixed_paths.insert(p.clone());
            parsed.push((p.clone(), fp, v.clone()));
        }
        let blame = |field: &str| blame_set(&base_before, &parsed, field, raw.output_dt.is_some());
        let base_file =
            path::to_file(base_value.clone()).map_err(|source| SweepError::OverridesParse {
                file: None,
                field: blame(""),
                source: Boxed::new(source),
            })?;
        let base =
            Scenario::from_file(base_file).map_err(|source| SweepError::OverridesInvalid {
                file: None,
                field: blame(&source.field),
                source: Boxed::new(source),
            })?;

        // varied fields
        let mut vary: Vec<Vary> = Vec::new();
        for (j, r) in raw.vary.iter().enumerate() {
            let who = format!("vary #{} ({})", j + 1, r.field);
            let fp = FieldPath::parse(&r.field).map_err(path_err(&who))?;
            if r.field == SENSOR_SEED {
                return Err(err(
                    &who,
                    "sensor.seed is derived for each run from the sweep seed and the run index; \
                     it cannot be varied",
                ));
            }
            if fixed_paths.contains(&r.field) {
                return Err(err(
                    &who,
                    format!("`{}` is also fixed in [set]; keep one", r.field),
                ));
            }
            if let Some(k) = vary.iter().position(|v| v.field == r.field) {
                return Err(err(
                    &who,
                    format!("`{}` is already varied by vary #{}", r.field, k + 1),
                ));
            }
            let dist = build_dist(&who, r)?;
            path::check(&base_value, &fp, &Value::Float(dist.representative()), true)
                .map_err(path_err(&who))?;
            vary.push(Vary {
                field: r.field.clone(),
                slot: fnv1a(r.field.as_bytes()),
                path: fp,
                dist,
            });
        }

        let lists = list_layout(&vary, raw.grid)?;
        if !runs.is_multiple_of(lists.period) {
            return Err(err(
                "runs",
                format!(
                    "runs = {runs} is not a multiple of the {} {} of the list entries; every {} \
                     must get the same number of runs",
                    lists.period,
                    if raw.grid { "grid points" } else { "values" },
                    if raw.grid { "grid point" } else { "value" },
                ),
            ));
        }

        let claim_ids = evaluate(&base, &Metrics::default())
            .claims
            .into_iter()
            .map(|c| c.id)
            .collect();
        let canon = serde_json::json!({
            "base": base_value,
            "vary": vary,
            "runs": runs,
            "seed": raw.seed,
            "grid": raw.grid,
        });
        let fingerprint = format!("{:016x}", fnv1a(canon.to_string().as_bytes()));
        Ok(Self {
            file: None,
            name: raw.name.unwrap_or_else(|| default_name.to_string()),
            description: raw.description,
            runs,
            seed: raw.seed,
            grid: raw.grid,
            vary,
            base,
            fingerprint,
            claim_ids,
            base_value,
            lists,
        })
    }

    /// The field paths of the vary entries.
    #[must_use]
    pub fn fields(&self) -> Vec<String> {
        self.vary.iter().map(|v| v.field.clone()).collect()
    }

    /// Number of distinct list combinations (1 without list entries).
    #[must_use]
    pub fn list_period(&self) -> usize {
        self.lists.period
    }

    /// The values of run `index`: random entries from their own stream (seed, field, index),
    /// list entries from the index.
    #[must_use]
    pub fn draw(&self, index: usize) -> Draw {
        let g = index % self.lists.period;
        let values = self
            .vary
            .iter()
            .enumerate()
            .map(|(j, v)| match &v.dist {
                Dist::List { values } => {
                    let (_, stride, len) = self
                        .lists
                        .entries
                        .iter()
                        .find(|e| e.0 == j)
                        .copied()
                        .unwrap_or((j, 1, values.len()));
                    values[(g / stride) % len]
                }
                d => d.sample(&mut stream(self.seed, v.slot, index as u64)),
            })
            .collect();
        Draw {
            index,
            seed: run_seed(self.seed, index as u64),
            values,
        }
    }

    /// The validated scenario of a draw.
    ///
    /// # Errors
    /// [`SweepError::Draw`] with the scenario's validation error (e.g. a drawn `plant.a_cbi`
    /// with |a_cbi| ≥ 1).
    pub fn scenario(&self, draw: &Draw) -> Result<Scenario, SweepError> {
        let mut v = self.base_value.clone();
        for (vary, x) in self.vary.iter().zip(&draw.values) {
            path::set(&mut v, &vary.path, Value::Float(*x)).map_err(path_err(""))?;
        }
        let invalid = |source: crate::scenario::ScenarioError| SweepError::Draw {
            index: draw.index,
            source: Boxed::new(source),
        };
        let mut file = path::to_file(v).map_err(invalid)?;
        file.sensor.seed = draw.seed;
        Scenario::from_file(file).map_err(invalid)
    }
}

fn list_layout(vary: &[Vary], grid: bool) -> Result<ListLayout, SweepError> {
    let lists: Vec<(usize, usize)> = vary
        .iter()
        .enumerate()
        .filter_map(|(j, v)| match &v.dist {
            Dist::List { values } => Some((j, values.len())),
            _ => None,
        })
        .collect();
    if lists.is_empty() {
        return Ok(ListLayout {
            period: 1,
            entries: Vec::new(),
        });
    }
    if grid {
        // row-major: the last list entry varies fastest
        let mut entries = Vec::new();
        let mut stride = 1usize;
        for &(j, len) in lists.iter().rev() {
            entries.push((j, stride, len));
            stride = stride.checked_mul(len).ok_or_else(|| {
                err(
                    "grid",
                    "the grid of the list entries has more points than fit in memory",
                )
            })?;
        }
        entries.reverse();
        Ok(ListLayout {
            period: stride,
            entries,
        })
    } else {
        let (j0, len0) = lists[0];
        for &(j, len) in &lists[1..] {
            if len != len0 {
                return Err(err(
                    format!("vary #{} ({})", j + 1, vary[j].field),
                    format!(
                        "values has {len} entries but vary #{} ({}) has {len0}; lists are zipped \
                         and need equal lengths (set grid = true for a Cartesian grid)",
                        j0 + 1,
                        vary[j0].field
                    ),
                ));
            }
        }
        Ok(ListLayout {
            period: len0,
            entries: lists.iter().map(|&(j, len)| (j, 1, len)).collect(),
        })
    }
}

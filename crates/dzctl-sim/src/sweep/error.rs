//! The errors of the sweep module: one enum, [`SweepError`], whose variants carry the file,
//! folder, field, row or run they are about and, where they wrap an error of a lower layer
//! (I/O, CSV, JSON, TOML, a scenario, a run, a field path), keep it as their `source()`.
//!
//! Each variant prints one line, as the command line shows it: `<file>: <field>: <what>`, or
//! `<path>: <what>` for files and folders.

use std::fmt;
use std::ops::Deref;
use std::path::PathBuf;

use crate::outdir::OutDirError;
use crate::scenario::ScenarioError;

/// Why a dotted field path (`plant.a_cbi`, `observer.theta_hat0[1]`) of a sweep cannot be
/// followed or set in the base scenario.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FieldError {
    /// Not the syntax of a path.
    #[error(
        "`{path}` is not a field path; write dotted keys with optional 0-based indices, \
         like `plant.a_cbi` or `observer.theta_hat0[1]`"
    )]
    NotAPath {
        /// As written.
        path: String,
    },
    /// A table on the way does not exist.
    #[error("unknown field `{path}`: the scenario has no table `{table}`")]
    NoTable {
        /// The path.
        path: String,
        /// The missing table (a prefix of `path`).
        table: String,
    },
    /// An index past the end of an array.
    #[error("`{path}`: index {index} is out of range (`{array}` has {len} entries)")]
    OutOfRange {
        /// The path.
        path: String,
        /// The index.
        index: usize,
        /// The array (a prefix of `path`).
        array: String,
        /// Its length.
        len: usize,
    },
    /// A key into something that is not a table, or an index into something that is not an
    /// array.
    #[error("`{path}`: `{at}` is {} {found}, not {expected}", article(found))]
    WrongKind {
        /// The path.
        path: String,
        /// The prefix of `path` that has the wrong kind.
        at: String,
        /// Its TOML type (`integer`, `string`, …).
        found: &'static str,
        /// `a table` or `an array`.
        expected: &'static str,
    },
    /// An integer field given to a distribution.
    #[error("`{path}` is an integer field; only real-valued fields can be varied")]
    Integer {
        /// The path.
        path: String,
    },
    /// A non-numeric field given to a distribution.
    #[error(
        "`{path}` is {} {found} (`{value}`), not a number; only numeric fields can be varied",
        article(found)
    )]
    NotANumber {
        /// The path.
        path: String,
        /// Its TOML type.
        found: &'static str,
        /// Its value, as TOML.
        value: String,
    },
    /// A key the schema accepts but drops (e.g. a parameter of a `zero` signal).
    #[error(
        "unknown field `{path}`: the scenario does not use it (it is dropped when the scenario \
         is read)"
    )]
    Dropped {
        /// The path.
        path: String,
    },
    /// A key the schema does not know.
    #[error("unknown field `{path}`: {source}")]
    Unknown {
        /// The path.
        path: String,
        /// The scenario's rejection.
        source: Boxed<ScenarioError>,
    },
    /// A value of the wrong type for the field.
    #[error("`{path}` cannot be set to {value}: {source}")]
    Rejected {
        /// The path.
        path: String,
        /// The value tried, as TOML.
        value: String,
        /// The scenario's rejection.
        source: Boxed<ScenarioError>,
    },
    /// The scenario could not be turned back into a tree.
    #[error("{source}")]
    Tree {
        /// The serialiser's error.
        #[from]
        source: toml::ser::Error,
    },
}

/// A large error kept on the heap (so that a `Result` with it stays small), whose `source()`
/// in the error holding it is the inner error itself: it derefs to it and, unlike `Box<T>`,
/// is not an error of its own, so the source can be downcast to `T`.
#[derive(Debug)]
pub struct Boxed<T>(Box<T>);

impl<T> Boxed<T> {
    /// Boxes `e`.
    pub fn new(e: T) -> Self {
        Self(Box::new(e))
    }

    /// The inner error.
    pub fn into_inner(self) -> T {
        *self.0
    }
}

impl<T> Deref for Boxed<T> {
    type Target = T;

    fn deref(&self) -> &T {
        &self.0
    }
}

impl<T: fmt::Display> fmt::Display for Boxed<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

/// `a` or `an` before a TOML type name.
fn article(ty: &str) -> &'static str {
    if matches!(ty, "integer" | "array") {
        "an"
    } else {
        "a"
    }
}

/// `<file>: ` or nothing.
struct In<'a>(&'a Option<String>);

impl fmt::Display for In<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(file) => write!(f, "{file}: "),
            None => Ok(()),
        }
    }
}

/// `<field>: ` or nothing.
struct Field<'a>(&'a str);

impl fmt::Display for Field<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            Ok(())
        } else {
            write!(f, "{}: ", self.0)
        }
    }
}

/// What went wrong in a sweep: a rejected sweep file, shard spec or shard output (an input
/// error, see [`SweepError::is_input`]), or a run, file or folder that failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// A rejected sweep file, sweep text or value, or shard spec: the file when known, the
    /// sweep field (`runs`, `vary #2 (plant.a_cbi)`, `--shard`; empty for the file as a whole)
    /// and what is wrong with the value.
    #[error("{}{}{message}", In(file), Field(field))]
    Spec {
        /// The file, when known.
        file: Option<String>,
        /// The sweep field.
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// A sweep file that cannot be read.
    #[error("{file}: cannot read: {source}")]
    Read {
        /// The file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A TOML syntax or schema error in a sweep file.
    #[error("{}{}{}", In(file), Line(*line), source.message().trim_end())]
    Syntax {
        /// The file, when known.
        file: Option<String>,
        /// The line (1-based), when known.
        line: Option<usize>,
        /// The parser's error (its own Display adds the offending text on more lines).
        source: Boxed<toml::de::Error>,
    },
    /// The base scenario (`base = …`) cannot be read or is invalid.
    #[error("{}base: {source}", In(file))]
    Base {
        /// The sweep file, when known.
        file: Option<String>,
        /// The scenario's error (naming the scenario file).
        source: Boxed<ScenarioError>,
    },
    /// A `[set]` override or a `[[vary]]` entry whose field path cannot be set.
    #[error("{}{}{source}", In(file), Field(field))]
    Path {
        /// The sweep file, when known.
        file: Option<String>,
        /// The sweep field (`set.plant.a_cbi`, `vary #1 (plant.a_cbi)`; empty for a draw).
        field: String,
        /// Why the path cannot be set.
        source: Boxed<FieldError>,
    },
    /// The base scenario with the `[set]` overrides does not parse.
    #[error(
        "{}{field}: the base scenario with the [set] overrides does not parse: {source}",
        In(file)
    )]
    OverridesParse {
        /// The sweep file, when known.
        file: Option<String>,
        /// The override blamed (`set.<path>`, `output_dt`, or `set`).
        field: String,
        /// The scenario's error.
        source: Boxed<ScenarioError>,
    },
    /// The base scenario with the `[set]` overrides is invalid.
    #[error(
        "{}{field}: the base scenario with the overrides is invalid: {}: {}",
        In(file),
        source.field,
        source.message
    )]
    OverridesInvalid {
        /// The sweep file, when known.
        file: Option<String>,
        /// The override blamed (`set.<path>`, `output_dt`, or `set`).
        field: String,
        /// The scenario's error.
        source: Boxed<ScenarioError>,
    },
    /// The scenario of a draw is invalid (e.g. a drawn |a_cbi| ≥ 1).
    #[error("{source}")]
    Draw {
        /// The run index.
        index: usize,
        /// The scenario's error.
        source: Boxed<ScenarioError>,
    },
    /// A run failed.
    #[error("run failed: {source}")]
    Run {
        /// The run index.
        index: usize,
        /// The run's error.
        source: Boxed<crate::pipeline::PipelineError>,
    },
    /// A run panicked (a bug; the sweep goes on).
    #[error("run panicked: {message}")]
    Panic {
        /// The run index.
        index: usize,
        /// The panic message.
        message: String,
    },
    /// The worker threads could not be started.
    #[error("cannot start {threads} threads: {source}")]
    Threads {
        /// Threads asked for.
        threads: usize,
        /// rayon's error.
        source: rayon::ThreadPoolBuildError,
    },
    /// A record whose number of drawn values does not match the sweep.
    #[error("run {index}: {got} drawn values, the sweep has {fields} fields")]
    Values {
        /// The run index.
        index: usize,
        /// Values in the record.
        got: usize,
        /// Fields of the sweep.
        fields: usize,
    },
    /// A record whose numbers of metrics and claims do not match the sweep.
    #[error("run {index}: {metrics} metrics and {claims} claims, the sweep has {want_metrics} and {want_claims}")]
    Columns {
        /// The run index.
        index: usize,
        /// Metrics in the record.
        metrics: usize,
        /// Claims in the record.
        claims: usize,
        /// Metrics of the sweep.
        want_metrics: usize,
        /// Claims of the sweep.
        want_claims: usize,
    },
    /// Records given to an output out of index order.
    #[error("run {index} arrives after run {after}: records must come in index order")]
    Order {
        /// The record's index.
        index: usize,
        /// The index of the record before it.
        after: usize,
    },
    /// `sweep.json` is not valid JSON of the manifest's schema.
    #[error("{label}: sweep.json is malformed: {source}")]
    ManifestJson {
        /// The folder, or the label of an in-memory output.
        label: String,
        /// The JSON error.
        source: serde_json::Error,
    },
    /// `sweep.json` is missing from a folder.
    #[error("{}: cannot read sweep.json ({source}); is this a sweep output folder?", folder.display())]
    NoManifest {
        /// The folder.
        folder: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Shard outputs that do not fit together, or an output that is not one of a sweep: the
    /// folder or label when there is one, and what differs or is missing.
    #[error("{}{message}", In(label))]
    Shard {
        /// The shard's folder or label.
        label: Option<String>,
        /// What differs or is missing.
        message: String,
    },
    /// A shard's output folder that is not a complete dzctl output (its `manifest.json`).
    #[error("{folder}: {source}")]
    Unfinished {
        /// The folder.
        folder: String,
        /// What its manifest says or lacks.
        #[source]
        source: Boxed<crate::outdir::ManifestError>,
    },
    /// A file of an output (`runs.csv`, `sweep.json`, …) that could not be read or written.
    #[error(transparent)]
    Table(#[from] TableError),
    /// A file of a shard output (a folder, or an output in memory) that is malformed: the
    /// output named first.
    #[error("{label}: {source}")]
    Output {
        /// The folder, or the label of an in-memory output.
        label: String,
        /// The error.
        source: TableError,
    },
    /// An output folder could not be prepared or committed.
    #[error(transparent)]
    OutDir(#[from] OutDirError),
    /// The histograms could not be drawn.
    #[error(transparent)]
    Plot(#[from] dzctl_plot::PlotError),
    /// A run's time series could not be written.
    #[error("{source}")]
    Trace {
        /// The run index.
        index: usize,
        /// Why (naming the file).
        #[source]
        source: Boxed<crate::record::TraceError>,
    },
}

/// A file of an output folder that could not be read or written, or that is malformed:
/// `runs.csv`, `sweep.json`, `summary.json`, `summary.md`, a spill file of the summary.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TableError {
    /// A file or folder could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path (or the label of an in-memory output).
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A JSON file (`sweep.json`, `summary.json`) could not be written.
    #[error("{}: {source}", path.display())]
    Json {
        /// The path.
        path: PathBuf,
        /// The JSON error.
        source: serde_json::Error,
    },
    /// `runs.csv` could not be read or written.
    #[error("{label}: {source}")]
    Csv {
        /// The path of the file, or the label of an in-memory output.
        label: String,
        /// The CSV error (its position names the row).
        source: csv::Error,
    },
    /// The header of `runs.csv` is not the one of its `sweep.json`.
    #[error(
        "{label}: the header does not match sweep.json (expected {} columns: {})",
        expected.len(),
        expected.join(",")
    )]
    Header {
        /// The path of the file, or the label of an in-memory output.
        label: String,
        /// The header of the manifest.
        expected: Vec<String>,
    },
    /// A cell of `runs.csv` that does not parse.
    #[error("{label}: line {line}, column {column}: `{value}` is not {expected}")]
    Cell {
        /// The path of the file, or the label of an in-memory output.
        label: String,
        /// The line (the header is line 1).
        line: usize,
        /// The column name.
        column: String,
        /// The cell.
        value: String,
        /// What it should be (`a number`, `a seed`, `0 or 1`, …).
        expected: &'static str,
    },
    /// A field of `sweep.json` out of its bounds.
    #[error("sweep.json: {field}: {message}")]
    Manifest {
        /// The field (`runs`, `shard.k`, `fields`, …).
        field: &'static str,
        /// What is wrong, with the value.
        message: String,
    },
}

impl TableError {
    /// Whether the file is malformed (rather than unreadable or unwritable).
    #[must_use]
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            TableError::Header { .. } | TableError::Cell { .. } | TableError::Manifest { .. }
        )
    }

    /// The path or label of the file, if the error names one.
    #[must_use]
    pub fn file(&self) -> Option<String> {
        match self {
            TableError::Io { path, .. } | TableError::Json { path, .. } => {
                Some(path.display().to_string())
            }
            TableError::Csv { label, .. }
            | TableError::Header { label, .. }
            | TableError::Cell { label, .. } => Some(label.clone()),
            _ => None,
        }
    }

    /// The same error in the output `label` (a folder or a label).
    pub(crate) fn within(self, label: impl Into<String>) -> SweepError {
        SweepError::Output {
            label: label.into(),
            source: self,
        }
    }
}

/// `line N: ` or nothing.
struct Line(Option<usize>);

impl fmt::Display for Line {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(n) => write!(f, "line {n}: "),
            None => Ok(()),
        }
    }
}

impl From<ScenarioError> for SweepError {
    /// A sweep read with the scenario reader (a value tree): the same file, field and message.
    fn from(e: ScenarioError) -> Self {
        SweepError::Spec {
            file: e.file,
            field: e.field,
            message: e.message,
        }
    }
}

impl SweepError {
    /// A [`SweepError::Spec`] without a file.
    pub(crate) fn spec(field: impl Into<String>, message: impl Into<String>) -> Self {
        SweepError::Spec {
            file: None,
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error with the sweep file named, where the variant names one.
    #[must_use]
    pub fn with_file(mut self, name: &str) -> Self {
        match &mut self {
            SweepError::Spec { file, .. }
            | SweepError::Syntax { file, .. }
            | SweepError::Base { file, .. }
            | SweepError::Path { file, .. }
            | SweepError::OverridesParse { file, .. }
            | SweepError::OverridesInvalid { file, .. } => *file = Some(name.to_string()),
            _ => {}
        }
        self
    }

    /// Whether this is a rejected input (a sweep file, a shard spec, a shard output that is
    /// malformed or does not fit) rather than a run, file or folder that failed.
    #[must_use]
    pub fn is_input(&self) -> bool {
        match self {
            SweepError::Spec { .. }
            | SweepError::Read { .. }
            | SweepError::Syntax { .. }
            | SweepError::Base { .. }
            | SweepError::Path { .. }
            | SweepError::OverridesParse { .. }
            | SweepError::OverridesInvalid { .. }
            | SweepError::ManifestJson { .. }
            | SweepError::NoManifest { .. }
            | SweepError::Shard { .. }
            | SweepError::Unfinished { .. }
            | SweepError::Output { .. } => true,
            SweepError::Table(t) => t.is_input(),
            _ => false,
        }
    }

    /// The file, folder or label the error names first, if any.
    #[must_use]
    pub fn file(&self) -> Option<String> {
        match self {
            SweepError::Spec { file, .. }
            | SweepError::Syntax { file, .. }
            | SweepError::Base { file, .. }
            | SweepError::Path { file, .. }
            | SweepError::OverridesParse { file, .. }
            | SweepError::OverridesInvalid { file, .. } => file.clone(),
            SweepError::Shard { label, .. } => label.clone(),
            SweepError::Unfinished { folder, .. } => Some(folder.clone()),
            SweepError::Read { file, .. } => Some(file.clone()),
            SweepError::Output { label, .. } | SweepError::ManifestJson { label, .. } => {
                Some(label.clone())
            }
            SweepError::Table(t) => t.file(),
            SweepError::NoManifest { folder, .. } => Some(folder.display().to_string()),
            _ => None,
        }
    }

    /// The sweep field the error is about (dotted, like `vary #1 (plant.a_cbi)`), or empty.
    #[must_use]
    pub fn field(&self) -> String {
        match self {
            SweepError::Spec { field, .. }
            | SweepError::Path { field, .. }
            | SweepError::OverridesParse { field, .. }
            | SweepError::OverridesInvalid { field, .. } => field.clone(),
            SweepError::Base { .. } => "base".into(),
            _ => String::new(),
        }
    }

    /// What is wrong: the one line without the file and the field named first.
    #[must_use]
    pub fn message(&self) -> String {
        let line = self.to_string();
        let mut rest = line.as_str();
        if let Some(file) = self.file() {
            rest = rest.strip_prefix(&format!("{file}: ")).unwrap_or(rest);
        }
        let field = self.field();
        if !field.is_empty() {
            rest = rest.strip_prefix(&format!("{field}: ")).unwrap_or(rest);
        }
        rest.to_string()
    }
}

//! Output folders: `runs.csv`, `sweep.json` (the manifest), `summary.json`, `summary.md`,
//! `histograms.{png,svg}`; reading them back and merging shards.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::stream::{SummaryBuilder, DEFAULT_BUDGET};
use super::summary::{render_summary_histograms, to_markdown, Summary};
use super::{Outcome, RunRecord, Shard, Sweep, SweepError, TableError, MAX_RUNS, METRICS};
use crate::outdir::{OutputDir, OutputManifest, Provenance};

/// The files of an output folder (histograms only when plots are written; `manifest.json` is
/// written last, by [`OutputDir::commit`]).
pub const OUTPUT_FILES: [&str; 7] = [
    "manifest.json",
    "runs.csv",
    "sweep.json",
    "summary.json",
    "summary.md",
    "histograms.png",
    "histograms.svg",
];

/// Format version of `sweep.json`.
const FORMAT: u32 = 1;

/// What an output folder holds: which sweep, which shard, and the columns of `runs.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Format version.
    pub format: u32,
    /// Sweep name.
    pub name: String,
    /// Sweep description.
    pub description: String,
    /// The sweep file as given on the command line (informative).
    pub sweep_file: Option<String>,
    /// Sweep fingerprint ([`Sweep::fingerprint`]).
    pub fingerprint: String,
    /// Master seed.
    pub seed: u64,
    /// Runs of the whole sweep.
    pub runs: usize,
    /// The shard in this folder (None: all runs).
    pub shard: Option<Shard>,
    /// Varied fields (columns of `runs.csv`).
    pub fields: Vec<String>,
    /// Metrics (columns of `runs.csv`).
    pub metrics: Vec<String>,
    /// Claims (`holds_<id>` columns of `runs.csv`).
    pub claims: Vec<String>,
    /// The base scenario's controller (`simulation.controller`).
    #[serde(default = "paper_controller")]
    pub controller: String,
    /// The claims of Theorems 1–2 apply to that controller (it has the paper's signals); when
    /// not, every `holds_<id>` cell is 0 and the summary says "not applicable".
    #[serde(default = "claims_apply_default")]
    pub claims_apply: bool,
    /// Version of dzctl-sim that ran it.
    pub version: String,
}

fn paper_controller() -> String {
    "paper".into()
}

fn claims_apply_default() -> bool {
    true
}

impl Manifest {
    /// The manifest of `sweep` (or one shard of it).
    #[must_use]
    pub fn new(sweep: &Sweep, shard: Option<Shard>) -> Self {
        Self {
            format: FORMAT,
            name: sweep.name.clone(),
            description: sweep.description.clone(),
            sweep_file: sweep.file.as_ref().map(|p| p.display().to_string()),
            fingerprint: sweep.fingerprint.clone(),
            seed: sweep.seed,
            runs: sweep.runs,
            shard,
            fields: sweep.fields(),
            metrics: METRICS.iter().map(|d| d.name.to_string()).collect(),
            claims: sweep.claim_ids.clone(),
            controller: sweep.base.simulation().controller.as_str().to_string(),
            claims_apply: crate::controller::build(&sweep.base, sweep.base.simulation().controller)
                .is_ok_and(|c| c.has_paper_signals()),
            version: env!("CARGO_PKG_VERSION").to_string(),
        }
    }

    /// The header of `runs.csv`.
    #[must_use]
    pub fn columns(&self) -> Vec<String> {
        let mut c = vec!["index".to_string(), "seed".to_string()];
        c.extend(self.fields.iter().cloned());
        c.extend(self.metrics.iter().cloned());
        c.extend(self.claims.iter().map(|id| format!("holds_{id}")));
        c.push("claims_held".into());
        c.push("error".into());
        c
    }
}

/// A number as text that parses back to the same bits (shortest round-trip form).
fn num(v: f64) -> String {
    if v == 0.0 || (v.abs() >= 1e-4 && v.abs() < 1e9) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// An I/O error on `path`.
fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> TableError + '_ {
    move |source| TableError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A JSON error writing `path`.
fn json_err(path: &Path) -> impl FnOnce(serde_json::Error) -> TableError + '_ {
    move |source| TableError::Json {
        path: path.to_path_buf(),
        source,
    }
}

/// A CSV error on the file or output `label`.
fn csv_err(label: &str) -> impl FnOnce(csv::Error) -> TableError + '_ {
    move |source| TableError::Csv {
        label: label.to_string(),
        source,
    }
}

/// Writes `runs.csv` row by row, to a file or (with [`RunsWriter::from_writer`]) any writer.
pub struct RunsWriter<W: std::io::Write = std::io::BufWriter<std::fs::File>> {
    /// Names the destination in errors.
    label: String,
    w: csv::Writer<W>,
    extra: usize,
    rec: Vec<String>,
}

impl RunsWriter {
    /// Creates `path` and writes the header of manifest `m`.
    ///
    /// # Errors
    /// [`TableError::Io`] naming the path.
    pub fn create(path: &Path, m: &Manifest) -> Result<Self, TableError> {
        let f = std::fs::File::create(path).map_err(io_err(path))?;
        RunsWriter::from_writer(std::io::BufWriter::new(f), &path.display().to_string(), m)
    }
}

impl<W: std::io::Write> RunsWriter<W> {
    /// Writes the header of manifest `m` to `w`; `label` names it in errors.
    ///
    /// # Errors
    /// [`TableError::Csv`] naming `label`.
    pub fn from_writer(w: W, label: &str, m: &Manifest) -> Result<Self, TableError> {
        let mut w = csv::Writer::from_writer(w);
        w.write_record(m.columns()).map_err(csv_err(label))?;
        Ok(Self {
            label: label.to_string(),
            w,
            extra: m.metrics.len() + m.claims.len() + 1,
            rec: Vec::new(),
        })
    }

    /// Writes one row.
    ///
    /// # Errors
    /// [`TableError::Csv`] naming the destination.
    pub fn push(&mut self, r: &RunRecord) -> Result<(), TableError> {
        let rec = &mut self.rec;
        rec.clear();
        rec.push(r.index.to_string());
        rec.push(r.seed.to_string());
        rec.extend(r.values.iter().map(|v| num(*v)));
        match &r.outcome {
            Outcome::Ok { metrics, holds } => {
                rec.extend(metrics.iter().map(|v| num(*v)));
                rec.extend(holds.iter().map(|&h| if h { "1" } else { "0" }.to_string()));
                rec.push(holds.iter().filter(|&&h| h).count().to_string());
                rec.push(String::new());
            }
            Outcome::Failed(e) => {
                rec.extend((0..self.extra).map(|_| String::new()));
                rec.push(e.replace(['\n', '\r'], " "));
            }
        }
        self.w.write_record(&*rec).map_err(csv_err(&self.label))
    }

    /// Flushes the file.
    ///
    /// # Errors
    /// [`TableError::Io`] naming the destination.
    pub fn finish(self) -> Result<(), TableError> {
        self.into_inner().map(drop)
    }

    /// Flushes and returns the writer.
    ///
    /// # Errors
    /// [`TableError::Io`] naming the destination.
    pub fn into_inner(self) -> Result<W, TableError> {
        let label = self.label;
        self.w.into_inner().map_err(|e| TableError::Io {
            path: PathBuf::from(label),
            source: e.into_error(),
        })
    }
}

/// `runs.csv` as text, byte for byte what [`write_runs_csv`] writes.
#[must_use]
pub fn runs_csv_string(m: &Manifest, records: &[RunRecord]) -> String {
    let write = || -> Result<Vec<u8>, TableError> {
        let mut w = RunsWriter::from_writer(Vec::new(), "runs.csv", m)?;
        for r in records {
            w.push(r)?;
        }
        w.into_inner()
    };
    // Writing to memory cannot fail, and every cell is valid UTF-8.
    String::from_utf8_lossy(&write().unwrap_or_default()).into_owned()
}

/// `sweep.json` as text, byte for byte what [`write_outputs`] writes.
#[must_use]
pub fn manifest_json_string(m: &Manifest) -> String {
    serde_json::to_string_pretty(m).unwrap_or_default() + "\n"
}

/// Writes `runs.csv`.
///
/// # Errors
/// [`TableError::Io`] or [`TableError::Csv`] naming the path.
pub fn write_runs_csv(path: &Path, m: &Manifest, records: &[RunRecord]) -> Result<(), TableError> {
    let mut w = RunsWriter::create(path, m)?;
    for r in records {
        w.push(r)?;
    }
    w.finish()
}

/// Reads `runs.csv` row by row, from a file or (with [`RunsReader::from_reader`]) any reader.
pub struct RunsReader<R: std::io::Read = std::fs::File> {
    /// Names the source in errors.
    label: String,
    r: csv::Reader<R>,
    cols: Vec<String>,
    nf: usize,
    nm: usize,
    nc: usize,
    line: usize,
    rec: csv::StringRecord,
}

impl RunsReader {
    /// Opens `path` and checks its header against manifest `m`.
    ///
    /// # Errors
    /// I/O errors or a header that does not match, naming the path.
    pub fn open(path: &Path, m: &Manifest) -> Result<Self, TableError> {
        let f = std::fs::File::open(path).map_err(io_err(path))?;
        RunsReader::from_reader(f, &path.display().to_string(), m)
    }
}

impl<R: std::io::Read> RunsReader<R> {
    /// Reads the header from `r` and checks it against manifest `m`; `label` names the source
    /// in errors.
    ///
    /// # Errors
    /// I/O errors or a header that does not match, naming `label`.
    pub fn from_reader(r: R, label: &str, m: &Manifest) -> Result<Self, TableError> {
        let mut r = csv::Reader::from_reader(r);
        let header: Vec<String> = r
            .headers()
            .map_err(csv_err(label))?
            .iter()
            .map(str::to_string)
            .collect();
        let cols = m.columns();
        if header != cols {
            return Err(TableError::Header {
                label: label.to_string(),
                expected: cols,
            });
        }
        Ok(Self {
            label: label.to_string(),
            r,
            cols,
            nf: m.fields.len(),
            nm: m.metrics.len(),
            nc: m.claims.len(),
            line: 1,
            rec: csv::StringRecord::new(),
        })
    }

    /// The line of the row last read (the header is line 1).
    #[must_use]
    pub fn line(&self) -> usize {
        self.line
    }

    /// The next row, `None` at the end.
    ///
    /// # Errors
    /// A malformed row, naming the path, line and column.
    pub fn next_record(&mut self) -> Result<Option<RunRecord>, TableError> {
        let more = self
            .r
            .read_record(&mut self.rec)
            .map_err(csv_err(&self.label))?;
        if !more {
            return Ok(None);
        }
        self.line += 1;
        let (rec, cols, line, path) = (&self.rec, &self.cols, self.line, &self.label);
        let (nf, nm, nc) = (self.nf, self.nm, self.nc);
        let cell = |j: usize| rec.get(j).unwrap_or("");
        let bad = |j: usize, expected: &'static str| TableError::Cell {
            label: path.clone(),
            line,
            column: cols[j].clone(),
            value: cell(j).to_string(),
            expected,
        };
        let f = |j: usize| cell(j).parse::<f64>().map_err(|_| bad(j, "a number"));
        let index: usize = cell(0).parse().map_err(|_| bad(0, "a run index"))?;
        let seed: u64 = cell(1).parse().map_err(|_| bad(1, "a seed"))?;
        let values = (2..2 + nf).map(f).collect::<Result<Vec<_>, _>>()?;
        let err_col = 2 + nf + nm + nc + 1;
        let error = cell(err_col);
        let outcome = if error.is_empty() {
            let metrics = (2 + nf..2 + nf + nm)
                .map(f)
                .collect::<Result<Vec<_>, _>>()?;
            let holds = (2 + nf + nm..2 + nf + nm + nc)
                .map(|j| match cell(j) {
                    "1" => Ok(true),
                    "0" => Ok(false),
                    _ => Err(bad(j, "0 or 1")),
                })
                .collect::<Result<Vec<_>, _>>()?;
            Outcome::Ok { metrics, holds }
        } else {
            Outcome::Failed(error.to_string())
        };
        Ok(Some(RunRecord {
            index,
            seed,
            values,
            outcome,
        }))
    }
}

/// Reads `runs.csv` written for manifest `m`.
///
/// # Errors
/// I/O errors, a header that does not match the manifest, or a malformed cell, naming the
/// path, line and column.
pub fn read_runs_csv(path: &Path, m: &Manifest) -> Result<Vec<RunRecord>, TableError> {
    let mut r = RunsReader::open(path, m)?;
    let mut out = Vec::new();
    while let Some(rec) = r.next_record()? {
        out.push(rec);
    }
    Ok(out)
}

/// Writes a sweep's output files into a folder as the records arrive, in bounded memory:
/// `runs.csv` row by row, the summary through a bounded [`SummaryBuilder`] (spilling into
/// `<dir>/.spill/`), then `sweep.json`, `summary.json`, `summary.md` and the histograms.
pub struct OutputWriter {
    dir: PathBuf,
    manifest: Manifest,
    runs: RunsWriter,
    summary: SummaryBuilder,
    last: Option<usize>,
}

impl OutputWriter {
    /// Starts writing into `dir` (which must exist).
    ///
    /// # Errors
    /// [`TableError::Io`] naming the path.
    pub fn create(dir: &Path, m: &Manifest) -> Result<Self, SweepError> {
        Self::with_budget(dir, m, DEFAULT_BUDGET)
    }

    /// [`OutputWriter::create`] holding at most `budget` summary values in memory.
    ///
    /// # Errors
    /// [`TableError::Io`] naming the path.
    pub fn with_budget(dir: &Path, m: &Manifest, budget: usize) -> Result<Self, SweepError> {
        Ok(Self {
            dir: dir.to_path_buf(),
            manifest: m.clone(),
            runs: RunsWriter::create(&dir.join("runs.csv"), m)?,
            summary: SummaryBuilder::bounded(m, &dir.join(".spill"), budget),
            last: None,
        })
    }

    /// Values the summary holds in memory now.
    #[must_use]
    pub fn resident_values(&self) -> usize {
        self.summary.resident_values()
    }

    /// Adds the next record; records must come in increasing index order.
    ///
    /// # Errors
    /// An index out of order, or I/O errors.
    pub fn push(&mut self, r: &RunRecord) -> Result<(), SweepError> {
        if let Some(after) = self.last.filter(|&l| r.index <= l) {
            return Err(SweepError::Order {
                index: r.index,
                after,
            });
        }
        self.last = Some(r.index);
        self.runs.push(r)?;
        self.summary.push(r)
    }

    /// Writes the remaining files; returns the summary and the files written.
    ///
    /// # Errors
    /// I/O and rendering errors, naming the path.
    pub fn finish(self, plots: bool) -> Result<(Summary, Vec<PathBuf>), SweepError> {
        let dir = &self.dir;
        let m = &self.manifest;
        self.runs.finish()?;
        let mut files = vec![dir.join("runs.csv")];
        let p = dir.join("sweep.json");
        let text = serde_json::to_string_pretty(m).map_err(json_err(&p))?;
        std::fs::write(&p, text + "\n").map_err(io_err(&p))?;
        files.push(p);
        let built = self.summary.finish()?;
        let sm = built.summary;
        let p = dir.join("summary.json");
        let text = serde_json::to_string_pretty(&sm).map_err(json_err(&p))?;
        std::fs::write(&p, text + "\n").map_err(io_err(&p))?;
        files.push(p);
        let p = dir.join("summary.md");
        std::fs::write(&p, to_markdown(&sm)).map_err(io_err(&p))?;
        files.push(p);
        if plots {
            files.extend(render_summary_histograms(&sm, &built.histograms, dir)?);
        }
        Ok((sm, files))
    }
}

/// Writes every output file of `records` into the output folder `dir`, atomically (an
/// [`OutputDir`]: written aside, renamed into place with `manifest.json`): `runs.csv`,
/// `sweep.json`, `summary.json`, `summary.md`, and with `plots` `histograms.png` and `.svg`.
/// Records are written in index order. Returns the paths in `dir`.
///
/// # Errors
/// I/O and rendering errors, naming the path.
pub fn write_outputs(
    dir: &Path,
    m: &Manifest,
    records: &[RunRecord],
    plots: bool,
) -> Result<(Summary, Vec<PathBuf>), SweepError> {
    let od = OutputDir::begin(dir)?;
    let mut recs: Vec<&RunRecord> = records.iter().collect();
    recs.sort_by_key(|r| r.index);
    let mut w = OutputWriter::create(od.path(), m)?;
    for r in recs {
        w.push(r)?;
    }
    let (sm, files) = w.finish(plots)?;
    od.commit(&Provenance {
        command: "sweep".into(),
        ..Provenance::default()
    })?;
    let files = files
        .iter()
        .filter_map(|p| p.file_name().map(|n| dir.join(n)))
        .collect();
    Ok((sm, files))
}

fn folder_err(dir: &Path, message: impl Into<String>) -> SweepError {
    label_err(&dir.display().to_string(), message)
}

/// `e` about the output folder `dir`.
fn within(dir: &Path, e: TableError) -> SweepError {
    e.within(dir.display().to_string())
}

fn label_err(label: &str, message: impl Into<String>) -> SweepError {
    SweepError::Shard {
        label: Some(label.to_string()),
        message: message.into(),
    }
}

/// Largest `sweep.json` read (bytes).
const MAX_MANIFEST_BYTES: u64 = 1 << 24;

/// Most varied fields or claims a manifest may list.
const MAX_COLUMNS: usize = 10_000;

impl Manifest {
    /// Checks every field against its bounds and the others, before anything is allocated from
    /// it: `runs` in 1..=[`MAX_RUNS`], a shard with 1 ≤ K ≤ N ≤ [`MAX_RUNS`], field and claim
    /// lists of at most 10,000 distinct names, the metrics of this dzctl.
    ///
    /// # Errors
    /// [`TableError::Manifest`] with the field and the value (`sweep.json: <field>: …`).
    pub fn validate(&self) -> Result<(), TableError> {
        let bad =
            |field: &'static str, message: String| Err(TableError::Manifest { field, message });
        if self.runs == 0 || self.runs as u64 > MAX_RUNS {
            return bad("runs", format!("{} is outside 1..={MAX_RUNS}", self.runs));
        }
        if let Some(s) = self.shard {
            if s.n == 0 || s.n as u64 > MAX_RUNS {
                return bad("shard.n", format!("{} is outside 1..={MAX_RUNS}", s.n));
            }
            if s.k == 0 || s.k > s.n {
                return bad(
                    "shard.k",
                    format!("{} is outside 1..={} (shard.n)", s.k, s.n),
                );
            }
        }
        for (what, list) in [("fields", &self.fields), ("claims", &self.claims)] {
            if list.len() > MAX_COLUMNS {
                return bad(
                    what,
                    format!("{} entries, at most {MAX_COLUMNS}", list.len()),
                );
            }
            let mut seen = std::collections::BTreeSet::new();
            for f in list {
                if f.is_empty() || f.len() > 200 || f.chars().any(char::is_control) {
                    return bad(what, format!("`{f}` is not a column name"));
                }
                if !seen.insert(f) {
                    return bad(what, format!("`{f}` appears twice"));
                }
            }
        }
        let ours: Vec<&str> = METRICS.iter().map(|d| d.name).collect();
        if self.metrics != ours {
            return bad(
                "metrics",
                format!(
                    "{:?} are not the metrics of this dzctl ({})",
                    self.metrics,
                    ours.join(", ")
                ),
            );
        }
        Ok(())
    }
}

/// Reads and validates the manifest of an output folder (and its `manifest.json`, which must
/// say complete and match the files' sizes).
///
/// # Errors
/// A missing, oversized, malformed or out-of-bounds `sweep.json`, or an incomplete folder.
pub fn read_manifest(dir: &Path) -> Result<Manifest, SweepError> {
    OutputManifest::verify(dir).map_err(|e| SweepError::Unfinished {
        folder: dir.display().to_string(),
        source: super::Boxed::new(e),
    })?;
    let mp = dir.join("sweep.json");
    let no_manifest = |source| SweepError::NoManifest {
        folder: dir.to_path_buf(),
        source,
    };
    let size = std::fs::metadata(&mp)
        .map(|m| m.len())
        .map_err(no_manifest)?;
    if size > MAX_MANIFEST_BYTES {
        return Err(folder_err(
            dir,
            format!("sweep.json has {size} bytes, at most {MAX_MANIFEST_BYTES}"),
        ));
    }
    let text = std::fs::read_to_string(&mp).map_err(no_manifest)?;
    parse_manifest(&dir.display().to_string(), &text)
}

/// The manifest in `text` (a `sweep.json`), checked: format and [`Manifest::validate`].
fn parse_manifest(label: &str, text: &str) -> Result<Manifest, SweepError> {
    let m: Manifest = serde_json::from_str(text).map_err(|source| SweepError::ManifestJson {
        label: label.to_string(),
        source,
    })?;
    if m.format != FORMAT {
        return Err(label_err(
            label,
            format!(
                "sweep.json has format {}, this dzctl reads format {FORMAT}",
                m.format
            ),
        ));
    }
    m.validate().map_err(|e| e.within(label))?;
    Ok(m)
}

/// Reads an output held in memory: the texts of its `sweep.json` and `runs.csv` (as
/// [`manifest_json_string`] and [`runs_csv_string`] give them), checked as [`read_output`]
/// checks a folder (without `manifest.json`, which belongs to folders). `label` names the
/// output in errors, like the folder does.
///
/// # Errors
/// A malformed manifest or `runs.csv`.
pub fn parse_output(
    label: &str,
    manifest_json: &str,
    runs_csv: &str,
) -> Result<(Manifest, Vec<RunRecord>), SweepError> {
    if manifest_json.len() as u64 > MAX_MANIFEST_BYTES {
        return Err(label_err(
            label,
            format!(
                "sweep.json has {} bytes, at most {MAX_MANIFEST_BYTES}",
                manifest_json.len()
            ),
        ));
    }
    let m = parse_manifest(label, manifest_json)?;
    let mut r = RunsReader::from_reader(runs_csv.as_bytes(), &format!("{label}/runs.csv"), &m)
        .map_err(|e| e.within(label))?;
    let mut recs = Vec::new();
    while let Some(rec) = r.next_record().map_err(|e| e.within(label))? {
        if recs.len() >= m.runs {
            return Err(label_err(
                label,
                format!("runs.csv holds more rows than the sweep's {} runs", m.runs),
            ));
        }
        recs.push(rec);
    }
    Ok((m, recs))
}

/// Reads the manifest and the runs of an output folder.
///
/// # Errors
/// A missing or malformed `sweep.json` or `runs.csv`.
pub fn read_output(dir: &Path) -> Result<(Manifest, Vec<RunRecord>), SweepError> {
    let m = read_manifest(dir)?;
    let recs = read_runs_csv(&dir.join("runs.csv"), &m).map_err(|e| within(dir, e))?;
    Ok((m, recs))
}

fn list(v: &[usize], total: usize) -> String {
    let shown: Vec<String> = v.iter().take(10).map(ToString::to_string).collect();
    if total > shown.len() {
        format!("{}, … ({total} in all)", shown.join(", "))
    } else {
        shown.join(", ")
    }
}

/// Why streaming a merge stopped: the shards (an input) or the destination (an output).
#[derive(Debug, thiserror::Error)]
pub enum MergeFailure {
    /// A shard folder is invalid (exit code 2).
    #[error(transparent)]
    Input(SweepError),
    /// The records could not be written (exit code 1).
    #[error(transparent)]
    Output(SweepError),
}

/// Shard folders checked against each other, ready to be streamed in index order.
pub struct MergePlan {
    manifest: Manifest,
    /// By shard K − 1: the folder and its manifest.
    shards: Vec<(PathBuf, Manifest)>,
}

/// Checks shard output folders for a merge: the same sweep (fingerprint, seed, runs,
/// columns, version), the same N, disjoint and complete. Nothing is allocated from a
/// manifest's numbers before they are validated.
///
/// # Errors
/// A [`SweepError`] naming the folder and what differs or is missing.
pub fn merge_plan(dirs: &[PathBuf]) -> Result<MergePlan, SweepError> {
    let mut parts: Vec<(String, Manifest)> = Vec::new();
    for d in dirs {
        parts.push((d.display().to_string(), read_manifest(d)?));
    }
    let (manifest, order) = check_shards(&parts)?;
    let shards = order
        .into_iter()
        .map(|i| (dirs[i].clone(), parts[i].1.clone()))
        .collect();
    Ok(MergePlan { manifest, shards })
}

/// Checks shard manifests, each named by a label, for a merge (see [`merge_plan`]): the merged
/// manifest and the parts' positions in shard order.
fn check_shards(parts: &[(String, Manifest)]) -> Result<(Manifest, Vec<usize>), SweepError> {
    let Some((first_dir, m0)) = parts.first() else {
        return Err(label_err("sweep-merge", "no shard folders given"));
    };
    let m0 = m0.clone();
    for (d, m) in &parts[1..] {
        let differs = |what: &str, a: &dyn std::fmt::Debug, b: &dyn std::fmt::Debug| {
            label_err(
                d,
                format!(
                    "not a shard of the same sweep as {first_dir}: {what} is {b:?} here, {a:?} \
                     there"
                ),
            )
        };
        if m.fingerprint != m0.fingerprint {
            return Err(differs(
                "the fingerprint (sweep file or base scenario changed)",
                &m0.fingerprint,
                &m.fingerprint,
            ));
        }
        if m.seed != m0.seed {
            return Err(differs("seed", &m0.seed, &m.seed));
        }
        if m.runs != m0.runs {
            return Err(differs("runs", &m0.runs, &m.runs));
        }
        if m.fields != m0.fields || m.metrics != m0.metrics || m.claims != m0.claims {
            return Err(differs(
                "the columns of runs.csv",
                &m0.columns(),
                &m.columns(),
            ));
        }
        if m.version != m0.version {
            return Err(differs("the dzctl version", &m0.version, &m.version));
        }
    }
    let shard_of = |m: &Manifest| m.shard.unwrap_or(Shard { k: 1, n: 1 });
    let n = shard_of(&m0).n;
    let mut by_k: BTreeMap<usize, usize> = BTreeMap::new();
    for (i, (d, m)) in parts.iter().enumerate() {
        let s = shard_of(m);
        if s.n != n {
            return Err(label_err(
                d,
                format!(
                    "holds shard {s}, but {first_dir} holds shard {} (of {n}); all shards must \
                     split the sweep the same way",
                    shard_of(&m0)
                ),
            ));
        }
        if let Some(other) = by_k.insert(s.k, i) {
            return Err(label_err(
                d,
                format!("shard {s} is given twice (also {})", parts[other].0),
            ));
        }
    }
    if by_k.len() < n {
        // by_k has at most dirs.len() entries: this walks at most dirs.len() + 10 values of k.
        let missing: Vec<String> = (1..=n)
            .filter(|k| !by_k.contains_key(k))
            .take(10)
            .map(|k| format!("{k}/{n}"))
            .collect();
        let count = n - by_k.len();
        let more = if count > missing.len() {
            format!(", … ({count} in all)")
        } else {
            String::new()
        };
        return Err(SweepError::Shard {
            label: None,
            message: format!(
                "incomplete sweep `{}`: missing shard{} {}{more} (run each missing shard \
                 K of N, then merge again)",
                m0.name,
                if count > 1 { "s" } else { "" },
                missing.join(", ")
            ),
        });
    }
    Ok((
        Manifest {
            shard: None,
            sweep_file: m0.sweep_file.clone(),
            ..m0
        },
        by_k.into_values().collect(),
    ))
}

impl MergePlan {
    /// The manifest of the merged sweep.
    #[must_use]
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// Streams the records of all shards in index order into `each` (one row of each shard
    /// in memory at a time). Each shard's `runs.csv` must hold exactly its runs, in index
    /// order, as `dzctl sweep` writes them.
    ///
    /// # Errors
    /// [`MergeFailure::Input`] for a shard whose rows are missing, extra or out of order;
    /// [`MergeFailure::Output`] for an error of `each`.
    pub fn for_each(
        &self,
        each: &mut dyn FnMut(RunRecord) -> Result<(), SweepError>,
    ) -> Result<(), MergeFailure> {
        let n = self.shards.len();
        let runs = self.manifest.runs;
        let mut readers = Vec::with_capacity(n);
        for (d, m) in &self.shards {
            let r = RunsReader::open(&d.join("runs.csv"), m)
                .map_err(|e| MergeFailure::Input(within(d, e)))?;
            readers.push(r);
        }
        let shard_name = |k: usize| Shard { k: k + 1, n };
        let missing_from = |k: usize, i: usize| {
            let miss: Vec<usize> = (i..runs).step_by(n).take(10).collect();
            let total = (runs - i).div_ceil(n);
            let expected = Shard { k: k + 1, n }.indices(runs).count();
            MergeFailure::Input(folder_err(
                &self.shards[k].0,
                format!(
                    "runs.csv of shard {} holds {} rows, the shard has {expected} runs; missing \
                     runs {}",
                    shard_name(k),
                    expected - total,
                    list(&miss, total)
                ),
            ))
        };
        for i in 0..runs {
            let k = i % n;
            let r = &mut readers[k];
            let rec = r
                .next_record()
                .map_err(|e| MergeFailure::Input(within(&self.shards[k].0, e)))?;
            let Some(rec) = rec else {
                return Err(missing_from(k, i));
            };
            if rec.index != i {
                let what = if rec.index < i || rec.index % n != k {
                    "which is out of order or does not belong to it"
                } else {
                    "so earlier runs are missing"
                };
                return Err(MergeFailure::Input(folder_err(
                    &self.shards[k].0,
                    format!(
                        "runs.csv of shard {}, line {}: run {}, expected run {i} ({what}; rows \
                         must be the shard's runs in index order)",
                        shard_name(k),
                        r.line(),
                        rec.index
                    ),
                )));
            }
            each(rec).map_err(MergeFailure::Output)?;
        }
        for (k, r) in readers.iter_mut().enumerate() {
            match r.next_record() {
                Ok(None) => {}
                Ok(Some(extra)) => {
                    return Err(MergeFailure::Input(folder_err(
                        &self.shards[k].0,
                        format!(
                            "runs.csv of shard {}, line {}: run {} does not belong to it (the \
                             shard's runs are done)",
                            shard_name(k),
                            r.line(),
                            extra.index
                        ),
                    )))
                }
                Err(e) => return Err(MergeFailure::Input(within(&self.shards[k].0, e))),
            }
        }
        Ok(())
    }
}

/// Merges shard output folders into the records of the whole sweep (in memory; the CLI streams
/// with [`merge_plan`] and [`MergePlan::for_each`] instead).
///
/// # Errors
/// A [`SweepError`] naming the folder and what differs or is missing.
pub fn merge(dirs: &[PathBuf]) -> Result<(Manifest, Vec<RunRecord>), SweepError> {
    let plan = merge_plan(dirs)?;
    let mut all = Vec::new();
    plan.for_each(&mut |r| {
        all.push(r);
        Ok(())
    })
    .map_err(|e| match e {
        MergeFailure::Input(e) => e,
        // `each` above cannot fail
        MergeFailure::Output(e) => e,
    })?;
    Ok((plan.manifest, all))
}

/// A shard output held in memory, with the label that names it in errors.
pub type LabelledOutput = (String, (Manifest, Vec<RunRecord>));

/// Merges shard outputs held in memory (each with a label naming it in errors: a folder, a
/// task), with the checks and the result of [`merge`]: the same sweep, every shard once, each
/// holding exactly its runs in index order.
///
/// # Errors
/// A [`SweepError`] naming the output and what differs or is missing.
pub fn merge_outputs(parts: Vec<LabelledOutput>) -> Result<(Manifest, Vec<RunRecord>), SweepError> {
    let heads: Vec<(String, Manifest)> = parts
        .iter()
        .map(|(l, (m, _))| (l.clone(), m.clone()))
        .collect();
    let (manifest, order) = check_shards(&heads)?;
    let n = order.len();
    let runs = manifest.runs;
    let mut parts: Vec<Option<LabelledOutput>> = parts.into_iter().map(Some).collect();
    let mut shards: Vec<(String, std::vec::IntoIter<RunRecord>)> = Vec::with_capacity(n);
    for (k, i) in order.into_iter().enumerate() {
        let Some((label, (_, recs))) = parts[i].take() else {
            return Err(label_err("sweep-merge", "a shard is listed twice"));
        };
        let expected = Shard { k: k + 1, n }.indices(runs).count();
        if recs.len() != expected {
            return Err(label_err(
                &label,
                format!(
                    "runs.csv of shard {} holds {} rows, the shard has {expected} runs",
                    Shard { k: k + 1, n },
                    recs.len()
                ),
            ));
        }
        shards.push((label, recs.into_iter()));
    }
    let mut all = Vec::with_capacity(runs);
    for i in 0..runs {
        let (label, it) = &mut shards[i % n];
        match it.next() {
            Some(rec) if rec.index == i => all.push(rec),
            Some(rec) => {
                return Err(label_err(
                    label,
                    format!(
                        "runs.csv of shard {}: run {}, expected run {i} (rows must be the \
                         shard's runs in index order)",
                        Shard { k: i % n + 1, n },
                        rec.index
                    ),
                ))
            }
            None => {
                return Err(label_err(
                    label,
                    format!(
                        "runs.csv of shard {}: run {i} is missing",
                        Shard { k: i % n + 1, n }
                    ),
                ))
            }
        }
    }
    Ok((manifest, all))
}

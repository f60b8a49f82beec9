//! Output folders: `runs.csv`, `sweep.json` (the manifest), `summary.json`, `summary.md`,
//! `histograms.{png,svg}`; reading them back and merging shards.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::summary::{histograms, summarize, to_markdown, Summary};
use super::{Outcome, RunRecord, Shard, Sweep, SweepError, METRICS};

/// The files of an output folder (histograms only when plots are written).
pub const OUTPUT_FILES: [&str; 6] = [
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
    /// Version of dzctl-sim that ran it.
    pub version: String,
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

fn io_err(path: &Path, e: &dyn std::fmt::Display) -> String {
    format!("{}: {e}", path.display())
}

/// Writes `runs.csv`.
///
/// # Errors
/// I/O errors, as text naming the path.
pub fn write_runs_csv(path: &Path, m: &Manifest, records: &[RunRecord]) -> Result<(), String> {
    let w = csv::Writer::from_path(path).map_err(|e| io_err(path, &e))?;
    write_runs(w, m, records).map_err(|e| io_err(path, &e))
}

/// `runs.csv` as text, byte for byte what [`write_runs_csv`] writes.
#[must_use]
pub fn runs_csv_string(m: &Manifest, records: &[RunRecord]) -> String {
    let mut buf = Vec::new();
    // Writing to memory cannot fail, and every cell is valid UTF-8.
    let _ = write_runs(csv::Writer::from_writer(&mut buf), m, records);
    String::from_utf8_lossy(&buf).into_owned()
}

/// `sweep.json` as text, byte for byte what [`write_outputs`] writes.
#[must_use]
pub fn manifest_json_string(m: &Manifest) -> String {
    serde_json::to_string_pretty(m).unwrap_or_default() + "\n"
}

fn write_runs<W: std::io::Write>(
    mut w: csv::Writer<W>,
    m: &Manifest,
    records: &[RunRecord],
) -> Result<(), csv::Error> {
    w.write_record(m.columns())?;
    let mut rec: Vec<String> = Vec::new();
    for r in records {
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
                rec.extend((0..m.metrics.len() + m.claims.len() + 1).map(|_| String::new()));
                rec.push(e.replace(['\n', '\r'], " "));
            }
        }
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}

/// Reads `runs.csv` written for manifest `m`.
///
/// # Errors
/// I/O errors, a header that does not match the manifest, or a malformed cell, naming the
/// path, line and column.
pub fn read_runs_csv(path: &Path, m: &Manifest) -> Result<Vec<RunRecord>, String> {
    let r = csv::Reader::from_path(path).map_err(|e| io_err(path, &e))?;
    read_runs(r, &path.display().to_string(), m)
}

fn read_runs<R: std::io::Read>(
    mut r: csv::Reader<R>,
    label: &str,
    m: &Manifest,
) -> Result<Vec<RunRecord>, String> {
    let path = label;
    let io_err = |_: &str, e: &dyn std::fmt::Display| format!("{label}: {e}");
    let header: Vec<String> = r
        .headers()
        .map_err(|e| io_err(path, &e))?
        .iter()
        .map(str::to_string)
        .collect();
    let cols = m.columns();
    if header != cols {
        return Err(format!(
            "{path}: the header does not match sweep.json (expected {} columns: {})",
            cols.len(),
            cols.join(",")
        ));
    }
    let nf = m.fields.len();
    let nm = m.metrics.len();
    let nc = m.claims.len();
    let mut out = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| io_err(path, &e))?;
        let line = i + 2;
        let cell = |j: usize| rec.get(j).unwrap_or("");
        let bad = |j: usize, what: &str| {
            format!(
                "{path}: line {line}, column {}: `{}` is not {what}",
                cols[j],
                cell(j)
            )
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
        out.push(RunRecord {
            index,
            seed,
            values,
            outcome,
        });
    }
    Ok(out)
}

/// Writes every output file into `dir` (created if needed): `runs.csv`, `sweep.json`,
/// `summary.json`, `summary.md`, and with `plots` `histograms.png` and `.svg`. Records are
/// written in index order.
///
/// # Errors
/// I/O and rendering errors, as text naming the path.
pub fn write_outputs(
    dir: &Path,
    m: &Manifest,
    records: &[RunRecord],
    plots: bool,
) -> Result<(Summary, Vec<PathBuf>), String> {
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, &e))?;
    let mut recs = records.to_vec();
    recs.sort_by_key(|r| r.index);
    let mut files = Vec::new();
    let p = dir.join("runs.csv");
    write_runs_csv(&p, m, &recs)?;
    files.push(p);
    let p = dir.join("sweep.json");
    let text = serde_json::to_string_pretty(m).map_err(|e| io_err(&p, &e))?;
    std::fs::write(&p, text + "\n").map_err(|e| io_err(&p, &e))?;
    files.push(p);
    let sm = summarize(m, &recs);
    let p = dir.join("summary.json");
    let text = serde_json::to_string_pretty(&sm).map_err(|e| io_err(&p, &e))?;
    std::fs::write(&p, text + "\n").map_err(|e| io_err(&p, &e))?;
    files.push(p);
    let p = dir.join("summary.md");
    std::fs::write(&p, to_markdown(&sm)).map_err(|e| io_err(&p, &e))?;
    files.push(p);
    if plots {
        files.extend(histograms(&sm, m, &recs, dir).map_err(|e| e.to_string())?);
    }
    Ok((sm, files))
}

fn folder_err(dir: &Path, message: impl Into<String>) -> SweepError {
    label_err(&dir.display().to_string(), message)
}

fn label_err(label: &str, message: impl Into<String>) -> SweepError {
    SweepError {
        file: Some(label.to_string()),
        field: String::new(),
        message: message.into(),
    }
}

/// Reads the manifest and the runs of an output folder.
///
/// # Errors
/// A missing or malformed `sweep.json` or `runs.csv`.
pub fn read_output(dir: &Path) -> Result<(Manifest, Vec<RunRecord>), SweepError> {
    let mp = dir.join("sweep.json");
    let text = std::fs::read_to_string(&mp).map_err(|e| {
        folder_err(
            dir,
            format!("cannot read sweep.json ({e}); is this a sweep output folder?"),
        )
    })?;
    let m = parse_manifest(&dir.display().to_string(), &text)?;
    let recs = read_runs_csv(&dir.join("runs.csv"), &m).map_err(|e| folder_err(dir, e))?;
    Ok((m, recs))
}

fn parse_manifest(label: &str, text: &str) -> Result<Manifest, SweepError> {
    let m: Manifest = serde_json::from_str(text)
        .map_err(|e| label_err(label, format!("sweep.json is malformed: {e}")))?;
    if m.format != FORMAT {
        return Err(label_err(
            label,
            format!(
                "sweep.json has format {}, this dzctl reads format {FORMAT}",
                m.format
            ),
        ));
    }
    Ok(m)
}

/// Reads an output held in memory: the texts of its `sweep.json` and `runs.csv` (as
/// [`manifest_json_string`] and [`runs_csv_string`] give them), checked as [`read_output`]
/// checks a folder. `label` names the output in errors (like the folder does).
///
/// # Errors
/// A malformed manifest or `runs.csv`.
pub fn parse_output(
    label: &str,
    manifest_json: &str,
    runs_csv: &str,
) -> Result<(Manifest, Vec<RunRecord>), SweepError> {
    let m = parse_manifest(label, manifest_json)?;
    let r = csv::Reader::from_reader(runs_csv.as_bytes());
    let recs = read_runs(r, &format!("{label}/runs.csv"), &m).map_err(|e| label_err(label, e))?;
    Ok((m, recs))
}

fn list(v: &[usize]) -> String {
    let shown: Vec<String> = v.iter().take(10).map(ToString::to_string).collect();
    if v.len() > 10 {
        format!("{}, … ({} in all)", shown.join(", "), v.len())
    } else {
        shown.join(", ")
    }
}

/// Merges shard output folders into the records of the whole sweep. The shards must come from
/// the same sweep (fingerprint, seed, runs, columns, version), use the same N, and be disjoint
/// and complete; each must hold exactly its runs.
///
/// # Errors
/// A [`SweepError`] naming the folder and what differs or is missing.
pub fn merge(dirs: &[PathBuf]) -> Result<(Manifest, Vec<RunRecord>), SweepError> {
    let mut parts = Vec::new();
    for d in dirs {
        parts.push((d.display().to_string(), read_output(d)?));
    }
    merge_outputs(parts)
}

/// Merges shard outputs held in memory, each with a label that names it in errors (a folder, a
/// task), with exactly the checks and the result of [`merge`].
///
/// # Errors
/// A [`SweepError`] naming the output and what differs or is missing.
pub fn merge_outputs(
    parts: Vec<(String, (Manifest, Vec<RunRecord>))>,
) -> Result<(Manifest, Vec<RunRecord>), SweepError> {
    let Some((first_dir, _)) = parts.first() else {
        return Err(label_err("sweep-merge", "no shard folders given"));
    };
    let first_dir = first_dir.clone();
    let m0 = parts[0].1 .0.clone();
    for (d, (m, _)) in &parts[1..] {
        let differs = |what: &str, a: &dyn std::fmt::Debug, b: &dyn std::fmt::Debug| {
            label_err(
                d,
                format!(
                    "not a shard of the same sweep as {}: {what} is {b:?} here, {a:?} there",
                    first_dir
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
    let mut by_k: BTreeMap<usize, &String> = BTreeMap::new();
    for (d, (m, _)) in &parts {
        let s = shard_of(m);
        if s.n != n {
            return Err(label_err(
                d,
                format!(
                    "holds shard {s}, but {} holds shard {} (of {n}); all shards must split the \
                     sweep the same way",
                    first_dir,
                    shard_of(&m0)
                ),
            ));
        }
        if let Some(other) = by_k.insert(s.k, d) {
            return Err(label_err(
                d,
                format!("shard {s} is given twice (also {})", other),
            ));
        }
    }
    let missing: Vec<String> = (1..=n)
        .filter(|k| !by_k.contains_key(k))
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(SweepError {
            file: None,
            field: String::new(),
            message: format!(
                "incomplete sweep `{}`: missing shard{} {} (run `dzctl sweep <file> --shard K/N` \
                 for each)",
                m0.name,
                if missing.len() > 1 { "s" } else { "" },
                missing.join(", ")
            ),
        });
    }
    let mut all = Vec::with_capacity(m0.runs);
    for (d, (m, recs)) in parts {
        let s = shard_of(&m);
        let expected: Vec<usize> = s.indices(m.runs).collect();
        let mut got: Vec<usize> = recs.iter().map(|r| r.index).collect();
        got.sort_unstable();
        if got != expected {
            let missing: Vec<usize> = expected
                .iter()
                .filter(|i| got.binary_search(i).is_err())
                .copied()
                .collect();
            let extra: Vec<usize> = got
                .iter()
                .filter(|i| expected.binary_search(i).is_err())
                .copied()
                .collect();
            let mut dup = got.clone();
            dup.dedup();
            let mut msg = format!(
                "runs.csv of shard {s} holds {} rows, the shard has {} runs",
                got.len(),
                expected.len()
            );
            if !missing.is_empty() {
                msg.push_str(&format!("; missing runs {}", list(&missing)));
            }
            if !extra.is_empty() {
                msg.push_str(&format!("; runs {} do not belong to it", list(&extra)));
            }
            if dup.len() != got.len() {
                msg.push_str("; some runs appear twice");
            }
            return Err(label_err(&d, msg));
        }
        all.extend(recs);
    }
    all.sort_by_key(|r| r.index);
    Ok((
        Manifest {
            shard: None,
            sweep_file: m0.sweep_file.clone(),
            ..m0
        },
        all,
    ))
}

//! Quantile summaries of a sweep's runs, as JSON, Markdown and histograms.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::stream::{Built, SummaryBuilder};
use super::table::Manifest;
use super::{RunRecord, Shard, METRICS};
use dzctl_plot::{render_binned_histograms, BinnedHistogram, PlotError};

/// Order statistics of one column.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Finite values.
    pub count: usize,
    /// Non-finite values (left out of everything else).
    pub nonfinite: usize,
    /// Mean.
    pub mean: Option<f64>,
    /// Sample standard deviation (n − 1); None below 2 values.
    pub std: Option<f64>,
    /// Minimum.
    pub min: Option<f64>,
    /// 5 % quantile.
    pub p5: Option<f64>,
    /// 25 % quantile.
    pub p25: Option<f64>,
    /// Median.
    pub p50: Option<f64>,
    /// 75 % quantile.
    pub p75: Option<f64>,
    /// 95 % quantile.
    pub p95: Option<f64>,
    /// Maximum.
    pub max: Option<f64>,
}

/// Quantile `p` of sorted values, by linear interpolation between order statistics
/// (Hyndman & Fan type 7, numpy's default): `h = (n − 1)p`, between `x[⌊h⌋]` and `x[⌊h⌋+1]`.
///
/// # Panics
/// On an empty slice.
#[must_use]
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    assert!(!sorted.is_empty(), "quantile of no values");
    quantile_by(sorted.len(), p, |i| sorted[i])
}

/// The ranks [`quantile`] reads for `p` among `n > 0` values: `(⌊h⌋, min(⌊h⌋ + 1, n − 1))`
/// with `h = (n − 1)p`.
pub(super) fn quantile_ranks(n: usize, p: f64) -> (usize, usize) {
    let h = (n - 1) as f64 * p;
    let lo = h.floor() as usize;
    (lo, (lo + 1).min(n - 1))
}

/// [`quantile`] with the order statistic of rank i given by `at(i)` (type 7, as there).
fn quantile_by(n: usize, p: f64, at: impl Fn(usize) -> f64) -> f64 {
    let h = (n - 1) as f64 * p;
    let (lo, hi) = quantile_ranks(n, p);
    let w = h - lo as f64;
    if w == 0.0 {
        at(lo)
    } else {
        at(lo) + w * (at(hi) - at(lo))
    }
}

/// The quantile levels of [`Stats`].
pub(super) const LEVELS: [f64; 5] = [0.05, 0.25, 0.5, 0.75, 0.95];

/// The statistics of `values`. They depend only on the multiset of values: the mean and
/// standard deviation are summed over the sorted values, so the order of the runs does not
/// matter.
#[must_use]
pub fn stats(values: impl IntoIterator<Item = f64>) -> Stats {
    let mut nonfinite = 0usize;
    let mut v: Vec<f64> = values
        .into_iter()
        .filter(|x| {
            let f = x.is_finite();
            if !f {
                nonfinite += 1;
            }
            f
        })
        .collect();
    v.sort_by(f64::total_cmp);
    stats_of_sorted(&v, nonfinite)
}

fn empty_stats(nonfinite: usize) -> Stats {
    Stats {
        count: 0,
        nonfinite,
        mean: None,
        std: None,
        min: None,
        p5: None,
        p25: None,
        p50: None,
        p75: None,
        p95: None,
        max: None,
    }
}

/// [`stats`] of finite values already sorted by [`f64::total_cmp`].
pub(super) fn stats_of_sorted(v: &[f64], nonfinite: usize) -> Stats {
    let n = v.len();
    if n == 0 {
        return empty_stats(nonfinite);
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    let std = (n > 1).then(|| {
        let ss: f64 = v.iter().map(|x| (x - mean) * (x - mean)).sum();
        (ss / (n - 1) as f64).sqrt()
    });
    let q = |p| Some(quantile(v, p));
    Stats {
        count: n,
        nonfinite,
        mean: Some(mean),
        std,
        min: Some(v[0]),
        p5: q(LEVELS[0]),
        p25: q(LEVELS[1]),
        p50: q(LEVELS[2]),
        p75: q(LEVELS[3]),
        p95: q(LEVELS[4]),
        max: Some(v[n - 1]),
    }
}

/// Statistics of a named column.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NamedStats {
    /// Column name (a metric, or a varied field).
    pub name: String,
    /// What it is.
    pub description: String,
    /// The numbers.
    #[serde(flatten)]
    pub stats: Stats,
}

/// How often a claim held.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClaimRate {
    /// Claim identifier (`all`: every claim held in the run).
    pub id: String,
    /// Runs where it held.
    pub held: usize,
    /// Runs that finished.
    pub of: usize,
    /// `held / of` (None when no run finished).
    pub fraction: Option<f64>,
}

/// A failed run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// Run index.
    pub index: usize,
    /// Why.
    pub error: String,
}

/// Most failed runs listed in a summary.
pub(super) const MAX_FAILURES_LISTED: usize = 20;

/// The summary of a sweep, or of one shard of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Sweep name.
    pub name: String,
    /// Sweep description.
    pub description: String,
    /// Sweep fingerprint.
    pub fingerprint: String,
    /// Master seed.
    pub seed: u64,
    /// Runs of the whole sweep.
    pub runs: usize,
    /// The shard summarised (None: the whole sweep).
    pub shard: Option<Shard>,
    /// Runs in this summary.
    pub runs_in_summary: usize,
    /// Runs that finished.
    pub ok: usize,
    /// Runs that failed (invalid draw or failed run).
    pub failed: usize,
    /// The drawn values, over all runs of the summary.
    pub parameters: Vec<NamedStats>,
    /// The metrics, over the runs that finished.
    pub metrics: Vec<NamedStats>,
    /// The base scenario's controller.
    #[serde(default = "paper_controller")]
    pub controller: String,
    /// The claims apply to it (else [`Summary::claims`] counts nothing and says so).
    #[serde(default = "claims_apply_default")]
    pub claims_apply: bool,
    /// How often each claim held, over the runs that finished.
    pub claims: Vec<ClaimRate>,
    /// The first failed runs, by index.
    pub failures: Vec<Failure>,
    /// Failed runs not listed.
    pub failures_not_listed: usize,
}

pub(super) fn metric_description(name: &str) -> String {
    METRICS
        .iter()
        .find(|d| d.name == name)
        .map(|d| d.description.to_string())
        .unwrap_or_default()
}

/// Summarises records (in any order) of the sweep described by `manifest`, in memory; for
/// runs that do not fit, push them through a bounded [`SummaryBuilder`] instead (same numbers).
#[must_use]
pub fn summarize(manifest: &Manifest, records: &[RunRecord]) -> Summary {
    built(manifest, records).summary
}

#[expect(
    clippy::panic,
    reason = "summarize's callers pass the records of the sweep they executed; a mismatch is a bug"
)]
fn built(manifest: &Manifest, records: &[RunRecord]) -> Built {
    let mut b = SummaryBuilder::in_memory(manifest);
    for r in records {
        if let Err(e) = b.push(r) {
            panic!("record does not match the manifest: {e}");
        }
    }
    match b.finish() {
        Ok(x) => x,
        Err(e) => panic!("in-memory summary cannot fail: {e}"),
    }
}

fn g(v: Option<f64>) -> String {
    match v {
        None => "–".into(),
        Some(0.0) => "0".into(),
        Some(v) if v.abs() >= 1e-3 && v.abs() < 1e4 => format!("{v:.4}"),
        Some(v) => format!("{v:.3e}"),
    }
}

fn stats_table(s: &mut String, title: &str, rows: &[NamedStats]) {
    let _ = writeln!(s, "## {title}\n");
    let _ = writeln!(
        s,
        "| {} | count | mean | std | min | p5 | p25 | p50 | p75 | p95 | max |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        if title == "Drawn values" { "field" } else { "metric" }
    );
    for r in rows {
        let st = &r.stats;
        let count = if st.nonfinite > 0 {
            format!("{} (+{} non-finite)", st.count, st.nonfinite)
        } else {
            st.count.to_string()
        };
        let _ = writeln!(
            s,
            "| `{}` | {count} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.name,
            g(st.mean),
            g(st.std),
            g(st.min),
            g(st.p5),
            g(st.p25),
            g(st.p50),
            g(st.p75),
            g(st.p95),
            g(st.max)
        );
    }
    let _ = writeln!(s);
}

fn paper_controller() -> String {
    "paper".into()
}

fn claims_apply_default() -> bool {
    true
}

/// The summary as Markdown.
#[must_use]
pub fn to_markdown(sm: &Summary) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Sweep summary: {}\n", sm.name);
    if !sm.description.is_empty() {
        let _ = writeln!(s, "{}\n", sm.description);
    }
    let scope = match sm.shard {
        Some(sh) => format!(
            "shard {sh} ({} of the {} runs)",
            sm.runs_in_summary, sm.runs
        ),
        None => format!("all {} runs", sm.runs),
    };
    let _ = writeln!(
        s,
        "Seed {}, fingerprint `{}`; {scope}: {} finished, {} failed.\n",
        sm.seed, sm.fingerprint, sm.ok, sm.failed
    );
    let _ = writeln!(
        s,
        "Quantiles interpolate linearly between order statistics (type 7); std is the sample \
         standard deviation. Metrics are over the runs that finished.\n"
    );
    if !sm.claims_apply {
        let _ = writeln!(
            s,
            "## Claims\n\nNot applicable: the runs' controller is `{}`, and the claims of \
             Theorems 1–2 are about the paper's controller (their `holds_*` cells in `runs.csv` \
             are 0). The metrics of the paper's observer and adaptation (e1, x̄1, θ̂, x1 − y_d) \
             are not measured with it: NaN, counted as non-finite below.\n",
            sm.controller
        );
    } else {
        let _ = writeln!(
            s,
            "## Claims\n\n| claim | held in | fraction |\n|---|---:|---:|"
        );
    }
    for c in sm.claims.iter().filter(|_| sm.claims_apply) {
        let _ = writeln!(
            s,
            "| `{}` | {} of {} | {} |",
            c.id,
            c.held,
            c.of,
            c.fraction
                .map_or("–".into(), |f| format!("{:.2}%", 100.0 * f))
        );
    }
    let _ = writeln!(s);
    stats_table(&mut s, "Metrics", &sm.metrics);
    if !sm.parameters.is_empty() {
        stats_table(&mut s, "Drawn values", &sm.parameters);
    }
    if sm.failed > 0 {
        let _ = writeln!(s, "## Failed runs\n");
        for f in &sm.failures {
            let _ = writeln!(s, "- run {}: {}", f.index, f.error);
        }
        if sm.failures_not_listed > 0 {
            let _ = writeln!(
                s,
                "- … and {} more (see `runs.csv`)",
                sm.failures_not_listed
            );
        }
        let _ = writeln!(s);
    }
    s
}

/// Writes `histograms.png` and `histograms.svg` into `dir`: one histogram per metric (finished
/// runs) and per varied field (all runs), with the median marked.
///
/// # Errors
/// A [`PlotError`] from rendering.
pub fn histograms(
    sm: &Summary,
    manifest: &Manifest,
    records: &[RunRecord],
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    render_summary_histograms(sm, &built(manifest, records).histograms, dir)
}

/// Writes `histograms.png` and `histograms.svg` of counted histograms (from
/// [`SummaryBuilder::finish`]) into `dir`.
///
/// # Errors
/// A [`PlotError`] from rendering.
pub fn render_summary_histograms(
    sm: &Summary,
    hists: &[BinnedHistogram],
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let title = match sm.shard {
        Some(sh) => format!(
            "sweep {}: shard {sh}, {} runs ({} failed)",
            sm.name, sm.runs_in_summary, sm.failed
        ),
        None => format!("sweep {}: {} runs ({} failed)", sm.name, sm.runs, sm.failed),
    };
    let columns = 4;
    let rows = hists.len().div_ceil(columns) as u32;
    let size = (1600, (60 + 300 * rows).min(16_000));
    let mut files = Vec::new();
    for ext in ["png", "svg"] {
        let p = dir.join(format!("histograms.{ext}"));
        render_binned_histograms(&title, hists, columns, &p, size)?;
        files.push(p);
    }
    Ok(files)
}

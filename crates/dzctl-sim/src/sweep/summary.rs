//! Quantile summaries of a sweep's runs, as JSON, Markdown and histograms.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::table::Manifest;
use super::{Outcome, RunRecord, Shard, METRICS};
use dzctl_plot::{render_histograms, Histogram, PlotError, VLine};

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
    let n = sorted.len();
    assert!(n > 0, "quantile of no values");
    let h = (n - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    let w = h - lo as f64;
    if w == 0.0 {
        sorted[lo]
    } else {
        sorted[lo] + w * (sorted[hi] - sorted[lo])
    }
}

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
    let n = v.len();
    if n == 0 {
        return Stats {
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
        };
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    let std = (n > 1).then(|| {
        let ss: f64 = v.iter().map(|x| (x - mean) * (x - mean)).sum();
        (ss / (n - 1) as f64).sqrt()
    });
    let q = |p| Some(quantile(&v, p));
    Stats {
        count: n,
        nonfinite,
        mean: Some(mean),
        std,
        min: Some(v[0]),
        p5: q(0.05),
        p25: q(0.25),
        p50: q(0.5),
        p75: q(0.75),
        p95: q(0.95),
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
const MAX_FAILURES_LISTED: usize = 20;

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
    /// How often each claim held, over the runs that finished.
    pub claims: Vec<ClaimRate>,
    /// The first failed runs, by index.
    pub failures: Vec<Failure>,
    /// Failed runs not listed.
    pub failures_not_listed: usize,
}

fn metric_description(name: &str) -> String {
    METRICS
        .iter()
        .find(|d| d.name == name)
        .map(|d| d.description.to_string())
        .unwrap_or_default()
}

/// Summarises records (in any order) of the sweep described by `manifest`.
#[must_use]
pub fn summarize(manifest: &Manifest, records: &[RunRecord]) -> Summary {
    let mut recs: Vec<&RunRecord> = records.iter().collect();
    recs.sort_by_key(|r| r.index);
    let ok: Vec<(&Vec<f64>, &Vec<bool>)> = recs
        .iter()
        .filter_map(|r| match &r.outcome {
            Outcome::Ok { metrics, holds } => Some((metrics, holds)),
            Outcome::Failed(_) => None,
        })
        .collect();
    let failures_all: Vec<Failure> = recs
        .iter()
        .filter_map(|r| match &r.outcome {
            Outcome::Failed(e) => Some(Failure {
                index: r.index,
                error: e.clone(),
            }),
            Outcome::Ok { .. } => None,
        })
        .collect();
    let parameters = manifest
        .fields
        .iter()
        .enumerate()
        .map(|(j, f)| NamedStats {
            name: f.clone(),
            description: "drawn value".into(),
            stats: stats(recs.iter().map(|r| r.values[j])),
        })
        .collect();
    let metrics = manifest
        .metrics
        .iter()
        .enumerate()
        .map(|(j, name)| NamedStats {
            name: name.clone(),
            description: metric_description(name),
            stats: stats(ok.iter().map(|(m, _)| m[j])),
        })
        .collect();
    let rate = |id: String, held: usize| ClaimRate {
        id,
        held,
        of: ok.len(),
        fraction: (!ok.is_empty()).then(|| held as f64 / ok.len() as f64),
    };
    let mut claims: Vec<ClaimRate> = manifest
        .claims
        .iter()
        .enumerate()
        .map(|(j, id)| rate(id.clone(), ok.iter().filter(|(_, h)| h[j]).count()))
        .collect();
    claims.push(rate(
        "all".into(),
        ok.iter().filter(|(_, h)| h.iter().all(|&b| b)).count(),
    ));
    let failed = failures_all.len();
    let failures: Vec<Failure> = failures_all.into_iter().take(MAX_FAILURES_LISTED).collect();
    Summary {
        name: manifest.name.clone(),
        description: manifest.description.clone(),
        fingerprint: manifest.fingerprint.clone(),
        seed: manifest.seed,
        runs: manifest.runs,
        shard: manifest.shard,
        runs_in_summary: recs.len(),
        ok: ok.len(),
        failed,
        failures_not_listed: failed - failures.len(),
        parameters,
        metrics,
        claims,
        failures,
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
    let _ = writeln!(
        s,
        "## Claims\n\n| claim | held in | fraction |\n|---|---:|---:|"
    );
    for c in &sm.claims {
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
    let mut hists = Vec::new();
    for (j, name) in manifest.metrics.iter().enumerate() {
        let values: Vec<f64> = records
            .iter()
            .filter_map(|r| match &r.outcome {
                Outcome::Ok { metrics, .. } => Some(metrics[j]),
                Outcome::Failed(_) => None,
            })
            .collect();
        hists.push(hist(
            name,
            &metric_description(name),
            values,
            sm.metrics.get(j),
        ));
    }
    for (j, name) in manifest.fields.iter().enumerate() {
        let values: Vec<f64> = records.iter().map(|r| r.values[j]).collect();
        hists.push(hist(
            &format!("drawn {name}"),
            "drawn value (all runs)",
            values,
            sm.parameters.get(j),
        ));
    }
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
        render_histograms(&title, &hists, columns, &p, size)?;
        files.push(p);
    }
    Ok(files)
}

fn hist(name: &str, x_label: &str, values: Vec<f64>, st: Option<&NamedStats>) -> Histogram {
    let markers = st
        .and_then(|s| s.stats.p50)
        .map(|m| {
            vec![VLine {
                x: m,
                label: "median".into(),
            }]
        })
        .unwrap_or_default();
    Histogram {
        title: name.to_string(),
        x_label: x_label.to_string(),
        values,
        bins: 0,
        markers,
    }
}

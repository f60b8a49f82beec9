//! The summary of a sweep computed as the runs stream past, in memory bounded independently of
//! the number of runs.
//!
//! Every column (a drawn field over all runs, a metric over the finished runs) is sorted
//! externally: values are kept in a buffer of at most `budget / columns` values; a full buffer
//! is sorted and appended to the column's spill file as one sorted segment. At the end the
//! segments are merged (a k-way merge reading 1024 values of each segment at a time), twice:
//! once for the sum (folded in sorted order, exactly as [`super::stats`] folds its sorted
//! vector), the minimum, maximum and the order statistics the quantiles need; once for the sum
//! of squared deviations and the histogram counts. A column that never filled its buffer is
//! summarised in memory by the same code as [`super::stats`]. Both give bit-identical numbers
//! (the test `streamed_summary_equals_the_in_memory_one` checks it for spilled columns), so
//! `summary.json` does not depend on the budget, the number of threads or the sharding.

use std::cmp::{Ordering, Reverse};
use std::collections::{BTreeMap, BinaryHeap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::summary::{
    metric_description, quantile_ranks, stats_of_sorted, ClaimRate, Failure, NamedStats, Stats,
    Summary, LEVELS, MAX_FAILURES_LISTED,
};
use super::table::Manifest;
use super::{Outcome, RunRecord, SweepError, TableError};
use dzctl_plot::{bin_of, hist_bins, BinnedHistogram, VLine};

/// Values held in memory by a [`SummaryBuilder`] over all its columns (16 MiB of `f64`).
pub const DEFAULT_BUDGET: usize = 1 << 21;

/// Values read per segment and refill during a merge.
const SEGMENT_BUFFER: usize = 1024;

/// A column's values, sorted externally.
#[derive(Debug)]
struct Column {
    buf: Vec<f64>,
    cap: usize,
    nonfinite: usize,
    spill_path: Option<PathBuf>,
    spill: Option<BufWriter<File>>,
    /// (first value index, length) of each sorted segment in the spill file.
    segments: Vec<(u64, u64)>,
    spilled: u64,
}

#[derive(PartialEq)]
struct Key(f64, usize);

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Key {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0).then(self.1.cmp(&other.1))
    }
}

fn read_at(f: &File, buf: &mut [u8], offset: u64) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileExt;
        f.read_exact_at(buf, offset)
    }
    #[cfg(windows)]
    {
        use std::os::windows::fs::FileExt;
        let mut done = 0;
        while done < buf.len() {
            let n = f.seek_read(&mut buf[done..], offset + done as u64)?;
            if n == 0 {
                return Err(std::io::ErrorKind::UnexpectedEof.into());
            }
            done += n;
        }
        Ok(())
    }
}

/// One segment being merged.
struct SegReader {
    next: u64,
    end: u64,
    buf: Vec<f64>,
    pos: usize,
}

impl SegReader {
    fn refill(&mut self, f: &File) -> std::io::Result<()> {
        let n = (self.end - self.next).min(SEGMENT_BUFFER as u64) as usize;
        let mut bytes = vec![0u8; n * 8];
        read_at(f, &mut bytes, self.next * 8)?;
        self.buf.clear();
        self.buf.extend(
            bytes
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))),
        );
        self.next += n as u64;
        self.pos = 0;
        Ok(())
    }

    fn pop(&mut self, f: &File) -> std::io::Result<Option<f64>> {
        if self.pos == self.buf.len() {
            if self.next == self.end {
                return Ok(None);
            }
            self.refill(f)?;
        }
        let v = self.buf[self.pos];
        self.pos += 1;
        Ok(Some(v))
    }
}

/// Calls `each` with every value of the segments in sorted order.
fn merge_segments(
    f: &File,
    segments: &[(u64, u64)],
    mut each: impl FnMut(f64),
) -> std::io::Result<()> {
    let mut readers: Vec<SegReader> = segments
        .iter()
        .map(|&(start, len)| SegReader {
            next: start,
            end: start + len,
            buf: Vec::new(),
            pos: 0,
        })
        .collect();
    let mut heap = BinaryHeap::with_capacity(readers.len());
    for (j, r) in readers.iter_mut().enumerate() {
        if let Some(v) = r.pop(f)? {
            heap.push(Reverse(Key(v, j)));
        }
    }
    while let Some(Reverse(Key(v, j))) = heap.pop() {
        each(v);
        if let Some(w) = readers[j].pop(f)? {
            heap.push(Reverse(Key(w, j)));
        }
    }
    Ok(())
}

/// A column's statistics and histogram counts.
struct ColumnResult {
    stats: Stats,
    extent: Option<(f64, f64)>,
    counts: Vec<usize>,
}

fn counts_of(sorted: impl Iterator<Item = f64>, n: usize, lo: f64, hi: f64) -> Vec<usize> {
    match hist_bins(lo, hi, n, 0) {
        None => Vec::new(),
        Some((blo, bhi, bins)) => {
            let mut c = vec![0usize; bins];
            for v in sorted {
                c[bin_of(v, blo, bhi, bins)] += 1;
            }
            c
        }
    }
}

impl Column {
    fn new(cap: usize, spill_path: Option<PathBuf>) -> Self {
        Self {
            buf: Vec::new(),
            cap,
            nonfinite: 0,
            spill_path,
            spill: None,
            segments: Vec::new(),
            spilled: 0,
        }
    }

    fn push(&mut self, v: f64) -> Result<(), TableError> {
        if !v.is_finite() {
            self.nonfinite += 1;
            return Ok(());
        }
        self.buf.push(v);
        if self.spill_path.is_some() && self.buf.len() >= self.cap {
            self.spill_buffer()?;
        }
        Ok(())
    }

    fn spill_buffer(&mut self) -> Result<(), TableError> {
        let Some(path) = &self.spill_path else {
            return Ok(());
        };
        if self.buf.is_empty() {
            return Ok(());
        }
        let err = |source| TableError::Io {
            path: path.clone(),
            source,
        };
        if self.spill.is_none() {
            self.spill = Some(BufWriter::new(File::create(path).map_err(err)?));
        }
        self.buf.sort_by(f64::total_cmp);
        if let Some(w) = self.spill.as_mut() {
            for v in &self.buf {
                w.write_all(&v.to_le_bytes()).map_err(err)?;
            }
        }
        let len = self.buf.len() as u64;
        self.segments.push((self.spilled, len));
        self.spilled += len;
        self.buf.clear();
        Ok(())
    }

    fn finish(mut self) -> Result<ColumnResult, TableError> {
        if self.segments.is_empty() {
            self.buf.sort_by(f64::total_cmp);
            let stats = stats_of_sorted(&self.buf, self.nonfinite);
            let extent = stats.min.zip(stats.max);
            let counts = extent.map_or_else(Vec::new, |(lo, hi)| {
                counts_of(self.buf.iter().copied(), self.buf.len(), lo, hi)
            });
            return Ok(ColumnResult {
                stats,
                extent,
                counts,
            });
        }
        self.spill_buffer()?;
        let path = self.spill_path.clone().unwrap_or_default();
        let err = |source| TableError::Io {
            path: path.clone(),
            source,
        };
        if let Some(mut w) = self.spill.take() {
            w.flush().map_err(err)?;
        }
        let f = File::open(&path).map_err(err)?;
        let n = self.spilled as usize;
        // Pass 1: sum in sorted order, extremes, the order statistics of the quantiles.
        let mut wanted: BTreeMap<usize, f64> = BTreeMap::new();
        for p in LEVELS {
            let (lo, hi) = quantile_ranks(n, p);
            wanted.insert(lo, f64::NAN);
            wanted.insert(hi, f64::NAN);
        }
        let (mut min, mut max) = (f64::NAN, f64::NAN);
        let mut rank = 0usize;
        let mut values = Vec::with_capacity(1);
        merge_segments(&f, &self.segments, |v| {
            if rank == 0 {
                min = v;
            }
            max = v;
            if let Some(slot) = wanted.get_mut(&rank) {
                *slot = v;
            }
            rank += 1;
            values.push(v);
            if values.len() == SEGMENT_BUFFER {
                let s: f64 = values.iter().sum();
                values.clear();
                values.push(s);
                // keep the running sum as the first element: `[s, v…]` folds the same as
                // the whole prefix, because a left fold only carries the running sum
            }
        })
        .map_err(err)?;
        // The left fold over the sorted values, continued over the rest.
        let sum: f64 = values.iter().sum();
        let mean = sum / n as f64;
        // Pass 2: squared deviations in sorted order, histogram counts.
        let bins = hist_bins(min, max, n, 0);
        let mut counts = vec![0usize; bins.map_or(0, |b| b.2)];
        let mut sq = Vec::with_capacity(1);
        merge_segments(&f, &self.segments, |v| {
            sq.push((v - mean) * (v - mean));
            if sq.len() == SEGMENT_BUFFER {
                let s: f64 = sq.iter().sum();
                sq.clear();
                sq.push(s);
            }
            if let Some((blo, bhi, b)) = bins {
                counts[bin_of(v, blo, bhi, b)] += 1;
            }
        })
        .map_err(err)?;
        drop(f);
        let _ = std::fs::remove_file(&path);
        let ss: f64 = sq.iter().sum();
        let q = |p: f64| {
            let h = (n - 1) as f64 * p;
            let (lo, hi) = quantile_ranks(n, p);
            let w = h - lo as f64;
            let (a, b) = (wanted[&lo], wanted[&hi]);
            Some(if w == 0.0 { a } else { a + w * (b - a) })
        };
        let stats = Stats {
            count: n,
            nonfinite: self.nonfinite,
            mean: Some(mean),
            std: (n > 1).then(|| (ss / (n - 1) as f64).sqrt()),
            min: Some(min),
            p5: q(LEVELS[0]),
            p25: q(LEVELS[1]),
            p50: q(LEVELS[2]),
            p75: q(LEVELS[3]),
            p95: q(LEVELS[4]),
            max: Some(max),
        };
        Ok(ColumnResult {
            stats,
            extent: Some((min, max)),
            counts,
        })
    }

    fn resident(&self) -> usize {
        self.buf.len()
    }
}

/// Builds a [`Summary`] (and the histogram counts) from records pushed one at a time.
#[derive(Debug)]
pub struct SummaryBuilder {
    manifest: Manifest,
    fields: Vec<Column>,
    metrics: Vec<Column>,
    held: Vec<usize>,
    all_held: usize,
    runs: usize,
    ok: usize,
    failed: usize,
    failures: Vec<Failure>,
    spill_dir: Option<PathBuf>,
}

/// What [`SummaryBuilder::finish`] gives.
#[derive(Debug)]
pub struct Built {
    /// The summary.
    pub summary: Summary,
    /// One histogram per metric, then per drawn field, medians marked.
    pub histograms: Vec<BinnedHistogram>,
}

impl SummaryBuilder {
    /// A builder that keeps every value in memory (for a known, small number of records).
    #[must_use]
    pub fn in_memory(manifest: &Manifest) -> Self {
        Self::build(manifest, None, usize::MAX)
    }

    /// A builder holding at most `budget` values in memory, spilling sorted segments to files in
    /// `spill_dir` (created if needed, and removed by [`SummaryBuilder::finish`] when empty).
    #[must_use]
    pub fn bounded(manifest: &Manifest, spill_dir: &Path, budget: usize) -> Self {
        Self::build(manifest, Some(spill_dir.to_path_buf()), budget)
    }

    fn build(manifest: &Manifest, spill_dir: Option<PathBuf>, budget: usize) -> Self {
        let ncol = (manifest.fields.len() + manifest.metrics.len()).max(1);
        let cap = (budget / ncol).max(1);
        let col = |kind: &str, j: usize| {
            Column::new(
                cap,
                spill_dir
                    .as_ref()
                    .map(|d| d.join(format!("{kind}-{j}.f64"))),
            )
        };
        Self {
            fields: (0..manifest.fields.len())
                .map(|j| col("field", j))
                .collect(),
            metrics: (0..manifest.metrics.len())
                .map(|j| col("metric", j))
                .collect(),
            held: vec![0; manifest.claims.len()],
            all_held: 0,
            runs: 0,
            ok: 0,
            failed: 0,
            failures: Vec::new(),
            manifest: manifest.clone(),
            spill_dir,
        }
    }

    /// Values held in memory now (at most the budget).
    #[must_use]
    pub fn resident_values(&self) -> usize {
        self.fields
            .iter()
            .chain(&self.metrics)
            .map(Column::resident)
            .sum()
    }

    /// Adds one record (in any order).
    ///
    /// # Errors
    /// A record whose shape does not match the manifest, or a spill file that cannot be
    /// written.
    pub fn push(&mut self, r: &RunRecord) -> Result<(), SweepError> {
        if self.runs == 0 {
            if let Some(d) = &self.spill_dir {
                std::fs::create_dir_all(d).map_err(|source| TableError::Io {
                    path: d.clone(),
                    source,
                })?;
            }
        }
        if r.values.len() != self.fields.len() {
            return Err(SweepError::Values {
                index: r.index,
                got: r.values.len(),
                fields: self.fields.len(),
            });
        }
        self.runs += 1;
        for (c, v) in self.fields.iter_mut().zip(&r.values) {
            c.push(*v)?;
        }
        match &r.outcome {
            Outcome::Ok { metrics, holds } => {
                if metrics.len() != self.metrics.len() || holds.len() != self.held.len() {
                    return Err(SweepError::Columns {
                        index: r.index,
                        metrics: metrics.len(),
                        claims: holds.len(),
                        want_metrics: self.metrics.len(),
                        want_claims: self.held.len(),
                    });
                }
                self.ok += 1;
                for (c, v) in self.metrics.iter_mut().zip(metrics) {
                    c.push(*v)?;
                }
                for (h, &b) in self.held.iter_mut().zip(holds) {
                    *h += usize::from(b);
                }
                self.all_held += usize::from(holds.iter().all(|&b| b));
            }
            Outcome::Failed(e) => {
                self.failed += 1;
                let f = Failure {
                    index: r.index,
                    error: e.clone(),
                };
                // keep the first failures by index, whatever the push order
                let at = self.failures.partition_point(|x| x.index < r.index);
                if at < MAX_FAILURES_LISTED {
                    self.failures.insert(at, f);
                    self.failures.truncate(MAX_FAILURES_LISTED);
                }
            }
        }
        Ok(())
    }

    /// The summary and the histograms.
    ///
    /// # Errors
    /// A spill file that cannot be read back.
    pub fn finish(self) -> Result<Built, SweepError> {
        let m = &self.manifest;
        let mut histograms = Vec::new();
        let mut metrics = Vec::new();
        let mut parameters = Vec::new();
        for (col, name) in self.metrics.into_iter().zip(&m.metrics) {
            let r = col.finish()?;
            let description = metric_description(name);
            histograms.push(binned(name, &description, &r));
            metrics.push(NamedStats {
                name: name.clone(),
                description,
                stats: r.stats,
            });
        }
        for (col, name) in self.fields.into_iter().zip(&m.fields) {
            let r = col.finish()?;
            histograms.push(binned(
                &format!("drawn {name}"),
                "drawn value (all runs)",
                &r,
            ));
            parameters.push(NamedStats {
                name: name.clone(),
                description: "drawn value".into(),
                stats: r.stats,
            });
        }
        if let Some(d) = &self.spill_dir {
            let _ = std::fs::remove_dir(d);
        }
        let ok = self.ok;
        let rate = |id: String, held: usize| ClaimRate {
            id,
            held,
            of: ok,
            fraction: (ok > 0).then(|| held as f64 / ok as f64),
        };
        let mut claims: Vec<ClaimRate> = m
            .claims
            .iter()
            .zip(&self.held)
            .map(|(id, &h)| rate(id.clone(), h))
            .collect();
        claims.push(rate("all".into(), self.all_held));
        let summary = Summary {
            name: m.name.clone(),
            description: m.description.clone(),
            fingerprint: m.fingerprint.clone(),
            seed: m.seed,
            runs: m.runs,
            shard: m.shard,
            runs_in_summary: self.runs,
            controller: m.controller.clone(),
            claims_apply: m.claims_apply,
            ok,
            failed: self.failed,
            failures_not_listed: self.failed - self.failures.len(),
            parameters,
            metrics,
            claims,
            failures: self.failures,
        };
        Ok(Built {
            summary,
            histograms,
        })
    }
}

fn binned(title: &str, x_label: &str, r: &ColumnResult) -> BinnedHistogram {
    BinnedHistogram {
        title: title.to_string(),
        x_label: x_label.to_string(),
        extent: r.extent,
        counts: r.counts.clone(),
        omitted: r.stats.nonfinite,
        markers: r
            .stats
            .p50
            .map(|m| {
                vec![VLine {
                    x: m,
                    label: "median".into(),
                }]
            })
            .unwrap_or_default(),
    }
}

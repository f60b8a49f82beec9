//! Monte-Carlo sweeps: a base scenario, distributions over its numeric fields, N runs in
//! parallel with per-run seeds derived from (seed, run index), per-run metrics and claims,
//! quantile summaries, shards and their merge. The file format and the outputs are documented
//! in `docs/sweeps.md`.
//!
//! | item | what |
//! |---|---|
//! | [`Sweep`] | a validated sweep file; [`Sweep::draw`] and [`Sweep::scenario`] give run i |
//! | [`Shard`] | `K/N`, 1-based: shard K runs the indices i with `i % N == K − 1` |
//! | [`execute`], [`execute_into`] | runs a sweep (or one shard) on the current rayon pool |
//! | [`RunRecord`], [`METRICS`] | one run's row of `runs.csv` |
//! | [`OutputWriter`], [`write_outputs`], [`read_output`], [`merge_plan`] | output folders (streamed) and shard merging |
//! | [`runs_csv_string`], [`parse_output`], [`merge_outputs`] | the same in memory (shards run elsewhere) |
//! | [`summarize`], [`Summary`] | the quantile summary (`summary.json`, `summary.md`) |
//!
//! Determinism: the draws of run i come from ChaCha8 streams keyed by (seed, field) on stream
//! number i, the run is sequential, and records are kept in index order, so `runs.csv` and the
//! summary do not depend on the number of threads or on sharding.

use std::fmt;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::str::FromStr;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::claims::ClaimsReport;
use crate::controller::{self, SimController};
use crate::metrics::Metrics;
use crate::pipeline::{self, PipelineError, Record};
use crate::record::Trace;
use crate::run::RunError;
use crate::scenario::{Scenario, ScenarioError};

mod dist;
mod error;
mod path;
mod spec;
mod stream;
mod summary;
mod table;

pub use dist::{fnv1a, run_seed, standard_normal_mass, stream, Dist, MIN_TRUNCATED_MASS};
pub use error::{Boxed, FieldError, SweepError, TableError};
pub use spec::{Draw, Sweep, Vary, MAX_RUNS};
pub use stream::{Built, SummaryBuilder, DEFAULT_BUDGET};
pub use summary::{
    histograms, quantile, render_summary_histograms, stats, summarize, to_markdown, ClaimRate,
    Failure, NamedStats, Stats, Summary,
};
pub use table::{
    manifest_json_string, merge, merge_outputs, merge_plan, parse_output, read_manifest,
    read_output, read_runs_csv, runs_csv_string, write_outputs, write_runs_csv, LabelledOutput,
    Manifest, MergeFailure, MergePlan, OutputWriter, RunsReader, RunsWriter, OUTPUT_FILES,
};

/// Slice `k` of `n` (1-based `k`): the run indices i with `i % n == k − 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which slice, 1..=n.
    pub k: usize,
    /// Number of slices, ≥ 1.
    pub n: usize,
}

impl Shard {
    /// Whether run `index` belongs to this shard.
    #[must_use]
    pub fn contains(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }

    /// The run indices of this shard among `runs`, increasing.
    pub fn indices(&self, runs: usize) -> impl Iterator<Item = usize> {
        (self.k - 1..runs).step_by(self.n)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl FromStr for Shard {
    type Err = SweepError;

    fn from_str(s: &str) -> Result<Self, SweepError> {
        let bad = |why: &str| SweepError::spec("shard", format!("`{s}`: {why}"));
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| bad("expected K/N, like 1/4 (K from 1 to N)"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number; expected K/N, like 1/4"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number; expected K/N, like 1/4"))?;
        if n == 0 {
            return Err(bad("N must be at least 1"));
        }
        if k == 0 || k > n {
            return Err(bad(&format!(
                "K must lie between 1 and N = {n} (shards are numbered from 1)"
            )));
        }
        Ok(Self { k, n })
    }
}

/// One per-run metric: its column name, meaning, and how it comes from [`Metrics`].
#[derive(Clone, Copy, Debug)]
pub struct MetricDef {
    /// Column name in `runs.csv`.
    pub name: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Extraction from a run's metrics.
    pub get: fn(&Metrics) -> f64,
}

/// The per-run metrics of `runs.csv`, in column order.
pub const METRICS: [MetricDef; 11] = [
    MetricDef {
        name: "max_abs_e1_settled",
        description: "max |e1| after the settling time",
        get: |m| m.max_abs_e1_settled,
    },
    MetricDef {
        name: "max_abs_e1_closed",
        description: "max |e1| from the loop closure on",
        get: |m| m.max_abs_e1_closed,
    },
    MetricDef {
        name: "iae_e1",
        description: "IAE: integral of |e1| over the closed loop",
        get: |m| m.iae_e1,
    },
    MetricDef {
        name: "iae_tracking",
        description: "integral of |x1 - y_d| over the closed loop",
        get: |m| m.iae_tracking,
    },
    MetricDef {
        name: "max_abs_tracking_settled",
        description: "max |x1 - y_d| after the settling time",
        get: |m| m.max_abs_tracking_settled,
    },
    MetricDef {
        name: "u_total_variation",
        description: "total variation of u over the closed loop",
        get: |m| m.u_total_variation,
    },
    MetricDef {
        name: "u_reversal_rate",
        description: "reversals of u per time unit (chattering measure)",
        get: |m| m.u_reversal_rate,
    },
    MetricDef {
        name: "saturation_fraction",
        description: "fraction of the closed loop with u_nc outside [u_min, u_max]",
        get: |m| m.saturation_fraction,
    },
    MetricDef {
        name: "max_abs_x1_bar",
        description: "max |x1_hat - x1| over the run",
        get: |m| m.max_abs_x1_bar,
    },
    MetricDef {
        name: "theta1_final",
        description: "final theta_hat[0]",
        get: |m| m.theta_final[0],
    },
    MetricDef {
        name: "theta2_final",
        description: "final theta_hat[1]",
        get: |m| m.theta_final[1],
    },
];

/// What became of one run.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The run finished.
    Ok {
        /// One value per entry of [`METRICS`].
        metrics: Vec<f64>,
        /// Whether each claim held, in [`Sweep::claim_ids`] order.
        holds: Vec<bool>,
    },
    /// The drawn scenario was invalid, or the run failed; the message says why. Text, as the
    /// `error` cell of `runs.csv` holds it (a record read back from a file has no error
    /// value to carry).
    Failed(String),
}

/// One row of `runs.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRecord {
    /// Run index (0-based).
    pub index: usize,
    /// The run's sensor seed.
    pub seed: u64,
    /// The drawn values, one per vary entry.
    pub values: Vec<f64>,
    /// Metrics and claims, or the error.
    pub outcome: Outcome,
}

/// How to execute a sweep.
#[derive(Clone, Copy, Default)]
pub struct ExecOptions<'a> {
    /// Run only this slice.
    pub shard: Option<Shard>,
    /// Run on a pool with this many threads (None: the current rayon pool).
    pub threads: Option<usize>,
    /// Write each run's time series as `run-<index>.csv` into this folder.
    pub trace_dir: Option<&'a Path>,
    /// A library user's plant, scenario changes or controller for every run (None: each run as
    /// drawn, with the scenario's controller).
    pub setup: Option<&'a dyn RunSetup>,
}

impl fmt::Debug for ExecOptions<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ExecOptions")
            .field("shard", &self.shard)
            .field("threads", &self.threads)
            .field("trace_dir", &self.trace_dir)
            .field("setup", &self.setup.map(|_| "RunSetup"))
            .finish()
    }
}

/// What a library user puts into every run of a sweep: a plant of their own
/// ([`Scenario::with_plant`]), other changes to the drawn scenario, and a controller of their
/// own. The draws, the records, the summary and the shards stay the sweep's; the user's code
/// must be deterministic in the draw for a sweep to be reproducible and shardable.
pub trait RunSetup: Send + Sync {
    /// The scenario of run `draw.index`, from the drawn and validated one. The default keeps
    /// it.
    ///
    /// # Errors
    /// A scenario the run cannot use: the run is recorded as failed, naming the error.
    fn scenario(&self, draw: &Draw, drawn: Scenario) -> Result<Scenario, ScenarioError> {
        let _ = draw;
        Ok(drawn)
    }

    /// The controller of a run. The default is the scenario's (`simulation.controller`).
    ///
    /// # Errors
    /// A controller that cannot be built: the run is recorded as failed.
    fn controller(&self, sc: &Scenario) -> Result<Box<dyn SimController>, ScenarioError> {
        controller::build(sc, sc.simulation().controller)
    }
}

/// The default setup: every run as drawn, with the scenario's controller.
struct AsDrawn;

impl RunSetup for AsDrawn {}

/// Threads of the current rayon pool (what [`execute`] uses without `threads`).
#[must_use]
pub fn current_threads() -> usize {
    rayon::current_num_threads()
}

/// The indices a sweep (or shard) runs.
#[must_use]
pub fn indices(sweep: &Sweep, shard: Option<Shard>) -> Vec<usize> {
    match shard {
        Some(s) => s.indices(sweep.runs).collect(),
        None => (0..sweep.runs).collect(),
    }
}

/// Runs that are in flight or waiting to be delivered in order, at most: [`execute_into`] runs
/// the indices in blocks of this many, in parallel within a block, and hands each block's
/// records over in index order before starting the next, so memory does not grow with the
/// number of runs.
pub const REORDER_BLOCK: usize = 1024;

/// Runs a sweep (or the shard of `opts`) in parallel and returns the records in index order.
/// `progress` is called from the worker threads after each run. Holds every record: for large
/// sweeps use [`execute_into`].
///
/// # Errors
/// A thread pool that cannot be built, or a time series that cannot be written.
pub fn execute(
    sweep: &Sweep,
    opts: &ExecOptions<'_>,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<RunRecord>, SweepError> {
    let mut out = Vec::new();
    execute_into(sweep, opts, progress, &mut |r| {
        out.push(r);
        Ok(())
    })?;
    Ok(out)
}

/// Runs a sweep (or the shard of `opts`) in parallel and hands every record to `each` in index
/// order, holding at most [`REORDER_BLOCK`] records at a time.
///
/// # Errors
/// A thread pool that cannot be built, a time series that cannot be written, or an error of
/// `each` (which stops the sweep).
pub fn execute_into(
    sweep: &Sweep,
    opts: &ExecOptions<'_>,
    progress: &(dyn Fn() + Sync),
    each: &mut (dyn FnMut(RunRecord) -> Result<(), SweepError> + Send),
) -> Result<(), SweepError> {
    let (start, step) = match opts.shard {
        Some(s) => (s.k - 1, s.n),
        None => (0, 1),
    };
    let mut work = || -> Result<(), SweepError> {
        let mut next = start;
        while next < sweep.runs {
            let block: Vec<usize> = (next..sweep.runs)
                .step_by(step)
                .take(REORDER_BLOCK)
                .collect();
            next = block.last().map_or(sweep.runs, |l| l + step);
            let recs = block
                .par_iter()
                .map(|&i| {
                    let r = run_one(sweep, i, opts);
                    progress();
                    r
                })
                .collect::<Result<Vec<_>, SweepError>>()?;
            for r in recs {
                each(r)?;
            }
        }
        Ok(())
    };
    match opts.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|source| SweepError::Threads { threads: n, source })?
            .install(work),
        None => work(),
    }
}

/// The number of runs a sweep (or shard) has.
#[must_use]
pub fn count(sweep: &Sweep, shard: Option<Shard>) -> usize {
    match shard {
        Some(s) => sweep.runs.saturating_sub(s.k - 1).div_ceil(s.n),
        None => sweep.runs,
    }
}

/// Runs scenario `index` into a metrics accumulator (and a trace when asked), catching panics.
fn simulate(
    sc: &Scenario,
    index: usize,
    keep_trace: bool,
    setup: &dyn RunSetup,
) -> Result<(ClaimsReport, Option<Trace>), SweepError> {
    let caught = catch_unwind(AssertUnwindSafe(|| {
        let ctrl = setup
            .controller(sc)
            .map_err(|e| PipelineError::Run(RunError::from(e)))?;
        let rec = Record {
            trace_every: keep_trace.then_some(1),
            ..Record::default()
        };
        pipeline::simulate(sc, ctrl.as_ref(), rec).map(|s| (s.report, s.trace))
    }));
    match caught {
        Ok(Ok(r)) => Ok(r),
        Ok(Err(e)) => Err(SweepError::Run {
            index,
            source: Boxed::new(e),
        }),
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(SweepError::Panic {
                index,
                message: msg,
            })
        }
    }
}

/// Draws, builds and runs scenario `index` (with the setup of `opts`); an invalid draw or a
/// failed run is a [`Outcome::Failed`] record, not an error.
///
/// # Errors
/// Only when the time series of `opts.trace_dir` cannot be written.
pub fn run_one(
    sweep: &Sweep,
    index: usize,
    opts: &ExecOptions<'_>,
) -> Result<RunRecord, SweepError> {
    let setup = opts.setup.unwrap_or(&AsDrawn);
    let trace_dir = opts.trace_dir;
    let draw = sweep.draw(index);
    let drawn = sweep.scenario(&draw).and_then(|sc| {
        setup
            .scenario(&draw, sc)
            .map_err(|source| SweepError::Draw {
                index,
                source: Boxed::new(source),
            })
    });
    let outcome = match drawn {
        Err(m) => Outcome::Failed(format!("invalid draw: {m}")),
        Ok(sc) => match simulate(&sc, index, trace_dir.is_some(), setup) {
            Err(e) => Outcome::Failed(e.to_string()),
            Ok((report, trace)) => {
                if let (Some(dir), Some(tr)) = (trace_dir, trace) {
                    tr.write_csv(&dir.join(format!("run-{index:06}.csv")))
                        .map_err(|e| SweepError::Trace {
                            index,
                            source: Boxed::new(e),
                        })?;
                }
                let m = &report.metrics;
                let holds = sweep
                    .claim_ids
                    .iter()
                    .map(|id| report.claims.iter().any(|c| &c.id == id && c.holds))
                    .collect();
                Outcome::Ok {
                    metrics: METRICS.iter().map(|d| (d.get)(m)).collect(),
                    holds,
                }
            }
        },
    };
    Ok(RunRecord {
        index,
        seed: draw.seed,
        values: draw.values,
        outcome,
    })
}

//! `dzctl bench`: in-process timing of whole scenario runs.
//!
//! Each scenario is loaded once, run `--warmup` times untimed, then `--repeats` times, each run
//! timed on its own with a monotonic clock, without files or plots. `--sink` picks what receives
//! the output:
//!
//! - `discard` (default): [`Discard`] wants no rows, so the run computes none: the solve alone
//!   (integration and controller), whatever `simulation.output_dt` says;
//! - `metrics`: a [`MetricsAccumulator`] (what the claims report and sweeps need): every row of the
//!   output grid is interpolated, its signals evaluated and accumulated;
//! - `trace`: a full in-memory [`Trace`] of every row (what keeping the trajectory costs).
//!
//! The integrator work (steps, right-hand-side evaluations) is that of one run; every run of a
//! scenario does the same work, with any sink (rows are interpolated, the solver's steps do not
//! depend on them).

use std::path::{Path, PathBuf};
use std::time::Instant;

use dzctl_sim::claims::metrics_config;
use dzctl_sim::metrics::MetricsAccumulator;
use dzctl_sim::record::{Discard, Trace};
use dzctl_sim::run::{run as run_scenario, RunError, RunSummary};
use dzctl_sim::scenario::Scenario;
use serde_json::json;

use crate::error::CliError;

/// What receives the rows of a timed run.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SinkKind {
    /// No rows at all: the solve alone.
    Discard,
    /// Rows on the output grid, streamed into the metrics of the claims report.
    Metrics,
    /// Rows on the output grid, every one kept in memory.
    Trace,
}

impl SinkKind {
    fn name(self) -> &'static str {
        match self {
            SinkKind::Discard => "discard",
            SinkKind::Metrics => "metrics",
            SinkKind::Trace => "trace",
        }
    }

    /// One run of `sc` into a fresh sink of this kind.
    fn run(self, sc: &Scenario) -> Result<RunSummary, RunError> {
        match self {
            SinkKind::Discard => run_scenario(sc, &mut Discard),
            SinkKind::Metrics => {
                let mut acc = MetricsAccumulator::new(metrics_config(sc));
                let s = run_scenario(sc, &mut acc)?;
                std::hint::black_box(acc.finish());
                Ok(s)
            }
            SinkKind::Trace => {
                let mut tr = Trace::new(sc.plant.as_plant().extra_names(), 1);
                let s = run_scenario(sc, &mut tr)?;
                std::hint::black_box(tr.len());
                Ok(s)
            }
        }
    }
}

/// Arguments of `dzctl bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Scenario files.
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Timed runs per scenario.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeats: u32,
    /// Untimed runs per scenario before the timed ones.
    #[arg(long, default_value_t = 1)]
    pub warmup: u32,
    /// What receives the output: `discard` computes no rows (the solve alone), `metrics` and
    /// `trace` compute every row of the output grid.
    #[arg(long, value_enum, default_value_t = SinkKind::Discard)]
    pub sink: SinkKind,
    /// Print one JSON document instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The timings of one scenario.
struct Timing {
    file: PathBuf,
    name: String,
    /// Wall time of each timed run (s), sorted.
    times: Vec<f64>,
    summary: RunSummary,
    sc: Scenario,
}

impl Timing {
    fn median(&self) -> f64 {
        median(&self.times)
    }
    fn min(&self) -> f64 {
        self.times[0]
    }
    fn max(&self) -> f64 {
        self.times[self.times.len() - 1]
    }
}

/// Median of sorted, non-empty values (mean of the middle two for an even count).
fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

fn time_one(path: &Path, a: &BenchArgs) -> Result<Timing, CliError> {
    let sc = crate::load(path)?;
    let fail = |e: RunError| CliError::Run(format!("{}: {e}", path.display()));
    let mut summary = None;
    for _ in 0..a.warmup {
        summary = Some(a.sink.run(&sc).map_err(fail)?);
    }
    let mut times = Vec::with_capacity(a.repeats as usize);
    for _ in 0..a.repeats {
        let t0 = Instant::now();
        let s = a.sink.run(&sc).map_err(fail)?;
        times.push(t0.elapsed().as_secs_f64());
        std::hint::black_box(&s);
        summary = Some(s);
    }
    times.sort_by(f64::total_cmp);
    #[expect(
        clippy::expect_used,
        reason = "clap rejects --repeats 0, so the loop ran"
    )]
    Ok(Timing {
        file: path.to_path_buf(),
        name: sc.file.name.clone(),
        times,
        summary: summary.expect("repeats >= 1"),
        sc,
    })
}

/// A duration in the unit that suits it.
fn fmt_time(s: f64) -> String {
    if s < 1e-3 {
        format!("{:.1} µs", s * 1e6)
    } else if s < 1.0 {
        format!("{:.3} ms", s * 1e3)
    } else {
        format!("{s:.3} s")
    }
}

/// Times scenario runs and prints the results.
///
/// # Errors
/// [`CliError::Input`] for a scenario that cannot be loaded, [`CliError::Run`] for a run that
/// fails.
pub fn run(a: BenchArgs) -> Result<(), CliError> {
    let mut results = Vec::with_capacity(a.scenarios.len());
    for path in &a.scenarios {
        results.push(time_one(path, &a)?);
    }
    if a.json {
        let items: Vec<_> = results
            .iter()
            .map(|r| {
                let s = &r.summary;
                let sim = &r.sc.file.simulation;
                json!({
                    "file": r.file.display().to_string(),
                    "name": r.name,
                    "repeats": r.times.len(),
                    "warmup": a.warmup,
                    "median_s": r.median(),
                    "min_s": r.min(),
                    "max_s": r.max(),
                    "times_s": r.times,
                    "steps": s.stats.steps,
                    "rhs_evals": s.stats.rhs_evals,
                    "jacobian_evals": s.stats.jacobian_evals,
                    "linear_solver_setups": s.stats.linear_solver_setups,
                    "error_test_failures": s.stats.error_test_failures,
                    "segments": s.segments,
                    "rows": s.rows,
                    "horizon": sim.horizon,
                    "output_dt": sim.output_dt,
                    "rtol": sim.rtol,
                    "atol": sim.atol,
                    "sample_time": s.sample_time,
                })
            })
            .collect();
        let doc = json!({ "sink": a.sink.name(), "results": items });
        let text = serde_json::to_string_pretty(&doc).map_err(|e| CliError::Run(e.to_string()))?;
        outln!("{text}");
        return Ok(());
    }
    outln!(
        "{:<24} {:>11} {:>11} {:>7} {:>9} {:>5} {:>9}",
        "scenario",
        "median",
        "min",
        "steps",
        "rhs evals",
        "segs",
        "rows"
    );
    for r in &results {
        let s = &r.summary;
        outln!(
            "{:<24} {:>11} {:>11} {:>7} {:>9} {:>5} {:>9}",
            r.name,
            fmt_time(r.median()),
            fmt_time(r.min()),
            s.stats.steps,
            s.stats.rhs_evals,
            s.segments,
            s.rows
        );
    }
    outln!(
        "(wall time per run, {} timed runs after {} warm-up, sink `{}`{})",
        a.repeats,
        a.warmup,
        a.sink.name(),
        if a.sink == SinkKind::Discard {
            ": no rows, the solve alone"
        } else {
            ""
        }
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[1.0, 2.0, 9.0]), 2.0);
        assert_eq!(median(&[1.0, 2.0, 4.0, 9.0]), 3.0);
        assert_eq!(median(&[5.0]), 5.0);
    }
}

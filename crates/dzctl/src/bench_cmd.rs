//! `dzctl bench`: in-process timing of whole scenario runs ([`dzctl_sim::bench`]).
//!
//! Each scenario is loaded once, run `--warmup` times untimed, then `--repeats` times, each run
//! timed on its own, without files or plots. `--sink` picks what receives the output: `discard`
//! (default, no rows: the solve alone), `metrics` (the streaming metrics of the claims report)
//! or `trace` (every row kept in memory); see [`dzctl_sim::bench::BenchSink`].

use std::path::PathBuf;

use dzctl_sim::bench::{time_scenario, BenchSink, Timing};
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
    fn sink(self) -> BenchSink {
        match self {
            SinkKind::Discard => BenchSink::Discard,
            SinkKind::Metrics => BenchSink::Metrics,
            SinkKind::Trace => BenchSink::Trace,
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

/// The timings of one scenario file.
struct Timed {
    file: PathBuf,
    sc: Scenario,
    timing: Timing,
}

fn time_one(path: &std::path::Path, a: &BenchArgs) -> Result<Timed, CliError> {
    let sc = crate::load(path)?;
    let timing = time_scenario(&sc, a.sink.sink(), a.warmup, a.repeats)
        .map_err(|e| CliError::Run(format!("{}: {e}", path.display())))?;
    Ok(Timed {
        file: path.to_path_buf(),
        sc,
        timing,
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
                let s = &r.timing.summary;
                let sim = &r.sc.simulation();
                json!({
                    "file": r.file.display().to_string(),
                    "name": r.sc.name(),
                    "controller": sim.controller,
                    "repeats": r.timing.times().len(),
                    "warmup": a.warmup,
                    "median_s": r.timing.median(),
                    "min_s": r.timing.min(),
                    "max_s": r.timing.max(),
                    "times_s": r.timing.times(),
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
        let doc = json!({ "sink": a.sink.sink().name(), "results": items });
        let text = serde_json::to_string_pretty(&doc).map_err(|e| CliError::Run(e.to_string()))?;
        outln!("{text}");
        return Ok(());
    }
    outln!(
        "{:<24} {:<10} {:>11} {:>11} {:>7} {:>9} {:>5} {:>9}",
        "scenario",
        "controller",
        "median",
        "min",
        "steps",
        "rhs evals",
        "segs",
        "rows"
    );
    for r in &results {
        let s = &r.timing.summary;
        outln!(
            "{:<24} {:<10} {:>11} {:>11} {:>7} {:>9} {:>5} {:>9}",
            r.sc.name(),
            r.sc.simulation().controller.as_str(),
            fmt_time(r.timing.median()),
            fmt_time(r.timing.min()),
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
        a.sink.sink().name(),
        if a.sink == SinkKind::Discard {
            ": no rows, the solve alone"
        } else {
            ""
        }
    );
    Ok(())
}

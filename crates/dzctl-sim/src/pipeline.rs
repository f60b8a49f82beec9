//! One scenario run from start to written outputs: run → sinks (the CSV streamed to disk, a
//! decimated trace for the figures, the streaming metrics) → claims → `timeseries.csv`, the
//! paper's figures (Figures 2–4) and `claims.md|json`.
//!
//! `dzctl run` and `dzctl reproduce` are this function over an atomic
//! [`OutputDir`](crate::outdir::OutputDir); a library user calls it the same way:
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use dzctl_sim::pipeline::{run_into, Options};
//! use dzctl_sim::scenario::Scenario;
//! let sc = Scenario::load(std::path::Path::new("scenarios/paper-case1.toml"))?;
//! let out = run_into(&sc, std::path::Path::new("out/case1"), &Options::default(), &|_| {})?;
//! println!("{} of {} claims hold", out.report.holding(), out.report.claims.len());
//! # Ok(()) }
//! ```

use std::path::{Path, PathBuf};

use dzctl_plot::PlotError;

use crate::claims::{evaluate, metrics_config, to_markdown, ClaimsReport};
use crate::figures::{plot_decimation, write_figures, FigureContext};
use crate::metrics::MetricsAccumulator;
use crate::record::{CsvError, CsvSink, Trace};
use crate::run::{run, RunError, RunSummary};
use crate::scenario::{Scenario, ScenarioError};

/// What [`run_into`] writes, and how the scenario is run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Run the sampled-data controller with this sample time (zero-order hold) instead of the
    /// scenario's `simulation.sample_time`.
    pub sample_time: Option<f64>,
    /// Write `timeseries.csv` (every row, streamed).
    pub timeseries: bool,
    /// Write `observer.{png,svg}` and `controller.{png,svg}`.
    pub figures: bool,
    /// Write `claims.md` and `claims.json`.
    pub claims: bool,
}

impl Default for Options {
    /// Everything `dzctl run` writes, with the scenario's own sample time.
    fn default() -> Self {
        Self {
            sample_time: None,
            timeseries: true,
            figures: true,
            claims: true,
        }
    }
}

/// The stage a run is in, for progress messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Stage {
    /// Integrating the closed loop.
    Simulating,
    /// Drawing the figures.
    Plotting,
}

/// What one run gave.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The claims report (always evaluated, whether written or not).
    pub report: ClaimsReport,
    /// Files written, in the order written.
    pub files: Vec<PathBuf>,
    /// The run's summary.
    pub summary: RunSummary,
}

/// Why [`run_into`] stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PipelineError {
    /// The sample time of [`Options::sample_time`] was refused by the scenario's validation.
    #[error("{0}")]
    SampleTime(#[source] ScenarioError),
    /// The run could not finish.
    #[error("{0}")]
    Run(#[from] RunError),
    /// `timeseries.csv` could not be written.
    #[error("{0}")]
    Csv(#[from] CsvError),
    /// A figure could not be drawn or written.
    #[error("{0}")]
    Figures(#[from] PlotError),
    /// A report file could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The claims report could not be serialised.
    #[error("claims.json: {0}")]
    Json(#[from] serde_json::Error),
}

impl PipelineError {
    /// True when the input (the scenario or an option) is at fault rather than the run or
    /// the file system.
    #[must_use]
    pub fn is_input(&self) -> bool {
        matches!(self, Self::SampleTime(_))
    }
}

fn write(path: PathBuf, text: &str, files: &mut Vec<PathBuf>) -> Result<(), PipelineError> {
    std::fs::write(&path, text).map_err(|source| PipelineError::Write {
        path: path.clone(),
        source,
    })?;
    files.push(path);
    Ok(())
}

/// Runs `sc` and writes what `opts` asks for into `dir` (which must exist; normally the partial
/// folder of an [`OutputDir`](crate::outdir::OutputDir)). The CSV is streamed, the figures are
/// drawn from a trace decimated to at most [`MAX_PLOT_ROWS`](crate::figures::MAX_PLOT_ROWS)
/// rows, and the claims are evaluated from the streaming metrics of every row.
///
/// # Errors
/// A sample time the scenario refuses, a failed run, or a file that cannot be written.
pub fn run_into(
    sc: &Scenario,
    dir: &Path,
    opts: &Options,
    progress: &dyn Fn(Stage),
) -> Result<Outcome, PipelineError> {
    let sampled;
    let sc = match opts.sample_time {
        Some(ts) => {
            sampled = sc.with_sample_time(ts).map_err(PipelineError::SampleTime)?;
            &sampled
        }
        None => sc,
    };
    let plant = sc.plant.as_plant();
    let csv = dir.join("timeseries.csv");
    let csv_sink = if opts.timeseries {
        Some(CsvSink::create(&csv, plant.extra_names())?)
    } else {
        None
    };
    let trace = opts
        .figures
        .then(|| Trace::new(plant.extra_names(), plot_decimation(sc)));
    let mut sink = (
        (csv_sink, trace),
        MetricsAccumulator::new(metrics_config(sc)),
    );
    progress(Stage::Simulating);
    let summary = run(sc, &mut sink)?;
    let ((csv_sink, trace), acc) = sink;
    let mut files = Vec::new();
    if let Some(s) = csv_sink {
        s.finish()?;
        files.push(csv);
    }
    let report = evaluate(sc, &acc.finish());
    if let Some(trace) = trace {
        progress(Stage::Plotting);
        files.extend(write_figures(
            &trace,
            &FigureContext::for_scenario(sc),
            dir,
        )?);
    }
    if opts.claims {
        write(dir.join("claims.md"), &to_markdown(&report), &mut files)?;
        let text = serde_json::to_string_pretty(&report)?;
        write(dir.join("claims.json"), &text, &mut files)?;
    }
    Ok(Outcome {
        report,
        files,
        summary,
    })
}

//! One scenario run from start to written outputs, for any controller: run → sinks (the CSV
//! streamed to disk, a decimated trace for the figures, the streaming metrics, the signals of the
//! step and window metrics when asked) → claims → `timeseries.csv`, the figures and
//! `claims.md|json`.
//!
//! [`simulate`] is the run and its sinks, writing at most the CSV; [`run_into`] writes the
//! outputs of one run into a folder; `compare`, `sweep`, `tune`, the sampling study and the
//! Python bindings are built on these two.
//!
//! For a controller with the paper's signals the figures are the paper's (Figures 2–4:
//! `observer.{png,svg}`, `controller.{png,svg}`) and the claims of Theorems 1–2 are judged; for
//! any other the figure is `overlay.{png,svg}` (y with r, u, r − y), the claims are "not
//! applicable", and `result.json` holds its step and window metrics.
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

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use dzctl_plot::{render_figure, PlotError};

use crate::claims::{judge, metrics_config, to_markdown, ClaimsReport};
use crate::compare::{self, ControllerResult, Recording};
use crate::controller::{self, ControllerName, SimController};
use crate::figures::{plot_decimation, write_figures, FigureContext};
use crate::metrics::MetricsAccumulator;
use crate::performance::PerformanceError;
use crate::record::{CsvError, CsvSink, Trace};
use crate::run::{run_controller, RunError, RunSummary};
use crate::scenario::{Scenario, ScenarioError};

/// What [`run_into`] writes, and how the scenario is run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Run the sampled-data controller with this sample time (zero-order hold) instead of the
    /// scenario's `simulation.sample_time`.
    pub sample_time: Option<f64>,
    /// Run this controller instead of the scenario's `simulation.controller`.
    pub controller: Option<ControllerName>,
    /// Write `timeseries.csv` (every row, streamed).
    pub timeseries: bool,
    /// Write the figures.
    pub figures: bool,
    /// Write `claims.md` and `claims.json`.
    pub claims: bool,
    /// Measure the step and window metrics ([`crate::performance`]) and write `result.json`.
    /// It keeps t, y, r, u of every row in memory; a controller without the paper's signals
    /// always has it (its metrics are its report).
    pub performance: bool,
}

impl Default for Options {
    /// Everything `dzctl run` writes, with the scenario's own sample time and controller.
    fn default() -> Self {
        Self {
            sample_time: None,
            controller: None,
            timeseries: true,
            figures: true,
            claims: true,
            performance: false,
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
    /// The step and window metrics, when measured ([`Options::performance`]).
    pub result: Option<ControllerResult>,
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
    /// The controller of [`Options::controller`] (or the scenario's) has no valid table.
    #[error("{0}")]
    Controller(#[source] ScenarioError),
    /// The run could not finish.
    #[error("{0}")]
    Run(#[from] RunError),
    /// `timeseries.csv` could not be written.
    #[error("{0}")]
    Csv(#[from] CsvError),
    /// A figure could not be drawn or written.
    #[error("{0}")]
    Figures(#[from] PlotError),
    /// The step or window metrics rejected the recorded signals.
    #[error("{controller}: metrics: {source}")]
    Metrics {
        /// The controller.
        controller: &'static str,
        /// The metric's error.
        #[source]
        source: PerformanceError,
    },
    /// A report file could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A report could not be serialised.
    #[error("{file}: {source}")]
    Json {
        /// The file.
        file: &'static str,
        /// The serialiser's error.
        #[source]
        source: serde_json::Error,
    },
}

impl PipelineError {
    /// True when the input (the scenario or an option) is at fault rather than the run or
    /// the file system.
    #[must_use]
    pub fn is_input(&self) -> bool {
        matches!(self, Self::SampleTime(_) | Self::Controller(_))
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

fn json<T: serde::Serialize>(file: &'static str, v: &T) -> Result<String, PipelineError> {
    serde_json::to_string_pretty(v).map_err(|source| PipelineError::Json { file, source })
}

/// What [`simulate`] records besides the metrics of the claims.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Record<'a> {
    /// Stream every row to this CSV file.
    pub csv: Option<&'a Path>,
    /// Keep every n-th row in a [`Trace`].
    pub trace_every: Option<usize>,
    /// Keep t, y, r, u, u_nc of every row for the step and window metrics.
    pub signals: bool,
}

/// One run and what its sinks gave.
#[derive(Clone, Debug)]
pub struct Simulated {
    /// The run's summary.
    pub summary: RunSummary,
    /// The claims report ([`judge`]).
    pub report: ClaimsReport,
    /// The trace, if one was asked for.
    pub trace: Option<Trace>,
    /// The signals of the step and window metrics, if asked for.
    pub signals: Option<Recording>,
    /// Rows written to the CSV, if one was asked for.
    pub csv_rows: Option<usize>,
}

/// Runs `sc` with `ctrl` into the sinks `rec` asks for and the streaming metrics, and judges the
/// claims.
///
/// # Errors
/// A failed run or a CSV file that cannot be written.
pub fn simulate(
    sc: &Scenario,
    ctrl: &dyn SimController,
    rec: Record<'_>,
) -> Result<Simulated, PipelineError> {
    let csv = rec.csv.map(CsvSink::create).transpose()?;
    let trace = rec.trace_every.map(Trace::new);
    let signals = rec.signals.then(Recording::default);
    let mut sink = (
        ((csv, trace), signals),
        MetricsAccumulator::new(metrics_config(sc)),
    );
    let summary = run_controller(sc, ctrl, &mut sink)?;
    let (((csv, trace), signals), acc) = sink;
    let csv_rows = csv.map(CsvSink::finish).transpose()?;
    Ok(Simulated {
        summary,
        report: judge(sc, ctrl, &acc.finish()),
        trace,
        signals,
        csv_rows,
    })
}

/// The scenario `opts` asks for: its own, or with [`Options::sample_time`] and
/// [`Options::controller`] applied (validated again).
///
/// # Errors
/// The scenario refuses the sample time or the controller.
pub fn scenario_for<'a>(
    sc: &'a Scenario,
    opts: &Options,
) -> Result<Cow<'a, Scenario>, PipelineError> {
    let mut sc = match opts.sample_time {
        Some(ts) => Cow::Owned(sc.with_sample_time(ts).map_err(PipelineError::SampleTime)?),
        None => Cow::Borrowed(sc),
    };
    if let Some(c) = opts.controller {
        sc = Cow::Owned(sc.with_controller(c).map_err(PipelineError::Controller)?);
    }
    Ok(sc)
}

/// Runs `sc` and writes what `opts` asks for into `dir` (which must exist; normally the partial
/// folder of an [`OutputDir`](crate::outdir::OutputDir)). The CSV is streamed, the paper's
/// figures are drawn from a trace decimated to at most
/// [`MAX_PLOT_ROWS`](crate::figures::MAX_PLOT_ROWS) rows, and the claims are evaluated from the
/// streaming metrics of every row.
///
/// # Errors
/// A sample time or controller the scenario refuses, a failed run, or a file that cannot be
/// written.
pub fn run_into(
    sc: &Scenario,
    dir: &Path,
    opts: &Options,
    progress: &dyn Fn(Stage),
) -> Result<Outcome, PipelineError> {
    let sc = &scenario_for(sc, opts)?;
    let ctrl =
        controller::build(sc, sc.simulation().controller).map_err(PipelineError::Controller)?;
    let applied = Options {
        sample_time: None,
        controller: None,
        ..*opts
    };
    run_with_into(sc, ctrl.as_ref(), dir, &applied, progress)
}

/// [`run_into`] with a controller of the caller's (a library user's [`SimController`]) in place
/// of the scenario's; [`Options::controller`] is not used.
///
/// # Errors
/// As [`run_into`].
pub fn run_with_into(
    sc: &Scenario,
    ctrl: &dyn SimController,
    dir: &Path,
    opts: &Options,
    progress: &dyn Fn(Stage),
) -> Result<Outcome, PipelineError> {
    let opts = &Options {
        controller: None,
        ..*opts
    };
    let sc = &scenario_for(sc, opts)?;
    let paper = ctrl.has_paper_signals();
    let csv = dir.join("timeseries.csv");
    let performance = opts.performance || !paper;
    progress(Stage::Simulating);
    let run = simulate(
        sc,
        ctrl,
        Record {
            csv: opts.timeseries.then_some(csv.as_path()),
            trace_every: (opts.figures && paper).then(|| plot_decimation(sc)),
            signals: performance,
        },
    )?;
    let mut files = Vec::new();
    if opts.timeseries {
        files.push(csv);
    }
    let result = match &run.signals {
        Some(sig) if performance => Some(
            compare::result(sc, ctrl, &run, sig, "timeseries.csv".into()).map_err(|source| {
                PipelineError::Metrics {
                    controller: ctrl.name(),
                    source,
                }
            })?,
        ),
        _ => None,
    };
    if opts.figures {
        progress(Stage::Plotting);
        match (&run.trace, &run.signals) {
            (Some(trace), _) => {
                files.extend(write_figures(trace, &FigureContext::for_scenario(sc), dir)?);
            }
            (None, Some(sig)) => {
                let fig = compare::overlay(sc, &[(ctrl.name(), sig)]);
                for ext in ["png", "svg"] {
                    let path = dir.join(format!("overlay.{ext}"));
                    render_figure(&fig, &path, (1600, 1500))?;
                    files.push(path);
                }
            }
            (None, None) => {}
        }
    }
    if opts.claims {
        write(dir.join("claims.md"), &to_markdown(&run.report), &mut files)?;
        let text = json("claims.json", &run.report)?;
        write(dir.join("claims.json"), &text, &mut files)?;
    }
    if let Some(r) = &result {
        let text = json("result.json", r)?;
        write(dir.join("result.json"), &text, &mut files)?;
    }
    Ok(Outcome {
        report: run.report,
        result,
        files,
        summary: run.summary,
    })
}

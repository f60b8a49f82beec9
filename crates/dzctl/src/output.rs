//! Writing a run's outputs: the CSV time series, the figures and the claims report.

use std::path::{Path, PathBuf};

use dzctl_sim::claims::{evaluate, metrics_config, to_markdown, ClaimsReport};
use dzctl_sim::figures::{write_figures, FigureContext};
use dzctl_sim::metrics::MetricsAccumulator;
use dzctl_sim::record::{CsvSink, Trace};
use dzctl_sim::run::{run, RunSummary};
use dzctl_sim::scenario::Scenario;

use crate::error::CliError;

/// What one scenario run wrote.
pub struct Written {
    /// The claims report.
    pub report: ClaimsReport,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// The run's summary.
    pub summary: RunSummary,
}

/// Rows kept for the figures: at most about this many, so that memory does not grow with the
/// horizon (the CSV is streamed to disk and keeps every row).
pub const MAX_PLOT_ROWS: usize = 20_000;

/// Keep every n-th row for plotting.
fn plot_decimation(sc: &Scenario) -> usize {
    let s = &sc.file.simulation;
    let step = match s.sample_time {
        Some(ts) => s.output_dt.max(ts),
        None => s.output_dt,
    };
    let rows = (s.horizon / step).ceil() as usize + 1;
    rows.div_ceil(MAX_PLOT_ROWS).max(1)
}

/// Runs `sc` (read from `source`, named first in errors) and writes `timeseries.csv`,
/// `observer.{png,svg}`, `controller.{png,svg}`, `claims.md` and `claims.json` into `dir` (the
/// partial folder of an [`dzctl_sim::outdir::OutputDir`]).
pub fn run_and_write(
    sc: &Scenario,
    source: &str,
    dir: &Path,
    progress: &dyn Fn(&str),
) -> Result<Written, CliError> {
    let plant = sc.plant.as_plant();
    let csv = dir.join("timeseries.csv");
    let mut sink = (
        (
            CsvSink::create(&csv, plant.extra_names()).map_err(CliError::Run)?,
            Trace::new(plant.extra_names(), plot_decimation(sc)),
        ),
        MetricsAccumulator::new(metrics_config(sc)),
    );
    progress(&format!("{}: simulating", sc.file.name));
    let summary = run(sc, &mut sink).map_err(|e| CliError::Run(format!("{source}: {e}")))?;
    let ((csv_sink, trace), acc) = sink;
    csv_sink.finish().map_err(CliError::Run)?;
    let report = evaluate(sc, &acc.finish());
    let mut files = vec![csv];
    progress(&format!("{}: plotting", sc.file.name));
    let ctx = FigureContext {
        name: &sc.file.name,
        units: plant.units(),
        eps: sc.params.eps,
        a_2: sc.params.a_2,
        t_close: sc.t_close(),
        u_limits: (sc.params.u_min, sc.params.u_max),
        detail: 2.0,
    };
    files.extend(
        write_figures(&trace, &ctx, dir).map_err(|e| CliError::Run(format!("{source}: {e}")))?,
    );
    let md = dir.join("claims.md");
    std::fs::write(&md, to_markdown(&report)).map_err(|e| CliError::io(&md, &e))?;
    files.push(md);
    let js = dir.join("claims.json");
    let text = serde_json::to_string_pretty(&report).map_err(|e| CliError::Run(e.to_string()))?;
    std::fs::write(&js, text).map_err(|e| CliError::io(&js, &e))?;
    files.push(js);
    Ok(Written {
        report,
        files,
        summary,
    })
}

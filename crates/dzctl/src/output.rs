//! Writing a run's outputs: [`dzctl_sim::pipeline`] with the command line's progress and errors.

use std::path::Path;

use dzctl_sim::pipeline::{run_into, Options, Outcome, PipelineError, Stage};
use dzctl_sim::scenario::Scenario;

use crate::error::CliError;

/// A pipeline error as the command line reports it: `source` (the scenario file) named first;
/// a refused option is an input error (exit code 2).
pub fn pipeline_error(source: &str, e: &PipelineError) -> CliError {
    match e {
        PipelineError::SampleTime(s) | PipelineError::Controller(s) => {
            let mut s = s.clone();
            s.file = Some(source.to_string());
            CliError::Input(s.to_string())
        }
        PipelineError::Csv(_) | PipelineError::Write { .. } => CliError::Run(e.to_string()),
        _ => CliError::Run(format!("{source}: {e}")),
    }
}

/// Runs `sc` with its controller (read from `source`, named first in errors) and writes what
/// `dzctl run` writes into `dir` (the partial folder of an [`dzctl_sim::outdir::OutputDir`]):
/// `timeseries.csv`, the figures and `claims.md|json` ([`dzctl_sim::pipeline`]).
pub fn run_and_write(
    sc: &Scenario,
    source: &str,
    dir: &Path,
    progress: &dyn Fn(&str),
) -> Result<Outcome, CliError> {
    let name = &sc.name();
    run_into(sc, dir, &Options::default(), &|stage| match stage {
        Stage::Plotting => progress(&format!("{name}: plotting")),
        _ => progress(&format!("{name}: simulating")),
    })
    .map_err(|e| pipeline_error(source, &e))
}

//! `dzctl sampling-study`: how the sampled-data loop degrades as the sample time grows.

use std::path::PathBuf;

use crate::error::CliError;

/// Arguments of `dzctl sampling-study`.
#[derive(clap::Args, Debug)]
pub struct StudyArgs {
    /// Scenario files.
    pub scenarios: Vec<PathBuf>,
}

/// Runs the study.
pub fn run(_a: StudyArgs) -> Result<(), CliError> {
    Err(CliError::Input("sampling-study: not available yet".into()))
}

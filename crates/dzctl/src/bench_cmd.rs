//! `dzctl bench`: in-process timing of whole scenario runs.

use std::path::PathBuf;

use crate::error::CliError;

/// Arguments of `dzctl bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Scenario files.
    pub scenarios: Vec<PathBuf>,
}

/// Times scenario runs.
pub fn run(_a: BenchArgs) -> Result<(), CliError> {
    Err(CliError::Input("bench: not available yet".into()))
}

//! `dzctl sweep` and `dzctl sweep-merge`: Monte-Carlo sweeps over scenario parameters.

use std::path::PathBuf;

use crate::error::CliError;

/// Arguments of `dzctl sweep`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// The sweep file (TOML; schema in docs/sweeps.md).
    pub sweep: PathBuf,
}

/// Arguments of `dzctl sweep-merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Shard output folders.
    pub shards: Vec<PathBuf>,
}

/// Runs a sweep.
pub fn run(_a: SweepArgs) -> Result<(), CliError> {
    Err(CliError::Input("sweep: not available yet".into()))
}

/// Merges shard outputs.
pub fn merge(_a: MergeArgs) -> Result<(), CliError> {
    Err(CliError::Input("sweep-merge: not available yet".into()))
}

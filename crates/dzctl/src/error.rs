//! Errors of the command line and their exit codes.

use std::fmt;
use std::path::Path;

/// An error that ends the command.
#[derive(Debug)]
pub enum CliError {
    /// Invalid input: a scenario or sweep file, or an argument (exit code 2).
    Input(String),
    /// A run or an output failed (exit code 1).
    Run(String),
}

impl CliError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, e: &std::io::Error) -> Self {
        CliError::Run(format!("{}: {e}", path.display()))
    }

    /// The same error with `source` (the input file) named first.
    #[must_use]
    pub fn with_source(self, source: &Path) -> Self {
        let p = source.display();
        match self {
            CliError::Input(m) => CliError::Input(format!("{p}: {m}")),
            CliError::Run(m) => CliError::Run(format!("{p}: {m}")),
        }
    }

    /// The process exit code.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Run(_) => 1,
        }
    }
}

impl From<dzctl_sim::outdir::OutDirError> for CliError {
    fn from(e: dzctl_sim::outdir::OutDirError) -> Self {
        match e {
            // --out names a folder that is not ours: an argument to change.
            dzctl_sim::outdir::OutDirError::NotAnOutput { .. } => CliError::Input(e.to_string()),
            _ => CliError::Run(e.to_string()),
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(m) | CliError::Run(m) => write!(f, "{m}"),
        }
    }
}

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
    /// A typed error of the library, printed by its Display: an input (exit code 2) or a run
    /// or output that failed (exit code 1), as the caller decides.
    Typed {
        /// The error.
        error: Box<dyn std::error::Error + Send + Sync>,
        /// Whether it is an input error.
        input: bool,
    },
}

impl CliError {
    /// Invalid input, as a typed error (exit code 2).
    pub fn bad_input(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        CliError::Typed {
            error: Box::new(e),
            input: true,
        }
    }

    /// A run or an output that failed, as a typed error (exit code 1).
    pub fn failed(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        CliError::Typed {
            error: Box::new(e),
            input: false,
        }
    }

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
            CliError::Typed { error, input: true } => CliError::Input(format!("{p}: {error}")),
            CliError::Typed { error, .. } => CliError::Run(format!("{p}: {error}")),
        }
    }

    /// The process exit code.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) | CliError::Typed { input: true, .. } => 2,
            CliError::Run(_) | CliError::Typed { .. } => 1,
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
            CliError::Typed { error, .. } => write!(f, "{error}"),
        }
    }
}

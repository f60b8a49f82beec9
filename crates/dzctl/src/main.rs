//! `dzctl`: reproduce the paper's simulations, run and check scenarios, run Monte-Carlo sweeps.
//!
//! Exit codes: 0 success; 1 a run or an output failed; 2 invalid input (arguments, scenario or
//! sweep file). A claim that does not hold is reported, not an error.

#![forbid(unsafe_code)]

#[macro_use]
mod print;
mod bench_cmd;
mod compare_cmd;
mod error;
mod fmu_cmd;
mod output;
mod paper;
mod run_cmd;
mod study_cmd;
mod sweep_cmd;
mod tune_cmd;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};
use dzctl_sim::outdir::{check_name, InputFile, OutputDir};
use dzctl_sim::scenario::Scenario;
use indicatif::{ProgressBar, ProgressStyle};

use error::CliError;

/// Observer-based adaptive control with dead-zone Lyapunov functions (Rincón, Restrepo & Hoyos 2021).
#[derive(Parser, Debug)]
#[command(name = "dzctl", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run both paper cases (and the labelled variant of case 1) and write every time series,
    /// figure and claims report.
    Reproduce {
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// Run one scenario file and write its time series, figures and claims report.
    Run {
        /// The scenario (TOML; schema in docs/scenarios.md).
        scenario: PathBuf,
        /// Output folder (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Use the sampled-data controller with this sample time (zero-order hold).
        #[arg(long)]
        sample_time: Option<f64>,
        /// The controller, instead of the scenario's `simulation.controller` (by default the
        /// paper's): `paper`, or a baseline (`pid`, `adrc`, `smc`, `dsc`) with its
        /// `[controllers.NAME]` table, which writes its time series, `result.json` (metrics),
        /// `overlay.{png,svg}` and `claims.md|json` (claims not applicable, run health).
        #[arg(long)]
        controller: Option<String>,
    },
    /// Validate a scenario file and print the theorems' condition report.
    Check {
        /// The scenario (TOML).
        scenario: PathBuf,
    },
    /// Run a Monte-Carlo sweep (parallel; shardable with --shard K/N).
    Sweep(sweep_cmd::SweepArgs),
    /// Combine the outputs of sweep shards into one summary.
    SweepMerge(sweep_cmd::MergeArgs),
    /// Time whole scenario runs in-process (median of repeats).
    Bench(bench_cmd::BenchArgs),
    /// Run scenarios with the sampled-data controller over a range of sample times.
    SamplingStudy(study_cmd::StudyArgs),
    /// Run every controller (the paper's and the baselines) on one scenario and compare them.
    Compare(compare_cmd::CompareArgs),
    /// Optimise one controller's gains on a scenario (Nelder–Mead over documented bounds).
    Tune(tune_cmd::TuneArgs),
    /// Export the scenario's sampled-data controller as an FMI 2.0 co-simulation FMU.
    ExportFmu(fmu_cmd::ExportFmuArgs),
}

/// A spinner on stderr (hidden when stderr is not a terminal).
pub fn spinner() -> ProgressBar {
    let pb = ProgressBar::new_spinner();
    pb.set_style(
        ProgressStyle::with_template("{spinner} {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    pb.enable_steady_tick(Duration::from_millis(120));
    pb
}

/// Loads a scenario, mapping errors to exit code 2.
pub fn load(path: &std::path::Path) -> Result<Scenario, CliError> {
    Scenario::load(path).map_err(|e| CliError::Input(e.to_string()))
}

/// Loads a scenario and hashes the bytes that were parsed.
pub fn load_with_hash(path: &std::path::Path) -> Result<(Scenario, InputFile), CliError> {
    let file = path.display().to_string();
    let bytes =
        std::fs::read(path).map_err(|e| CliError::Input(format!("{file}: cannot read: {e}")))?;
    let text = String::from_utf8(bytes.clone())
        .map_err(|e| CliError::Input(format!("{file}: not UTF-8 text: {e}")))?;
    let sc = Scenario::from_toml_str(&text).map_err(|mut e| {
        e.file = Some(file.clone());
        CliError::Input(e.to_string())
    })?;
    Ok((sc, InputFile::from_bytes(file, &bytes)))
}

/// `out/<folder>` for a `name` taken from `file`, refused when the name is not a folder name.
pub fn default_out(file: &str, field: &str, name: &str, folder: &str) -> Result<PathBuf, CliError> {
    check_name(name).map_err(|why| {
        CliError::Input(format!(
            "{file}: {field}: `{}` cannot name the output folder: it {why} (or give --out)",
            name.escape_debug()
        ))
    })?;
    Ok(PathBuf::from("out").join(folder))
}

/// The command line, for manifests.
pub fn command_line() -> Vec<String> {
    std::env::args().collect()
}

/// Prints the warning of an output folder whose previous writer died.
pub fn warn_stale(od: &OutputDir) {
    if let Some(s) = od.stale() {
        errln!("dzctl: warning: {s}");
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let res = match cli.command {
        Command::Reproduce { out } => paper::reproduce(&out),
        Command::Run {
            scenario,
            out,
            sample_time,
            controller,
        } => run_cmd::run(scenario, out, sample_time, controller.as_deref()),
        Command::Check { scenario } => run_cmd::check(scenario),
        Command::Sweep(a) => sweep_cmd::run(a),
        Command::SweepMerge(a) => sweep_cmd::merge(a),
        Command::Bench(a) => bench_cmd::run(a),
        Command::SamplingStudy(a) => study_cmd::run(a),
        Command::ExportFmu(a) => fmu_cmd::run(a),
        Command::Compare(a) => compare_cmd::run(a),
        Command::Tune(a) => tune_cmd::run(a),
    };
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            errln!("dzctl: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

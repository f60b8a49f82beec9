//! `dzctl sampling-study`: how the sampled-data loop degrades as the sample time grows.
//!
//! The study itself (runs per TS, judging, tables, figures) is [`dzctl_sim::study`]; this
//! command reads the arguments and scenarios, writes into an atomic output folder and prints
//! each scenario's verdict. Written: `study.csv`, `study.md`, `study.png|svg` and, for
//! `--trace-ts`, a `traces-<scenario>.png|svg` time plot per scenario.

use std::fmt::Write as _;
use std::path::PathBuf;

use dzctl_sim::outdir::{InputFile, OutputDir, Provenance};
use dzctl_sim::study::{
    check_sample_times, fmt_ts, study_scenario, write_study, write_traces, SampleTimeError,
    StudyError,
};

use crate::error::CliError;

/// The default sample times (in the scenario's time unit).
pub const DEFAULT_TS: [f64; 9] = [1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2];

/// Arguments of `dzctl sampling-study`.
#[derive(clap::Args, Debug)]
pub struct StudyArgs {
    /// Scenario files (TOML).
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Sample times, comma-separated, in the scenario's time unit (min for the reactor). The
    /// continuous-time run is always added as the reference row.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true,
          default_values_t = DEFAULT_TS)]
    pub ts: Vec<f64>,
    /// Sample times whose time series are also recorded and plotted (with the continuous
    /// reference) in `traces-<scenario>.png|svg`; none by default.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub trace_ts: Vec<f64>,
    /// Output folder.
    #[arg(long, default_value = "out/sampling-study")]
    pub out: PathBuf,
}

/// A refused sample-time list: an input error naming the flag.
fn flag_error(flag: &str, e: &SampleTimeError) -> CliError {
    CliError::Input(format!("{flag}: {e}"))
}

/// A study error for the scenario read from `path`: a refused variant is an input error.
fn study_error(path: &std::path::Path, e: &StudyError) -> CliError {
    let m = format!("{}: {e}", path.display());
    match e {
        StudyError::Scenario { .. } => CliError::Input(m),
        _ => CliError::Run(m),
    }
}

fn command_line(a: &StudyArgs, ts: &[f64], trace_ts: &[f64]) -> String {
    let mut s = String::from("dzctl sampling-study");
    for p in &a.scenarios {
        let _ = write!(s, " {}", p.display());
    }
    let list = |v: &[f64]| v.iter().map(|t| fmt_ts(*t)).collect::<Vec<_>>().join(",");
    if ts != DEFAULT_TS {
        let _ = write!(s, " --ts {}", list(ts));
    }
    if !trace_ts.is_empty() {
        let _ = write!(s, " --trace-ts {}", list(trace_ts));
    }
    let _ = write!(s, " --out {}", a.out.display());
    s
}

/// Runs the study; returns the files written (under `--out`).
pub fn run_study(a: &StudyArgs) -> Result<Vec<PathBuf>, CliError> {
    let mut scenarios = Vec::new();
    for p in &a.scenarios {
        scenarios.push((p.clone(), crate::load(p)?));
    }
    if a.ts.is_empty() {
        return Err(flag_error("--ts", &SampleTimeError::Empty));
    }
    let ts = check_sample_times(&a.ts, &scenarios).map_err(|e| flag_error("--ts", &e))?;
    let trace_ts =
        check_sample_times(&a.trace_ts, &scenarios).map_err(|e| flag_error("--trace-ts", &e))?;
    for (path, sc) in &scenarios {
        dzctl_sim::outdir::check_name(sc.name()).map_err(|why| {
            CliError::Input(format!(
                "{}: name: `{}` cannot name the traces file: it {why}",
                path.display(),
                sc.name().escape_debug()
            ))
        })?;
    }
    let od = OutputDir::begin(&a.out)?;
    crate::warn_stale(&od);
    let dir = od.path().to_path_buf();
    let pb = crate::spinner();
    let mut studies = Vec::new();
    let mut files = Vec::new();
    for (path, sc) in &scenarios {
        let name = &sc.name();
        let st = study_scenario(sc, &ts, &|t| match t {
            None => pb.set_message(format!("{name}: continuous reference")),
            Some(t) => pb.set_message(format!("{name}: TS = {t}")),
        })
        .map_err(|e| study_error(path, &e))?;
        pb.suspend(|| outln!("{}: {}", st.name, st.verdict()));
        if !trace_ts.is_empty() {
            pb.set_message(format!("{name}: traces"));
            files.extend(write_traces(sc, &trace_ts, &dir).map_err(|e| study_error(path, &e))?);
        }
        studies.push(st);
    }
    pb.set_message("writing");
    let command = command_line(a, &ts, &trace_ts);
    files.extend(write_study(&studies, &command, &dir).map_err(|e| CliError::Run(e.to_string()))?);
    pb.finish_and_clear();
    let mut inputs = Vec::new();
    for (p, _) in &scenarios {
        inputs.push(InputFile::read(p)?);
    }
    od.commit(&Provenance {
        command: "sampling-study".into(),
        args: crate::command_line(),
        inputs,
    })?;
    let files = files
        .iter()
        .filter_map(|p| p.strip_prefix(&dir).ok().map(|r| a.out.join(r)))
        .collect();
    Ok(files)
}

/// Runs the study and reports what was written.
pub fn run(a: StudyArgs) -> Result<(), CliError> {
    let files = run_study(&a)?;
    outln!("wrote {} files to {}", files.len(), a.out.display());
    Ok(())
}

//! `dzctl export-fmu`: the sampled-data controller of a scenario as an FMI 2.0 co-simulation FMU.
//!
//! The packaging is `dzctl_fmu::export_fmu`; this file maps the scenario to the FMU's start
//! values ([`config_from_scenario`]) and finds the compiled FMU binary.

use std::path::{Path, PathBuf};

use dzctl_core::{FilterPolicy, Options};
use dzctl_fmu::{FmuConfig, Units};
use dzctl_sim::scenario::{Scenario, StartPolicy};

use crate::error::CliError;

/// Arguments of `dzctl export-fmu`.
#[derive(clap::Args, Debug)]
pub struct ExportFmuArgs {
    /// The scenario whose controller parameters, initial states and open-loop phase become the
    /// FMU's start values.
    pub scenario: PathBuf,
    /// The FMU to write (`DIR/NAME.fmu`; NAME becomes the model name).
    #[arg(long)]
    pub out: PathBuf,
    /// The compiled FMU binary (default: `libdzctl_fmu.so` next to this executable, as
    /// `cargo build --release -p dzctl-fmu` leaves it).
    #[arg(long)]
    pub binary: Option<PathBuf>,
}

/// The unit inside the parentheses of a label such as `"C_b (mol/L)"`.
fn unit_of(label: &str) -> Option<String> {
    let open = label.rfind('(')?;
    let close = label.rfind(')')?;
    (close > open + 1).then(|| label[open + 1..close].trim().to_string())
}

/// Scenario → FMU start values: the one place that knows the scenario's layout.
pub fn config_from_scenario(sc: &Scenario) -> FmuConfig {
    let plant = sc.plant();
    let u = plant.units();
    let x0 = plant.initial_state();
    let known = plant.known(0.0, &x0);
    let options = Options {
        manual_filters: match sc.controller_spec().start {
            StartPolicy::Bumpless => FilterPolicy::Hold,
            StartPolicy::FromT0 => FilterPolicy::Run,
        },
        ..Options::default()
    };
    FmuConfig {
        params: *sc.params(),
        init: *sc.init(),
        options,
        open_loop_duration: sc.t_close(),
        open_loop_u: sc.open_loop().u,
        input_starts: [
            x0[0],
            sc.command().prepare().eval(0.0),
            known.f_1a,
            known.f_1b,
            known.f_2c,
        ],
        units: Units {
            x1: unit_of(u.x1),
            x2: unit_of(u.x2),
            u: unit_of(u.u),
            time: unit_of(u.time),
        },
        description: format!(
            "dzctl sampled-data controller (Rincon, Restrepo & Hoyos 2021), start values from scenario {}",
            sc.name()
        ),
    }
}

fn default_binary() -> Result<PathBuf, CliError> {
    let exe =
        std::env::current_exe().map_err(|e| CliError::Run(format!("current executable: {e}")))?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    Ok(dir.join(dzctl_fmu::binary_file_name()))
}

/// Runs `dzctl export-fmu`.
pub fn run(a: ExportFmuArgs) -> Result<(), CliError> {
    let sc = crate::load(&a.scenario)?;
    let name = a
        .out
        .file_stem()
        .and_then(|s| s.to_str())
        .filter(|s| !s.is_empty())
        .ok_or_else(|| CliError::Input(format!("--out {}: needs a file name", a.out.display())))?
        .to_string();
    let binary = match a.binary {
        Some(b) => b,
        None => default_binary()?,
    };
    let cfg = config_from_scenario(&sc);
    dzctl_fmu::export_fmu(&cfg, &name, &binary, &a.out).map_err(|e| match e {
        dzctl_fmu::FmuError::Config(m) => CliError::Input(format!("{}: {m}", a.scenario.display())),
        dzctl_fmu::FmuError::MissingBinary(_) => CliError::Input(e.to_string()),
        other => CliError::Run(other.to_string()),
    })?;
    outln!(
        "{}: wrote FMI 2.0 co-simulation FMU {} (model {name}, binary {})",
        sc.name(),
        a.out.display(),
        binary.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::unit_of;

    #[test]
    fn units_are_read_from_labels() {
        assert_eq!(unit_of("C_b (mol/L)").as_deref(), Some("mol/L"));
        assert_eq!(unit_of("t (min)").as_deref(), Some("min"));
        assert_eq!(unit_of("x1"), None);
        assert_eq!(unit_of("x ()"), None);
    }
}

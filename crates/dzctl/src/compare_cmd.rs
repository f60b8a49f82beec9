//! `dzctl compare`: every controller on one scenario (logic in `dzctl_sim::compare`).

use std::path::PathBuf;

use clap::Args;
use dzctl_sim::compare::{compare, parse_controllers, CompareError};
use dzctl_sim::outdir::{OutputDir, Provenance};

use crate::error::CliError;

/// Arguments of `dzctl compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The scenario (TOML), with a `[controllers.NAME]` table for each baseline compared.
    pub scenario: PathBuf,
    /// Comma-separated controllers (paper, pid, adrc, smc, dsc), or `all`.
    #[arg(long, default_value = "all")]
    pub controllers: String,
    /// Output folder (default: out/<scenario name>-compare).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `dzctl compare`.
///
/// # Errors
/// Exit 2 for an unknown controller or a missing or invalid table; exit 1 for a failed run or
/// output.
pub fn run(a: CompareArgs) -> Result<(), CliError> {
    let names = parse_controllers(&a.controllers)
        .map_err(|e| CliError::Input(format!("--controllers: {e}")))?;
    let (sc, input) = crate::load_with_hash(&a.scenario)?;
    let source = a.scenario.display().to_string();
    for &n in &names {
        dzctl_sim::controller::build(&sc, n).map_err(|mut e| {
            e.file = Some(source.clone());
            CliError::Input(e.to_string())
        })?;
    }
    let dir = match a.out {
        Some(d) => d,
        None => crate::default_out(
            &source,
            "name",
            &sc.file.name,
            &format!("{}-compare", sc.file.name),
        )?,
    };
    let od = OutputDir::begin(&dir)?;
    crate::warn_stale(&od);
    let pb = crate::spinner();
    pb.set_message(format!(
        "{}: running {} controllers",
        sc.file.name,
        names.len()
    ));
    let cmp = compare(&sc, &names, od.path()).map_err(|e| match e {
        CompareError::Scenario(mut s) => {
            s.file = Some(source.clone());
            CliError::Input(s.to_string())
        }
        e => CliError::Run(format!("{source}: {e}")),
    })?;
    pb.finish_and_clear();
    od.commit(&Provenance {
        command: "compare".into(),
        args: crate::command_line(),
        inputs: vec![input],
    })?;
    outln!(
        "{}: compared {} controllers; wrote {}",
        sc.file.name,
        cmp.controllers.len(),
        dir.display()
    );
    for r in &cmp.controllers {
        let w = &r.window;
        let f = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |x| format!("{x:.4e}"));
        outln!(
            "  {:<6} IAE {}  ISE {}  max|e| {}  TV(u) {}  claims {}",
            r.name,
            f(w.iae),
            f(w.ise),
            f(w.max_abs_error),
            f(w.u_total_variation),
            if r.claims_apply {
                format!("{}/{} hold", r.claims_holding, r.claims.len())
            } else {
                "not applicable".to_string()
            }
        );
    }
    Ok(())
}

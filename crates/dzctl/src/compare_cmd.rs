//! `dzctl compare`: every controller on one scenario (logic in `dzctl_sim::compare`).

use std::path::PathBuf;

use clap::Args;
use dzctl_sim::compare::{compare, parse_controllers, CompareError};
use dzctl_sim::outdir::{InputFile, OutputDir, Provenance};

use crate::error::CliError;

/// Arguments of `dzctl compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The scenario (TOML), with a `[controllers.NAME]` table for each baseline compared.
    pub scenario: PathBuf,
    /// Comma-separated controllers (paper, pid, adrc, smc, dsc), or `all`.
    #[arg(long, default_value = "all")]
    pub controllers: String,
    /// A parameter fragment merged into the scenario before it is read (e.g. the `tuned.toml`
    /// of `dzctl tune`): its keys replace the scenario's, table by table. Repeatable.
    #[arg(long)]
    pub params: Vec<PathBuf>,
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
    let (mut sc, input) = crate::load_with_hash(&a.scenario)?;
    let source = a.scenario.display().to_string();
    let mut inputs = vec![input];
    if !a.params.is_empty() {
        let mut text = std::fs::read_to_string(&a.scenario)
            .map_err(|e| CliError::Input(format!("{source}: cannot read: {e}")))?;
        for p in &a.params {
            let file = p.display().to_string();
            let bytes = std::fs::read(p)
                .map_err(|e| CliError::Input(format!("--params {file}: cannot read: {e}")))?;
            let frag = String::from_utf8(bytes.clone())
                .map_err(|e| CliError::Input(format!("--params {file}: not UTF-8 text: {e}")))?;
            let merged = dzctl_sim::tune::merge_text(&text, &frag).map_err(|mut e| {
                e.file = Some(file.clone());
                CliError::Input(e.to_string())
            })?;
            text = merged;
            inputs.push(InputFile::from_bytes(file, &bytes));
        }
        sc = dzctl_sim::tune::merged_scenario(&text).map_err(|mut e| {
            e.file = Some(format!("{source} with --params"));
            CliError::Input(e.to_string())
        })?;
    }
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
            sc.name(),
            &format!("{}-compare", sc.name()),
        )?,
    };
    let od = OutputDir::begin(&dir)?;
    crate::warn_stale(&od);
    let pb = crate::spinner();
    pb.set_message(format!(
        "{}: running {} controllers",
        sc.name(),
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
        inputs,
    })?;
    outln!(
        "{}: compared {} controllers; wrote {}",
        sc.name(),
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

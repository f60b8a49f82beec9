//! `dzctl reproduce`: the paper's two cases (and the labelled variant of case 1), with an index.

use std::fmt::Write as _;
use std::path::Path;

use dzctl_sim::outdir::{write_atomic, InputFile, OutputDir, Provenance};
use dzctl_sim::scenario::Scenario;

use crate::error::CliError;
use crate::output::run_and_write;

/// The shipped scenario files, embedded so that `reproduce` works from any folder.
pub const PAPER_SCENARIOS: [(&str, &str, &str); 3] = [
    (
        "paper-case1.toml",
        include_str!("../../../scenarios/paper-case1.toml"),
        "Figures 2 and 3 (case 1, as printed)",
    ),
    (
        "paper-case2.toml",
        include_str!("../../../scenarios/paper-case2.toml"),
        "Figures 2 and 4 (case 2, as printed)",
    ),
    (
        "paper-case1-reachable.toml",
        include_str!("../../../scenarios/paper-case1-reachable.toml"),
        "VARIANT of case 1 (open-loop flow 0.001 L/min), not a paper case",
    ),
];

/// Runs every paper scenario into `out/<name>/` (each an atomic [`OutputDir`] with its
/// `manifest.json`) and then writes `out/index.md` and `out/claims.json` (each replaced
/// atomically, after all cases are complete).
pub fn reproduce(out: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(out).map_err(|e| CliError::io(out, &e))?;
    let pb = crate::spinner();
    let mut index = String::from(
        "# dzctl reproduce\n\nRincón, Restrepo & Hoyos (2021), Section 5. Each folder holds \
         `timeseries.csv`, `observer.png|svg` (Figure 2), `controller.png|svg` (Figures 3/4) and \
         `claims.md|json`.\n\n| scenario | paper figures | claims holding |\n|---|---|---|\n",
    );
    let mut reports = Vec::new();
    for (file, text, what) in PAPER_SCENARIOS {
        let source = format!("scenarios/{file}");
        let sc = Scenario::from_toml_str(text).map_err(|mut e| {
            e.file = Some(source.clone());
            CliError::Input(e.to_string())
        })?;
        dzctl_sim::outdir::check_name(sc.name())
            .map_err(|why| CliError::Input(format!("{source}: name: {why}")))?;
        let dir = out.join(sc.name());
        let od = OutputDir::begin(&dir)?;
        pb.suspend(|| crate::warn_stale(&od));
        let w = run_and_write(&sc, &source, od.path(), &|m| pb.set_message(m.to_string()))?;
        od.commit(&Provenance {
            command: "reproduce".into(),
            args: crate::command_line(),
            inputs: vec![InputFile::from_bytes(
                format!("{source} (embedded)"),
                text.as_bytes(),
            )],
        })?;
        let _ = writeln!(
            index,
            "| [{}]({}/claims.md) | {what} | {} of {} |",
            sc.name(),
            sc.name(),
            w.report.holding(),
            w.report.claims.len()
        );
        pb.suspend(|| {
            outln!(
                "{}: {} of {} claims hold -> {}",
                sc.name(),
                w.report.holding(),
                w.report.claims.len(),
                dir.display()
            )
        });
        reports.push(w.report);
    }
    pb.finish_and_clear();
    let idx = out.join("index.md");
    write_atomic(&idx, index.as_bytes())?;
    let js = out.join("claims.json");
    let text = serde_json::to_string_pretty(&reports).map_err(|e| CliError::Run(e.to_string()))?;
    write_atomic(&js, text.as_bytes())?;
    outln!("wrote {}", idx.display());
    Ok(())
}

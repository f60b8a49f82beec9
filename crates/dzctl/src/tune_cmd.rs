//! `dzctl tune`: one controller's gains optimised on one scenario (logic in `dzctl_sim::tune`).

use std::path::PathBuf;

use clap::Args;
use dzctl_sim::controller::ControllerName;
use dzctl_sim::outdir::{OutputDir, Provenance};
use dzctl_sim::tune::{tune, CostPreset, TuneError, TuneOptions, TuneReport, TuneResult};
use indicatif::{ProgressBar, ProgressStyle};

use crate::error::CliError;

/// Arguments of `dzctl tune`.
#[derive(Args, Debug)]
pub struct TuneArgs {
    /// The scenario (TOML), with the controller's `[controllers.NAME]` table to start from.
    pub scenario: PathBuf,
    /// The controller: paper, pid, adrc, smc or dsc.
    #[arg(long)]
    pub controller: String,
    /// The cost: `default` (ISE/ISE0 + 0.1·TV(u)/TV0 + saturated fraction, ISE0 and TV0 of the
    /// paper controller with the scenario's gains), `ise`, `iae`, `itae`.
    #[arg(long, default_value = "default")]
    pub cost: String,
    /// Budget of cost evaluations (at least the number of gains + 1).
    #[arg(long, default_value_t = 60)]
    pub budget: usize,
    /// Seed of the initial simplex.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Paper controller only: search only gains that meet Theorem 2's sufficient conditions, and
    /// also run the unconstrained search (same budget and seed) to report what they cost.
    #[arg(long)]
    pub within_conditions: bool,
    /// Judge the untuned and the tuned gains on the perturbed plants of this sweep file (its
    /// first --holdout-runs draws; its base should be the tuned scenario).
    #[arg(long)]
    pub holdout: Option<PathBuf>,
    /// Draws of the --holdout sweep evaluated.
    #[arg(long, default_value_t = 100)]
    pub holdout_runs: usize,
    /// Output folder (default: out/<scenario name>-tune-<controller>).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn arg_error(e: TuneError, source: &str) -> CliError {
    match e {
        // the library names the option; here it is the flag
        TuneError::Argument { arg, message } => {
            CliError::Input(format!("--{}: {message}", arg.replace('_', "-")))
        }
        TuneError::Scenario(mut s) => {
            s.file = Some(source.to_string());
            CliError::Input(s.to_string())
        }
        e => CliError::Run(format!("{source}: {e}")),
    }
}

fn progress(budget: usize, label: String) -> ProgressBar {
    let pb = ProgressBar::new(budget as u64);
    pb.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} evaluations {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb.set_message(label);
    pb
}

fn run_one(
    sc: &dzctl_sim::scenario::Scenario,
    opts: &TuneOptions,
    source: &str,
) -> Result<TuneResult, CliError> {
    let pb = progress(
        opts.budget,
        format!(
            "{} {}{}",
            sc.name(),
            opts.controller,
            if opts.within_conditions {
                " (within conditions)"
            } else {
                ""
            }
        ),
    );
    let best = std::sync::Mutex::new(f64::INFINITY);
    let r = tune(sc, opts, &|i, c| {
        let mut b = best
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if c < *b {
            *b = c;
            pb.set_message(format!("best cost {c:.4}"));
        }
        pb.set_position(i as u64);
    })
    .map_err(|e| arg_error(e, source));
    pb.finish_and_clear();
    r
}

/// Runs `dzctl tune`.
///
/// # Errors
/// Exit 2 for an unknown controller or cost, a budget too small, `--within-conditions` on a
/// baseline, or a missing or invalid table; exit 1 for a failed untuned run or output.
pub fn run(a: TuneArgs) -> Result<(), CliError> {
    let controller = ControllerName::parse(&a.controller).ok_or_else(|| {
        CliError::Input(format!(
            "--controller: unknown controller `{}` (dzctl has: paper, pid, adrc, smc, dsc)",
            a.controller
        ))
    })?;
    let cost = CostPreset::parse(&a.cost).map_err(|e| CliError::Input(e.to_string()))?;
    let (sc, input) = crate::load_with_hash(&a.scenario)?;
    let source = a.scenario.display().to_string();
    let opts = TuneOptions {
        controller,
        cost,
        budget: a.budget,
        seed: a.seed,
        within_conditions: a.within_conditions,
    };
    // Arguments and tables are checked before the output folder is made.
    dzctl_sim::tune::check(&sc, &opts).map_err(|e| arg_error(e, &source))?;
    let sweep = match &a.holdout {
        Some(p) => {
            if a.holdout_runs == 0 {
                return Err(CliError::Input(
                    "--holdout-runs: 0 draws judge nothing".into(),
                ));
            }
            Some(
                dzctl_sim::sweep::Sweep::load(p)
                    .map_err(|e| CliError::Input(format!("--holdout: {e}")))?,
            )
        }
        None => None,
    };
    let dir = match a.out {
        Some(d) => d,
        None => crate::default_out(
            &source,
            "name",
            sc.name(),
            &format!("{}-tune-{controller}", sc.name()),
        )?,
    };
    let od = OutputDir::begin(&dir)?;
    crate::warn_stale(&od);
    let result = run_one(&sc, &opts, &source)?;
    let unconstrained: Option<TuneResult> = if a.within_conditions {
        let o = TuneOptions {
            within_conditions: false,
            ..opts.clone()
        };
        Some(run_one(&sc, &o, &source)?)
    } else {
        None
    };
    let holdout = match &sweep {
        Some(sw) => {
            let pb = crate::spinner();
            pb.set_message(format!(
                "held-out plants: {} draws of {}",
                a.holdout_runs, sw.name
            ));
            let starts: Vec<f64> = result.gains.iter().map(|g| g.start).collect();
            let h = dzctl_sim::tune::holdout(
                sc.file(),
                sw,
                a.holdout_runs,
                controller,
                &starts,
                &result,
            );
            pb.finish_and_clear();
            Some(h)
        }
        None => None,
    };
    let report = TuneReport::new(&sc, result, unconstrained, holdout);
    report
        .write_into(od.path())
        .map_err(|(p, e)| CliError::io(&p, &e))?;
    od.commit(&Provenance {
        command: "tune".into(),
        args: crate::command_line(),
        inputs: vec![input],
    })?;
    let result = &report.result;
    outln!(
        "{}: tuned {controller} ({} cost, {} evaluations, {}): cost {:.4} -> {:.4}; wrote {}",
        sc.name(),
        cost.name(),
        result.evaluations,
        result.stopped,
        result.start_cost,
        result.tuned_cost,
        dir.display()
    );
    for (f, v) in result.tuned_fields() {
        outln!("  {f} = {v:?}");
    }
    if let (Some(u), Some(d)) = (&report.unconstrained, report.cost_of_conditions) {
        outln!(
            "  unconstrained optimum: cost {:.6}; the conditions cost {d:+.3e}",
            u.tuned_cost
        );
    }
    if let Some(h) = &report.holdout {
        let f = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |x| format!("{x:.4}"));
        outln!(
            "  held out ({} draws of {}): median cost untuned {} tuned {}; tuned better on {}",
            h.runs,
            h.sweep,
            f(h.untuned.p50),
            f(h.tuned.p50),
            h.tuned_better
        );
    }
    Ok(())
}

//! `dzctl tune`: one controller's gains optimised on one scenario (logic in `dzctl_sim::tune`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;
use dzctl_sim::controller::ControllerName;
use dzctl_sim::outdir::{OutputDir, Provenance};
use dzctl_sim::tune::{history_csv, tune, CostPreset, Holdout, TuneError, TuneOptions, TuneResult};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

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

/// `tune.json`.
#[derive(Serialize)]
struct Report<'a> {
    scenario: &'a str,
    result: &'a TuneResult,
    /// The unconstrained search of `--within-conditions`.
    unconstrained: Option<&'a TuneResult>,
    /// Tuned cost within the conditions minus the unconstrained tuned cost.
    cost_of_conditions: Option<f64>,
    /// Theorem 2's conditions on the result, as `dzctl check` reports them.
    conditions_on_result: Option<Vec<String>>,
    /// The held-out evaluation of `--holdout`.
    holdout: Option<Holdout>,
}

fn arg_error(e: TuneError, source: &str) -> CliError {
    match e {
        TuneError::Argument { .. } => CliError::Input(e.to_string()),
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
            sc.file.name,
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

fn write(path: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text).map_err(|e| CliError::io(path, &e))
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
    if a.budget == 0 {
        return Err(CliError::Input(
            "--budget: 0 cost evaluations cannot tune anything".into(),
        ));
    }
    if a.within_conditions && controller != ControllerName::Paper {
        return Err(CliError::Input(format!(
            "--within-conditions: Theorem 2's conditions are the paper controller's; the \
             {controller} controller has none"
        )));
    }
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
    dzctl_sim::tune::search_space(&sc.file, controller).map_err(|e| arg_error(e, &source))?;
    let n = dzctl_sim::tune::search_space(&sc.file, controller)
        .map(|g| g.len())
        .unwrap_or(0);
    if a.budget > dzctl_sim::tune::MAX_BUDGET {
        return Err(CliError::Input(format!(
            "--budget: {} is above the limit of {} cost evaluations",
            a.budget,
            dzctl_sim::tune::MAX_BUDGET
        )));
    }
    if a.budget < n + 1 {
        return Err(CliError::Input(format!(
            "--budget: {} is too small: the {controller} controller has {n} gains and the \
             initial simplex needs {} cost evaluations",
            a.budget,
            n + 1
        )));
    }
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
            &sc.file.name,
            &format!("{}-tune-{controller}", sc.file.name),
        )?,
    };
    let od = OutputDir::begin(&dir)?;
    crate::warn_stale(&od);
    let result = run_one(&sc, &opts, &source)?;
    let unconstrained = if a.within_conditions {
        let o = TuneOptions {
            within_conditions: false,
            ..opts.clone()
        };
        Some(run_one(&sc, &o, &source)?)
    } else {
        None
    };
    let conditions_on_result = a.within_conditions.then(|| {
        let tuned = dzctl_sim::tune::apply(&sc.file, controller, &result.tuned);
        match dzctl_sim::scenario::Scenario::from_file(tuned) {
            Ok(t) => {
                let rep = dzctl_core::condition_report(&t.params, sc.file.controller.beta2, None);
                rep.all()
                    .iter()
                    .take(2)
                    .map(|c| {
                        format!(
                            "{}: {} vs {} ({:?})",
                            c.statement, c.value, c.bound, c.verdict
                        )
                    })
                    .collect()
            }
            Err(e) => vec![e.to_string()],
        }
    });
    let holdout = match &sweep {
        Some(sw) => {
            let pb = crate::spinner();
            pb.set_message(format!(
                "held-out plants: {} draws of {}",
                a.holdout_runs, sw.name
            ));
            let starts: Vec<f64> = result.gains.iter().map(|g| g.start).collect();
            let h = dzctl_sim::tune::holdout(
                &sc.file,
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
    let report = Report {
        scenario: &sc.file.name,
        result: &result,
        unconstrained: unconstrained.as_ref(),
        cost_of_conditions: unconstrained
            .as_ref()
            .map(|u| result.tuned_cost - u.tuned_cost),
        conditions_on_result,
        holdout,
    };
    let p = od.path();
    write(&p.join("tuned.toml"), &result.fragment(&sc.file.name))?;
    write(&p.join("history.csv"), &history_csv(&result))?;
    if let Some(u) = &unconstrained {
        write(
            &p.join("tuned-unconstrained.toml"),
            &u.fragment(&sc.file.name),
        )?;
        write(&p.join("history-unconstrained.csv"), &history_csv(u))?;
    }
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| CliError::Run(format!("tune.json: {e}")))?;
    write(&p.join("tune.json"), &json)?;
    write(&p.join("tune.md"), &markdown(&report))?;
    od.commit(&Provenance {
        command: "tune".into(),
        args: crate::command_line(),
        inputs: vec![input],
    })?;
    outln!(
        "{}: tuned {controller} ({} cost, {} evaluations, {}): cost {:.4} -> {:.4}; wrote {}",
        sc.file.name,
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
    if let Some(u) = &unconstrained {
        outln!(
            "  unconstrained optimum: cost {:.6}; the conditions cost {:+.3e}",
            u.tuned_cost,
            result.tuned_cost - u.tuned_cost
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

fn terms_row(label: &str, cost: f64, t: Option<&dzctl_sim::tune::CostTerms>) -> String {
    match t {
        Some(t) => format!(
            "| {label} | {cost:.4} | {:.4e} | {:.4e} | {:.4e} | {:.4e} | {:.2} |\n",
            t.ise,
            t.iae,
            t.itae,
            t.tv,
            100.0 * t.saturated
        ),
        None => format!("| {label} | {cost:.4} | – | – | – | – | – |\n"),
    }
}

fn markdown(r: &Report<'_>) -> String {
    let t = r.result;
    let mut s = format!(
        "# Tune: {} on {}\n\nCost `{}`: {}. Budget {} evaluations, seed {}, {} made ({}); best at \
         evaluation {}.\n\n",
        t.controller,
        r.scenario,
        t.cost.name(),
        t.cost_formula,
        t.budget,
        t.seed,
        t.evaluations,
        t.stopped,
        t.best_index
    );
    s.push_str("| gains | cost | ISE | IAE | ITAE | TV(u) | saturated % |\n|---|---|---|---|---|---|---|\n");
    s.push_str(&terms_row("untuned", t.start_cost, Some(&t.start_terms)));
    s.push_str(&terms_row("tuned", t.tuned_cost, t.tuned_terms.as_ref()));
    if let Some(u) = r.unconstrained {
        s.push_str(&terms_row(
            "tuned, unconstrained",
            u.tuned_cost,
            u.tuned_terms.as_ref(),
        ));
    }
    s.push_str("\n| gain | field | bounds | scale | untuned | tuned |");
    if r.unconstrained.is_some() {
        s.push_str(" unconstrained |\n|---|---|---|---|---|---|---|\n");
    } else {
        s.push_str("\n|---|---|---|---|---|---|\n");
    }
    for (i, g) in t.gains.iter().enumerate() {
        let _ = write!(
            s,
            "| {} | `{}` | [{:.4e}, {:.4e}] | {:?} | {} | {:.6e} |",
            g.name, g.field, g.lo, g.hi, g.scale, g.start, t.tuned[i]
        );
        if let Some(u) = r.unconstrained {
            let _ = write!(s, " {:.6e} |", u.tuned[i]);
        }
        s.push('\n');
    }
    if let (Some(c), Some(d)) = (&t.conditions, r.cost_of_conditions) {
        let _ = write!(
            s,
            "\nWithin Theorem 2's conditions: k_c1·k_c2 ≥ {:.6} (β2 {}), k_f > ε = {}. They cost \
             {d:+.3e} against the unconstrained optimum.\n",
            c.kc_product_bound,
            c.beta2
                .map_or_else(|| "not given: the limit 1".to_string(), |b| b.to_string()),
            c.eps
        );
    }
    if let Some(v) = &r.conditions_on_result {
        s.push('\n');
        for l in v {
            let _ = writeln!(s, "- {l}");
        }
    }
    if let Some(h) = &r.holdout {
        let f = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |x| format!("{x:.4}"));
        let _ = write!(
            s,
            "\n## Held-out plants\n\nThe first {} draws of sweep `{}` ({} invalid), each judged \
             with the same cost (normalised by the nominal paper controller's run).\n\n| gains | mean | \
             p5 | median | p95 | max | failed |\n|---|---|---|---|---|---|---|\n",
            h.runs, h.sweep, h.invalid
        );
        for (label, st, failed) in [
            ("untuned", &h.untuned, h.untuned_failed),
            ("tuned", &h.tuned, h.tuned_failed),
        ] {
            let _ = writeln!(
                s,
                "| {label} | {} | {} | {} | {} | {} | {failed} |",
                f(st.mean),
                f(st.p5),
                f(st.p50),
                f(st.p95),
                f(st.max)
            );
        }
        let _ = writeln!(
            s,
            "\nThe tuned gains cost less on {} of {} draws.",
            h.tuned_better,
            h.runs - h.invalid
        );
    }
    s.push_str("\nUse: `dzctl compare SCENARIO.toml --params tuned.toml`.\n");
    s
}

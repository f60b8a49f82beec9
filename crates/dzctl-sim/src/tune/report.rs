//! What a tune reports: `tuned.toml`, `history.csv`, `tune.json` and `tune.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{CostTerms, Holdout, TuneResult};
use crate::controller::ControllerName;
use crate::scenario::Scenario;

/// The history as CSV: `evaluation,cost,GAIN…,failed`.
#[must_use]
pub fn history_csv(r: &TuneResult) -> String {
    let mut s = String::from("evaluation,cost");
    for g in &r.gains {
        s.push(',');
        s.push_str(g.name);
    }
    s.push_str(",failed\n");
    for e in &r.history {
        s.push_str(&format!("{},{:e}", e.index, e.cost));
        for v in &e.gains {
            s.push_str(&format!(",{v:e}"));
        }
        let f = e
            .failed
            .as_deref()
            .unwrap_or("")
            .replace(['"', '\n', ','], " ");
        s.push_str(&format!(",{f}\n"));
    }
    s
}

/// `tune.json`: a tune's result, the unconstrained search of `--within-conditions`, Theorem 2's
/// conditions on the result, and the held-out evaluation.
#[derive(Clone, Debug, Serialize)]
pub struct TuneReport {
    /// The scenario's name.
    pub scenario: String,
    /// The tune.
    pub result: TuneResult,
    /// The unconstrained search of `--within-conditions` (same budget and seed).
    pub unconstrained: Option<TuneResult>,
    /// Tuned cost within the conditions minus the unconstrained tuned cost.
    pub cost_of_conditions: Option<f64>,
    /// Theorem 2's conditions (eqs. 96, 90) on the tuned gains, as `dzctl check` reports them.
    pub conditions_on_result: Option<Vec<String>>,
    /// The held-out evaluation.
    pub holdout: Option<Holdout>,
}

impl TuneReport {
    /// The report of `result` on `sc`, with the conditions judged on the tuned gains when the
    /// search was made within them.
    #[must_use]
    pub fn new(
        sc: &Scenario,
        result: TuneResult,
        unconstrained: Option<TuneResult>,
        holdout: Option<Holdout>,
    ) -> Self {
        let name = ControllerName::parse(result.controller);
        let within = result.conditions.is_some();
        let conditions_on_result = name.filter(|_| within).map(|name| {
            let tuned = super::apply(sc.file(), name, &result.tuned);
            match Scenario::from_file(tuned) {
                Ok(t) => {
                    let rep =
                        dzctl_core::condition_report(t.params(), sc.controller_spec().beta2, None);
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
        Self {
            scenario: sc.name().to_string(),
            cost_of_conditions: unconstrained
                .as_ref()
                .map(|u| result.tuned_cost - u.tuned_cost),
            result,
            unconstrained,
            conditions_on_result,
            holdout,
        }
    }

    /// Writes `tuned.toml`, `history.csv` (and their `-unconstrained` twins), `tune.json` and
    /// `tune.md` into `dir`; returns the paths.
    ///
    /// # Errors
    /// The first file that could not be written, with its path.
    pub fn write_into(&self, dir: &Path) -> Result<Vec<PathBuf>, (PathBuf, std::io::Error)> {
        let mut files: Vec<(&str, String)> = vec![
            ("tuned.toml", self.result.fragment(&self.scenario)),
            ("history.csv", history_csv(&self.result)),
        ];
        if let Some(u) = &self.unconstrained {
            files.push(("tuned-unconstrained.toml", u.fragment(&self.scenario)));
            files.push(("history-unconstrained.csv", history_csv(u)));
        }
        let json = serde_json::to_string_pretty(self)
            .map_err(|e| (dir.join("tune.json"), std::io::Error::other(e)))?;
        files.push(("tune.json", json));
        files.push(("tune.md", self.to_markdown()));
        let mut out = Vec::new();
        for (name, text) in files {
            let p = dir.join(name);
            std::fs::write(&p, text).map_err(|e| (p.clone(), e))?;
            out.push(p);
        }
        Ok(out)
    }

    /// `tune.md`.
    #[must_use]
    pub fn to_markdown(&self) -> String {
        let t = &self.result;
        let mut s = format!(
            "# Tune: {} on {}\n\nCost `{}`: {}. Budget {} evaluations, seed {}, {} made ({}); \
             best at evaluation {}.\n\n",
            t.controller,
            self.scenario,
            t.cost.name(),
            t.cost_formula,
            t.budget,
            t.seed,
            t.evaluations,
            t.stopped,
            t.best_index
        );
        s.push_str(
            "| gains | cost | ISE | IAE | ITAE | TV(u) | saturated % |\n|---|---|---|---|---|---|---|\n",
        );
        s.push_str(&terms_row("untuned", t.start_cost, Some(&t.start_terms)));
        s.push_str(&terms_row("tuned", t.tuned_cost, t.tuned_terms.as_ref()));
        if let Some(u) = &self.unconstrained {
            s.push_str(&terms_row(
                "tuned, unconstrained",
                u.tuned_cost,
                u.tuned_terms.as_ref(),
            ));
        }
        s.push_str("\n| gain | field | bounds | scale | untuned | tuned |");
        if self.unconstrained.is_some() {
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
            if let Some(u) = &self.unconstrained {
                let _ = write!(s, " {:.6e} |", u.tuned[i]);
            }
            s.push('\n');
        }
        if let (Some(c), Some(d)) = (&t.conditions, self.cost_of_conditions) {
            let _ = write!(
                s,
                "\nWithin Theorem 2's conditions: k_c1·k_c2 ≥ {:.6} (β2 {}), k_f > ε = {}. They \
                 cost {d:+.3e} against the unconstrained optimum.\n",
                c.kc_product_bound,
                c.beta2
                    .map_or_else(|| "not given: the limit 1".to_string(), |b| b.to_string()),
                c.eps
            );
        }
        if let Some(v) = &self.conditions_on_result {
            s.push('\n');
            for l in v {
                let _ = writeln!(s, "- {l}");
            }
        }
        if let Some(h) = &self.holdout {
            let f = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |x| format!("{x:.4}"));
            let _ = write!(
                s,
                "\n## Held-out plants\n\nThe first {} draws of sweep `{}` ({} invalid), each \
                 judged with the same cost (normalised by the nominal paper controller's run).\n\n\
                 | gains | mean | p5 | median | p95 | max | failed |\n|---|---|---|---|---|---|---|\n",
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
}

fn terms_row(label: &str, cost: f64, t: Option<&CostTerms>) -> String {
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

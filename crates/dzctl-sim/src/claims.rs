//! The claims report: each claim of the paper's Section 5 and Theorems 1–2, the measured figure,
//! whether it holds, and, where it does not, why.

use dzctl_core::{condition_report, Condition, Params, Verdict};
use serde::{Deserialize, Serialize};

use crate::controller::SimController;
use crate::metrics::{Metrics, MetricsConfig};
use crate::scenario::Scenario;

/// One claim, measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Claim {
    /// Identifier.
    pub id: String,
    /// The claim as the paper makes it, with its source.
    pub statement: String,
    /// What was measured, in words with the numbers.
    pub measured: String,
    /// The measured figure.
    pub value: f64,
    /// The bound it is compared with.
    pub bound: f64,
    /// Whether the claim was measured and holds in this run (false when it fails and when it
    /// was not evaluated: see [`Claim::status`]).
    pub holds: bool,
    /// Holds, fails, or not evaluated (its window had no data).
    pub status: Status,
    /// Why it does not hold, or why it was not evaluated (empty when it holds).
    pub why: Vec<String>,
}

/// The verdict on one claim.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Status {
    /// Measured, and it holds.
    Holds,
    /// Measured, and it does not hold.
    Fails,
    /// The data the claim is judged on is missing (an empty window, every sample faulty):
    /// nothing is said about it.
    NotEvaluated,
    /// The controller has none of the paper's signals the claim is about (x̂1, x̂2, θ̂, e1, …):
    /// the claims of Theorems 1–2 say nothing about it.
    NotApplicable,
}

impl Status {
    /// As written in reports.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Holds => "holds",
            Status::Fails => "fails",
            Status::NotEvaluated => "not evaluated",
            Status::NotApplicable => "not applicable",
        }
    }
}

/// What a run's data can and cannot support: faults, non-finite values, empty windows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct RunHealth {
    /// Rows recorded.
    pub rows: usize,
    /// Controller samples whose output did not come from the law (held or fallback input).
    pub faulty_samples: usize,
    /// Rows recorded at such samples (left out of every claim's window).
    pub faulty_rows: usize,
    /// Rows with a non-finite value.
    pub nonfinite_rows: usize,
    /// Rows where −f_1a fell below its floor in the division of eq. (67); `None` (`null`) for
    /// a controller without the paper's signals, where it is not measured.
    pub f1a_clamped_rows: Option<usize>,
    /// Windows of the claims that hold no data, in words.
    pub empty_windows: Vec<String>,
    /// Work limits the run hit, in words (e.g. the sampled controller's sub-step cap).
    #[serde(default)]
    pub work_limits: Vec<String>,
}

impl RunHealth {
    /// True when nothing limits what the claims can say.
    #[must_use]
    pub fn is_clean(&self) -> bool {
        self.faulty_samples == 0
            && self.nonfinite_rows == 0
            && self.f1a_clamped_rows.unwrap_or(0) == 0
            && self.empty_windows.is_empty()
            && self.work_limits.is_empty()
    }
}

/// The data windows claims are judged on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Window {
    /// Every row from the law.
    Run,
    /// Closed loop, rows from the law.
    Closed,
    /// Closed loop from `t_close + settle_time`, rows from the law.
    Settled,
    /// The last quarter of the run.
    Late,
}

impl Window {
    /// Why the window cannot support a claim, if it cannot.
    fn missing(self, m: &Metrics) -> Option<String> {
        match self {
            Window::Run if m.rows - m.faulty_rows == 0 => {
                Some("no row of the run has an output from the control law".into())
            }
            Window::Closed if m.closed_rows < 2 || m.closed_time <= 0.0 => Some(format!(
                "the closed loop (from t = {}) holds {} row(s) from the control law over {} time units:                  nothing to judge",
                g(m.t_close),
                m.closed_rows,
                g(m.closed_time)
            )),
            Window::Settled if m.settled_rows == 0 => Some(format!(
                "the settled window (closed loop from t = {} to the end at t = {}) holds no row from                  the control law: the horizon ends before the settling time, or every sample was faulty",
                g(m.t_settled),
                g(m.t_end)
            )),
            Window::Late if m.late_rows < 2 => Some(format!(
                "the last quarter of the run holds {} row(s): θ̂'s late change is not measured",
                m.late_rows
            )),
            _ => None,
        }
    }
}

/// One sufficient condition of the theorems, as reported.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConditionEntry {
    /// Identifier.
    pub id: String,
    /// The condition.
    pub statement: String,
    /// Value checked.
    pub value: f64,
    /// Bound.
    pub bound: f64,
    /// `holds`, `fails` or `unknown`.
    pub verdict: String,
}

impl From<Condition> for ConditionEntry {
    fn from(c: Condition) -> Self {
        Self {
            id: c.id.to_string(),
            statement: c.statement.to_string(),
            value: c.value,
            bound: c.bound,
            verdict: match c.verdict {
                Verdict::Holds => "holds",
                Verdict::Fails => "fails",
                Verdict::Unknown => "unknown",
            }
            .to_string(),
        }
    }
}

/// The whole report of one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClaimsReport {
    /// Scenario name.
    pub scenario: String,
    /// Scenario description.
    pub description: String,
    /// Sample time of a sampled-data run (None: continuous).
    pub sample_time: Option<f64>,
    /// The controller that ran (`paper`, a baseline's name, or a library user's controller's).
    #[serde(default = "paper_name")]
    pub controller: String,
    /// The theorems' sufficient conditions.
    pub conditions: Vec<ConditionEntry>,
    /// What the run's data can support.
    pub health: RunHealth,
    /// The claims.
    pub claims: Vec<Claim>,
    /// The metrics behind them.
    pub metrics: Metrics,
}

impl ClaimsReport {
    /// Number of claims that hold.
    #[must_use]
    pub fn holding(&self) -> usize {
        self.count(Status::Holds)
    }

    /// Number of claims with `status`.
    #[must_use]
    pub fn count(&self, status: Status) -> usize {
        self.claims.iter().filter(|c| c.status == status).count()
    }
}

fn paper_name() -> String {
    "paper".into()
}

/// The accumulator settings a scenario implies.
#[must_use]
pub fn metrics_config(sc: &Scenario) -> MetricsConfig {
    MetricsConfig {
        eps: sc.params().eps,
        a_2: sc.params().a_2,
        t_close: sc.t_close(),
        settle_time: sc.claims_spec().settle_time,
        u_min: sc.params().u_min,
        u_max: sc.params().u_max,
        chatter_amplitude: sc.claims_spec().chatter_amplitude,
        horizon: sc.simulation().horizon,
        saturation_tolerance: sc.claims_spec().saturation_tolerance
            * (sc.params().u_max - sc.params().u_min),
    }
}

/// The run health a run's metrics show.
#[must_use]
pub fn health(m: &Metrics) -> RunHealth {
    let empty_windows = [Window::Run, Window::Closed, Window::Settled, Window::Late]
        .into_iter()
        .filter_map(|w| w.missing(m))
        .collect();
    RunHealth {
        rows: m.rows,
        faulty_samples: m.faulty_samples,
        faulty_rows: m.faulty_rows,
        nonfinite_rows: m.nonfinite_rows,
        f1a_clamped_rows: Some(m.f1a_clamped_rows),
        empty_windows,
        work_limits: Vec::new(),
    }
}

fn g(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e-3 && v.abs() < 1e4 {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

/// Reasons that apply to every tracking claim of the run.
fn tracking_reasons(sc: &Scenario, m: &Metrics, p: &Params, conds: &[Condition]) -> Vec<String> {
    let mut why = Vec::new();
    let plant = sc.plant();
    if plant.output_nondecreasing(p.u_min) && m.x1_at_close > m.r_closed_range[0] + p.eps {
        why.push(format!(
            "unreachable command: x1 = {} at the loop closure (t = {}), but r falls to {} \
             afterwards; this plant's x1 cannot decrease for u >= u_min = {} (a batch reactor only \
             adds base), so e1 cannot return to the band",
            g(m.x1_at_close),
            g(m.t_close),
            g(m.r_closed_range[0]),
            g(p.u_min)
        ));
    }
    if m.saturation_fraction > sc.claims_spec().saturation_max_fraction {
        why.push(format!(
            "u_nc lies outside [u_min, u_max] during {:.1}% of the closed loop; Theorem 2's proof \
             covers only moments without saturation",
            100.0 * m.saturation_fraction
        ));
    }
    for c in conds {
        if c.verdict == Verdict::Fails {
            why.push(format!(
                "sufficient condition fails: {} (value {}, bound {}), so Theorem 2's guarantee does \
                 not apply",
                c.statement,
                g(c.value),
                g(c.bound)
            ));
        }
    }
    why
}

/// Work limits a run of `sc` hits by construction: a sample time longer than the sampled
/// controller's sub-steps can cover (`max_substeps` × `max_substep`, 64 × 10·τ_T1 by default),
/// where its states are integrated with steps longer than the bound it documents.
#[must_use]
pub fn work_limits(sc: &Scenario) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(ts) = sc.simulation().sample_time {
        let o = dzctl_core::Options::default();
        let substep = o.max_substep.unwrap_or(10.0 * sc.params().tau_t1);
        let cap = f64::from(o.max_substeps) * substep;
        if ts > cap {
            out.push(format!(
                "the sample time {ts} exceeds {} sub-steps of {substep:e} (10·τ_T1): the \
                 controller's states were integrated in steps of {:e}, coarser than its bound",
                o.max_substeps,
                ts / f64::from(o.max_substeps)
            ));
        }
    }
    out
}

/// Builds the report from a run's metrics.
#[must_use]
pub fn evaluate(sc: &Scenario, m: &Metrics) -> ClaimsReport {
    let p = sc.params();
    let cl = &sc.claims_spec();
    let slack = 1.0 + cl.band_slack;
    let eps = p.eps;
    let cr = condition_report(
        p,
        sc.controller_spec().beta2,
        Some((m.neg_f1a_range[0], m.neg_f1a_range[1])),
    );
    let conds = cr.all();
    let track_why = tracking_reasons(sc, m, p, &conds);
    let mut claims = Vec::new();
    let mut push = |id: &str,
                    windows: &[Window],
                    statement: &str,
                    measured: String,
                    value: f64,
                    bound: f64,
                    holds: bool,
                    why: Vec<String>| {
        let missing: Vec<String> = windows.iter().filter_map(|w| w.missing(m)).collect();
        let (status, why) = if !missing.is_empty() {
            (Status::NotEvaluated, missing)
        } else if holds {
            (Status::Holds, Vec::new())
        } else {
            (Status::Fails, why)
        };
        claims.push(Claim {
            id: id.into(),
            statement: statement.into(),
            measured: if status == Status::NotEvaluated {
                "not evaluated: no data".into()
            } else {
                measured
            },
            value: if status == Status::NotEvaluated {
                f64::NAN
            } else {
                value
            },
            bound,
            holds: status == Status::Holds,
            status,
            why,
        });
    };

    // Theorem 1 (Tii), Section 5 "remains in the compact set"
    let holds = m.max_abs_x1_bar <= eps * slack;
    push(
        "observer_x1_band",
        &[Window::Run],
        "x̄1 = x̂1 − x1 stays in [−ε, ε] (Theorem 1 Tii; Section 5, Figure 2b)",
        format!(
            "max |x̄1| = {} over the run (ε = {}); outside the band {:.2}% of the time",
            g(m.max_abs_x1_bar),
            g(eps),
            100.0 * m.x1_bar_outside_fraction
        ),
        m.max_abs_x1_bar,
        eps,
        holds,
        vec![format!(
            "the observer error left the band: max |x̄1| = {} > ε = {}",
            g(m.max_abs_x1_bar),
            g(eps)
        )],
    );

    // Theorem 1 (Tiii)
    let [lo, hi] = m.delta2_over_a2;
    let [xlo, xhi] = m.x2_bar_settled;
    let tol = cl.band_slack * lo.abs().max(hi.abs()).max(eps) + 1e-15;
    let holds = xlo >= lo - tol && xhi <= hi + tol;
    let dist = (lo - xlo).max(xhi - hi).max(0.0);
    push(
        "observer_x2_set",
        &[Window::Settled],
        "x̄2 = x̂2 − x2 converges to [min δ2/a_2, max δ2/a_2] (Theorem 1 Tiii)",
        format!(
            "after t = {}: x̄2 in [{}, {}]; the set is [{}, {}] (width {}); largest excursion beyond it {}",
            g(m.t_settled),
            g(xlo),
            g(xhi),
            g(lo),
            g(hi),
            g(hi - lo),
            g(dist)
        ),
        dist,
        0.0,
        holds,
        vec![format!(
            "x̄2 leaves Theorem 1's set by up to {} after the settling time",
            g(dist)
        )],
    );

    // Theorem 2
    let holds = m.max_abs_e1_settled <= eps * slack;
    let entry = if m.e1_last_outside.is_nan() {
        "e1 never left the band after the closure".to_string()
    } else {
        format!(
            "e1 was last outside the band at t = {}",
            g(m.e1_last_outside)
        )
    };
    push(
        "tracking_e1_converges",
        &[Window::Settled],
        "e1 = x̂1 − y_d converges to [−ε, ε] and stays (Theorem 2)",
        format!(
            "max |e1| after t = {} is {} (ε = {}); {entry}",
            g(m.t_settled),
            g(m.max_abs_e1_settled),
            g(eps)
        ),
        m.max_abs_e1_settled,
        eps,
        holds,
        track_why.clone(),
    );
    let holds = m.max_abs_e1_closed <= eps * slack;
    push(
        "tracking_e1_always",
        &[Window::Closed],
        "e1 remains in [−ε, ε] from the loop closure on (Section 5, Figures 3c,d and 4c,d)",
        format!(
            "max |e1| from the closure = {}; outside the band {:.2}% of the closed loop",
            g(m.max_abs_e1_closed),
            100.0 * m.e1_outside_fraction
        ),
        m.max_abs_e1_closed,
        eps,
        holds,
        track_why.clone(),
    );

    // θ̂
    let change = m.theta_change[0].max(m.theta_change[1]);
    // dθ̂/dt = Γ|f_v1|φ is exactly zero while f_v1 = 0; an implicit integrator still moves θ̂ by
    // round-off of the order of its absolute tolerance, which is not a change of θ̂.
    let theta_tol = if sc.simulation().sample_time.is_some() {
        0.0
    } else {
        10.0 * sc.tol().atol
    };
    let late_bound = 0.05 * change + theta_tol;
    let finite = m.theta_final.iter().all(|v| v.is_finite());
    let holds = finite && m.theta_late_change <= late_bound;
    push(
        "theta_bounded",
        &[Window::Late],
        "θ̂ remains bounded, with no excessive increase (Theorem 1 Ti)",
        format!(
            "θ̂ moved by {} in all, {} over the last quarter of the run; final θ̂ = [{}, {}]",
            g(change),
            g(m.theta_late_change),
            g(m.theta_final[0]),
            g(m.theta_final[1])
        ),
        m.theta_late_change,
        late_bound,
        holds,
        vec![if finite {
            format!(
                "θ̂ still grows late in the run: {} over the last quarter, more than 5% of its total change {}",
                g(m.theta_late_change),
                g(change)
            )
        } else {
            "θ̂ is not finite".into()
        }],
    );
    let holds = finite && change <= theta_tol;
    push(
        "theta_constant",
        &[Window::Run],
        "θ̂ stays at its initial value, since f_v1 = 0 throughout (Section 5)",
        format!(
            "max |θ̂ − θ̂(t0)| = [{}, {}]",
            g(m.theta_change[0]),
            g(m.theta_change[1])
        ),
        change,
        theta_tol,
        holds,
        vec![format!(
            "x̄1 left the band (max |x̄1| = {}), f_v1 was non-zero and θ̂ moved by {}",
            g(m.max_abs_x1_bar),
            g(change)
        )],
    );

    // chattering
    let holds = m.u_reversal_rate <= cl.chatter_max_rate;
    push(
        "no_chattering",
        &[Window::Closed],
        "the input shows no chattering (Section 5, Conclusions)",
        format!(
            "{} reversals of u larger than {}% of the input range in closed loop ({} per time unit); total variation of u {}",
            m.u_reversals,
            g(100.0 * cl.chatter_amplitude),
            g(m.u_reversal_rate),
            g(m.u_total_variation)
        ),
        m.u_reversal_rate,
        cl.chatter_max_rate,
        holds,
        vec![format!(
            "u reverses {} times per time unit, above {}",
            g(m.u_reversal_rate),
            g(cl.chatter_max_rate)
        )],
    );

    // saturation
    let holds = m.saturation_fraction <= cl.saturation_max_fraction;
    let mut why = vec![format!(
        "u_nc was outside [u_min, u_max] during {:.1}% of the closed loop in {} episodes",
        100.0 * m.saturation_fraction,
        m.saturation_episodes
    )];
    why.extend(
        track_why
            .iter()
            .filter(|w| w.starts_with("unreachable"))
            .cloned(),
    );
    push(
        "few_saturation",
        &[Window::Closed],
        "only a few moments of input saturation (Section 5, Figures 3e,f and 4e,f)",
        format!(
            "u_nc outside the limits {:.2}% of the closed loop, {} episodes",
            100.0 * m.saturation_fraction,
            m.saturation_episodes
        ),
        m.saturation_fraction,
        cl.saturation_max_fraction,
        holds,
        why,
    );

    // x1 − y_d
    let bound = cl.tracking_bound.unwrap_or(2.0 * eps);
    let holds = m.max_abs_tracking_settled <= bound * slack;
    push(
        "x1_tracking_small",
        &[Window::Settled],
        "x1 − y_d stays in a small set, since |x̄1| ≤ ε and |e1| ≤ ε give |x1 − y_d| ≤ 2ε (Section 5, Figures 3g and 4g)",
        format!(
            "max |x1 − y_d| after t = {} is {} (bound {}); IAE {}",
            g(m.t_settled),
            g(m.max_abs_tracking_settled),
            g(bound),
            g(m.iae_tracking)
        ),
        m.max_abs_tracking_settled,
        bound,
        holds,
        {
            let mut why = track_why;
            if m.max_abs_x1_bar > eps * slack {
                why.push(format!(
                    "the observer error reached max |x̄1| = {} > ε, so |x1 − y_d| ≤ |x̄1| + |e1| is not bounded by 2ε",
                    g(m.max_abs_x1_bar)
                ));
            }
            why
        },
    );

    ClaimsReport {
        scenario: sc.name().to_string(),
        description: sc.description().to_string(),
        sample_time: sc.simulation().sample_time,
        controller: paper_name(),
        conditions: conds.into_iter().map(ConditionEntry::from).collect(),
        health: RunHealth {
            work_limits: work_limits(sc),
            ..health(m)
        },
        claims,
        metrics: m.clone(),
    }
}

/// The report of a run by `ctrl`: [`evaluate`] for a controller with the paper's signals; for
/// any other, the run's health and metrics, no sufficient conditions (they are the paper's
/// design's) and every claim [`not_applicable`].
#[must_use]
pub fn judge(sc: &Scenario, ctrl: &dyn SimController, m: &Metrics) -> ClaimsReport {
    let report = evaluate(sc, m);
    if ctrl.has_paper_signals() {
        return report;
    }
    ClaimsReport {
        controller: ctrl.name().to_string(),
        health: RunHealth {
            f1a_clamped_rows: None,
            ..report.health
        },
        conditions: Vec::new(),
        claims: not_applicable(sc, ctrl.name()),
        ..report
    }
}

/// The claims of a run by a controller without the paper's signals (a baseline): every claim of
/// the report, [`Status::NotApplicable`], with no measured value (`value` NaN, written as `null`
/// in JSON) and the reason.
#[must_use]
pub fn not_applicable(sc: &Scenario, controller: &str) -> Vec<Claim> {
    evaluate(sc, &Metrics::default())
        .claims
        .into_iter()
        .map(|c| Claim {
            measured: String::new(),
            value: f64::NAN,
            holds: false,
            status: Status::NotApplicable,
            why: vec![format!(
                "the {controller} controller has no x̂1, x̂2, θ̂, e1, T_1 signals: Theorems 1–2 \
                 are about the paper's controller"
            )],
            ..c
        })
        .collect()
}

/// The report as Markdown.
#[must_use]
pub fn to_markdown(r: &ClaimsReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "# Claims report: {}\n", r.scenario);
    if !r.description.is_empty() {
        let _ = writeln!(s, "{}\n", r.description);
    }
    match r.sample_time {
        Some(ts) => {
            let _ = writeln!(s, "Sampled-data controller, sample time {}.\n", g(ts));
        }
        None => {
            let _ = writeln!(s, "Continuous-time controller integrated with the plant.\n");
        }
    }
    let applicable = r.count(Status::NotApplicable) < r.claims.len() || r.claims.is_empty();
    if applicable {
        let _ = writeln!(s, "## Sufficient conditions of the theorems\n");
        let _ = writeln!(
            s,
            "| condition | value | bound | verdict |\n|---|---|---|---|"
        );
        for c in &r.conditions {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} |",
                c.statement,
                g(c.value),
                g(c.bound),
                c.verdict
            );
        }
        let _ = writeln!(
            s,
            "\nTheorem 2's proof covers moments without input saturation only. A failed \
             condition means the guarantee does not apply; the simulation still runs.\n"
        );
    } else {
        let _ = writeln!(
            s,
            "The controller is `{}`: Theorems 1–2, their conditions and their claims are about \
             the paper's controller and do not apply to it. Its step and window metrics are in \
             `result.json`.\n",
            r.controller
        );
    }
    write_health(&mut s, &r.health);
    let not_evaluated = r.count(Status::NotEvaluated);
    let _ = if applicable {
        writeln!(
            s,
            "## Claims ({} of {} hold{})\n\n| claim | measured | holds |\n|---|---|---|",
            r.holding(),
            r.claims.len(),
            if not_evaluated > 0 {
                format!(", {not_evaluated} not evaluated")
            } else {
                String::new()
            }
        )
    } else {
        writeln!(
            s,
            "## Claims (not applicable)\n\n| claim | measured | holds |\n|---|---|---|"
        )
    };
    for c in &r.claims {
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            c.statement,
            c.measured,
            match c.status {
                Status::Holds => "yes",
                Status::Fails => "**no**",
                Status::NotEvaluated => "*not evaluated*",
                Status::NotApplicable => "*not applicable*",
            }
        );
    }
    for (status, title) in [
        (Status::Fails, "Why claims fail"),
        (Status::NotEvaluated, "Why claims were not evaluated"),
    ] {
        let listed: Vec<&Claim> = r.claims.iter().filter(|c| c.status == status).collect();
        if listed.is_empty() {
            continue;
        }
        let _ = writeln!(s, "\n## {title}\n");
        for c in listed {
            let _ = writeln!(s, "- **{}**", c.id);
            for w in &c.why {
                let _ = writeln!(s, "  - {w}");
            }
        }
    }
    s
}

fn write_health(s: &mut String, h: &RunHealth) {
    use std::fmt::Write;
    let _ = writeln!(s, "## Run health\n");
    let _ = writeln!(
        s,
        "| check | value |\n|---|---|\n| rows recorded | {} |\n| faulty controller samples (input held or fallback) | {} |\n\
         | rows at faulty samples (left out of every claim) | {} |\n| rows with a non-finite value | {} |\n\
         | rows with −f_1a below its floor | {} |",
        h.rows,
        h.faulty_samples,
        h.faulty_rows,
        h.nonfinite_rows,
        h.f1a_clamped_rows
            .map_or_else(|| "not measured (the paper's guard)".into(), |n| n.to_string())
    );
    if h.is_clean() {
        let _ = writeln!(
            s,
            "\nEvery window the claims are judged on holds data from the control law.\n"
        );
    } else {
        let _ = writeln!(
            s,
            "\n**The claims below are limited by this run's data:**\n"
        );
        if h.faulty_samples > 0 {
            let _ = writeln!(
                s,
                "- {} controller sample(s) were faulty: the input did not come from the law there",
                h.faulty_samples
            );
        }
        if let Some(n) = h.f1a_clamped_rows.filter(|n| *n > 0) {
            let _ = writeln!(
                s,
                "- −f_1a fell below its floor in {n} row(s): the law divided by the floor"
            );
        }
        for w in h.empty_windows.iter().chain(&h.work_limits) {
            let _ = writeln!(s, "- {w}");
        }
        let _ = writeln!(s);
    }
}

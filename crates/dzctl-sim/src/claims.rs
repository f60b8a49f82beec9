//! The claims report: each claim of the paper's Section 5 and Theorems 1–2, the measured figure,
//! whether it holds, and, where it does not, why.

use dzctl_core::{condition_report, Condition, Params, Verdict};
use serde::{Deserialize, Serialize};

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
    /// Whether the claim holds in this run.
    pub holds: bool,
    /// Why it does not hold (empty when it does).
    pub why: Vec<String>,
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
    /// The theorems' sufficient conditions.
    pub conditions: Vec<ConditionEntry>,
    /// The claims.
    pub claims: Vec<Claim>,
    /// The metrics behind them.
    pub metrics: Metrics,
}

impl ClaimsReport {
    /// Number of claims that hold.
    #[must_use]
    pub fn holding(&self) -> usize {
        self.claims.iter().filter(|c| c.holds).count()
    }
}

/// The accumulator settings a scenario implies.
#[must_use]
pub fn metrics_config(sc: &Scenario) -> MetricsConfig {
    MetricsConfig {
        eps: sc.params.eps,
        a_2: sc.params.a_2,
        t_close: sc.t_close(),
        settle_time: sc.file.claims.settle_time,
        u_min: sc.params.u_min,
        u_max: sc.params.u_max,
        chatter_amplitude: sc.file.claims.chatter_amplitude,
        horizon: sc.file.simulation.horizon,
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
    let plant = sc.plant.as_plant();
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
    if m.saturation_fraction > sc.file.claims.saturation_max_fraction {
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

/// Builds the report from a run's metrics.
#[must_use]
pub fn evaluate(sc: &Scenario, m: &Metrics) -> ClaimsReport {
    let p = &sc.params;
    let cl = &sc.file.claims;
    let slack = 1.0 + cl.band_slack;
    let eps = p.eps;
    let cr = condition_report(
        p,
        sc.file.controller.beta2,
        Some((m.neg_f1a_range[0], m.neg_f1a_range[1])),
    );
    let conds = cr.all();
    let track_why = tracking_reasons(sc, m, p, &conds);
    let mut claims = Vec::new();
    let mut push = |id: &str,
                    statement: &str,
                    measured: String,
                    value: f64,
                    bound: f64,
                    holds: bool,
                    why: Vec<String>| {
        claims.push(Claim {
            id: id.into(),
            statement: statement.into(),
            measured,
            value,
            bound,
            holds,
            why: if holds { Vec::new() } else { why },
        });
    };

    // Theorem 1 (Tii), Section 5 "remains in the compact set"
    let holds = m.max_abs_x1_bar <= eps * slack;
    push(
        "observer_x1_band",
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
    let theta_tol = if sc.file.simulation.sample_time.is_some() {
        0.0
    } else {
        10.0 * sc.tol.atol
    };
    let late_bound = 0.05 * change + theta_tol;
    let finite = m.theta_final.iter().all(|v| v.is_finite());
    let holds = finite && m.theta_late_change <= late_bound;
    push(
        "theta_bounded",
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
        scenario: sc.file.name.clone(),
        description: sc.file.description.clone(),
        sample_time: sc.file.simulation.sample_time,
        conditions: conds.into_iter().map(ConditionEntry::from).collect(),
        claims,
        metrics: m.clone(),
    }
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
        "\nTheorem 2's proof covers moments without input saturation only. A failed condition \
         means the guarantee does not apply; the simulation still runs.\n"
    );
    let _ = writeln!(
        s,
        "## Claims ({} of {} hold)\n\n| claim | measured | holds |\n|---|---|---|",
        r.holding(),
        r.claims.len()
    );
    for c in &r.claims {
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            c.statement,
            c.measured,
            if c.holds { "yes" } else { "**no**" }
        );
    }
    let failing: Vec<&Claim> = r.claims.iter().filter(|c| !c.holds).collect();
    if !failing.is_empty() {
        let _ = writeln!(s, "\n## Why claims fail\n");
        for c in failing {
            let _ = writeln!(s, "- **{}**", c.id);
            for w in &c.why {
                let _ = writeln!(s, "  - {w}");
            }
        }
    }
    s
}

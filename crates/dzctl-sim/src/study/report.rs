//! The sampled-data study's tables: `study.md` and `study.csv`.

use std::fmt::Write as _;

use super::{ScenarioStudy, StudyRow};

/// A sample time as short text: `1e-4`, `0.002`, `0.5`.
#[must_use]
pub fn fmt_ts(ts: f64) -> String {
    if ts < 1e-3 {
        format!("{ts:e}")
    } else {
        let s = format!("{ts}");
        if s.len() > 8 {
            format!("{ts:e}")
        } else {
            s
        }
    }
}

fn sci(v: f64) -> String {
    if v.is_nan() {
        // not measured (a controller without the paper's observer)
        "–".into()
    } else if v == 0.0 {
        "0".into()
    } else {
        format!("{v:.3e}")
    }
}

fn claims_cell(reference: &StudyRow, row: &StudyRow) -> String {
    if row.n_claims == 0 {
        // a controller without the paper's signals: the claims of Theorems 1–2 do not apply
        return "not applicable".into();
    }
    let mut s = format!("{}/{}", row.holding.len(), row.n_claims);
    if row.ts.is_none() {
        return s;
    }
    let lost: Vec<&str> = reference
        .holding
        .iter()
        .filter(|c| !row.holding.contains(c))
        .map(String::as_str)
        .collect();
    let gained: Vec<&str> = row
        .holding
        .iter()
        .filter(|c| !reference.holding.contains(c))
        .map(String::as_str)
        .collect();
    let mut notes: Vec<String> = lost.iter().map(|c| format!("−{c}")).collect();
    notes.extend(gained.iter().map(|c| format!("+{c}")));
    if !notes.is_empty() {
        let _ = write!(s, " ({})", notes.join(", "));
    }
    s
}

/// `study.md`.
#[must_use]
pub fn to_markdown(studies: &[ScenarioStudy], command: &str) -> String {
    let mut s = String::from("# Sampled-data study\n\n");
    let _ = writeln!(
        s,
        "The sampled-data controller (`Controller::step`, input held between samples: \
         zero-order hold) against the continuous-time loop, for a range of sample times TS. \
         Metrics are taken at every controller sample (continuous reference: every `output_dt`); \
         \"settled\" is the window from the loop closure plus `claims.settle_time` to the \
         horizon.\n\nReproduce with:\n\n```sh\n{command}\n```\n"
    );
    let _ = writeln!(
        s,
        "A sampled run **breaks** when, through sampling, it loses a property the continuous \
         reference has:\n\n\
         1. *non-finite*: a non-finite signal or a faulty controller sample;\n\
         2. *e1 band*: max |e1| after settling exceeds ε while the reference's does not (when \
         the reference is itself outside the band, when it exceeds the reference's by more than \
         ε);\n\
         3. *x̄1 band*: the same test for the observer error max |x̄1| over the whole run;\n\
         4. *chatter*: u reverses more often than `claims.chatter_max_rate` per time unit (by \
         more than `claims.chatter_amplitude` of the input range) while the reference does \
         not (when it already does, more than twice as often).\n\n\
         The claims column counts the claims of the claims report that hold, with the ones lost \
         (−) or gained (+) relative to the continuous reference.\n"
    );
    let _ = writeln!(
        s,
        "## Summary\n\n| scenario | ε | loop breaks from TS | largest TS below the first break |\n|---|---|---|---|"
    );
    for st in studies {
        let first = match st.first_break() {
            None => format!("does not break up to {} {}", fmt_ts(last_ts(st)), st.unit),
            Some((ts, true)) => format!("{} {}", fmt_ts(ts), st.unit),
            Some((ts, false)) => {
                format!("{} {} (but {})", fmt_ts(ts), st.unit, st.unbroken_note())
            }
        };
        let ok = st
            .sampled()
            .iter()
            .take_while(|r| r.breaks.is_empty())
            .last()
            .and_then(|r| r.ts)
            .map_or_else(
                || "none".to_string(),
                |t| format!("{} {}", fmt_ts(t), st.unit),
            );
        let _ = writeln!(s, "| {} | {} | {first} | {ok} |", st.name, st.eps);
    }
    for st in studies {
        let _ = writeln!(s, "\n## {}\n", st.name);
        if !st.description.is_empty() {
            let _ = writeln!(s, "{}\n", st.description);
        }
        let _ = writeln!(
            s,
            "ε = {}, settled from t = {} {u}, horizon {} {u}.{}\n",
            st.eps,
            st.t_settled,
            st.horizon,
            if st.reference_without_noise {
                " The continuous reference is run without the scenario's sensor noise."
            } else {
                ""
            },
            u = st.unit
        );
        let _ = writeln!(
            s,
            "| TS ({u}) | max\\|e1\\| settled | max\\|e1\\|/ε | IAE e1 | max\\|x1−y_d\\| settled | \
             max\\|x̄1\\| | saturated | TV(u) | u reversals /{u} | claims | breaks |\n\
             |---|---|---|---|---|---|---|---|---|---|---|",
            u = st.unit
        );
        let r0 = st.reference();
        for row in &st.rows {
            let m = &row.metrics;
            let ts = row.ts.map_or_else(|| "continuous".to_string(), fmt_ts);
            let breaks = if row.ts.is_none() {
                "(reference)".to_string()
            } else if row.breaks.is_empty() {
                "no".to_string()
            } else {
                format!("**yes**: {}", row.breaks.join("; "))
            };
            let _ = writeln!(
                s,
                "| {ts} | {} | {} | {} | {} | {} | {:.1}% | {} | {:.2} | {} | {breaks} |",
                sci(m.max_abs_e1_settled),
                match m.max_abs_e1_settled / st.eps {
                    v if v.is_nan() => "–".to_string(),
                    v => format!("{v:.3}"),
                },
                sci(m.iae_e1),
                sci(m.max_abs_tracking_settled),
                sci(m.max_abs_x1_bar),
                100.0 * m.saturation_fraction,
                sci(m.u_total_variation),
                m.u_reversal_rate,
                claims_cell(r0, row),
            );
        }
    }
    s
}

/// The largest sample time run.
pub(crate) fn last_ts(st: &ScenarioStudy) -> f64 {
    st.sampled().last().and_then(|r| r.ts).unwrap_or(f64::NAN)
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `study.csv`: one line per scenario and run; `ts` is empty for the continuous reference.
#[must_use]
pub fn to_csv(studies: &[ScenarioStudy]) -> String {
    let mut s = String::from(
        "scenario,ts,eps,max_abs_e1_settled,iae_e1,max_abs_tracking_settled,max_abs_x1_bar,\
         saturation_fraction,u_total_variation,u_reversal_rate,claims_holding,claims_total,\
         faults,nonfinite_rows,breaks,break_reasons\n",
    );
    for st in studies {
        for row in &st.rows {
            let m = &row.metrics;
            let _ = writeln!(
                s,
                "{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{},{},{},{},{}",
                csv_field(&st.name),
                row.ts.map_or_else(String::new, |t| format!("{t:e}")),
                st.eps,
                m.max_abs_e1_settled,
                m.iae_e1,
                m.max_abs_tracking_settled,
                m.max_abs_x1_bar,
                m.saturation_fraction,
                m.u_total_variation,
                m.u_reversal_rate,
                row.holding.len(),
                row.n_claims,
                row.faults,
                m.nonfinite_rows,
                if row.ts.is_none() {
                    String::new()
                } else {
                    (!row.breaks.is_empty()).to_string()
                },
                csv_field(&row.breaks.join("; ")),
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_times_print_short() {
        assert_eq!(fmt_ts(1e-4), "1e-4");
        assert_eq!(fmt_ts(0.002), "0.002");
        assert_eq!(fmt_ts(0.5), "0.5");
        assert_eq!(fmt_ts(1.0), "1");
    }

    #[test]
    fn csv_fields_with_commas_are_quoted() {
        assert_eq!(csv_field("a, b"), "\"a, b\"");
        assert_eq!(csv_field("ab"), "ab");
    }
}

//! The sampled-data study's figures: `study.png|svg` (metrics against TS) and
//! `traces-<scenario>.png|svg` (time plots).

use dzctl_plot::{Band, Figure, LineStyle, Panel, Series};

use super::{fmt_ts, time_unit, unit_of, variant, ScenarioStudy, StudyError, StudyRow};
use crate::record::Trace;
use crate::run::run as run_scenario;
use crate::scenario::Scenario;

/// Isolated points (each followed by a gap), drawn as dots.
fn dots(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut xs = Vec::with_capacity(2 * x.len());
    let mut ys = Vec::with_capacity(2 * x.len());
    for (a, b) in x.iter().zip(y) {
        xs.extend([*a, *a]);
        ys.extend([*b, f64::NAN]);
    }
    (xs, ys)
}

/// The finite range of every series of a panel, widened by 5 % (and to include `include`).
fn fitted_range(p: &Panel, include: Option<f64>) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in p
        .series
        .iter()
        .flat_map(|s| s.y.iter())
        .chain(include.iter())
    {
        if v.is_finite() {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let span = (hi - lo).max(1e-3 * hi.abs().max(1.0));
    Some((lo - 0.05 * span, hi + 0.05 * span))
}

/// What one panel of `study.png` shows.
struct MetricPanel {
    title: &'static str,
    y_label: String,
    /// The value from a run's metrics, ε and the number of claims holding.
    get: fn(&StudyRow, f64) -> f64,
    /// Plot log10 of the value.
    log: bool,
    /// Shade `y ≤ band` (in plotted units) with this label.
    band: Option<(f64, &'static str)>,
}

/// `study.png|svg`: eight metrics against log10 TS, one colour per scenario, dots at the sample
/// times run, the continuous reference as a dashed line of the same colour.
#[must_use]
pub fn study_figure(studies: &[ScenarioStudy]) -> Figure {
    // Units of the first scenario, or none when the scenarios disagree.
    let common = |f: fn(&ScenarioStudy) -> &String| -> String {
        match studies.first() {
            Some(s0) if studies.iter().all(|s| f(s) == f(s0)) => f(s0).clone(),
            _ => String::new(),
        }
    };
    let unit = common(|s| &s.unit);
    let x1_unit = common(|s| &s.x1_unit);
    let u_unit = common(|s| &s.u_unit);
    let paren = |u: &str| {
        if u.is_empty() {
            String::new()
        } else {
            format!(" ({u})")
        }
    };
    let xlabel = format!("log10 TS{}", paren(&unit));
    let specs = [
        MetricPanel {
            title: "(a) tracking error after settling",
            y_label: "log10(max|e1| / ε)".into(),
            get: |r, eps| r.metrics.max_abs_e1_settled / eps,
            log: true,
            band: Some((0.0, "|e1| ≤ ε")),
        },
        MetricPanel {
            title: "(b) integrated tracking error",
            y_label: format!("log10 IAE e1{}", paren(&format!("{x1_unit}·{unit}"))),
            get: |r, _| r.metrics.iae_e1,
            log: true,
            band: None,
        },
        MetricPanel {
            title: "(c) output tracking after settling",
            y_label: "log10(max|x1 − y_d| / ε)".into(),
            get: |r, eps| r.metrics.max_abs_tracking_settled / eps,
            log: true,
            band: Some((2f64.log10(), "|x1 − y_d| ≤ 2ε")),
        },
        MetricPanel {
            title: "(d) observer error, whole run",
            y_label: "log10(max|x̄1| / ε)".into(),
            get: |r, eps| r.metrics.max_abs_x1_bar / eps,
            log: true,
            band: Some((0.0, "|x̄1| ≤ ε")),
        },
        MetricPanel {
            title: "(e) input saturation",
            y_label: "u_nc outside limits (% of closed loop)".into(),
            get: |r, _| 100.0 * r.metrics.saturation_fraction,
            log: false,
            band: None,
        },
        MetricPanel {
            title: "(f) control effort",
            y_label: format!("log10 total variation of u{}", paren(&u_unit)),
            get: |r, _| r.metrics.u_total_variation,
            log: true,
            band: None,
        },
        MetricPanel {
            title: "(g) input reversals",
            y_label: format!(
                "u reversals per {}",
                if unit.is_empty() { "time unit" } else { &unit }
            ),
            get: |r, _| r.metrics.u_reversal_rate,
            log: false,
            band: None,
        },
        MetricPanel {
            title: "(h) claims of the claims report",
            y_label: "claims holding".into(),
            get: |r, _| r.holding.len() as f64,
            log: false,
            band: None,
        },
    ];
    let xs: Vec<f64> = studies
        .iter()
        .flat_map(|st| st.sampled().iter().filter_map(|r| r.ts))
        .map(f64::log10)
        .collect();
    let xlo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let xhi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut panels = Vec::new();
    for (pi, spec) in specs.iter().enumerate() {
        let mut p = Panel::new(spec.title, xlabel.clone(), spec.y_label.clone());
        let tr = |v: f64| {
            if !spec.log {
                v
            } else if v > 0.0 {
                v.log10()
            } else {
                f64::NAN
            }
        };
        for (si, st) in studies.iter().enumerate() {
            let x: Vec<f64> = st
                .sampled()
                .iter()
                .map(|r| r.ts.map_or(f64::NAN, f64::log10))
                .collect();
            let y: Vec<f64> = st
                .sampled()
                .iter()
                .map(|r| tr((spec.get)(r, st.eps)))
                .collect();
            let label = if pi == 0 {
                match st.first_break() {
                    Some((ts, _)) => format!("{} (breaks from TS = {})", st.name, fmt_ts(ts)),
                    None => format!("{} (no break)", st.name),
                }
            } else {
                String::new()
            };
            let (dx, dy) = dots(&x, &y);
            p.series.push(Series::new(label, x, y).with_color(si));
            p.series.push(Series::new("", dx, dy).with_color(si));
            let refv = tr((spec.get)(st.reference(), st.eps));
            p.series.push(
                Series::new("", vec![xlo, xhi], vec![refv, refv])
                    .with_style(LineStyle::Dashed)
                    .with_color(si),
            );
        }
        if pi == 0 {
            // a legend key only (no finite sample)
            p.series.push(
                Series::new("dashed: continuous reference", vec![xlo], vec![f64::NAN])
                    .with_style(LineStyle::Dashed)
                    .with_color(6),
            );
        }
        p.y_range = fitted_range(&p, spec.band.map(|b| b.0));
        if let (Some((edge, label)), Some((lo, _))) = (spec.band, p.y_range) {
            p.bands.push(Band {
                lo,
                hi: edge,
                label: label.into(),
            });
        }
        if xhi > xlo {
            let m = 0.02 * (xhi - xlo);
            p.x_range = Some((xlo - m, xhi + m));
        }
        panels.push(p);
    }
    Figure {
        title: "Sampled-data controller (zero-order hold) against sample time TS".into(),
        panels,
        columns: 2,
    }
}

/// Staircase of a held signal recorded at the samples: each value kept until the next sample.
fn staircase(t: &[f64], v: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut xs = Vec::with_capacity(2 * t.len());
    let mut ys = Vec::with_capacity(2 * t.len());
    for i in 0..t.len() {
        xs.push(t[i]);
        ys.push(v[i]);
        if i + 1 < t.len() {
            xs.push(t[i + 1]);
            ys.push(v[i]);
        }
    }
    (xs, ys)
}

/// The figure of `traces-<scenario>.png|svg`: e1, u, x̄1 and x1 − y_d against time for the
/// continuous reference and every sample time of `ts_list`, each run keeping every row; for a
/// controller without the paper's signals (a baseline), r − x1 and u.
///
/// # Errors
/// A refused variant, a failed run, or a trace without a column the panels need.
pub fn trace_figure(sc: &Scenario, ts_list: &[f64]) -> Result<Figure, StudyError> {
    let plant = sc.plant();
    let units = plant.units();
    let eps = sc.params().eps;
    let mut runs: Vec<(String, Trace)> = Vec::new();
    let mut variants = vec![None];
    variants.extend(ts_list.iter().map(|&t| Some(t)));
    for v in variants {
        let (vsc, _) = variant(sc, v)?;
        let mut trace = Trace::new(1);
        run_scenario(&vsc, &mut trace).map_err(|source| StudyError::Run {
            scenario: sc.name().to_string(),
            ts: v,
            source,
        })?;
        let label = v.map_or_else(
            || "continuous".to_string(),
            |t| format!("TS = {} {}", fmt_ts(t), time_unit(units.time)),
        );
        runs.push((label, trace));
    }
    let col = |tr: &Trace, n: &str| -> Result<Vec<f64>, StudyError> {
        tr.column(n)
            .map(<[f64]>::to_vec)
            .ok_or_else(|| StudyError::MissingColumn(n.to_string()))
    };
    let range = (sc.t_close(), sc.simulation().horizon);
    let xu = unit_of(units.x1, "x1 unit");
    let paper = runs
        .first()
        .is_some_and(|(_, tr)| tr.column("x1_hat").is_some());
    let mut pe = if paper {
        Panel::new(
            "(a) tracking error e1 = x̂1 − y_d",
            units.time,
            format!("e1 ({xu})"),
        )
    } else {
        Panel::new(
            "(a) tracking error r − x1",
            units.time,
            format!("r − x1 ({xu})"),
        )
    };
    let mut pu = Panel::new(
        "(b) applied input u (held between samples)",
        units.time,
        units.u,
    );
    let mut px = Panel::new(
        "(c) observer error x̄1 = x̂1 − x1",
        units.time,
        format!("x̄1 ({xu})"),
    );
    let mut py = Panel::new(
        "(d) output tracking x1 − y_d",
        units.time,
        format!("x1 − y_d ({xu})"),
    );
    for (i, (label, tr)) in runs.iter().enumerate() {
        // closed-loop rows only (the continuous row at t_close still belongs to the open loop)
        let closed = col(tr, "closed")?;
        let keep = |v: Vec<f64>| -> Vec<f64> {
            v.into_iter()
                .zip(&closed)
                .filter(|(_, c)| **c == 1.0)
                .map(|(x, _)| x)
                .collect()
        };
        let t = keep(col(tr, "t")?);
        let u = keep(col(tr, "u")?);
        let x1 = keep(col(tr, "x1")?);
        let (e1, xb, track) = if paper {
            let x1h = keep(col(tr, "x1_hat")?);
            let yd = keep(col(tr, "y_d")?);
            (
                keep(col(tr, "e1")?),
                x1h.iter().zip(&x1).map(|(a, b)| a - b).collect(),
                x1.iter().zip(&yd).map(|(a, b)| a - b).collect(),
            )
        } else {
            let r = keep(col(tr, "r")?);
            let e: Vec<f64> = r.iter().zip(&x1).map(|(a, b)| a - b).collect();
            (e, Vec::new(), Vec::new())
        };
        let (ut, uv) = if i == 0 {
            (t.clone(), u)
        } else {
            staircase(&t, &u)
        };
        let style = if i == 0 {
            LineStyle::Dashed
        } else {
            LineStyle::Solid
        };
        let color = if i == 0 { 6 } else { i - 1 };
        let line = |l: &str, x: Vec<f64>, y: Vec<f64>| {
            Series::new(l, x, y).with_style(style).with_color(color)
        };
        pe.series.push(line("", t.clone(), e1));
        pu.series.push(line(label, ut, uv));
        px.series.push(line("", t.clone(), xb));
        py.series.push(line("", t, track));
    }
    for p in [&mut pe, &mut px].into_iter().filter(|_| paper) {
        p.bands.push(Band {
            lo: -eps,
            hi: eps,
            label: "±ε".into(),
        });
    }
    // The view: everything, but at most 3 times the continuous run's extent (at least 1.5ε for
    // the errors), so that one diverging run does not flatten the others; it leaves the axes.
    for (p, floor) in [
        (&mut pe, 1.5 * eps),
        (&mut pu, 0.0),
        (&mut px, 1.5 * eps),
        (&mut py, 1.5 * eps),
    ] {
        let cont = p.series.first().map_or(0.0, |s| {
            s.y.iter()
                .filter(|v| v.is_finite())
                .fold(0.0f64, |m, v| m.max(v.abs()))
        });
        let cap = 3.0 * cont.max(floor);
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for v in p.series.iter().flat_map(|s| s.y.iter()) {
            if v.is_finite() {
                lo = lo.min(v.max(-cap));
                hi = hi.max(v.min(cap));
            }
        }
        if floor > 0.0 {
            lo = lo.min(-floor);
            hi = hi.max(floor);
        }
        if lo.is_finite() && hi > lo {
            let m = 0.05 * (hi - lo);
            p.y_range = Some((lo - m, hi + m));
        }
        // the continuous reference on top
        p.series.rotate_left(1);
    }
    for p in [&mut pe, &mut pu, &mut px, &mut py] {
        p.x_range = Some(range);
    }
    let panels = if paper {
        vec![pe, pu, px, py]
    } else {
        vec![pe, pu]
    };
    Ok(Figure {
        title: format!(
            "{}: sampled-data runs against the continuous loop",
            sc.name()
        ),
        panels,
        columns: 2,
    })
}

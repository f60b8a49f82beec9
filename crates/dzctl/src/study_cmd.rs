//! `dzctl sampling-study`: how the sampled-data loop degrades as the sample time grows.
//!
//! For every scenario the continuous-time loop is run once as the reference, then the
//! sampled-data controller ([`dzctl_core::Controller::step`], zero-order hold) at every sample
//! time of the list. Each run streams into a [`MetricsAccumulator`] (no trace is kept), the claims
//! are evaluated, and the run is judged against the reference (see [`judge`] for what "breaks"
//! means). Written: `study.csv`, `study.md`, `study.png|svg` and, for `--trace-ts`, a
//! `traces-<scenario>.png|svg` time plot per scenario.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use dzctl_plot::{render_figure, Band, Figure, LineStyle, Panel, Series};
use dzctl_sim::claims::{evaluate, metrics_config};
use dzctl_sim::metrics::{Metrics, MetricsAccumulator};
use dzctl_sim::outdir::{InputFile, OutputDir, Provenance};
use dzctl_sim::record::Trace;
use dzctl_sim::run::run as run_scenario;
use dzctl_sim::scenario::Scenario;

use crate::error::CliError;

/// The default sample times (in the scenario's time unit).
pub const DEFAULT_TS: [f64; 9] = [1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2];

/// Most controller samples one run may take (`horizon / TS`).
const MAX_SAMPLES: f64 = 5.0e7;

/// Arguments of `dzctl sampling-study`.
#[derive(clap::Args, Debug)]
pub struct StudyArgs {
    /// Scenario files (TOML).
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Sample times, comma-separated, in the scenario's time unit (min for the reactor). The
    /// continuous-time run is always added as the reference row.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true,
          default_values_t = DEFAULT_TS)]
    pub ts: Vec<f64>,
    /// Sample times whose time series are also recorded and plotted (with the continuous
    /// reference) in `traces-<scenario>.png|svg`; none by default.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub trace_ts: Vec<f64>,
    /// Output folder.
    #[arg(long, default_value = "out/sampling-study")]
    pub out: PathBuf,
}

/// One run of the study, measured.
#[derive(Clone, Debug)]
pub struct StudyRow {
    /// Sample time; `None` for the continuous-time reference.
    pub ts: Option<f64>,
    /// The run's metrics (rows at every controller sample; continuous: every `output_dt`).
    pub metrics: Metrics,
    /// Ids of the claims that hold.
    pub holding: Vec<String>,
    /// Number of claims.
    pub n_claims: usize,
    /// Faulty controller samples.
    pub faults: usize,
    /// Why the run counts as broken (empty: it does not).
    pub breaks: Vec<String>,
}

/// One scenario's rows: the reference first, then the sample times in increasing order.
#[derive(Clone, Debug)]
pub struct ScenarioStudy {
    /// Scenario name.
    pub name: String,
    /// Scenario description.
    pub description: String,
    /// ε.
    pub eps: f64,
    /// Start of the settled window.
    pub t_settled: f64,
    /// Horizon.
    pub horizon: f64,
    /// Time unit, e.g. `min`.
    pub unit: String,
    /// Unit of x1, e.g. `mol/L`.
    pub x1_unit: String,
    /// Unit of u, e.g. `L/min`.
    pub u_unit: String,
    /// The reference run had its sensor noise removed (a continuous run cannot have any).
    pub reference_without_noise: bool,
    /// Continuous reference and sampled runs.
    pub rows: Vec<StudyRow>,
}

impl ScenarioStudy {
    /// The continuous reference.
    #[must_use]
    pub fn reference(&self) -> &StudyRow {
        &self.rows[0]
    }

    /// The sampled runs.
    #[must_use]
    pub fn sampled(&self) -> &[StudyRow] {
        &self.rows[1..]
    }

    /// The smallest sample time that breaks the loop, and whether every larger one breaks too.
    #[must_use]
    pub fn first_break(&self) -> Option<(f64, bool)> {
        let s = self.sampled();
        let i = s.iter().position(|r| !r.breaks.is_empty())?;
        let all_after = s[i..].iter().all(|r| !r.breaks.is_empty());
        Some((s[i].ts.unwrap_or(f64::NAN), all_after))
    }

    /// The sample times above the first break that do not break (a non-monotone loop: the
    /// closure or a command step happens to fall on a favourable sample).
    #[must_use]
    pub fn unbroken_after_first_break(&self) -> Vec<f64> {
        let s = self.sampled();
        let Some(i) = s.iter().position(|r| !r.breaks.is_empty()) else {
            return Vec::new();
        };
        s[i..]
            .iter()
            .filter(|r| r.breaks.is_empty())
            .filter_map(|r| r.ts)
            .collect()
    }

    /// `"0.7, 1 min do not break"` for [`Self::unbroken_after_first_break`].
    fn unbroken_note(&self) -> String {
        let v = self.unbroken_after_first_break();
        let list: Vec<String> = v.iter().map(|t| fmt_ts(*t)).collect();
        format!(
            "{} {} {} not break",
            list.join(", "),
            self.unit,
            if v.len() == 1 { "does" } else { "do" }
        )
    }
}

/// The unit inside the parentheses of a label such as `t (min)`, or `default`.
fn unit_of(label: &str, default: &str) -> String {
    match (label.find('('), label.rfind(')')) {
        (Some(a), Some(b)) if b > a + 1 => label[a + 1..b].to_string(),
        _ => default.to_string(),
    }
}

/// The time unit of a label such as `t (min)`.
fn time_unit(label: &str) -> String {
    unit_of(label, "time unit")
}

/// Checks the sample-time list against every scenario; sorts and de-duplicates it.
fn check_ts(
    list: &[f64],
    what: &str,
    scenarios: &[(PathBuf, Scenario)],
) -> Result<Vec<f64>, CliError> {
    for &ts in list {
        if !(ts.is_finite() && ts > 0.0) {
            return Err(CliError::Input(format!(
                "{what}: sample time {ts} must be a finite number > 0"
            )));
        }
        for (path, sc) in scenarios {
            let h = sc.file.simulation.horizon;
            if ts > h {
                return Err(CliError::Input(format!(
                    "{what}: sample time {ts} exceeds the horizon {h} of {}",
                    path.display()
                )));
            }
            if h / ts > MAX_SAMPLES {
                return Err(CliError::Input(format!(
                    "{what}: sample time {ts} gives {:.0} samples over the horizon {h} of {}; at most {MAX_SAMPLES:e}",
                    h / ts,
                    path.display()
                )));
            }
        }
    }
    let mut v = list.to_vec();
    v.sort_by(f64::total_cmp);
    v.dedup();
    Ok(v)
}

/// The scenario as run for the study: continuous (`None`) or sampled every `ts`, with a row at
/// every controller sample so that the metrics see every held value of u.
fn variant(base: &Scenario, ts: Option<f64>) -> Result<(Scenario, bool), CliError> {
    let mut file = base.file.clone();
    let mut noise_removed = false;
    match ts {
        Some(ts) => {
            file.simulation.sample_time = Some(ts);
            file.simulation.output_dt = ts;
        }
        None => {
            file.simulation.sample_time = None;
            if file.sensor.noise_std > 0.0 {
                file.sensor.noise_std = 0.0;
                noise_removed = true;
            }
        }
    }
    let sc = Scenario::from_file(file)
        .map_err(|e| CliError::Input(format!("{}: {e}", base.file.name)))?;
    Ok((sc, noise_removed))
}

/// Runs one variant into a metrics accumulator and evaluates the claims.
fn measure(sc: &Scenario) -> Result<StudyRow, CliError> {
    let mut acc = MetricsAccumulator::new(metrics_config(sc));
    let summary = run_scenario(sc, &mut acc).map_err(|e| {
        let at = sc
            .file
            .simulation
            .sample_time
            .map_or_else(|| "continuous".to_string(), |ts| format!("TS = {ts}"));
        CliError::Run(format!("{} ({at}): {e}", sc.file.name))
    })?;
    let report = evaluate(sc, &acc.finish());
    Ok(StudyRow {
        ts: sc.file.simulation.sample_time,
        holding: report
            .claims
            .iter()
            .filter(|c| c.holds)
            .map(|c| c.id.clone())
            .collect(),
        n_claims: report.claims.len(),
        faults: summary.faults,
        metrics: report.metrics,
        breaks: Vec::new(),
    })
}

/// Whether a sampled run `row` breaks, relative to the continuous `reference` of the same
/// scenario. The loop breaks when it loses, through sampling, a property of the continuous loop:
///
/// 1. **non-finite**: a non-finite signal in a recorded row, or a faulty controller sample;
/// 2. **e1 band**: max |e1| over the settled window (from `t_close + settle_time`) exceeds
///    ε (with the claims' `band_slack`) while the reference's stays within it; when the reference
///    itself is outside (an unreachable command), when it exceeds the reference's by more than ε;
/// 3. **x̄1 band**: the same test for the observer error max |x̄1| over the whole run;
/// 4. **chatter**: u reverses (by more than `chatter_amplitude` of the input range) more often
///    than `chatter_max_rate` per time unit while the reference does not; when the reference
///    already does, more than twice as often as it.
#[must_use]
pub fn judge(sc: &Scenario, reference: &Metrics, row: &StudyRow) -> Vec<String> {
    let m = &row.metrics;
    let eps = sc.params.eps;
    let cl = &sc.file.claims;
    let edge = eps * (1.0 + cl.band_slack);
    let mut why = Vec::new();
    if m.nonfinite_rows > 0 || row.faults > 0 {
        why.push(format!(
            "non-finite: {} rows, {} faulty samples",
            m.nonfinite_rows, row.faults
        ));
    }
    let band = |value: f64, refv: f64| -> bool {
        if !value.is_finite() {
            return true;
        }
        if refv <= edge {
            value > edge
        } else {
            value > refv + eps
        }
    };
    if band(m.max_abs_e1_settled, reference.max_abs_e1_settled) {
        why.push(format!(
            "e1 out of band after settling ({:.2}ε)",
            m.max_abs_e1_settled / eps
        ));
    }
    if band(m.max_abs_x1_bar, reference.max_abs_x1_bar) {
        why.push(format!("x̄1 out of band ({:.2}ε)", m.max_abs_x1_bar / eps));
    }
    let rate = m.u_reversal_rate;
    let chatters = if reference.u_reversal_rate <= cl.chatter_max_rate {
        rate > cl.chatter_max_rate
    } else {
        rate > 2.0 * reference.u_reversal_rate
    };
    if chatters {
        why.push(format!("u chatters ({rate:.1} reversals per time unit)"));
    }
    why
}

/// Runs the whole study for one scenario.
fn study_one(
    sc: &Scenario,
    ts_list: &[f64],
    progress: &dyn Fn(&str),
) -> Result<ScenarioStudy, CliError> {
    let name = &sc.file.name;
    progress(&format!("{name}: continuous reference"));
    let (rsc, noise_removed) = variant(sc, None)?;
    let reference = measure(&rsc)?;
    let mut rows = vec![reference];
    for &ts in ts_list {
        progress(&format!("{name}: TS = {ts}"));
        let (ssc, _) = variant(sc, Some(ts))?;
        let mut row = measure(&ssc)?;
        row.breaks = judge(sc, &rows[0].metrics, &row);
        rows.push(row);
    }
    Ok(ScenarioStudy {
        name: name.clone(),
        description: sc.file.description.clone(),
        eps: sc.params.eps,
        t_settled: sc.t_close() + sc.file.claims.settle_time,
        horizon: sc.file.simulation.horizon,
        unit: time_unit(sc.plant.as_plant().units().time),
        x1_unit: unit_of(sc.plant.as_plant().units().x1, "x1 unit"),
        u_unit: unit_of(sc.plant.as_plant().units().u, "u unit"),
        reference_without_noise: noise_removed,
        rows,
    })
}

/// A sample time as short text: `1e-4`, `0.002`, `0.5`.
fn fmt_ts(ts: f64) -> String {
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
    if v == 0.0 {
        "0".into()
    } else {
        format!("{v:.3e}")
    }
}

fn claims_cell(reference: &StudyRow, row: &StudyRow) -> String {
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
                "| {ts} | {} | {:.3} | {} | {} | {} | {:.1}% | {} | {:.2} | {} | {breaks} |",
                sci(m.max_abs_e1_settled),
                m.max_abs_e1_settled / st.eps,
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

fn last_ts(st: &ScenarioStudy) -> f64 {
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
fn study_figure(studies: &[ScenarioStudy]) -> Figure {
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

/// `traces-<scenario>.png|svg`: e1, u and x̄1 against time for the continuous reference and
/// the sample times of `--trace-ts`.
fn trace_figure(sc: &Scenario, ts_list: &[f64], dir: &Path) -> Result<Vec<PathBuf>, CliError> {
    let plant = sc.plant.as_plant();
    let units = plant.units();
    let eps = sc.params.eps;
    let mut runs: Vec<(String, Trace)> = Vec::new();
    let mut variants = vec![None];
    variants.extend(ts_list.iter().map(|&t| Some(t)));
    for v in variants {
        let (vsc, _) = variant(sc, v)?;
        let mut trace = Trace::new(plant.extra_names(), 1);
        run_scenario(&vsc, &mut trace)
            .map_err(|e| CliError::Run(format!("{}: {e}", sc.file.name)))?;
        let label = v.map_or_else(
            || "continuous".to_string(),
            |t| format!("TS = {} {}", fmt_ts(t), time_unit(units.time)),
        );
        runs.push((label, trace));
    }
    let col = |tr: &Trace, n: &str| -> Result<Vec<f64>, CliError> {
        tr.column(n)
            .map(<[f64]>::to_vec)
            .ok_or_else(|| CliError::Run(format!("trace has no column {n}")))
    };
    let range = (sc.t_close(), sc.file.simulation.horizon);
    let xu = unit_of(units.x1, "x1 unit");
    let mut pe = Panel::new(
        "(a) tracking error e1 = x̂1 − y_d",
        units.time,
        format!("e1 ({xu})"),
    );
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
        let e1 = keep(col(tr, "e1")?);
        let u = keep(col(tr, "u")?);
        let x1 = keep(col(tr, "x1")?);
        let x1h = keep(col(tr, "x1_hat")?);
        let yd = keep(col(tr, "y_d")?);
        let xb: Vec<f64> = x1h.iter().zip(&x1).map(|(a, b)| a - b).collect();
        let track: Vec<f64> = x1.iter().zip(&yd).map(|(a, b)| a - b).collect();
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
    for p in [&mut pe, &mut px] {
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
    let fig = Figure {
        title: format!(
            "{}: sampled-data runs against the continuous loop",
            sc.file.name
        ),
        panels: vec![pe, pu, px, py],
        columns: 2,
    };
    let mut files = Vec::new();
    for ext in ["png", "svg"] {
        let path = dir.join(format!("traces-{}.{ext}", sc.file.name));
        render_figure(&fig, &path, (1400, 1000)).map_err(|e| CliError::Run(e.to_string()))?;
        files.push(path);
    }
    Ok(files)
}

fn command_line(a: &StudyArgs, ts: &[f64], trace_ts: &[f64]) -> String {
    let mut s = String::from("dzctl sampling-study");
    for p in &a.scenarios {
        let _ = write!(s, " {}", p.display());
    }
    let list = |v: &[f64]| v.iter().map(|t| fmt_ts(*t)).collect::<Vec<_>>().join(",");
    if ts != DEFAULT_TS {
        let _ = write!(s, " --ts {}", list(ts));
    }
    if !trace_ts.is_empty() {
        let _ = write!(s, " --trace-ts {}", list(trace_ts));
    }
    let _ = write!(s, " --out {}", a.out.display());
    s
}

/// Runs the study.
pub fn run_study(a: &StudyArgs) -> Result<Vec<PathBuf>, CliError> {
    let mut scenarios = Vec::new();
    for p in &a.scenarios {
        scenarios.push((p.clone(), crate::load(p)?));
    }
    if a.ts.is_empty() {
        return Err(CliError::Input("--ts: no sample time given".into()));
    }
    let ts = check_ts(&a.ts, "--ts", &scenarios)?;
    let trace_ts = check_ts(&a.trace_ts, "--trace-ts", &scenarios)?;
    for (path, sc) in &scenarios {
        dzctl_sim::outdir::check_name(&sc.file.name).map_err(|why| {
            CliError::Input(format!(
                "{}: name: `{}` cannot name the traces file: it {why}",
                path.display(),
                sc.file.name.escape_debug()
            ))
        })?;
    }
    let od = OutputDir::begin(&a.out)?;
    crate::warn_stale(&od);
    let dir = od.path().to_path_buf();
    let pb = crate::spinner();
    let mut studies = Vec::new();
    let mut files = Vec::new();
    for (path, sc) in &scenarios {
        let st = study_one(sc, &ts, &|m| pb.set_message(m.to_string()))
            .map_err(|e| e.with_source(path))?;
        pb.suspend(|| {
            let verdict = match st.first_break() {
                None => format!(
                    "does not break up to TS = {} {}",
                    fmt_ts(last_ts(&st)),
                    st.unit
                ),
                Some((t, true)) => format!("breaks from TS = {} {}", fmt_ts(t), st.unit),
                Some((t, false)) => format!(
                    "breaks from TS = {} {} (but {})",
                    fmt_ts(t),
                    st.unit,
                    st.unbroken_note()
                ),
            };
            outln!("{}: {verdict}", st.name);
        });
        if !trace_ts.is_empty() {
            pb.set_message(format!("{}: traces", sc.file.name));
            files.extend(trace_figure(sc, &trace_ts, &dir).map_err(|e| e.with_source(path))?);
        }
        studies.push(st);
    }
    pb.set_message("writing");
    let csv = dir.join("study.csv");
    std::fs::write(&csv, to_csv(&studies)).map_err(|e| CliError::io(&csv, &e))?;
    files.push(csv);
    let md = dir.join("study.md");
    let text = to_markdown(&studies, &command_line(a, &ts, &trace_ts));
    std::fs::write(&md, text).map_err(|e| CliError::io(&md, &e))?;
    files.push(md);
    let fig = study_figure(&studies);
    for ext in ["png", "svg"] {
        let path = dir.join(format!("study.{ext}"));
        render_figure(&fig, &path, (1400, 1900)).map_err(|e| CliError::Run(e.to_string()))?;
        files.push(path);
    }
    pb.finish_and_clear();
    let mut inputs = Vec::new();
    for (p, _) in &scenarios {
        inputs.push(InputFile::read(p)?);
    }
    od.commit(&Provenance {
        command: "sampling-study".into(),
        args: crate::command_line(),
        inputs,
    })?;
    let files = files
        .iter()
        .filter_map(|p| p.strip_prefix(&dir).ok().map(|r| a.out.join(r)))
        .collect();
    Ok(files)
}

/// Runs the study and reports what was written.
pub fn run(a: StudyArgs) -> Result<(), CliError> {
    let files = run_study(&a)?;
    outln!("wrote {} files to {}", files.len(), a.out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_unit_is_read_from_the_label() {
        assert_eq!(time_unit("t (min)"), "min");
        assert_eq!(time_unit("time"), "time unit");
    }

    #[test]
    fn sample_times_print_short() {
        assert_eq!(fmt_ts(1e-4), "1e-4");
        assert_eq!(fmt_ts(0.002), "0.002");
        assert_eq!(fmt_ts(0.5), "0.5");
        assert_eq!(fmt_ts(1.0), "1");
    }

    fn row(ts: f64, f: impl FnOnce(&mut Metrics)) -> StudyRow {
        let mut metrics = Metrics::default();
        f(&mut metrics);
        StudyRow {
            ts: Some(ts),
            metrics,
            holding: Vec::new(),
            n_claims: 0,
            faults: 0,
            breaks: Vec::new(),
        }
    }

    #[test]
    fn breaking_is_judged_against_the_reference() {
        let sc =
            Scenario::from_toml_str(include_str!("../../../scenarios/paper-case2.toml")).unwrap();
        let eps = sc.params.eps;
        let inside = row(0.0, |m| {
            m.max_abs_e1_settled = 0.2 * eps;
            m.max_abs_x1_bar = 0.01 * eps;
        })
        .metrics;
        // within the band like the reference: no break
        assert!(judge(
            &sc,
            &inside,
            &row(0.01, |m| m.max_abs_e1_settled = 0.9 * eps)
        )
        .is_empty());
        // the reference is in the band, the sampled run is not
        let why = judge(
            &sc,
            &inside,
            &row(0.5, |m| m.max_abs_e1_settled = 1.2 * eps),
        );
        assert_eq!(why.len(), 1, "{why:?}");
        assert!(why[0].starts_with("e1 out of band"), "{why:?}");
        // the reference is already outside (unreachable command): more than ε worse breaks
        let outside = row(0.0, |m| m.max_abs_e1_settled = 15.0 * eps).metrics;
        assert!(judge(
            &sc,
            &outside,
            &row(0.1, |m| m.max_abs_e1_settled = 15.5 * eps)
        )
        .is_empty());
        assert!(!judge(
            &sc,
            &outside,
            &row(0.3, |m| m.max_abs_e1_settled = 16.5 * eps)
        )
        .is_empty());
        // observer band, chatter, non-finite values
        let why = judge(&sc, &inside, &row(0.3, |m| m.max_abs_x1_bar = 2.0 * eps));
        assert!(why[0].starts_with("x̄1 out of band"), "{why:?}");
        let why = judge(&sc, &inside, &row(0.3, |m| m.u_reversal_rate = 10.0));
        assert!(why[0].starts_with("u chatters"), "{why:?}");
        let why = judge(&sc, &inside, &row(0.3, |m| m.max_abs_e1_settled = f64::NAN));
        assert!(why[0].starts_with("e1 out of band"), "{why:?}");
        let mut faulty = row(0.3, |m| m.nonfinite_rows = 2);
        faulty.faults = 1;
        assert!(judge(&sc, &inside, &faulty)[0].starts_with("non-finite"));
    }

    #[test]
    fn larger_sample_times_that_do_not_break_are_listed() {
        let broken = |ts: f64| {
            let mut r = row(ts, |_| {});
            r.breaks.push("e1 out of band".into());
            r
        };
        let mut st = ScenarioStudy {
            name: "s".into(),
            description: String::new(),
            eps: 1e-3,
            t_settled: 1.0,
            horizon: 2.0,
            unit: "min".into(),
            x1_unit: String::new(),
            u_unit: String::new(),
            reference_without_noise: false,
            rows: vec![
                row(0.0, |_| {}),
                row(0.1, |_| {}),
                broken(0.5),
                row(0.7, |_| {}),
            ],
        };
        st.rows[0].ts = None;
        assert_eq!(st.first_break(), Some((0.5, false)));
        assert_eq!(st.unbroken_after_first_break(), vec![0.7]);
        assert_eq!(st.unbroken_note(), "0.7 min does not break");
        st.rows.push(broken(1.0));
        st.rows.push(row(1.5, |_| {}));
        assert_eq!(st.unbroken_note(), "0.7, 1.5 min do not break");
        st.rows.truncate(3);
        assert_eq!(st.first_break(), Some((0.5, true)));
        assert!(st.unbroken_after_first_break().is_empty());
    }

    #[test]
    fn bad_sample_times_are_input_errors() {
        let sc =
            Scenario::from_toml_str(include_str!("../../../scenarios/paper-case2.toml")).unwrap();
        let list = [(PathBuf::from("case2.toml"), sc)];
        for bad in [0.0, -1e-3, f64::NAN, f64::INFINITY, 13.0, 1e-9] {
            let e = check_ts(&[1e-3, bad], "--ts", &list).unwrap_err();
            assert_eq!(e.exit_code(), 2, "{bad}: {e}");
        }
        let ok = check_ts(&[1e-2, 1e-3, 1e-2], "--ts", &list).unwrap();
        assert_eq!(ok, vec![1e-3, 1e-2]);
    }

    #[test]
    fn csv_fields_with_commas_are_quoted() {
        assert_eq!(csv_field("a, b"), "\"a, b\"");
        assert_eq!(csv_field("ab"), "ab");
    }
}

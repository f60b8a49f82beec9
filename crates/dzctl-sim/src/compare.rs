//! Every controller on one scenario: the same plant, command, open-loop phase, disturbances,
//! sensor noise and input limits, each controller with its parameters from the scenario
//! (`[observer]`/`[controller]` for the paper's, `[controllers.NAME]` for a baseline).
//!
//! Per controller: the step metrics of every command step after the closure and the window
//! metrics over the closed loop ([`crate::performance`], python-control's definitions), the
//! claims of Theorems 1–2 where they apply (the paper's controller) and "not applicable"
//! otherwise ([`crate::claims::not_applicable`]). Written by [`compare`]: `comparison.json`,
//! `comparison.md`, `comparison.csv`, overlay figures `overlay.png`/`overlay.svg` (y with r, u,
//! the error r − y) and `NAME/timeseries.csv` for each controller. The paper controller's
//! time series is the one `dzctl run` writes (the same run, the same columns).
//!
//! The error of every metric is `e = r − y` with `y = x1`, the command itself, not a reference
//! model's output, so that controllers with and without a reference model are judged against
//! the same target.

use std::path::{Path, PathBuf};

use dzctl_plot::{render_figure, Band, Figure, LineStyle, Panel, PlotError, Series, VLine};
use serde::Serialize;

use crate::claims::{Claim, Status};
use crate::command::Command;
use crate::controller::{self, ControllerName, SimController};
use crate::performance::{
    step_metrics, PerformanceError, StepConfig, StepMetrics, WindowAccumulator, WindowConfig,
    WindowMetrics,
};
use crate::pipeline::{simulate, PipelineError, Record, Simulated};
use crate::record::{Row, Sink};
use crate::scenario::{Scenario, ScenarioError};

/// Why a comparison could not be made or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CompareError {
    /// A controller's table is missing or invalid.
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    /// A controller's run failed, or its time series could not be written.
    #[error("{controller}: {source}")]
    Run {
        /// The controller.
        controller: &'static str,
        /// The run's error.
        #[source]
        source: PipelineError,
    },
    /// A metric rejected the recorded signals.
    #[error("{controller}: metrics: {source}")]
    Metrics {
        /// The controller.
        controller: &'static str,
        /// The metric's error.
        #[source]
        source: PerformanceError,
    },
    /// A file could not be written.
    #[error("{}: {message}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A figure could not be drawn.
    #[error("overlay figure: {0}")]
    Plot(#[from] PlotError),
}

/// A controller name that dzctl does not have.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown controller `{name}` (dzctl has: paper, pid, adrc, smc, dsc)")]
pub struct UnknownController {
    /// The name given.
    pub name: String,
}

/// Parses a comma-separated list of controller names, or `all` for every controller. Duplicates
/// are kept once, in the order given.
///
/// # Errors
/// The first name dzctl does not have.
pub fn parse_controllers(list: &str) -> Result<Vec<ControllerName>, UnknownController> {
    if list.trim() == "all" {
        return Ok(ControllerName::ALL.to_vec());
    }
    let mut out = Vec::new();
    for name in list.split(',').map(str::trim) {
        let c = ControllerName::parse(name).ok_or_else(|| UnknownController {
            name: name.to_string(),
        })?;
        if !out.contains(&c) {
            out.push(c);
        }
    }
    Ok(out)
}

/// One controller's results.
#[derive(Clone, Debug, Serialize)]
pub struct ControllerResult {
    /// Its name.
    pub name: &'static str,
    /// Its parameters as used (defaults filled in).
    pub parameters: serde_json::Value,
    /// Metrics of each command step after the closure (see [`step_times`]).
    pub steps: Vec<StepMetrics>,
    /// Metrics over the closed loop.
    pub window: WindowMetrics,
    /// True when the claims of Theorems 1–2 apply (the controller has the paper's signals).
    pub claims_apply: bool,
    /// Claims that hold (0 when they do not apply).
    pub claims_holding: usize,
    /// The claims, measured or "not applicable".
    pub claims: Vec<Claim>,
    /// Faulty controller samples (sampled runs).
    pub faults: usize,
    /// Rows recorded.
    pub rows: usize,
    /// Its time series, relative to the output folder.
    pub timeseries: String,
}

/// A whole comparison.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// Scenario name.
    pub scenario: String,
    /// Scenario description.
    pub description: String,
    /// Sample time (None: continuous controllers).
    pub sample_time: Option<f64>,
    /// Loop closure time: the window metrics run from here to the horizon.
    pub t_close: f64,
    /// The horizon.
    pub horizon: f64,
    /// Step times of the step metrics.
    pub step_times: Vec<f64>,
    /// What the error is.
    pub error: &'static str,
    /// Per controller, in the order run.
    pub controllers: Vec<ControllerResult>,
}

/// The step times judged by the step metrics: for a command of steps, the loop's closure after
/// an open-loop phase (the loop then jumps onto its first set point) and every step after the
/// closure; none for a smooth command (a ramp or the pH command of case 2 is not a step, and
/// rise or settling times of it would mean nothing).
#[must_use]
pub fn step_times(sc: &Scenario) -> Vec<f64> {
    match &sc.command() {
        Command::Steps { steps, .. } => {
            let tc = sc.t_close();
            let mut v = if tc > 0.0 { vec![tc] } else { Vec::new() };
            v.extend(steps.iter().map(|s| s[0]).filter(|&t| t > tc));
            v
        }
        _ => Vec::new(),
    }
}

/// The signals of the step and window metrics and of the overlay figure, at every row: a sink
/// whose memory grows with the run (t, y, r, u, u_nc, closed, faulty per row).
#[derive(Clone, Debug, Default)]
pub struct Recording {
    t: Vec<f64>,
    y: Vec<f64>,
    r: Vec<f64>,
    u: Vec<f64>,
    u_nc: Vec<f64>,
    closed: Vec<bool>,
    faulty: Vec<bool>,
}

impl Sink for Recording {
    fn record(&mut self, row: &Row<'_>) {
        self.t.push(row.t);
        self.y.push(row.x[0]);
        self.r.push(row.r);
        self.u.push(row.core.u);
        self.u_nc.push(row.core.u_nc);
        self.closed.push(row.closed);
        self.faulty.push(row.faulty);
    }
}

/// The step and window metrics of one controller's signals.
fn performance(
    sc: &Scenario,
    s: &Recording,
) -> Result<(Vec<StepMetrics>, WindowMetrics), PerformanceError> {
    let idx: Vec<usize> = (0..s.t.len())
        .filter(|&i| s.closed[i] && !s.faulty[i])
        .collect();
    let pick = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let (t, y, r) = (pick(&s.t), pick(&s.y), pick(&s.r));
    let steps = step_metrics(&t, &y, &r, &step_times(sc), &StepConfig::default())?;
    let mut w = WindowAccumulator::new(WindowConfig::for_limits(
        sc.params().u_min,
        sc.params().u_max,
    ))?;
    for &i in &idx {
        w.push(s.t[i], s.r[i] - s.y[i], s.u[i], Some(s.u_nc[i]))?;
    }
    Ok((steps, w.finish()))
}

fn write_err(path: &Path, e: impl std::fmt::Display) -> CompareError {
    CompareError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The results of one run of `ctrl` on `sc`: its step and window metrics from `sig`, its claims
/// from the run's report, its time series named `timeseries` (relative to the output folder).
///
/// # Errors
/// A metric rejects the recorded signals.
pub fn result(
    sc: &Scenario,
    ctrl: &dyn SimController,
    run: &Simulated,
    sig: &Recording,
    timeseries: String,
) -> Result<ControllerResult, PerformanceError> {
    let (steps, window) = performance(sc, sig)?;
    let claims = run.report.claims.clone();
    Ok(ControllerResult {
        name: ctrl.name(),
        parameters: ctrl.parameters(),
        steps,
        window,
        claims_apply: ctrl.has_paper_signals(),
        claims_holding: claims.iter().filter(|c| c.status == Status::Holds).count(),
        claims,
        faults: run.summary.faults,
        rows: run.summary.rows,
        timeseries,
    })
}

/// Runs the controller `name` on `sc`, recording the signals of the metrics and, with `csv`, its
/// time series.
fn run_measured(
    sc: &Scenario,
    name: ControllerName,
    csv: Option<&Path>,
) -> Result<(Box<dyn SimController>, Simulated, Recording), CompareError> {
    let ctrl = controller::build(sc, name)?;
    let controller = ctrl.name();
    let rec = Record {
        csv,
        trace_every: None,
        signals: true,
    };
    let mut run = simulate(sc, ctrl.as_ref(), rec)
        .map_err(|source| CompareError::Run { controller, source })?;
    let sig = run.signals.take().unwrap_or_default();
    Ok((ctrl, run, sig))
}

/// Runs one controller, writes `dir/NAME/timeseries.csv` (for the paper's controller the file
/// `dzctl run` writes), and returns its results and signals.
fn run_one(
    sc: &Scenario,
    name: ControllerName,
    dir: &Path,
) -> Result<(ControllerResult, Recording), CompareError> {
    let sub = dir.join(name.as_str());
    std::fs::create_dir_all(&sub).map_err(|e| write_err(&sub, e))?;
    let (ctrl, run, sig) = run_measured(sc, name, Some(&sub.join("timeseries.csv")))?;
    let res = result(
        sc,
        ctrl.as_ref(),
        &run,
        &sig,
        format!("{name}/timeseries.csv"),
    )
    .map_err(|source| CompareError::Metrics {
        controller: ctrl.name(),
        source,
    })?;
    Ok((res, sig))
}

/// One controller's metrics on `sc`, measured as [`compare`] measures them but without writing
/// anything (the cost evaluations of `crate::tune`).
#[derive(Clone, Debug)]
pub struct Measured {
    /// Metrics of each command step after the closure.
    pub steps: Vec<StepMetrics>,
    /// Metrics over the closed loop.
    pub window: WindowMetrics,
    /// Faulty controller samples (sampled runs).
    pub faults: usize,
    /// The controller's parameters as used.
    pub parameters: serde_json::Value,
}

/// Runs the controller `name` on `sc` and measures it (no file written).
///
/// # Errors
/// A missing or invalid table, a failed run, or a rejected metric.
pub fn measure(sc: &Scenario, name: ControllerName) -> Result<Measured, CompareError> {
    let (ctrl, run, sig) = run_measured(sc, name, None)?;
    let (steps, window) = performance(sc, &sig).map_err(|source| CompareError::Metrics {
        controller: ctrl.name(),
        source,
    })?;
    Ok(Measured {
        steps,
        window,
        faults: run.summary.faults,
        parameters: ctrl.parameters(),
    })
}

/// Runs every controller of `names` on `sc` and writes the comparison into `dir` (which must
/// exist; `dzctl compare` gives the partial folder of an [`crate::outdir::OutputDir`]).
///
/// # Errors
/// A missing or invalid `[controllers.NAME]` table (checked for every controller before any
/// runs), a failed run, a rejected metric, or a write error.
pub fn compare(
    sc: &Scenario,
    names: &[ControllerName],
    dir: &Path,
) -> Result<Comparison, CompareError> {
    for &n in names {
        controller::build(sc, n)?;
    }
    let mut results = Vec::new();
    let mut traces = Vec::new();
    for &n in names {
        let (res, sig) = run_one(sc, n, dir)?;
        traces.push((res.name, sig));
        results.push(res);
    }
    let cmp = Comparison {
        scenario: sc.name().to_string(),
        description: sc.description().to_string(),
        sample_time: sc.simulation().sample_time,
        t_close: sc.t_close(),
        horizon: sc.simulation().horizon,
        step_times: step_times(sc),
        error: "r - y, y = x1, over the closed loop (rows of faulty samples left out)",
        controllers: results,
    };
    let js = dir.join("comparison.json");
    let text = serde_json::to_string_pretty(&cmp).map_err(|e| write_err(&js, e))?;
    std::fs::write(&js, text).map_err(|e| write_err(&js, e))?;
    let md = dir.join("comparison.md");
    std::fs::write(&md, to_markdown(&cmp)).map_err(|e| write_err(&md, e))?;
    let csv = dir.join("comparison.csv");
    std::fs::write(&csv, to_csv(&cmp)).map_err(|e| write_err(&csv, e))?;
    let refs: Vec<(&str, &Recording)> = traces.iter().map(|(n, s)| (*n, s)).collect();
    let fig = overlay(sc, &refs);
    for ext in ["png", "svg"] {
        render_figure(&fig, &dir.join(format!("overlay.{ext}")), (1600, 1500))?;
    }
    Ok(cmp)
}

/// A number for a table: 4 significant digits, `–` for a metric that was not evaluated.
fn g(v: Option<f64>) -> String {
    match v {
        Some(0.0) => "0".into(),
        Some(x) if x.abs() >= 1e-3 && x.abs() < 1e4 => {
            let d = (3 - x.abs().log10().floor() as i32).max(0) as usize;
            format!("{x:.d$}")
        }
        Some(x) => format!("{x:.3e}"),
        None => "–".into(),
    }
}

/// The window-metric columns of the tables: header and value.
type Col = (&'static str, fn(&ControllerResult) -> Option<f64>);

const WINDOW_COLS: [Col; 8] = [
    ("IAE", |r| r.window.iae),
    ("ISE", |r| r.window.ise),
    ("ITAE", |r| r.window.itae),
    ("max \\|e\\|", |r| r.window.max_abs_error),
    ("TV(u)", |r| r.window.u_total_variation),
    ("energy ∫u²", |r| r.window.control_energy),
    ("saturated %", |r| {
        r.window.saturated_fraction.map(|f| 100.0 * f)
    }),
    ("u reversals", |r| r.window.u_reversals.map(|n| n as f64)),
];

/// The step-metric columns of the Markdown table: header and value.
type StepCol = (&'static str, fn(&StepMetrics) -> Option<f64>);

const STEP_COLS: [StepCol; 4] = [
    ("rise", |s| s.rise_time),
    ("settling", |s| s.settling_time),
    ("overshoot %", |s| s.overshoot_pct),
    ("ss error", |s| s.steady_state_error),
];

fn claims_cell(r: &ControllerResult) -> String {
    if r.claims_apply {
        format!("{}/{}", r.claims_holding, r.claims.len())
    } else {
        "not applicable".into()
    }
}

/// The comparison as Markdown: one table of the window metrics, one of the step metrics.
#[must_use]
pub fn to_markdown(c: &Comparison) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "# Comparison: {}\n", c.scenario);
    if !c.description.is_empty() {
        let _ = writeln!(s, "{}\n", c.description);
    }
    let _ = writeln!(
        s,
        "{} controllers. Error e = {}; window t = {} … {}.\n",
        match c.sample_time {
            Some(ts) => format!("Sampled-data (sample time {ts})"),
            None => "Continuous-time".to_string(),
        },
        c.error,
        g(Some(c.t_close)),
        g(Some(c.horizon))
    );
    let head: Vec<&str> = WINDOW_COLS.iter().map(|(h, _)| *h).collect();
    let _ = writeln!(
        s,
        "| controller | {} | claims of Theorems 1–2 |\n|---|{}---|",
        head.join(" | "),
        "---|".repeat(head.len())
    );
    for r in &c.controllers {
        let vals: Vec<String> = WINDOW_COLS
            .iter()
            .map(|(h, f)| match (*h, f(r)) {
                ("u reversals", Some(n)) => format!("{n:.0}"),
                (_, v) => g(v),
            })
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            r.name,
            vals.join(" | "),
            claims_cell(r)
        );
    }
    if !c.step_times.is_empty() {
        let _ = writeln!(s, "\n## Command steps\n");
        let mut head = String::from("| controller |");
        let mut rule = String::from("|---|");
        for t in &c.step_times {
            for (h, _) in STEP_COLS {
                let _ = write!(head, " {h} @{} |", g(Some(*t)));
                rule.push_str("---|");
            }
        }
        let _ = writeln!(s, "{head}\n{rule}");
        for r in &c.controllers {
            let mut line = format!("| {} |", r.name);
            for st in &r.steps {
                for (_, f) in STEP_COLS {
                    let _ = write!(line, " {} |", g(f(st)));
                }
            }
            let _ = writeln!(s, "{line}");
        }
        let _ = writeln!(
            s,
            "\nRise time 10–90 %, settling time 2 % band, both from the step time \
             (python-control's `step_info` on the response change; docs/metrics.md)."
        );
    }
    s
}

/// The comparison as CSV: one row per controller, window metrics then each step's metrics.
#[must_use]
pub fn to_csv(c: &Comparison) -> String {
    let cell = |v: Option<f64>| v.map_or_else(String::new, |x| format!("{x:e}"));
    let mut head = vec!["controller".to_string()];
    head.extend(
        [
            "iae",
            "ise",
            "itae",
            "max_abs_error",
            "u_total_variation",
            "control_energy",
            "saturated_fraction",
            "u_reversals",
        ]
        .map(String::from),
    );
    for (k, _) in c.step_times.iter().enumerate() {
        for n in [
            "t_step",
            "rise_time",
            "settling_time",
            "overshoot_pct",
            "peak",
            "peak_time",
            "steady_state_error",
        ] {
            head.push(format!("step{}_{n}", k + 1));
        }
    }
    head.extend(["claims_holding", "claims_total", "claims_apply"].map(String::from));
    let mut out = head.join(",") + "\n";
    for r in &c.controllers {
        let w = &r.window;
        let mut row = vec![r.name.to_string()];
        row.extend(
            [
                w.iae,
                w.ise,
                w.itae,
                w.max_abs_error,
                w.u_total_variation,
                w.control_energy,
                w.saturated_fraction,
                w.u_reversals.map(|n| n as f64),
            ]
            .map(cell),
        );
        for st in &r.steps {
            row.extend(
                [
                    Some(st.t_step),
                    st.rise_time,
                    st.settling_time,
                    st.overshoot_pct,
                    st.peak,
                    st.peak_time,
                    st.steady_state_error,
                ]
                .map(cell),
            );
        }
        row.push(r.claims_holding.to_string());
        row.push(r.claims.len().to_string());
        row.push(r.claims_apply.to_string());
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// At most this many points per drawn line.
const MAX_PLOT_POINTS: usize = 20_000;

/// The overlay figure: (a) y of every controller with r, (b) u with the limits, (c) r − y.
/// The overlay figure of one or more runs of `sc`: (a) y with r, (b) u, (c) r − y in closed loop.
pub(crate) fn overlay(sc: &Scenario, traces: &[(&str, &Recording)]) -> Figure {
    let units = sc.plant().units();
    let vl = if sc.t_close() > 0.0 {
        vec![VLine {
            x: sc.t_close(),
            label: "loop closes".into(),
        }]
    } else {
        Vec::new()
    };
    let mut a = Panel::new("(a) output y = x1 and command r", units.time, units.x1);
    let mut b = Panel::new("(b) applied input u", units.time, units.u);
    let mut c = Panel::new("(c) error r − y (closed loop)", units.time, units.x1);
    for (k, (name, s)) in traces.iter().enumerate() {
        let every = s.t.len().div_ceil(MAX_PLOT_POINTS).max(1);
        let dec = |v: &[f64]| v.iter().step_by(every).copied().collect::<Vec<f64>>();
        let t = dec(&s.t);
        a.series
            .push(Series::new(*name, t.clone(), dec(&s.y)).with_color(k));
        b.series
            .push(Series::new(*name, t.clone(), dec(&s.u)).with_color(k));
        let idx: Vec<usize> = (0..s.t.len())
            .step_by(every)
            .filter(|&i| s.closed[i])
            .collect();
        c.series.push(
            Series::new(
                *name,
                idx.iter().map(|&i| s.t[i]).collect(),
                idx.iter().map(|&i| s.r[i] - s.y[i]).collect(),
            )
            .with_color(k),
        );
    }
    if let Some((_, s)) = traces.first() {
        let every = s.t.len().div_ceil(MAX_PLOT_POINTS).max(1);
        a.series.push(
            Series::new(
                "r",
                s.t.iter().step_by(every).copied().collect(),
                s.r.iter().step_by(every).copied().collect(),
            )
            .with_style(LineStyle::Dotted)
            .with_color(traces.len()),
        );
    }
    b.bands = vec![Band {
        lo: sc.params().u_min,
        hi: sc.params().u_max,
        label: "[u_min, u_max]".into(),
    }];
    a.vlines.clone_from(&vl);
    b.vlines.clone_from(&vl);
    Figure {
        title: if traces.len() == 1 {
            format!("{}: {} controller", sc.name(), traces[0].0)
        } else {
            format!("{}: controllers compared", sc.name())
        },
        panels: vec![a, b, c],
        columns: 1,
    }
}

//! The sampled-data study: how the sampled-data loop degrades as the sample time grows.
//!
//! For every scenario the continuous-time loop is run once as the reference, then the
//! sampled-data controller ([`dzctl_core::Controller::step`], zero-order hold) at every sample
//! time of the list. Each run streams into a [`MetricsAccumulator`] (no trace is kept), the claims
//! are evaluated, and the run is judged against the reference (see [`judge`] for what "breaks"
//! means). [`write_study`] writes `study.csv`, `study.md` and `study.png|svg`; [`write_traces`]
//! a `traces-<scenario>.png|svg` time plot per scenario.
//!
//! | module | what |
//! |---|---|
//! | this one | runs, judging, the study's types and errors |
//! | [`report`] | `study.md` and `study.csv` |
//! | [`figures`] | `study.png|svg` and `traces-<scenario>.png|svg` |

pub mod figures;
pub mod report;

use std::path::{Path, PathBuf};

use dzctl_plot::{render_figure, PlotError};

use crate::claims::{self, metrics_config};
use crate::controller;
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::run::{run_controller, RunError};
use crate::scenario::{Scenario, ScenarioError};

pub use figures::{study_figure, trace_figure};
pub use report::{fmt_ts, to_csv, to_markdown};

/// Most controller samples one run may take (`horizon / TS`).
pub const MAX_SAMPLES: f64 = crate::scenario::limits::MAX_POINTS;

/// A sample time refused for a study.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SampleTimeError {
    /// No sample time at all.
    #[error("no sample time given")]
    Empty,
    /// Zero, negative or not finite.
    #[error("sample time {ts} must be a finite number > 0")]
    NotPositive {
        /// The sample time.
        ts: f64,
    },
    /// Longer than a scenario's horizon.
    #[error("sample time {ts} exceeds the horizon {horizon} of {}", scenario.display())]
    BeyondHorizon {
        /// The sample time.
        ts: f64,
        /// The scenario's horizon.
        horizon: f64,
        /// The scenario file.
        scenario: PathBuf,
    },
    /// More than [`MAX_SAMPLES`] controller samples over a scenario's horizon.
    #[error("sample time {ts} gives {:.0} samples over the horizon {horizon} of {}; at most {MAX_SAMPLES:e}", horizon / ts, scenario.display())]
    TooManySamples {
        /// The sample time.
        ts: f64,
        /// The scenario's horizon.
        horizon: f64,
        /// The scenario file.
        scenario: PathBuf,
    },
}

/// Why a study stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// The study's variant of a scenario (sampled, or continuous without noise) was refused.
    #[error("{scenario}: {source}")]
    Scenario {
        /// Scenario name.
        scenario: String,
        /// The validation error.
        #[source]
        source: ScenarioError,
    },
    /// A run could not finish.
    #[error("{scenario} ({}): {source}", ts.map_or_else(|| "continuous".to_string(), |t| format!("TS = {t}")))]
    Run {
        /// Scenario name.
        scenario: String,
        /// The sample time; `None` for the continuous reference.
        ts: Option<f64>,
        /// The run's error.
        #[source]
        source: RunError,
    },
    /// A recorded trace lacks a column a figure needs.
    #[error("trace has no column {0}")]
    MissingColumn(String),
    /// A figure could not be drawn or written.
    #[error("{0}")]
    Plot(#[from] PlotError),
    /// A file could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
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
    #[must_use]
    pub fn unbroken_note(&self) -> String {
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
pub(crate) fn unit_of(label: &str, default: &str) -> String {
    match (label.find('('), label.rfind(')')) {
        (Some(a), Some(b)) if b > a + 1 => label[a + 1..b].to_string(),
        _ => default.to_string(),
    }
}

/// The time unit of a label such as `t (min)`.
pub(crate) fn time_unit(label: &str) -> String {
    unit_of(label, "time unit")
}

/// Checks a sample-time list against every scenario (`path` names it in errors); returns it
/// sorted and de-duplicated.
///
/// # Errors
/// A sample time that is not finite and positive, exceeds a horizon, or gives more than
/// [`MAX_SAMPLES`] controller samples.
pub fn check_sample_times(
    list: &[f64],
    scenarios: &[(PathBuf, Scenario)],
) -> Result<Vec<f64>, SampleTimeError> {
    for &ts in list {
        if !(ts.is_finite() && ts > 0.0) {
            return Err(SampleTimeError::NotPositive { ts });
        }
        for (path, sc) in scenarios {
            let horizon = sc.simulation().horizon;
            if ts > horizon {
                return Err(SampleTimeError::BeyondHorizon {
                    ts,
                    horizon,
                    scenario: path.clone(),
                });
            }
            if horizon / ts > MAX_SAMPLES {
                return Err(SampleTimeError::TooManySamples {
                    ts,
                    horizon,
                    scenario: path.clone(),
                });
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
pub(crate) fn variant(base: &Scenario, ts: Option<f64>) -> Result<(Scenario, bool), StudyError> {
    let mut file = base.file().clone();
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
    let sc = Scenario::from_file(file).map_err(|source| StudyError::Scenario {
        scenario: base.name().to_string(),
        source,
    })?;
    Ok((sc, noise_removed))
}

/// Runs one variant (with the scenario's controller) into a metrics accumulator and judges the
/// claims.
fn measure(sc: &Scenario) -> Result<StudyRow, StudyError> {
    let run_err = |source| StudyError::Run {
        scenario: sc.name().to_string(),
        ts: sc.simulation().sample_time,
        source,
    };
    let ctrl = controller::build(sc, sc.simulation().controller)
        .map_err(|e| run_err(RunError::Scenario(e)))?;
    let mut acc = MetricsAccumulator::new(metrics_config(sc));
    let summary = run_controller(sc, ctrl.as_ref(), &mut acc).map_err(run_err)?;
    let report = claims::judge(sc, ctrl.as_ref(), &acc.finish());
    Ok(StudyRow {
        ts: sc.simulation().sample_time,
        holding: report
            .claims
            .iter()
            .filter(|c| c.holds)
            .map(|c| c.id.clone())
            .collect(),
        // the claims that apply to the scenario's controller (none for a baseline)
        n_claims: report
            .claims
            .iter()
            .filter(|c| c.status != crate::claims::Status::NotApplicable)
            .count(),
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
    let eps = sc.params().eps;
    let cl = &sc.claims_spec();
    let edge = eps * (1.0 + cl.band_slack);
    let mut why = Vec::new();
    if m.nonfinite_rows > 0 || row.faults > 0 {
        why.push(format!(
            "non-finite: {} rows, {} faulty samples",
            m.nonfinite_rows, row.faults
        ));
    }
    let band = |value: f64, refv: f64| -> bool {
        if value.is_nan() && refv.is_nan() {
            // not measured (a controller without the paper's observer): no band to keep
            return false;
        }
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

/// Runs the whole study for one scenario: the continuous reference, then every sample time of
/// `ts_list` (checked with [`check_sample_times`]), each judged with [`judge`]. `progress` is
/// told each run before it starts (`None`: the continuous reference).
///
/// # Errors
/// A variant the scenario's validation refuses, or a run that cannot finish.
pub fn study_scenario(
    sc: &Scenario,
    ts_list: &[f64],
    progress: &dyn Fn(Option<f64>),
) -> Result<ScenarioStudy, StudyError> {
    let name = &sc.name();
    progress(None);
    let (rsc, noise_removed) = variant(sc, None)?;
    let reference = measure(&rsc)?;
    let mut rows = vec![reference];
    for &ts in ts_list {
        progress(Some(ts));
        let (ssc, _) = variant(sc, Some(ts))?;
        let mut row = measure(&ssc)?;
        row.breaks = judge(sc, &rows[0].metrics, &row);
        rows.push(row);
    }
    Ok(ScenarioStudy {
        name: name.to_string(),
        description: sc.description().to_string(),
        eps: sc.params().eps,
        t_settled: sc.t_close() + sc.claims_spec().settle_time,
        horizon: sc.simulation().horizon,
        unit: time_unit(sc.plant().units().time),
        x1_unit: unit_of(sc.plant().units().x1, "x1 unit"),
        u_unit: unit_of(sc.plant().units().u, "u unit"),
        reference_without_noise: noise_removed,
        rows,
    })
}

impl ScenarioStudy {
    /// The one-line verdict: `breaks from TS = 0.5 min`, with the larger sample times that do
    /// not break, or `does not break up to TS = …`.
    #[must_use]
    pub fn verdict(&self) -> String {
        match self.first_break() {
            None => format!(
                "does not break up to TS = {} {}",
                fmt_ts(report::last_ts(self)),
                self.unit
            ),
            Some((t, true)) => format!("breaks from TS = {} {}", fmt_ts(t), self.unit),
            Some((t, false)) => format!(
                "breaks from TS = {} {} (but {})",
                fmt_ts(t),
                self.unit,
                self.unbroken_note()
            ),
        }
    }
}

fn write_file(path: PathBuf, bytes: &str, files: &mut Vec<PathBuf>) -> Result<(), StudyError> {
    std::fs::write(&path, bytes).map_err(|source| StudyError::Write {
        path: path.clone(),
        source,
    })?;
    files.push(path);
    Ok(())
}

/// Writes `study.csv`, `study.md` (with `command`, the command line that reproduces it) and
/// `study.png|svg` into `dir`; returns the paths written.
///
/// # Errors
/// A file that cannot be written or a figure that cannot be drawn.
pub fn write_study(
    studies: &[ScenarioStudy],
    command: &str,
    dir: &Path,
) -> Result<Vec<PathBuf>, StudyError> {
    let mut files = Vec::new();
    write_file(dir.join("study.csv"), &to_csv(studies), &mut files)?;
    write_file(
        dir.join("study.md"),
        &to_markdown(studies, command),
        &mut files,
    )?;
    let fig = study_figure(studies);
    for ext in ["png", "svg"] {
        let path = dir.join(format!("study.{ext}"));
        render_figure(&fig, &path, (1400, 1900))?;
        files.push(path);
    }
    Ok(files)
}

/// Runs `sc` continuous and at every sample time of `ts_list`, keeping every row, and writes
/// `traces-<name>.png|svg` ([`trace_figure`]) into `dir`; returns the paths written.
///
/// # Errors
/// A refused variant, a failed run, or a figure that cannot be drawn or written.
pub fn write_traces(
    sc: &Scenario,
    ts_list: &[f64],
    dir: &Path,
) -> Result<Vec<PathBuf>, StudyError> {
    let fig = trace_figure(sc, ts_list)?;
    let mut files = Vec::new();
    for ext in ["png", "svg"] {
        let path = dir.join(format!("traces-{}.{ext}", sc.name()));
        render_figure(&fig, &path, (1400, 1000))?;
        files.push(path);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_unit_is_read_from_the_label() {
        assert_eq!(time_unit("t (min)"), "min");
        assert_eq!(time_unit("time"), "time unit");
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
        let sc = Scenario::from_toml_str(include_str!("../../../../scenarios/paper-case2.toml"))
            .unwrap();
        let eps = sc.params().eps;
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
        assert_eq!(
            st.verdict(),
            "breaks from TS = 0.5 min (but 0.7 min does not break)"
        );
        st.rows.push(broken(1.0));
        st.rows.push(row(1.5, |_| {}));
        assert_eq!(st.unbroken_note(), "0.7, 1.5 min do not break");
        st.rows.truncate(3);
        assert_eq!(st.first_break(), Some((0.5, true)));
        assert!(st.unbroken_after_first_break().is_empty());
        assert_eq!(st.verdict(), "breaks from TS = 0.5 min");
        st.rows.truncate(2);
        assert_eq!(st.first_break(), None);
        assert_eq!(st.verdict(), "does not break up to TS = 0.1 min");
    }

    #[test]
    fn bad_sample_times_are_input_errors() {
        let sc = Scenario::from_toml_str(include_str!("../../../../scenarios/paper-case2.toml"))
            .unwrap();
        let list = [(PathBuf::from("case2.toml"), sc)];
        for bad in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
            let e = check_sample_times(&[1e-3, bad], &list).unwrap_err();
            assert!(
                matches!(e, SampleTimeError::NotPositive { .. }),
                "{bad}: {e}"
            );
        }
        let e = check_sample_times(&[13.0], &list).unwrap_err();
        assert!(matches!(e, SampleTimeError::BeyondHorizon { .. }), "{e}");
        assert!(e.to_string().contains("case2.toml"), "{e}");
        let e = check_sample_times(&[1e-9], &list).unwrap_err();
        assert!(matches!(e, SampleTimeError::TooManySamples { .. }), "{e}");
        let ok = check_sample_times(&[1e-2, 1e-3, 1e-2], &list).unwrap();
        assert_eq!(ok, vec![1e-3, 1e-2]);
    }
}

//! `dzctl.run`, `dzctl.check`, `dzctl.load_scenario`, `dzctl.reproduce` and the `Run` result.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use dzctl_sim::claims::{to_markdown, ClaimsReport};
use dzctl_sim::controller::ControllerName;
use dzctl_sim::pipeline::{run_into, scenario_for, simulate, Options, PipelineError, Record};
use dzctl_sim::record::Trace;
use dzctl_sim::run::RunSummary;
use dzctl_sim::scenario::Scenario;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::{errors, input};

/// The shipped paper scenarios, as `dzctl reproduce` runs them (same files, same order).
const PAPER_SCENARIOS: [(&str, &str, &str); 3] = [
    (
        "paper-case1.toml",
        include_str!("../../../scenarios/paper-case1.toml"),
        "Figures 2 and 3 (case 1, as printed)",
    ),
    (
        "paper-case2.toml",
        include_str!("../../../scenarios/paper-case2.toml"),
        "Figures 2 and 4 (case 2, as printed)",
    ),
    (
        "paper-case1-reachable.toml",
        include_str!("../../../scenarios/paper-case1-reachable.toml"),
        "VARIANT of case 1 (open-loop flow 0.001 L/min), not a paper case",
    ),
];

/// One scenario run: its time series, claims and metrics.
///
/// Attributes: `name`, `timeseries` (dict of column -> read-only 1-D float64 array, the
/// columns of the CLI's `timeseries.csv`, same values bit for bit), `claims` (list of dicts),
/// `conditions`, `metrics` (dict), `summary` (integrator work), `scenario` (the scenario as a
/// dict, defaults filled in). Methods: `to_pandas()`, `figures(out_dir)`, `write(out_dir)`,
/// `claims_markdown()`.
#[pyclass(module = "dzctl._dzctl", frozen)]
pub struct Run {
    scenario: Scenario,
    names: Vec<String>,
    timeseries: Py<PyDict>,
    report: ClaimsReport,
    summary: RunSummary,
}

/// Runs `sc` with its controller into a full trace and the claims report, without the GIL.
fn simulate_full(py: Python<'_>, sc: &Scenario) -> PyResult<(Trace, ClaimsReport, RunSummary)> {
    let res = py.detach(|| {
        let ctrl = dzctl_sim::controller::build(sc, sc.simulation().controller)
            .map_err(|e| e.to_string())?;
        let rec = Record {
            trace_every: Some(1),
            ..Record::default()
        };
        let run = simulate(sc, ctrl.as_ref(), rec).map_err(|e| format!("{}: {e}", sc.name()))?;
        Ok::<_, String>((
            run.trace.unwrap_or_else(|| Trace::new(1)),
            run.report,
            run.summary,
        ))
    });
    res.map_err(errors::run)
}

/// A pipeline error as a Python exception: a refused option is a `ScenarioError`, a failed run a
/// `RunError`, anything else an `OutputError`.
fn pipeline_err(py: Python<'_>, e: &PipelineError) -> PyErr {
    match e {
        PipelineError::SampleTime(s) | PipelineError::Controller(s) => errors::scenario(py, s),
        PipelineError::Run(_) | PipelineError::Metrics { .. } => errors::run(e.to_string()),
        _ => errors::output(e.to_string()),
    }
}

impl Run {
    fn new(py: Python<'_>, scenario: Scenario) -> PyResult<Self> {
        let (trace, report, summary) = simulate_full(py, &scenario)?;
        let ts = PyDict::new(py);
        let write = pyo3::intern!(py, "setflags");
        for (name, col) in trace.names.iter().zip(trace.columns) {
            // Moved, not copied; read-only so that the figures and files stay those of the run.
            let a = PyArray1::from_vec(py, col);
            a.call_method1(write, (false,))?;
            ts.set_item(name, a)?;
        }
        Ok(Self {
            scenario,
            names: trace.names,
            timeseries: ts.unbind(),
            report,
            summary,
        })
    }

    /// Writes through the pipeline of `dzctl run` ([`dzctl_sim::pipeline::run_into`]): the
    /// scenario runs again (a run is deterministic: the same rows, bit for bit) and the files
    /// asked for by `opts` are written into `dir`, created if needed.
    fn write_through_pipeline(
        &self,
        py: Python<'_>,
        dir: &Path,
        opts: &Options,
    ) -> PyResult<Vec<PathBuf>> {
        let sc = &self.scenario;
        let out = py.detach(|| {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            Ok::<_, String>(run_into(sc, dir, opts, &|_| {}))
        });
        match out.map_err(errors::output)? {
            Ok(o) => Ok(o.files),
            Err(e) => Err(pipeline_err(py, &e)),
        }
    }

    fn write_into(&self, py: Python<'_>, dir: &Path) -> PyResult<Vec<PathBuf>> {
        self.write_through_pipeline(py, dir, &Options::default())
    }
}

fn to_py<'py, T: serde::Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, v).map_err(|e| errors::output(e.to_string()))
}

fn claims_list<'py>(py: Python<'py>, r: &ClaimsReport) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for c in &r.claims {
        let d = PyDict::new(py);
        d.set_item("id", &c.id)?;
        d.set_item("holds", c.holds)?;
        d.set_item("status", to_py(py, &c.status)?)?;
        d.set_item("value", c.value)?;
        d.set_item("bound", c.bound)?;
        d.set_item("text", &c.statement)?;
        d.set_item("measured", &c.measured)?;
        d.set_item("why", &c.why)?;
        out.append(d)?;
    }
    Ok(out)
}

#[pymethods]
impl Run {
    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        self.scenario.name()
    }

    /// Column name -> read-only 1-D float64 array: the columns of `timeseries.csv`, in order.
    #[getter]
    fn timeseries(&self, py: Python<'_>) -> Py<PyDict> {
        self.timeseries.clone_ref(py)
    }

    /// Column names in the order of `timeseries.csv`.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.names.clone()
    }

    /// The claims report: a list of dicts with `id`, `holds`, `status` (`holds`, `fails` or
    /// `not_evaluated` when its window held no data), `value`, `bound`, `text` (the claim and
    /// its source), `measured` (in words) and `why` (reasons it fails or was not evaluated).
    #[getter]
    fn claims<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        claims_list(py, &self.report)
    }

    /// The run's health (dict, as `claims.json` → `health`): rows, faulty samples and rows,
    /// non-finite rows, rows where −f_1a hit its floor, empty claim windows.
    #[getter]
    fn health<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.report.health)
    }

    /// The theorems' sufficient conditions: list of dicts `id`, `statement`, `value`, `bound`,
    /// `verdict` (`holds`, `fails`, `unknown`).
    #[getter]
    fn conditions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.report.conditions)
    }

    /// The metrics behind the claims (dict, as in `claims.json`).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.report.metrics)
    }

    /// What the run did: `t_close`, `rows`, `segments`, `sample_time`, `faults`, and the
    /// integrator's `steps`, `rhs_evals`, `jacobian_evals`, `error_test_failures`.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.summary;
        let d = PyDict::new(py);
        d.set_item("t_close", s.t_close)?;
        d.set_item("rows", s.rows)?;
        d.set_item("segments", s.segments)?;
        d.set_item("sample_time", s.sample_time)?;
        d.set_item("faults", s.faults)?;
        d.set_item("steps", s.stats.steps)?;
        d.set_item("rhs_evals", s.stats.rhs_evals)?;
        d.set_item("jacobian_evals", s.stats.jacobian_evals)?;
        d.set_item("error_test_failures", s.stats.error_test_failures)?;
        Ok(d)
    }

    /// The scenario that ran, as a dict with every default filled in (`dzctl.run` accepts it).
    #[getter]
    fn scenario<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.scenario.file())
    }

    /// The claims report as Markdown (`claims.md`).
    fn claims_markdown(&self) -> String {
        to_markdown(&self.report)
    }

    /// The claims report as JSON text (`claims.json`).
    fn claims_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.report).map_err(|e| errors::output(e.to_string()))
    }

    /// The time series as a `pandas.DataFrame` (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = py.import("pandas").map_err(|_| {
            pyo3::exceptions::PyImportError::new_err(
                "Run.to_pandas needs pandas: pip install pandas",
            )
        })?;
        pd.getattr("DataFrame")?
            .call1((self.timeseries.bind(py), py.None(), self.names.clone()))
    }

    /// Writes the figures `dzctl run` draws (`observer.png|svg` and `controller.png|svg` for
    /// the paper's controller, `overlay.png|svg` for a baseline) into `out_dir` (created if
    /// needed); returns the paths. The scenario runs again through `dzctl run`'s pipeline.
    fn figures(&self, py: Python<'_>, out_dir: PathBuf) -> PyResult<Vec<PathBuf>> {
        let opts = Options {
            timeseries: false,
            claims: false,
            ..Options::default()
        };
        self.write_through_pipeline(py, &out_dir, &opts)
    }

    /// Writes what `dzctl run --out out_dir` writes: `timeseries.csv`, the figures,
    /// `claims.md`, `claims.json` (and `result.json` for a baseline); returns the paths. The
    /// scenario runs again through `dzctl run`'s pipeline (a run is deterministic: the files
    /// hold the rows of `timeseries`, bit for bit).
    fn write(&self, py: Python<'_>, out_dir: PathBuf) -> PyResult<Vec<PathBuf>> {
        self.write_into(py, &out_dir)
    }

    fn __len__(&self, py: Python<'_>) -> PyResult<usize> {
        let ts = self.timeseries.bind(py);
        match ts.get_item("t")? {
            Some(t) => t.len(),
            None => Ok(0),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "<dzctl.Run {}: {} rows, {} of {} claims hold>",
            self.scenario.name(),
            self.summary.rows,
            self.report.holding(),
            self.report.claims.len()
        )
    }
}

/// The controller called `name`, as a `ScenarioError` on field `controller` when dzctl has none.
fn controller_name(py: Python<'_>, name: Option<&str>) -> PyResult<Option<ControllerName>> {
    name.map(|n| {
        ControllerName::parse(n).ok_or_else(|| {
            let e = dzctl_sim::scenario::ScenarioError {
                file: None,
                field: "controller".into(),
                message: dzctl_sim::compare::UnknownController { name: n.into() }.to_string(),
            };
            errors::scenario(py, &e)
        })
    })
    .transpose()
}

/// Runs a scenario and returns a `Run`.
///
/// `scenario` is a path to a scenario file, a TOML string, or a dict with the structure of a
/// file (docs/scenarios.md). `sample_time`, when given, runs the sampled-data controller with
/// that sample time (zero-order hold), as `dzctl run --sample-time`; `controller` runs that
/// controller (`paper`, `pid`, `adrc`, `smc`, `dsc`) instead of the scenario's
/// `simulation.controller`, as `dzctl run --controller`. The GIL is released while the scenario
/// runs.
///
/// Raises `ScenarioError` for an invalid scenario (the message names file, field and value)
/// and `RunError` when the run cannot finish.
///
/// >>> r = dzctl.run("scenarios/paper-case2.toml")
/// >>> r.timeseries["x1"][-1]
#[pyfunction]
#[pyo3(signature = (scenario, *, sample_time = None, controller = None))]
pub fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    sample_time: Option<f64>,
    controller: Option<&str>,
) -> PyResult<Run> {
    let opts = Options {
        sample_time,
        controller: controller_name(py, controller)?,
        ..Options::default()
    };
    let given = input::scenario(scenario)?;
    let sc = scenario_for(&given, &opts).map_err(|e| pipeline_err(py, &e))?;
    Run::new(py, sc.into_owned())
}

/// Validates a scenario and returns the theorems' sufficient conditions, as `dzctl check`
/// prints them: a list of dicts `id`, `statement`, `value`, `bound`, `verdict`. Raises
/// `ScenarioError` when the scenario is invalid.
#[pyfunction]
pub fn check<'py>(py: Python<'py>, scenario: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let sc = input::scenario(scenario)?;
    let report = dzctl_core::condition_report(sc.params(), sc.controller_spec().beta2, None);
    let entries: Vec<dzctl_sim::claims::ConditionEntry> =
        report.all().into_iter().map(Into::into).collect();
    to_py(py, &entries)
}

/// Reads and validates a scenario (path, TOML string or dict) and returns it as a dict with
/// every default filled in: change a field and pass it to `dzctl.run`.
#[pyfunction]
pub fn load_scenario<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let sc = input::scenario(scenario)?;
    to_py(py, sc.file())
}

/// Runs both paper cases and the labelled variant of case 1 into `out_dir/<name>/`, with
/// `out_dir/index.md` and `out_dir/claims.json`, as `dzctl reproduce --out out_dir`. Returns
/// the `Run` of each scenario.
#[pyfunction]
pub fn reproduce(py: Python<'_>, out_dir: PathBuf) -> PyResult<Vec<Run>> {
    std::fs::create_dir_all(&out_dir)
        .map_err(|e| errors::output(format!("{}: {e}", out_dir.display())))?;
    let mut index = String::from(
        "# dzctl reproduce\n\nRincón, Restrepo & Hoyos (2021), Section 5. Each folder holds \
         `timeseries.csv`, `observer.png|svg` (Figure 2), `controller.png|svg` (Figures 3/4) and \
         `claims.md|json`.\n\n| scenario | paper figures | claims holding |\n|---|---|---|\n",
    );
    let mut runs = Vec::new();
    for (file, text, what) in PAPER_SCENARIOS {
        let sc = Scenario::from_toml_str(text).map_err(|mut e| {
            e.file = Some(format!("scenarios/{file}"));
            errors::scenario(py, &e)
        })?;
        let r = Run::new(py, sc)?;
        let name = r.scenario.name().to_string();
        r.write_into(py, &out_dir.join(&name))?;
        let _ = writeln!(
            index,
            "| [{name}]({name}/claims.md) | {what} | {} of {} |",
            r.report.holding(),
            r.report.claims.len()
        );
        runs.push(r);
    }
    let idx = out_dir.join("index.md");
    std::fs::write(&idx, index).map_err(|e| errors::output(format!("{}: {e}", idx.display())))?;
    let reports: Vec<&ClaimsReport> = runs.iter().map(|r| &r.report).collect();
    let js = out_dir.join("claims.json");
    let text = serde_json::to_string_pretty(&reports).map_err(|e| errors::output(e.to_string()))?;
    std::fs::write(&js, text).map_err(|e| errors::output(format!("{}: {e}", js.display())))?;
    Ok(runs)
}

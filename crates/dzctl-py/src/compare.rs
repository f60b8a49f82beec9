//! `dzctl.compare`: every controller on one scenario, as `dzctl compare` (logic in
//! `dzctl_sim::compare`).

use std::path::PathBuf;

use dzctl_sim::compare::{compare as sim_compare, parse_controllers, CompareError};
use dzctl_sim::outdir::{OutputDir, Provenance};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::{errors, input};

/// Runs the controllers (`"all"`, or a comma-separated list of paper, pid, adrc, smc, dsc) on
/// one scenario and writes what `dzctl compare --out out_dir` writes: `comparison.json`,
/// `comparison.md`, `comparison.csv`, the overlay figures and each controller's
/// `NAME/timeseries.csv`, into a folder that appears complete or not at all. Returns
/// `comparison.json` as a dict. Each baseline needs its `[controllers.NAME]` table in the
/// scenario (docs/scenarios.md). The GIL is released while the controllers run.
#[pyfunction]
#[pyo3(signature = (scenario, out_dir, *, controllers = "all"))]
pub fn compare<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    out_dir: PathBuf,
    controllers: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let names = parse_controllers(controllers)
        .map_err(|e| PyValueError::new_err(format!("controllers: {e}")))?;
    let sc = input::scenario(scenario)?;
    for &n in &names {
        dzctl_sim::controller::build(&sc, n).map_err(|e| errors::scenario(py, &e))?;
    }
    let od = OutputDir::begin(&out_dir).map_err(|e| errors::output(e.to_string()))?;
    let cmp = py
        .detach(|| sim_compare(&sc, &names, od.path()))
        .map_err(|e| match e {
            CompareError::Scenario(s) => errors::scenario(py, &s),
            CompareError::Write { .. } | CompareError::Plot(_) => errors::output(e.to_string()),
            e => errors::run(format!("{}: {e}", sc.name())),
        })?;
    od.commit(&Provenance {
        command: "compare (Python)".into(),
        args: vec![controllers.to_string()],
        inputs: Vec::new(),
    })
    .map_err(|e| errors::output(e.to_string()))?;
    pythonize::pythonize(py, &cmp).map_err(|e| errors::output(e.to_string()))
}

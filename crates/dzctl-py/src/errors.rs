//! The exceptions: one class per kind of failure, each message the CLI's one line.

use dzctl_sim::scenario::ScenarioError as SimScenarioError;
use dzctl_sim::sweep::SweepError as SimSweepError;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

pyo3::create_exception!(
    _dzctl,
    DzctlError,
    PyException,
    "Base class of every dzctl error."
);
pyo3::create_exception!(
    _dzctl,
    ScenarioError,
    DzctlError,
    "A rejected scenario (file, TOML text or dict): `file`, `field` (dotted path) and `message` \
     name what is wrong; str() is the CLI's one line."
);
pyo3::create_exception!(
    _dzctl,
    SweepError,
    DzctlError,
    "A rejected sweep file, shard spec or shard output; attributes as ScenarioError."
);
pyo3::create_exception!(
    _dzctl,
    ParamError,
    DzctlError,
    "A rejected controller parameter, initial state, option or mode: `field` and `value`."
);
pyo3::create_exception!(
    _dzctl,
    RunError,
    DzctlError,
    "A run that could not finish (the integrator failed, or the controller could not be built)."
);
pyo3::create_exception!(
    _dzctl,
    OutputError,
    DzctlError,
    "An output (CSV, figure, report) that could not be written."
);

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("DzctlError", py.get_type::<DzctlError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("SweepError", py.get_type::<SweepError>())?;
    m.add("ParamError", py.get_type::<ParamError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("OutputError", py.get_type::<OutputError>())?;
    Ok(())
}

fn with_fields(err: PyErr, py: Python<'_>, e: &SimScenarioError) -> PyErr {
    let v = err.value(py);
    let _ = v.setattr("file", e.file.clone());
    let _ = v.setattr("field", e.field.clone());
    let _ = v.setattr("message", e.message.clone());
    err
}

/// A rejected scenario.
pub fn scenario(py: Python<'_>, e: &SimScenarioError) -> PyErr {
    with_fields(ScenarioError::new_err(e.to_string()), py, e)
}

/// A rejected sweep: its one line, and the file, field and message it names.
pub fn sweep(py: Python<'_>, e: &SimSweepError) -> PyErr {
    let err = SweepError::new_err(e.to_string());
    let v = err.value(py);
    let _ = v.setattr("file", e.file());
    let _ = v.setattr("field", e.field());
    let _ = v.setattr("message", e.message());
    err
}

/// A rejected controller parameter; `prefix` names the argument (`params`, `initial`, …).
pub fn param(py: Python<'_>, prefix: &str, e: &dzctl_core::ParamError) -> PyErr {
    let err = ParamError::new_err(format!("{prefix}: {e}"));
    let v = err.value(py);
    let _ = v.setattr("field", e.field);
    let _ = v.setattr("value", e.value);
    err
}

/// A rejected controller argument that is not a value error of the core (missing key, type).
pub fn param_msg(py: Python<'_>, field: &str, msg: String) -> PyErr {
    let err = ParamError::new_err(msg);
    let _ = err.value(py).setattr("field", field);
    err
}

/// A failed run.
pub fn run(msg: impl Into<String>) -> PyErr {
    RunError::new_err(msg.into())
}

/// A failed output.
pub fn output(msg: impl Into<String>) -> PyErr {
    OutputError::new_err(msg.into())
}

//! Python bindings of dzctl.
use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _dzctl(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}

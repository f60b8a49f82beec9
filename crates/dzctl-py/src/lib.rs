//! Python bindings of dzctl: `import dzctl`.
//!
//! A thin layer over the library crates: scenarios are loaded by `dzctl_sim::scenario`, run by
//! `dzctl_sim::run`, judged by `dzctl_sim::claims`, drawn by `dzctl_sim::figures`, swept and
//! merged by `dzctl_sim::sweep`; the controller is `dzctl_core::Controller`. This crate converts
//! between Python objects and those types, releases the GIL while Rust works, and maps every
//! error to a Python exception carrying the one-line message the CLI prints.

mod compare;
mod controller;
mod errors;
mod input;
mod run;
mod sweep;

use pyo3::prelude::*;

/// The native module `dzctl._dzctl`; the Python package `dzctl` re-exports it.
#[pymodule]
fn _dzctl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(run::check, m)?)?;
    m.add_function(wrap_pyfunction!(run::load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(run::reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(compare::compare, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_fn, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::merge, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::check_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_merge, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_result_from_texts, m)?)?;
    m.add_class::<run::Run>()?;
    m.add_class::<sweep::SweepResult>()?;
    m.add_class::<controller::Controller>()?;
    m.add_class::<controller::StepOutput>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

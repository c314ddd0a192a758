//! # gendyn-python
//!
//! The compiled part of the `gendyn` Python package (`gendyn._gendyn`): [`model::Model`]
//! (a robot's dynamics, NumPy in and out, batches over the cores), the shipped robots with
//! their generated kernels, [`constraint`] (constraint text interpreted at run time, the
//! exact tracking step) and [`topp`] (time-optimal motion through joint waypoints).
//! The Python package `python/gendyn/` re-exports it with documentation and type stubs.
//! Every argument is checked at the boundary ([`arrays`]); a library error becomes a
//! `ValueError` carrying the CLI's message.

mod arrays;
mod constraint;
mod model;
mod topp;

use pyo3::prelude::*;

/// The compiled module.
// The argument checks read callers' arrays in place under the GIL (`arrays::copy_vector`).
#[pymodule(gil_used = true)]
fn _gendyn(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::Model>()?;
    m.add_class::<topp::ToppResult>()?;
    m.add_class::<constraint::Constraint>()?;
    m.add_class::<constraint::ConstraintTerms>()?;
    m.add_class::<constraint::Tracker>()?;
    m.add_function(wrap_pyfunction!(topp::solve_waypoints, m)?)?;
    m.add(
        "InfeasibleError",
        m.py().get_type::<topp::InfeasibleError>(),
    )?;
    let names: Vec<&str> = gendyn_robots::ALL.iter().map(|r| r.name).collect();
    m.add("SHIPPED_ROBOTS", names)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

//! The Python package `hitl_formation`: the library's graphs, frameworks,
//! formations, laws (6) and (9), arms, impedance law (13), HITL tick and
//! the paper's simulated experiment, on numpy arrays (float64, SI units).
//!
//! The API and its conventions are in `docs/design.md#the-python-package`.

mod arm;
mod arrays;
mod error;
mod formation;
mod graph;
mod hitl;
mod impedance;
mod scenario;
mod tier;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("Error", m.py().get_type::<error::Error>())?;
    m.add_class::<graph::Graph>()?;
    m.add_class::<arm::Arm>()?;
    m.add_class::<graph::Framework>()?;
    m.add_class::<formation::Formation>()?;
    m.add_class::<formation::GradientLaw>()?;
    m.add_class::<formation::ModifiedLaw>()?;
    m.add_class::<formation::LawState>()?;
    m.add_class::<impedance::Impedance>()?;
    m.add_class::<impedance::ImpedanceState>()?;
    m.add_class::<hitl::Hitl>()?;
    m.add_class::<hitl::HitlState>()?;
    m.add_function(wrap_pyfunction!(scenario::run_paper, m)?)?;
    Ok(())
}

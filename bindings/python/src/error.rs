//! Every error of the package becomes one Python exception here:
//! `hitl_formation.Error`, a `ValueError`, carrying the library's message
//! (the parameter, its value and the limit it broke).

use core::fmt::Display;

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

create_exception!(
    hitl_formation,
    Error,
    PyValueError,
    "A parameter or input the library refused, or a run that could not go on. \
     The message names the parameter, its value and the limit it broke."
);

/// An error of the library (any of its error types), with its origin
/// (`"formation law: ..."`) as `hitl_formation::Error` displays it.
pub(crate) fn lib<E: Into<hitl_formation::Error>>(e: E) -> PyErr {
    message(e.into())
}

/// An error of the simulation crate.
pub(crate) fn sim(e: hitl_sim::SimError) -> PyErr {
    message(format_args!("simulation: {e}"))
}

/// An argument the bindings refuse before the library sees it: a wrong
/// array shape, an unknown option, a size beyond the package's capacity.
pub(crate) fn arg(parameter: &str, problem: impl Display) -> PyErr {
    message(format_args!("parameter `{parameter}` {problem}"))
}

fn message(m: impl Display) -> PyErr {
    Error::new_err(m.to_string())
}

/// An error of the library on row `row` of a stacked input `parameter`
/// (`None` for an input without a batch axis).
pub(crate) fn lib_at<E: Into<hitl_formation::Error>>(
    parameter: &str,
    row: Option<usize>,
    e: E,
) -> PyErr {
    match row {
        Some(k) => message(format_args!("{parameter}[{k}]: {}", e.into())),
        None => lib(e),
    }
}

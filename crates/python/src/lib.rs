//! `import softgrasp`: the Python bindings of the softgrasp crates (docs/python.md).
//!
//! - `softgrasp.Model`: a URDF robot's kinematics and dynamics, NumPy arrays in and out, one
//!   state or a batch; `softgrasp.Data`, its buffers for one thread; `softgrasp.ReferenceFrame`;
//! - `softgrasp.Scenario`: a scenario file, run with the paper's controller or one written in
//!   Python, into a `softgrasp.RunResult`;
//! - `softgrasp.sweep`: a sweep file over the engine of `softgrasp sweep`.
//!
//! Errors of the Rust side keep their one-line messages: `softgrasp.InputError` for files and
//! values the Rust side refuses, `softgrasp.FaultError` for a fault event when asked to raise
//! one, `ValueError`/`TypeError` for Python arguments of the wrong shape or type.

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyUserWarning, PyValueError};
use pyo3::prelude::*;

mod convert;
mod frames;
mod model;
mod run;
mod sweep;

create_exception!(
    softgrasp,
    SoftgraspError,
    PyException,
    "Base class of the errors softgrasp raises itself."
);
create_exception!(
    softgrasp,
    InputError,
    SoftgraspError,
    "A file or value the Rust side refuses (a URDF, a scenario, a sweep, an output directory), \
     with its one-line message naming the file, the field and the reason."
);
create_exception!(
    softgrasp,
    FaultError,
    SoftgraspError,
    "A fault event stopped a run (raised by `Scenario.run(..., raise_on_fault=True)`); \
     `.result` holds the record up to the event."
);
create_exception!(
    softgrasp,
    SoftgraspWarning,
    PyUserWarning,
    "A loader or scenario warning (one line): the input loaded, but something in it is doubtful."
);

/// An `InputError` with `message`.
pub(crate) fn input_error(message: impl std::fmt::Display) -> PyErr {
    InputError::new_err(softgrasp_message::one_line(&message.to_string()))
}

/// A `ValueError` with `message`.
pub(crate) fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(softgrasp_message::one_line(&message.to_string()))
}

/// Issues each line of `warnings` as a `SoftgraspWarning`.
pub(crate) fn warn_all(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    if warnings.is_empty() {
        return Ok(());
    }
    let category = py.get_type::<SoftgraspWarning>();
    let warn = py.import("warnings")?.getattr("warn")?;
    for w in warnings {
        warn.call1((w.as_str(), &category, 2))?;
    }
    Ok(())
}

/// The native module `softgrasp._softgrasp`, which the package `softgrasp` re-exports.
#[pymodule]
#[pyo3(name = "_softgrasp")]
fn softgrasp_python(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SoftgraspError", py.get_type::<SoftgraspError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("FaultError", py.get_type::<FaultError>())?;
    m.add("SoftgraspWarning", py.get_type::<SoftgraspWarning>())?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<model::PyData>()?;
    m.add_class::<frames::ReferenceFrame>()?;
    m.add_class::<run::PyScenario>()?;
    m.add_class::<run::RunResult>()?;
    m.add_class::<run::Fingertip>()?;
    m.add_class::<sweep::SweepResult>()?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    Ok(())
}

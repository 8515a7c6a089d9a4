//! `import softgrasp`: the Python bindings of the softgrasp crates (docs/python.md).
//!
//! - `softgrasp.Model`: a URDF robot's kinematics and dynamics, NumPy arrays in and out, one
//!   state or a batch; `softgrasp.Data`, its buffers for one thread; `softgrasp.ReferenceFrame`;
//! - `softgrasp.Scenario`: a scenario file, run with the paper's controller or one written in
//!   Python, into a `softgrasp.RunResult`;
//! - `softgrasp.sweep`: a sweep file over the engine of `softgrasp sweep`.
//!
//! Errors of the Rust side keep their one-line messages: `softgrasp.InputError` for files and
//! values the Rust side refuses (its kinds `FileError`, `FormatError`, `FieldError`,
//! `GraspError` and `OutputError`, with the file, the field or the kind as attributes), `softgrasp.FaultError` for a fault event when asked to raise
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
    FileError,
    InputError,
    "A file cannot be read: missing, not a regular file, too large or not UTF-8 (`.file`)."
);
create_exception!(
    softgrasp,
    FormatError,
    InputError,
    "A file is not TOML of its schema: a syntax error, an unknown field, a value of the wrong \
     type (`.file`; the message has the line)."
);
create_exception!(
    softgrasp,
    FieldError,
    InputError,
    "A field's value is refused: out of its bounds, inconsistent with another field or with \
     the robot (`.file`, `.field`: its path, e.g. `fingers[1].radius`)."
);
create_exception!(
    softgrasp,
    GraspError,
    InputError,
    "Every field is valid but the initial grasp is not: unreachable, singular, or the closed \
     loop cannot be solved there (`.file`, `.field`: the fields to change)."
);
create_exception!(
    softgrasp,
    OutputError,
    InputError,
    "An output directory cannot be written: another process writes it (`.kind == \"busy\"`), \
     it is not softgrasp's to replace (`\"refused\"`) or the file system failed (`\"io\"`)."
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

/// The exception of a scenario's (or sweep's) kind of refusal, with `.file` and `.field` (None
/// for the kinds without one).
pub(crate) fn scenario_error(py: Python<'_>, e: &softgrasp_scenario::ScenarioError) -> PyErr {
    let message = softgrasp_message::one_line(&e.to_string());
    let err = match e.kind() {
        "read" => FileError::new_err(message),
        "syntax" => FormatError::new_err(message),
        "grasp" => GraspError::new_err(message),
        _ => FieldError::new_err(message),
    };
    with_attributes(py, err, &[("file", Some(e.file())), ("field", e.field())])
}

/// An `OutputError` with `.kind` (`"busy"`, `"refused"` or `"io"`).
pub(crate) fn output_error(py: Python<'_>, e: &softgrasp_record::OutputError) -> PyErr {
    let kind = match e.kind {
        softgrasp_record::OutputErrorKind::Busy => "busy",
        softgrasp_record::OutputErrorKind::Refused => "refused",
        softgrasp_record::OutputErrorKind::Io => "io",
    };
    let err = OutputError::new_err(softgrasp_message::one_line(&e.message));
    with_attributes(py, err, &[("kind", Some(kind))])
}

/// `err` with these attributes set on its value (an attribute that cannot be set is left out:
/// the message still says it).
fn with_attributes(py: Python<'_>, err: PyErr, attributes: &[(&str, Option<&str>)]) -> PyErr {
    let value = err.value(py);
    for (name, v) in attributes {
        let _ = value.setattr(*name, *v);
    }
    err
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
    m.add("FileError", py.get_type::<FileError>())?;
    m.add("FormatError", py.get_type::<FormatError>())?;
    m.add("FieldError", py.get_type::<FieldError>())?;
    m.add("GraspError", py.get_type::<GraspError>())?;
    m.add("OutputError", py.get_type::<OutputError>())?;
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

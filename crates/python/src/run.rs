//! `softgrasp.Scenario`: a scenario file, its run (with the paper's controller or one written
//! in Python), and the result.

use nalgebra::Matrix3;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PySlice};
use softgrasp_contact::FingertipKinematics;
use softgrasp_control::{ControlError, ControlInput, Controller};
use softgrasp_message::Num;
use softgrasp_record::{OutputError, OutputErrorKind, RunDir, Summary, TIMESERIES};
use softgrasp_scenario::{Record, RunFilesError, RunOutcome, Scenario};
use std::cell::{Cell, RefCell};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use crate::convert::{array1, json_to_py, matrix3, matrix3_arg, matrix3x, vector};
use crate::{FaultError, input_error, output_error, scenario_error, value_error, warn_all};

/// A scenario file, validated, with its initial grasp solved.
#[pyclass(frozen, module = "softgrasp", name = "Scenario")]
pub struct PyScenario {
    scenario: Scenario,
}

/// What a run produced.
///
/// `columns` maps every column of `timeseries.csv` (docs/outputs.md) to a float64 array, in
/// the file's order; `values` is the same table as one (rows x columns) array, and the
/// columns are views of it (the record is held once); `summary` is
/// `summary.json` as a dict, `fault` its `fault` entry (`None`, or a dict with `time`, `kind`,
/// `finger`, `phase` and `message`).
#[pyclass(frozen, module = "softgrasp")]
pub struct RunResult {
    #[pyo3(get)]
    columns: Py<PyDict>,
    #[pyo3(get)]
    values: Py<PyArray2<f64>>,
    #[pyo3(get)]
    summary: Py<PyAny>,
    #[pyo3(get)]
    fault: Py<PyAny>,
    /// Whether the run stopped before its end (Ctrl-C, or an exception of a Python controller).
    #[pyo3(get)]
    interrupted: bool,
    rows: usize,
}

#[pymethods]
impl RunResult {
    fn __len__(&self) -> usize {
        self.rows
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let how = if self.fault.is_none(py) { "" } else { ", stopped by a fault" };
        let interrupted = if self.interrupted { ", interrupted" } else { "" };
        format!("RunResult({} rows{how}{interrupted})", self.rows)
    }
}

/// The kinematics of one fingertip, as a controller sees it (world frame, n joints).
#[pyclass(frozen, module = "softgrasp")]
pub struct Fingertip {
    k: FingertipKinematics,
}

#[pymethods]
impl Fingertip {
    /// `x_0i` (3,): centre of the fingertip hemisphere.
    #[getter]
    fn p_W<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.k.p_W.as_slice())
    }
    /// Its velocity (3,).
    #[getter]
    fn v_W<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.k.v_W.as_slice())
    }
    /// Angular velocity of the fingertip link (3,).
    #[getter]
    fn omega_W<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.k.omega_W.as_slice())
    }
    /// `J_0i` (3 x n): the linear-velocity Jacobian of the centre.
    #[getter]
    fn jacobian_linear<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix3x(py, &self.k.jacobian_linear)
    }
    /// `J_Ωi` (3 x n): the angular-velocity Jacobian of the link.
    #[getter]
    fn jacobian_angular<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix3x(py, &self.k.jacobian_angular)
    }
    /// `J̇_0i q̇` (3,).
    #[getter]
    fn bias_linear<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.k.bias_linear.as_slice())
    }
    /// `J̇_Ωi q̇` (3,).
    #[getter]
    fn bias_angular<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.k.bias_angular.as_slice())
    }
    fn __repr__(&self) -> String {
        let p = &self.k.p_W;
        format!("Fingertip(p_W=[{}, {}, {}])", p.x, p.y, p.z)
    }
}

/// The first Python exception of a run's controller, kept for the caller.
type Raised = Arc<Mutex<Option<PyErr>>>;

/// A controller written in Python: an object with `torques(t, q, qd, fingertips, R_measured)`
/// and optionally `desired_attitude(t)`; each call takes the GIL.
struct PyController {
    object: Py<PyAny>,
    has_desired_attitude: bool,
    n: usize,
    raised: Raised,
}

/// What the simulator is told when the Python controller raised (the exception itself
/// reaches the caller instead).
const RAISED: ControlError = ControlError::NonFinite { what: "torques of the Python controller" };

impl PyController {
    fn keep(&self, e: PyErr) {
        let mut raised = self.raised.lock().unwrap_or_else(PoisonError::into_inner);
        raised.get_or_insert(e);
    }

    fn has_raised(&self) -> bool {
        self.raised.lock().unwrap_or_else(PoisonError::into_inner).is_some()
    }

    fn call(&self, py: Python<'_>, input: &ControlInput<'_>, u: &mut [f64]) -> PyResult<()> {
        let tips = input
            .fingertips
            .iter()
            .map(|k| Bound::new(py, Fingertip { k: k.clone() }))
            .collect::<PyResult<Vec<_>>>()?;
        let args = (
            input.t,
            array1(py, input.q),
            array1(py, input.q_dot),
            PyList::new(py, tips)?,
            matrix3(py, &input.R_WO),
        );
        let out = self.object.bind(py).call_method1("torques", args)?;
        let torques = vector(&out, "controller.torques() result", self.n)?;
        u.copy_from_slice(torques.as_slice());
        Ok(())
    }
}

impl Controller for PyController {
    fn torques(&mut self, input: &ControlInput<'_>, u: &mut [f64]) -> Result<(), ControlError> {
        if self.has_raised() {
            return Err(RAISED);
        }
        Python::attach(|py| self.call(py, input, u)).map_err(|e| {
            self.keep(e);
            RAISED
        })
    }

    fn desired_attitude(&self, t: f64) -> Option<Matrix3<f64>> {
        if !self.has_desired_attitude {
            return None;
        }
        let r = Python::attach(|py| -> PyResult<Option<Matrix3<f64>>> {
            let out = self.object.bind(py).call_method1("desired_attitude", (t,))?;
            if out.is_none() {
                return Ok(None);
            }
            matrix3_arg(&out, "controller.desired_attitude() result").map(Some)
        });
        // An exception stops the run at the next torques call.
        r.unwrap_or_else(|e| {
            self.keep(e);
            None
        })
    }
}

/// What a run left, in plain data (a [`Record`] may not cross threads).
struct Ran {
    header: Vec<String>,
    values: Vec<f64>,
    summary: Summary,
    /// The `KeyboardInterrupt` that stopped it, or the exception its Python controller raised.
    raised: Option<PyErr>,
    /// Writing `out` failed (the run itself is in the result).
    write_error: Option<RunFilesError>,
}

/// Runs `scenario` with `controller` for attitude control without the GIL, and writes the
/// output directory when there is one (an interrupted run's beside it, `OUT.interrupted`);
/// Ctrl-C stops the run within 256 steps, settling included. `raised` is where a Python
/// controller keeps its exception.
fn execute<C: Controller + Send>(
    py: Python<'_>,
    scenario: &Scenario,
    controller: C,
    duration: f64,
    raised: &Raised,
    dir: Option<RunDir>,
) -> Ran {
    py.detach(|| {
        let record = Record::new(&scenario.system, &controller);
        let started = Instant::now();
        // Ctrl-C: Python's handlers run when asked with the GIL, here every 256 steps (of
        // settling too) and at every recorded row.
        let interrupt = RefCell::new(None);
        let steps = Cell::new(0u32);
        let check = || match Python::attach(|py| py.check_signals()) {
            Ok(()) => false,
            Err(e) => {
                *interrupt.borrow_mut() = Some(e);
                true
            }
        };
        let stop = || {
            steps.set(steps.get().wrapping_add(1));
            interrupt.borrow().is_some() || (steps.get().is_multiple_of(256) && check())
        };
        let settled = softgrasp_scenario::settle(scenario, &stop);
        let mut outcome = softgrasp_scenario::run_settled_with(
            scenario,
            settled,
            controller,
            duration,
            record,
            &stop,
            |_t| if check() { ControlFlow::Break(()) } else { ControlFlow::Continue(()) },
        );
        let interrupt = interrupt.into_inner();
        let wall = started.elapsed().as_secs_f64();
        // The controller's exception, not the stand-in fault it left in the simulator.
        let raised = raised.lock().unwrap_or_else(PoisonError::into_inner).take();
        if raised.is_some() {
            outcome.fault = None;
            outcome.interrupted = true;
        }
        let summary = softgrasp_scenario::summarize(scenario, &outcome, wall);
        let write_error =
            dir.and_then(|dir| write(dir, scenario, &outcome, &summary, duration).err());
        Ran {
            header: outcome.record.header().to_vec(),
            values: outcome.record.take_values(),
            summary,
            raised: raised.or(interrupt),
            write_error,
        }
    })
}

/// The files of `softgrasp run --out` into `dir`.
fn write(
    dir: RunDir,
    scenario: &Scenario,
    outcome: &RunOutcome,
    summary: &Summary,
    duration: f64,
) -> Result<(), RunFilesError> {
    let file = dir.create_file(TIMESERIES)?;
    softgrasp_scenario::write_timeseries(&outcome.record, std::io::BufWriter::new(file))?;
    softgrasp_scenario::write_run_files(&dir, scenario, outcome, summary, duration)?;
    dir.commit(!outcome.interrupted)?;
    Ok(())
}

impl RunResult {
    /// The result of `ran`, its record moved into one NumPy array, the columns views of it
    /// (no copy of the record is made).
    fn new(py: Python<'_>, ran: &mut Ran) -> PyResult<Self> {
        let width = ran.header.len();
        let values = std::mem::take(&mut ran.values);
        let rows = values.len().checked_div(width).unwrap_or(0);
        let table = PyArray1::from_vec(py, values).reshape([rows, width])?;
        let columns = PyDict::new(py);
        let all_rows = PySlice::full(py);
        for (c, name) in ran.header.iter().enumerate() {
            columns.set_item(name, table.get_item((&all_rows, c))?)?;
        }
        let json =
            serde_json::to_value(&ran.summary).map_err(|e| value_error(format!("JSON: {e}")))?;
        let summary = json_to_py(py, &json)?;
        let fault = summary.get_item("fault")?;
        Ok(Self {
            columns: columns.unbind(),
            values: table.unbind(),
            summary: summary.unbind(),
            fault: fault.unbind(),
            interrupted: json["interrupted"].as_bool().unwrap_or(false),
            rows,
        })
    }
}

/// Most numbers a run's result holds in memory: 2^27, 1 GiB of float64 (the record grows to
/// it during the run, then becomes the result's one array).
pub const MAX_RESULT_VALUES: usize = 1 << 27;

/// Refuses a run whose record (its rows at the scenario's rate, every column) would hold more
/// than [`MAX_RESULT_VALUES`] numbers, before the run.
fn check_result_size(scenario: &Scenario, duration: f64) -> PyResult<()> {
    let width = Record::new(&scenario.system, &scenario.controller).width();
    let rows = (duration / scenario.record_interval).ceil() + 1.0;
    let values = rows * width as f64;
    if values <= MAX_RESULT_VALUES as f64 {
        return Ok(());
    }
    let (rate, d) = (Num(1.0 / scenario.record_interval), Num(duration));
    Err(input_error(format!(
        "duration: {d} s at record_rate {rate} /s is {} rows of {width} columns, more than the {MAX_RESULT_VALUES} numbers a result holds in memory; lower simulation.record_rate or the duration, or run it with softgrasp run, which streams timeseries.csv",
        Num(rows)
    )))
}

/// `e` with `result` as its `.result` attribute.
fn with_result(py: Python<'_>, e: PyErr, result: &Py<RunResult>) -> PyErr {
    // An exception object that takes no attributes still propagates, without it.
    let _ = e.value(py).setattr("result", result.clone_ref(py));
    e
}

#[pymethods]
impl PyScenario {
    /// Reads and validates a scenario file (TOML) and solves its initial grasp. Raises
    /// `softgrasp.InputError` with the one-line message of `softgrasp run`; the scenario's
    /// warnings are issued as `softgrasp.SoftgraspWarning`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let scenario = py.detach(|| Scenario::load(&path)).map_err(|e| scenario_error(py, &e))?;
        warn_all(py, &scenario.warnings)?;
        Ok(Self { scenario })
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.scenario.name
    }

    /// The file it was read from.
    #[getter]
    fn path(&self) -> String {
        self.scenario.path.display().to_string()
    }

    /// Seconds of attitude control a run lasts by default.
    #[getter]
    fn duration(&self) -> f64 {
        self.scenario.duration
    }

    /// Seconds between recorded rows.
    #[getter]
    fn record_interval(&self) -> f64 {
        self.scenario.record_interval
    }

    /// The robot's joints, in the order of `q`.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.scenario.system.model().joint_names().map(String::from).collect()
    }

    /// Number of fingers.
    #[getter]
    fn n_fingers(&self) -> usize {
        self.scenario.system.n_fingers()
    }

    /// Joint angles of the initial grasp (after the IK, before any settling phase).
    #[getter]
    fn initial_q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.scenario.initial.q.as_slice())
    }

    /// The scenario's warnings, one line each.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.scenario.warnings.clone()
    }

    /// Runs the scenario: its settling phase, then `duration` seconds of attitude control
    /// (default: the scenario's), recorded in memory; with `out`, also writes
    /// `timeseries.csv`, `summary.json`, `columns.json` and `scenario.resolved.json` there as
    /// `softgrasp run --out` does. `controller` replaces the paper's controller during
    /// attitude control (an object with `torques(t, q, qd, fingertips, R_measured)`).
    ///
    /// The GIL is released while Rust integrates. Ctrl-C stops the run at its next row and
    /// raises `KeyboardInterrupt` whose `.result` is the record so far; an exception of a
    /// Python controller propagates the same way. A fault event ends the run early with
    /// `result.fault` set, or raises `softgrasp.FaultError` (with `.result`) when
    /// `raise_on_fault`.
    #[pyo3(signature = (duration = None, out = None, controller = None, raise_on_fault = false))]
    fn run(
        &self,
        py: Python<'_>,
        duration: Option<f64>,
        out: Option<PathBuf>,
        controller: Option<Py<PyAny>>,
        raise_on_fault: bool,
    ) -> PyResult<Py<RunResult>> {
        let scenario = &self.scenario;
        let duration = match duration {
            Some(d) if d.is_finite() && d > 0.0 => d,
            Some(d) => {
                let d = Num(d);
                return Err(value_error(format!("duration: {d} must be a finite number > 0")));
            }
            None => scenario.duration,
        };
        scenario.check_steps(duration).map_err(|e| scenario_error(py, &e))?;
        check_result_size(scenario, duration)?;
        let dir = out.as_deref().map(RunDir::create).transpose();
        let dir = dir.map_err(|e| output_error(py, &e))?;
        let raised: Raised = Arc::default();
        let mut ran = match controller {
            None => execute(py, scenario, scenario.controller.clone(), duration, &raised, dir),
            Some(object) => {
                let bound = object.bind(py);
                if !bound.getattr("torques").is_ok_and(|t| t.is_callable()) {
                    return Err(PyTypeError::new_err(
                        "controller: needs a method torques(t, q, qd, fingertips, R_measured)",
                    ));
                }
                let has_desired_attitude =
                    bound.getattr("desired_attitude").is_ok_and(|d| d.is_callable());
                let n = scenario.system.n_joints();
                let c = PyController { object, has_desired_attitude, n, raised: raised.clone() };
                execute(py, scenario, c, duration, &raised, dir)
            }
        };
        let result = Py::new(py, RunResult::new(py, &mut ran)?)?;
        if let Some(e) = ran.raised {
            return Err(with_result(py, e, &result));
        }
        if let Some(e) = ran.write_error {
            let err = match &e {
                RunFilesError::Output(e) => output_error(py, e),
                RunFilesError::Write(e) => output_error(
                    py,
                    &OutputError { kind: OutputErrorKind::Io, message: e.0.clone() },
                ),
            };
            return Err(with_result(py, err, &result));
        }
        if let (true, Some(fault)) = (raise_on_fault, &ran.summary.fault) {
            let e = FaultError::new_err(fault.message.clone());
            return Err(with_result(py, e, &result));
        }
        Ok(result)
    }

    fn __repr__(&self) -> String {
        format!("Scenario('{}', {})", self.scenario.name, self.scenario.path.display())
    }
}

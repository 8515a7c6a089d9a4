//! `softgrasp.Model` (a URDF robot, immutable, shared by threads) and `softgrasp.Data` (the
//! buffers of one thread's calls); the algorithms of `softgrasp-multibody`, one state or a
//! batch per call, without the GIL.

use nalgebra::{Matrix3xX, Vector3};
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::PyOverflowError;
use pyo3::prelude::*;
use pyo3::types::PyString;
use softgrasp_message::quoted;
use softgrasp_multibody::{
    self as mb, Data, FrameId, LoadOptions, MAX_A, MAX_Q, MAX_TAU, MAX_V, Model,
};
use softgrasp_scenario::MAX_GRAVITY;
use std::fmt::Display;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, PoisonError};

use crate::convert::{States, states, vector3_or_zero, zeros};
use crate::frames::ReferenceFrame;
use crate::{input_error, value_error, warn_all};

/// A robot loaded from a URDF: immutable, so threads share it, each with its own `Data`.
///
/// Every algorithm takes float64 NumPy arrays (or anything `numpy.asarray` turns into one),
/// one state `(n,)` or a batch `(K, n)`, and returns new arrays (a leading axis of K for a
/// batch); a wrong shape or a non-finite element raises `ValueError` naming the argument.
/// `gravity=None` means no gravity (as `softgrasp dynamics` without `--gravity`). `data` is a
/// `Data` of this model (`create_data()`); without it, calls share the model's own, one at a
/// time. The GIL is released while Rust computes.
#[pyclass(frozen, module = "softgrasp", name = "Model")]
pub struct PyModel {
    model: Arc<Model>,
    /// The buffers of calls without `data`.
    data: Mutex<Data>,
    path: String,
}

/// The preallocated buffers of the algorithms for one `Model` (Pinocchio's `Data`): give each
/// thread its own to run calls on one model in parallel.
#[pyclass(module = "softgrasp", name = "Data")]
pub struct PyData {
    model: Arc<Model>,
    data: Data,
}

#[pymethods]
impl PyData {
    /// Buffers for `model` (as `model.create_data()`).
    #[new]
    fn new(model: &Bound<'_, PyModel>) -> Self {
        model.get().create_data()
    }

    fn __repr__(&self) -> String {
        format!("Data(of model '{}')", self.model.name)
    }
}

/// A batch checks for Ctrl-C every this many states (a few milliseconds).
const SIGNAL_INTERVAL: usize = 1024;

/// An error of the Rust side as the one line of a `ValueError`.
fn text(e: impl Display) -> String {
    e.to_string()
}

impl PyModel {
    /// `frame`: a link name or its id (its index in `frame_names`).
    fn frame(&self, frame: &Bound<'_, PyAny>) -> PyResult<FrameId> {
        if let Ok(name) = frame.cast::<PyString>() {
            let name = name.to_cow()?;
            return self.model.frame_id(&name).ok_or_else(|| {
                value_error(format!(
                    "frame {}: {} has no link of that name",
                    quoted(&name),
                    self.path
                ))
            });
        }
        let count = self.model.frames.len();
        let out_of_range = |id: &dyn Display| {
            value_error(format!(
                "frame {id}: out of range ({} has {count} frames, ids 0 to {})",
                self.path,
                count.saturating_sub(1)
            ))
        };
        match frame.extract::<i64>() {
            Ok(id) => match usize::try_from(id) {
                Ok(i) if i < count => Ok(FrameId(i)),
                _ => Err(out_of_range(&id)),
            },
            Err(e) if e.is_instance_of::<PyOverflowError>(frame.py()) => {
                Err(out_of_range(&frame.str()?))
            }
            Err(_) => Err(value_error(format!(
                "frame: expected a link name or an int id, got {}",
                frame.repr()?
            ))),
        }
    }

    /// Runs `kernel` on each state of `args` (one, or a batch along their leading axis) with
    /// the GIL released, in `data` or else the model's own buffers, into a new array: `shape`
    /// per state, `(K, *shape)` for a batch. `kernel` gets the state's rows of `args` (up to
    /// three) and its part of the result, C order. Ctrl-C raises `KeyboardInterrupt`.
    fn compute<'py>(
        &self,
        py: Python<'py>,
        data: Option<&Bound<'py, PyData>>,
        args: &[&States],
        shape: &[usize],
        mut kernel: impl FnMut(&mut Data, [&[f64]; 3], &mut [f64]) -> Result<(), String> + Send,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let batch = args[0].batch;
        let size: usize = shape.iter().product();
        let out = zeros(py, &[batch.as_slice(), shape].concat())?;
        // SAFETY: the array was just made here, C-contiguous, and nothing else refers to it yet.
        let buf = unsafe { out.as_slice_mut() }.map_err(value_error)?;
        let mut run = |d: &mut Data| -> PyResult<()> {
            for k in 0..args[0].count() {
                // Ctrl-C (Python's handlers need the GIL) stops a long batch.
                if k % SIGNAL_INTERVAL == SIGNAL_INTERVAL - 1 {
                    Python::attach(|py| py.check_signals())?;
                }
                let mut rows: [&[f64]; 3] = [&[]; 3];
                for (row, arg) in rows.iter_mut().zip(args) {
                    *row = arg.row(k);
                }
                kernel(d, rows, &mut buf[k * size..(k + 1) * size]).map_err(value_error)?;
            }
            Ok(())
        };
        match data {
            Some(d) => {
                let mut d = d.try_borrow_mut().map_err(|_| {
                    value_error("data: in use by another call (give each thread its own Data)")
                })?;
                if !Arc::ptr_eq(&d.model, &self.model) {
                    return Err(value_error(
                        "data: made for another Model (use this model's create_data())",
                    ));
                }
                let d = &mut d.data;
                py.detach(|| run(d))
            }
            None => {
                py.detach(|| run(&mut self.data.lock().unwrap_or_else(PoisonError::into_inner)))
            }
        }?;
        Ok(out)
    }

    /// The argument `q`: one state or a batch, which the other state arguments follow.
    fn q(&self, q: &Bound<'_, PyAny>) -> PyResult<States> {
        states(q, "q", self.model.nq(), MAX_Q, None)
    }
}

#[pymethods]
impl PyModel {
    /// Loads a URDF. `strict=True` refuses what otherwise loads with a warning (an inertia
    /// breaking the triangle inequality); warnings are issued as `softgrasp.SoftgraspWarning`
    /// and kept in `warnings`. Raises `softgrasp.InputError` with the loader's one-line message.
    #[staticmethod]
    #[pyo3(signature = (path, strict = false))]
    fn from_urdf(py: Python<'_>, path: PathBuf, strict: bool) -> PyResult<Self> {
        let model =
            Model::from_urdf_file_with(&path, &LoadOptions { strict }).map_err(input_error)?;
        warn_all(py, &model.warnings)?;
        let data = Mutex::new(Data::new(&model));
        Ok(Self { model: Arc::new(model), data, path: path.display().to_string() })
    }

    /// New buffers for this model's algorithms, for one thread (`data=` of every method).
    fn create_data(&self) -> PyData {
        PyData { model: Arc::clone(&self.model), data: Data::new(&self.model) }
    }

    /// Number of position coordinates.
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }

    /// Number of velocity coordinates.
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }

    /// The robot's name in the URDF.
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }

    /// The joints of the coordinates, in order (mimic joints excluded).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names().map(String::from).collect()
    }

    /// Every link, as a frame that `frame_placement` and friends take; a frame's id is its
    /// index here.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames.iter().map(|f| f.name.clone()).collect()
    }

    /// The id of the link `name` (its index in `frame_names`); raises `ValueError` for a name
    /// the model has no link of.
    fn frame_id(&self, name: &Bound<'_, PyString>) -> PyResult<usize> {
        Ok(self.frame(name.as_any())?.0)
    }

    /// The loader's warnings, one line each.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model.warnings.clone()
    }

    /// The joint-space mass matrix `H(q)` (nv x nv, both triangles), by CRBA.
    #[pyo3(signature = (q, *, data = None))]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        data: Option<&Bound<'py, PyData>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (m, n) = (&*self.model, self.model.nv());
        let q = self.q(q)?;
        self.compute(py, data, &[&q], &[n, n], |d, [q, ..], out| {
            let h = mb::crba(m, d, q).map_err(text)?;
            for (i, row) in out.chunks_exact_mut(n).enumerate() {
                for (j, x) in row.iter_mut().enumerate() {
                    *x = h[(i, j)];
                }
            }
            Ok(())
        })
    }

    /// Inverse dynamics `tau = H(q) a + h(q, v)` by RNEA.
    #[pyo3(signature = (q, v, a, gravity = None, *, data = None))]
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
        data: Option<&Bound<'py, PyData>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (m, n) = (&*self.model, self.model.nv());
        let q = self.q(q)?;
        let v = states(v, "v", n, MAX_V, Some(&q))?;
        let a = states(a, "a", n, MAX_A, Some(&q))?;
        let g = vector3_or_zero(gravity, "gravity", MAX_GRAVITY)?;
        self.compute(py, data, &[&q, &v, &a], &[n], |d, [q, v, a], out| {
            out.copy_from_slice(mb::rnea(m, d, q, v, a, &g).map_err(text)?.as_slice());
            Ok(())
        })
    }

    /// The bias `h(q, v)` (Coriolis, centrifugal and gravity terms): RNEA with `a = 0`.
    #[pyo3(signature = (q, v, gravity = None, *, data = None))]
    fn nonlinear_effects<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
        data: Option<&Bound<'py, PyData>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (m, n) = (&*self.model, self.model.nv());
        let q = self.q(q)?;
        let v = states(v, "v", n, MAX_V, Some(&q))?;
        let g = vector3_or_zero(gravity, "gravity", MAX_GRAVITY)?;
        self.compute(py, data, &[&q, &v], &[n], |d, [q, v, _], out| {
            out.copy_from_slice(mb::nonlinear_effects(m, d, q, v, &g).map_err(text)?.as_slice());
            Ok(())
        })
    }

    /// Forward dynamics `a = H(q)^-1 (tau - h(q, v))` by ABA (by a Cholesky factorization of
    /// `H` on models with mimic joints). Raises `ValueError` naming the joint on a model with a
    /// joint that moves no mass (`H` singular).
    #[pyo3(signature = (q, v, tau, gravity = None, *, data = None))]
    fn aba<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
        data: Option<&Bound<'py, PyData>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (m, n) = (&*self.model, self.model.nv());
        let q = self.q(q)?;
        let v = states(v, "v", n, MAX_V, Some(&q))?;
        let tau = states(tau, "tau", n, MAX_TAU, Some(&q))?;
        let g = vector3_or_zero(gravity, "gravity", MAX_GRAVITY)?;
        self.compute(py, data, &[&q, &v, &tau], &[n], |d, [q, v, tau], out| {
            out.copy_from_slice(mb::aba(m, d, q, v, tau, &g).map_err(text)?.as_slice());
            Ok(())
        })
    }

    /// The world placement of the link `name` (a name or an id) as a 4 x 4 homogeneous
    /// matrix `[[R, p], [0, 1]]` (`R` world from frame, `p` its origin in the world).
    #[pyo3(signature = (name, q, *, data = None))]
    fn frame_placement<'py>(
        &self,
        py: Python<'py>,
        name: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        data: Option<&Bound<'py, PyData>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (m, frame) = (&*self.model, self.frame(name)?);
        let q = self.q(q)?;
        self.compute(py, data, &[&q], &[4, 4], |d, [q, ..], out| {
            mb::forward_kinematics(m, d, q).map_err(text)?;
            let x = mb::frame_placement(m, d, frame);
            for i in 0..3 {
                for j in 0..3 {
                    out[4 * i + j] = x.rotation[(i, j)];
                }
                out[4 * i + 3] = x.translation[i];
            }
            out[15] = 1.0;
            Ok(())
        })
    }

    /// The Jacobian (6 x nv) of the link `name` (a name or an id) in `reference_frame`
    /// (Pinocchio's conventions): rows 0-2 map `v` to the linear velocity, rows 3-5 to the
    /// angular one. `LOCAL_WORLD_ALIGNED` (the default): the velocity of the link's origin and
    /// the angular velocity, world axes; `WORLD`: the spatial velocity at the world origin;
    /// `LOCAL`: the spatial velocity at the link's origin in its own axes.
    #[pyo3(signature = (name, q, reference_frame = ReferenceFrame::LocalWorldAligned, *, data = None))]
    fn frame_jacobian<'py>(
        &self,
        py: Python<'py>,
        name: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        reference_frame: ReferenceFrame,
        data: Option<&Bound<'py, PyData>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (m, n, frame) = (&*self.model, self.model.nv(), self.frame(name)?);
        let q = self.q(q)?;
        let (mut jl, mut ja) = (Matrix3xX::zeros(n), Matrix3xX::zeros(n));
        self.compute(py, data, &[&q], &[6, n], move |d, [q, ..], out| {
            mb::forward_kinematics(m, d, q).map_err(text)?;
            mb::point_jacobian(m, d, frame, &Vector3::zeros(), &mut jl, &mut ja).map_err(text)?;
            let x = mb::frame_placement(m, d, frame);
            reference_frame.jacobian(&x.rotation, &x.translation, &jl, &ja, out);
            Ok(())
        })
    }

    /// `J̇ v` (6,) of the link `name` (a name or an id) at `a = 0`, in `reference_frame`: the
    /// time derivative of the twist `frame_jacobian(name, q, reference_frame) @ v` with no
    /// joint acceleration (linear, then angular; no gravity). `LOCAL_WORLD_ALIGNED` (the
    /// default): the classical acceleration of the link's origin and the angular acceleration;
    /// `WORLD`, `LOCAL`: the spatial acceleration in that frame.
    #[pyo3(signature = (name, q, v, reference_frame = ReferenceFrame::LocalWorldAligned, *, data = None))]
    fn frame_bias_acceleration<'py>(
        &self,
        py: Python<'py>,
        name: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        reference_frame: ReferenceFrame,
        data: Option<&Bound<'py, PyData>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (m, frame) = (&*self.model, self.frame(name)?);
        let q = self.q(q)?;
        let v = states(v, "v", self.model.nv(), MAX_V, Some(&q))?;
        self.compute(py, data, &[&q, &v], &[6], |d, [q, v, _], out| {
            mb::forward_kinematics_velocity(m, d, q, v).map_err(text)?;
            let origin = Vector3::zeros();
            let velocity = mb::point_velocity(m, d, frame, &origin);
            let bias = mb::point_bias_acceleration(m, d, frame, &origin);
            let x = mb::frame_placement(m, d, frame);
            out.copy_from_slice(&reference_frame.bias(&x.rotation, &x.translation, velocity, bias));
            Ok(())
        })
    }

    fn __repr__(&self) -> String {
        format!("Model('{}': nq={}, file {})", self.model.name, self.model.nq(), self.path)
    }
}

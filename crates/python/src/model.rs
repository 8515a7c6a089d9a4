//! `softgrasp.Model`: a URDF robot and its buffers; the algorithms of `softgrasp-multibody`.

use nalgebra::{Matrix3xX, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use softgrasp_message::quoted;
use softgrasp_multibody::{
    self as mb, Data, FrameId, LoadOptions, MAX_A, MAX_Q, MAX_TAU, MAX_V, Model,
};
use softgrasp_scenario::MAX_GRAVITY;
use std::path::PathBuf;

use crate::convert::{array1, array2, bounded, dmatrix, vector3_or_zero};
use crate::{input_error, value_error, warn_all};

/// A robot loaded from a URDF, with its preallocated buffers.
///
/// Every method takes float64 NumPy arrays (or anything `numpy.asarray` turns into one) and
/// returns new ones; a wrong shape or a non-finite element raises `ValueError` naming the
/// argument. `gravity=None` means no gravity (as `softgrasp dynamics` without `--gravity`).
#[pyclass(module = "softgrasp", name = "Model")]
pub struct PyModel {
    model: Model,
    data: Data,
    path: String,
}

fn size_error(e: mb::SizeError) -> PyErr {
    value_error(e)
}

impl PyModel {
    fn frame(&self, name: &str) -> PyResult<FrameId> {
        self.model.frame_id(name).ok_or_else(|| {
            value_error(format!("frame {}: {} has no link of that name", quoted(name), self.path))
        })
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
        let data = Data::new(&model);
        Ok(Self { model, data, path: path.display().to_string() })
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

    /// Every link, as a frame that `frame_placement` and friends take.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames.iter().map(|f| f.name.clone()).collect()
    }

    /// The loader's warnings, one line each.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model.warnings.clone()
    }

    /// The joint-space mass matrix `H(q)` (nv x nv, both triangles), by CRBA.
    fn mass_matrix<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = bounded(q, "q", self.model.nq(), MAX_Q)?;
        let h = mb::crba(&self.model, &mut self.data, q.as_slice()).map_err(size_error)?;
        Ok(dmatrix(py, h))
    }

    /// Inverse dynamics `tau = H(q) a + h(q, v)` by RNEA.
    #[pyo3(signature = (q, v, a, gravity = None))]
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.model.nv();
        let (q, v, a) =
            (bounded(q, "q", n, MAX_Q)?, bounded(v, "v", n, MAX_V)?, bounded(a, "a", n, MAX_A)?);
        let g = vector3_or_zero(gravity, "gravity", MAX_GRAVITY)?;
        let (m, d) = (&self.model, &mut self.data);
        let tau = mb::rnea(m, d, q.as_slice(), v.as_slice(), a.as_slice(), &g);
        Ok(array1(py, tau.map_err(size_error)?.as_slice()))
    }

    /// The bias `h(q, v)` (Coriolis, centrifugal and gravity terms): RNEA with `a = 0`.
    #[pyo3(signature = (q, v, gravity = None))]
    fn nonlinear_effects<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.model.nv();
        let (q, v) = (bounded(q, "q", n, MAX_Q)?, bounded(v, "v", n, MAX_V)?);
        let g = vector3_or_zero(gravity, "gravity", MAX_GRAVITY)?;
        let h = mb::nonlinear_effects(&self.model, &mut self.data, q.as_slice(), v.as_slice(), &g);
        Ok(array1(py, h.map_err(size_error)?.as_slice()))
    }

    /// Forward dynamics `a = H(q)^-1 (tau - h(q, v))` by ABA (by a Cholesky factorization of
    /// `H` on models with mimic joints). Raises `ValueError` naming the joint on a model with a
    /// joint that moves no mass (`H` singular).
    #[pyo3(signature = (q, v, tau, gravity = None))]
    fn aba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.model.nv();
        let (q, v, tau) = (
            bounded(q, "q", n, MAX_Q)?,
            bounded(v, "v", n, MAX_V)?,
            bounded(tau, "tau", n, MAX_TAU)?,
        );
        let g = vector3_or_zero(gravity, "gravity", MAX_GRAVITY)?;
        let (m, d) = (&self.model, &mut self.data);
        let ddq = mb::aba(m, d, q.as_slice(), v.as_slice(), tau.as_slice(), &g);
        Ok(array1(py, ddq.map_err(value_error)?.as_slice()))
    }

    /// The world placement of the link `name` as a 4 x 4 homogeneous matrix
    /// `[[R, p], [0, 1]]` (`R` world from frame, `p` its origin in the world).
    fn frame_placement<'py>(
        &mut self,
        py: Python<'py>,
        name: &str,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let frame = self.frame(name)?;
        let q = bounded(q, "q", self.model.nq(), MAX_Q)?;
        mb::forward_kinematics(&self.model, &mut self.data, q.as_slice()).map_err(size_error)?;
        let x = mb::frame_placement(&self.model, &self.data, frame);
        Ok(array2(py, 4, 4, |i, j| match (i, j) {
            (3, 3) => 1.0,
            (3, _) => 0.0,
            (_, 3) => x.translation[i],
            _ => x.rotation[(i, j)],
        }))
    }

    /// The world-aligned Jacobian (6 x nv) of the link `name` at its origin: rows 0-2 map
    /// `v` to the origin's velocity, rows 3-5 to the link's angular velocity (Pinocchio's
    /// `LOCAL_WORLD_ALIGNED` order).
    fn frame_jacobian<'py>(
        &mut self,
        py: Python<'py>,
        name: &str,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let frame = self.frame(name)?;
        let n = self.model.nv();
        let q = bounded(q, "q", self.model.nq(), MAX_Q)?;
        mb::forward_kinematics(&self.model, &mut self.data, q.as_slice()).map_err(size_error)?;
        let (mut jl, mut ja) = (Matrix3xX::zeros(n), Matrix3xX::zeros(n));
        mb::point_jacobian(&self.model, &self.data, frame, &Vector3::zeros(), &mut jl, &mut ja)
            .map_err(size_error)?;
        Ok(array2(py, 6, n, |i, j| if i < 3 { jl[(i, j)] } else { ja[(i - 3, j)] }))
    }

    /// The bias acceleration (6,) of the link `name` at `a = 0`, world-aligned: the classical
    /// acceleration of its origin (`J̇ v`, entries 0-2), then the link's angular acceleration
    /// (entries 3-5); no gravity.
    fn frame_bias_acceleration<'py>(
        &mut self,
        py: Python<'py>,
        name: &str,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let frame = self.frame(name)?;
        let n = self.model.nv();
        let (q, v) = (bounded(q, "q", n, MAX_Q)?, bounded(v, "v", n, MAX_V)?);
        let (m, d) = (&self.model, &mut self.data);
        mb::forward_kinematics_velocity(m, d, q.as_slice(), v.as_slice()).map_err(size_error)?;
        let (lin, ang) = mb::point_bias_acceleration(m, d, frame, &Vector3::zeros());
        Ok(array1(py, &[lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]))
    }

    fn __repr__(&self) -> String {
        format!("Model('{}': nq={}, file {})", self.model.name, self.model.nq(), self.path)
    }
}

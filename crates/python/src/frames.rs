//! `softgrasp.ReferenceFrame`: Pinocchio's conventions for a frame's Jacobian and `J̇ v`.

use nalgebra::{Matrix3, Matrix3xX, Vector3};
use pyo3::prelude::*;
use pyo3::types::PyString;

use crate::value_error;

/// Where a frame's spatial velocity is taken and in which axes, as Pinocchio's
/// `pinocchio.ReferenceFrame` (the same integer values): `WORLD` at the world origin in world
/// axes, `LOCAL` at the frame's origin in its own axes, `LOCAL_WORLD_ALIGNED` at the frame's
/// origin in world axes.
#[pyclass(eq, eq_int, frozen, module = "softgrasp", name = "ReferenceFrame")]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    #[pyo3(name = "WORLD")]
    World = 0,
    #[pyo3(name = "LOCAL")]
    Local = 1,
    #[pyo3(name = "LOCAL_WORLD_ALIGNED")]
    LocalWorldAligned = 2,
}

const NAMES: [(&str, ReferenceFrame); 3] = [
    ("WORLD", ReferenceFrame::World),
    ("LOCAL", ReferenceFrame::Local),
    ("LOCAL_WORLD_ALIGNED", ReferenceFrame::LocalWorldAligned),
];

/// A `reference_frame` argument: a `ReferenceFrame` or its name.
impl<'a, 'py> FromPyObject<'a, 'py> for ReferenceFrame {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if let Ok(rf) = obj.cast::<ReferenceFrame>() {
            return Ok(*rf.get());
        }
        if let Ok(s) = obj.cast::<PyString>() {
            let s = s.to_cow()?;
            if let Some(&(_, rf)) = NAMES.iter().find(|(name, _)| *name == s) {
                return Ok(rf);
            }
        }
        Err(value_error(format!(
            "reference_frame: expected a softgrasp.ReferenceFrame or 'LOCAL', 'WORLD', \
             'LOCAL_WORLD_ALIGNED', got {}",
            obj.repr()?
        )))
    }
}

impl ReferenceFrame {
    /// A twist `(v, ω)` taken at the frame's origin `p` in world axes, in this frame;
    /// `r` rotates frame to world.
    fn twist(
        self,
        r: &Matrix3<f64>,
        p: &Vector3<f64>,
        v: Vector3<f64>,
        w: Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            Self::LocalWorldAligned => (v, w),
            // The velocity of the point at the world origin: v + ω × (0 - p).
            Self::World => (v + p.cross(&w), w),
            Self::Local => (r.transpose() * v, r.transpose() * w),
        }
    }

    /// The 6 x nv Jacobian in this frame into `out` (C order, rows 0-2 linear, 3-5 angular),
    /// from the world-aligned one of the frame's origin at `p` (`r` frame to world).
    pub fn jacobian(
        self,
        r: &Matrix3<f64>,
        p: &Vector3<f64>,
        linear: &Matrix3xX<f64>,
        angular: &Matrix3xX<f64>,
        out: &mut [f64],
    ) {
        let n = linear.ncols();
        for j in 0..n {
            let (v, w) = self.twist(r, p, linear.column(j).into(), angular.column(j).into());
            for i in 0..3 {
                out[i * n + j] = v[i];
                out[(i + 3) * n + j] = w[i];
            }
        }
    }

    /// `J̇ v` in this frame (linear, then angular): the time derivative at `a = 0` of the
    /// twist that the Jacobian in this frame gives, from the origin's velocity `(ṗ, ω)` and
    /// classical acceleration `(p̈, ω̇)` at `p`, world-aligned (`r` frame to world). So the
    /// classical acceleration for `LOCAL_WORLD_ALIGNED`, the spatial one for `WORLD`, `LOCAL`.
    pub fn bias(
        self,
        r: &Matrix3<f64>,
        p: &Vector3<f64>,
        (pd, w): (Vector3<f64>, Vector3<f64>),
        (pdd, wd): (Vector3<f64>, Vector3<f64>),
    ) -> [f64; 6] {
        let (a, alpha) = match self {
            Self::LocalWorldAligned => (pdd, wd),
            // d/dt (ṗ + p × ω)
            Self::World => (pdd + pd.cross(&w) + p.cross(&wd), wd),
            // d/dt (Rᵀ ṗ) = Rᵀ (p̈ - ω × ṗ); d/dt (Rᵀ ω) = Rᵀ ω̇
            Self::Local => (r.transpose() * (pdd - w.cross(&pd)), r.transpose() * wd),
        };
        [a.x, a.y, a.z, alpha.x, alpha.y, alpha.z]
    }
}

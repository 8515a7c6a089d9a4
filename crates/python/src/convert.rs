//! NumPy arrays in and out: shapes and values checked, with a `ValueError` naming the argument.

use nalgebra::{Matrix3, Matrix3xX, Vector3};
use numpy::npyffi::npy_intp;
use numpy::{
    Element, PY_ARRAY_API, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods,
    PyReadonlyArray1, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyMemoryError;
use pyo3::prelude::*;
use std::ffi::c_int;

use crate::value_error;

/// A float64 vector argument: borrowed from a contiguous NumPy array, or converted.
pub enum Vector<'py> {
    Borrowed(PyReadonlyArray1<'py, f64>),
    Owned(Vec<f64>),
}

impl Vector<'_> {
    pub fn as_slice(&self) -> &[f64] {
        match self {
            // Only contiguous arrays are kept borrowed.
            Self::Borrowed(a) => a.as_slice().unwrap_or(&[]),
            Self::Owned(v) => v,
        }
    }
}

/// `(7,)`, `(3, 3)`: a shape as NumPy prints it.
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// Any array-like of real numbers as a float64 NumPy array (no copy for one already).
/// Complex, object and string arrays are refused, not truncated or guessed at.
fn as_float_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    let not_numbers = |e: PyErr| value_error(format!("{name}: not an array of numbers ({e})"));
    let np = obj.py().import("numpy")?;
    let array = np.call_method1("asarray", (obj,)).map_err(not_numbers)?;
    // Booleans, integers and floats: the kinds that convert to float64 exactly or by rounding.
    let dtype = array.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
        let dtype = dtype.str()?.to_string_lossy().into_owned();
        return Err(value_error(format!("{name}: not an array of real numbers (dtype {dtype})")));
    }
    let converted = array.call_method1("astype", ("float64",)).map_err(not_numbers)?;
    converted
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| value_error(format!("{name}: not an array of numbers")))
}

/// The first non-finite element, as an error naming `name`.
fn check_finite(name: &str, values: &[f64]) -> PyResult<()> {
    match values.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(value_error(format!("{name}[{i}] = {} is not finite", values[i]))),
        None => Ok(()),
    }
}

/// A vector argument `name` of length `len`, every element finite.
pub fn vector<'py>(obj: &Bound<'py, PyAny>, name: &str, len: usize) -> PyResult<Vector<'py>> {
    // The fast path: a float64 vector of the right length.
    let v = if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        let a = a.try_readonly().map_err(|e| value_error(format!("{name}: {e}")))?;
        if a.is_contiguous() { Vector::Borrowed(a) } else { Vector::Owned(a.as_array().to_vec()) }
    } else {
        let a = as_float_array(obj, name)?;
        if a.ndim() != 1 {
            return Err(value_error(format!(
                "{name}: expected shape ({len},), got {}",
                shape_text(a.shape())
            )));
        }
        let a = a.try_readonly().map_err(|e| value_error(format!("{name}: {e}")))?;
        Vector::Owned(a.as_array().iter().copied().collect())
    };
    let found = v.as_slice().len();
    if found != len {
        return Err(value_error(format!("{name}: expected shape ({len},), got ({found},)")));
    }
    check_finite(name, v.as_slice())?;
    Ok(v)
}

/// [`vector`] with every element within `±max` (the command line's bounds).
pub fn bounded<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    len: usize,
    max: f64,
) -> PyResult<Vector<'py>> {
    let v = vector(obj, name, len)?;
    match v.as_slice().iter().position(|x| x.abs() > max) {
        // As the command line says it.
        Some(i) => Err(value_error(format!(
            "{name}[{i}] = {:e} is out of range (|x| ≤ {max:e})",
            v.as_slice()[i]
        ))),
        None => Ok(v),
    }
}

/// One state argument (`(len,)`) or a batch of them (`(k, len)`), copied out of the array so
/// that the values checked are the values computed with, whatever other threads do.
pub struct States {
    name: &'static str,
    len: usize,
    /// The states one after the other (C order).
    values: Vec<f64>,
    /// `Some(k)` for a `(k, len)` batch.
    pub batch: Option<usize>,
}

impl States {
    /// How many states: 1 unless a batch.
    pub fn count(&self) -> usize {
        self.batch.unwrap_or(1)
    }

    /// State `k`.
    pub fn row(&self, k: usize) -> &[f64] {
        &self.values[k * self.len..(k + 1) * self.len]
    }
}

/// The state argument `name` of length `len`, every element finite and within `±max`. Without
/// `like` its shape decides, `(len,)` or a batch `(k, len)`; with it, it has `like`'s shape.
pub fn states(
    obj: &Bound<'_, PyAny>,
    name: &'static str,
    len: usize,
    max: f64,
    like: Option<&States>,
) -> PyResult<States> {
    let a = as_float_array(obj, name)?;
    let shape = a.shape();
    let wrong = |expected: String, hint: &str| {
        value_error(format!("{name}: expected shape {expected}, got {}{hint}", shape_text(shape)))
    };
    let batch = match like.map(|first| (first.name, first.batch)) {
        None => match *shape {
            [n] if n == len => None,
            [k, n] if n == len => Some(k),
            [_] => return Err(wrong(format!("({len},)"), "")),
            _ => return Err(wrong(format!("({len},)"), &format!("; a batch is (K, {len})"))),
        },
        Some((_, None)) if shape == [len] => None,
        Some((_, None)) => return Err(wrong(format!("({len},)"), "")),
        Some((_, Some(k))) if shape == [k, len] => Some(k),
        Some((first, Some(k))) => {
            return Err(wrong(format!("({k}, {len}) as {first} is a batch of {k}"), ""));
        }
    };
    let ro = a.try_readonly().map_err(|e| value_error(format!("{name}: {e}")))?;
    // (A broadcast view can be far larger than the memory behind it.)
    let mut values = Vec::new();
    values.try_reserve_exact(ro.len()).map_err(|_| {
        PyMemoryError::new_err(format!(
            "{name}: {} states do not fit in memory",
            batch.unwrap_or(1)
        ))
    })?;
    match ro.as_slice() {
        Ok(s) if a.is_c_contiguous() => values.extend_from_slice(s),
        _ => values.extend(ro.as_array().iter()),
    }
    let bad = |i: usize| -> String {
        match batch {
            None => format!("{name}[{i}]"),
            Some(_) => format!("{name}[{}, {}]", i / len.max(1), i % len.max(1)),
        }
    };
    if let Some(i) = values.iter().position(|x| !x.is_finite()) {
        return Err(value_error(format!("{} = {} is not finite", bad(i), values[i])));
    }
    if let Some(i) = values.iter().position(|x| x.abs() > max) {
        // As the command line says it.
        return Err(value_error(format!(
            "{} = {:e} is out of range (|x| ≤ {max:e})",
            bad(i),
            values[i]
        )));
    }
    Ok(States { name, len, values, batch })
}

/// A new float64 array of zeros of `shape`, C order; numpy's `MemoryError` (or `ValueError`)
/// for one too large, where `PyArray::zeros` would panic.
pub fn zeros<'py>(py: Python<'py>, shape: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut dims: Vec<npy_intp> = shape.iter().map(|&d| d as npy_intp).collect();
    // SAFETY: as `PyArray::zeros`: `dims` holds `ndim` dimensions and the descriptor's new
    // reference is stolen; the result is a new reference, or null with an exception set.
    let array = unsafe {
        let ptr = PY_ARRAY_API.PyArray_Zeros(
            py,
            dims.len() as c_int,
            dims.as_mut_ptr(),
            f64::get_dtype(py).into_dtype_ptr(),
            0,
        );
        Bound::from_owned_ptr_or_err(py, ptr)?
    };
    Ok(array.cast_into::<PyArrayDyn<f64>>()?)
}

/// A bounded 3-vector argument, or zero when `None`.
pub fn vector3_or_zero(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    max: f64,
) -> PyResult<Vector3<f64>> {
    match obj {
        None => Ok(Vector3::zeros()),
        Some(o) if o.is_none() => Ok(Vector3::zeros()),
        Some(o) => Ok(Vector3::from_column_slice(bounded(o, name, 3, max)?.as_slice())),
    }
}

/// A 1-D float64 array.
pub fn array1<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

/// A 2-D float64 array of `rows` x `cols` from `at(i, j)` (C order).
pub fn array2<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    at: impl Fn(usize, usize) -> f64,
) -> Bound<'py, PyArray2<f64>> {
    let array = PyArray2::<f64>::zeros(py, [rows, cols], false);
    // SAFETY: the array was just made here, C-contiguous, and nothing else refers to it yet.
    if let Ok(slice) = unsafe { array.as_slice_mut() } {
        for (i, row) in slice.chunks_exact_mut(cols.max(1)).enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = at(i, j);
            }
        }
    }
    array
}

pub fn matrix3<'py>(py: Python<'py>, m: &Matrix3<f64>) -> Bound<'py, PyArray2<f64>> {
    array2(py, 3, 3, |i, j| m[(i, j)])
}

pub fn matrix3x<'py>(py: Python<'py>, m: &Matrix3xX<f64>) -> Bound<'py, PyArray2<f64>> {
    array2(py, 3, m.ncols(), |i, j| m[(i, j)])
}

/// A 3 x 3 matrix argument (a rotation a Python controller returns, say).
pub fn matrix3_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Matrix3<f64>> {
    let a = as_float_array(obj, name)?;
    if a.shape() != [3, 3] {
        return Err(value_error(format!(
            "{name}: expected shape (3, 3), got {}",
            shape_text(a.shape())
        )));
    }
    let ro = a.try_readonly().map_err(|e| value_error(format!("{name}: {e}")))?;
    let view = ro.as_array();
    let m = Matrix3::from_fn(|i, j| view[[i, j]]);
    check_finite(name, m.as_slice())?;
    Ok(m)
}

/// A JSON value as Python objects (`json.loads` of its text).
pub fn json_to_py<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| value_error(format!("JSON: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

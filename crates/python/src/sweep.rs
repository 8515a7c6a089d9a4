//! `softgrasp.sweep`: a sweep file over the engine of `softgrasp sweep`.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use softgrasp_scenario::{Sweep, csv_fields, shard};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crate::convert::array1;
use crate::{input_error, scenario_error, value_error};

/// The rows of a sweep: `columns` maps every column of `sweep.csv` (docs/sweeps.md) to a
/// float64 array, or to a list of strings for a column that is not numeric (`outcome`).
#[pyclass(frozen, module = "softgrasp")]
pub struct SweepResult {
    #[pyo3(get)]
    columns: Py<PyDict>,
    /// Rows done (fewer than `runs` when Ctrl-C stopped the sweep).
    #[pyo3(get)]
    rows: usize,
    /// Runs of the shard.
    #[pyo3(get)]
    runs: usize,
    /// Whether every run of the shard was done.
    #[pyo3(get)]
    complete: bool,
}

#[pymethods]
impl SweepResult {
    fn __len__(&self) -> usize {
        self.rows
    }

    fn __repr__(&self) -> String {
        format!("SweepResult({} of {} runs)", self.rows, self.runs)
    }
}

/// Runs the sweep file `spec` on `jobs` threads (default: the machine's cores), or only
/// shard `k` of `n` (`shard=(k, n)`, from 1), as `softgrasp sweep` does. The GIL is released;
/// Ctrl-C lets the runs under way finish, starts no new one, and raises `KeyboardInterrupt`
/// whose `.result` holds the rows done. Raises `softgrasp.InputError` for a sweep file the
/// Rust side refuses, `ValueError` for bad `jobs` or `shard`.
#[pyfunction]
#[pyo3(signature = (spec, jobs = None, shard = None))]
pub fn sweep(
    py: Python<'_>,
    spec: PathBuf,
    jobs: Option<usize>,
    shard: Option<(usize, usize)>,
) -> PyResult<Py<SweepResult>> {
    let (k, n) = shard.unwrap_or((1, 1));
    if k == 0 || k > n {
        return Err(value_error(format!("shard: ({k}, {n}) is not (k, n) with 1 <= k <= n")));
    }
    let jobs = softgrasp_scenario::jobs(jobs).map_err(value_error)?;
    let sweep = py.detach(|| Sweep::load(&spec)).map_err(|e| scenario_error(py, &e))?;
    let range = self::shard(k, n, sweep.runs.len());
    let stop = AtomicBool::new(false);
    let (rows, interrupt) = py.detach(|| {
        std::thread::scope(|s| {
            let worker = s.spawn(|| sweep.run_range(range.clone(), jobs, &stop, |_| {}));
            // This (the calling) thread watches for Ctrl-C meanwhile.
            let mut interrupt = None;
            while !worker.is_finished() {
                std::thread::sleep(Duration::from_millis(20));
                if interrupt.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    interrupt = Some(e);
                    stop.store(true, Ordering::Relaxed);
                }
            }
            let rows = worker.join().map_err(|_| "a sweep thread panicked".to_string());
            (rows, interrupt)
        })
    });
    let rows = rows.map_err(input_error)?.map_err(input_error)?;
    let header = sweep.header();
    let cells: Vec<Vec<String>> = rows.iter().map(csv_fields).collect();
    let columns = PyDict::new(py);
    for (c, name) in header.iter().enumerate() {
        let texts: Vec<&str> = cells.iter().map(|r| r.get(c).map_or("", String::as_str)).collect();
        let numbers: Option<Vec<f64>> = texts.iter().map(|t| t.parse::<f64>().ok()).collect();
        match numbers {
            Some(x) => columns.set_item(name, array1(py, &x))?,
            None => columns.set_item(name, PyList::new(py, texts)?)?,
        }
    }
    let result = SweepResult {
        columns: columns.unbind(),
        rows: rows.len(),
        runs: range.len(),
        complete: rows.len() == range.len(),
    };
    let result = Py::new(py, result)?;
    match interrupt {
        Some(e) => {
            let _ = e.value(py).setattr("result", result.clone_ref(py));
            Err(e)
        }
        None => Ok(result),
    }
}

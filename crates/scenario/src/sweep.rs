//! Parameter sweeps: many runs of one base scenario with some fields changed, in parallel, one
//! summary row per run (`softgrasp sweep`, `docs/sweeps.md`).
//!
//! A sweep file names a base scenario and the fields to vary by their dotted paths in the
//! scenario file (`control.attitude_gain`, `fingers[0].depth`), each over a list of values or a
//! linear or logarithmic range; the runs are their grid (the first parameter varies slowest) or
//! a seeded random sample. Every run is deterministic, so a sweep's rows are too: a sweep split
//! into shards (contiguous blocks of runs) writes CSVs that concatenate to the unsharded one.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use softgrasp_message::{Num, one_line, quoted};

use crate::fields::{Segment, path_segments};
use crate::run::SettlingProblem;
use crate::{Record, Scenario, ScenarioError, Settled, Stop, run_settled, settle};
use softgrasp_sim::SimError;
use softgrasp_spec::exact::exact_option;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// A sweep file as written (TOML, unknown fields refused).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// The base scenario, relative to the sweep file.
    pub base: PathBuf,
    /// Simulated seconds of attitude control per run (default: the base scenario's).
    #[serde(default)]
    pub duration: Option<f64>,
    /// The fields varied.
    pub parameters: Vec<ParameterSpec>,
    /// A seeded random sample of the ranges instead of their grid.
    #[serde(default)]
    pub sample: Option<SampleSpec>,
    /// How runs are classified.
    #[serde(default)]
    pub classify: ClassifySpec,
}

/// One varied value, applied to one field or to several together.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Dotted path of a number (or an array of numbers) in the scenario file, with `[i]` for
    /// array elements: `control.attitude_gain`, `fingers[0].depth`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// Instead of `field`: several paths that take each value together (`object.mass` with
    /// `object.inertia`, scaled by one factor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fields: Option<Vec<String>>,
    /// `set` (default): the field takes the value; `scale`: every number of the field (an
    /// array's entries too) is multiplied by it.
    #[serde(default)]
    pub mode: ParameterMode,
    /// Explicit values.
    #[serde(default)]
    pub values: Option<Vec<f64>>,
    /// `[low, high]`, evenly spaced (`steps` values) or sampled uniformly.
    #[serde(default, deserialize_with = "exact_option")]
    pub range: Option<[f64; 2]>,
    /// `[low, high]` (both > 0), evenly spaced in the logarithm or sampled log-uniformly.
    #[serde(default, deserialize_with = "exact_option")]
    pub log_range: Option<[f64; 2]>,
    /// Number of grid values of a range.
    #[serde(default)]
    pub steps: Option<usize>,
}

impl ParameterSpec {
    /// A parameter of one field.
    pub fn of(field: &str, mode: ParameterMode) -> Self {
        let field = Some(field.to_string());
        Self { field, fields: None, mode, values: None, range: None, log_range: None, steps: None }
    }

    /// The paths the value goes to: `field`, or `fields` (one of them is given, checked by
    /// [`Sweep::load`]).
    pub fn paths(&self) -> &[String] {
        match (&self.field, &self.fields) {
            (Some(f), _) => std::slice::from_ref(f),
            (None, Some(fs)) => fs,
            (None, None) => &[],
        }
    }

    /// Its column in `sweep.csv`: the paths joined by `+`, and ` (×)` for a scale factor
    /// (`control.joint_damping (×)`: the column holds factors, not the field's unit).
    pub fn column(&self) -> String {
        let names = self.paths().join("+");
        match self.mode {
            ParameterMode::Set => names,
            ParameterMode::Scale => format!("{names} (×)"),
        }
    }
}

/// How a parameter changes its field.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ParameterMode {
    /// The field takes the value.
    #[default]
    Set,
    /// Every number of the field (an array's entries too) is multiplied by the value.
    Scale,
}

/// A seeded random sample of `count` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SampleSpec {
    /// Number of runs drawn.
    pub count: usize,
    /// Seed of the ChaCha8 stream the values are drawn from.
    pub seed: u64,
}

/// Thresholds of the outcome classes.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ClassifySpec {
    /// A run whose final attitude error is below this (rad) converged.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
}

fn default_tolerance() -> f64 {
    1e-3
}

impl Default for ClassifySpec {
    fn default() -> Self {
        Self { tolerance: default_tolerance() }
    }
}

/// Largest number of runs a sweep may have.
pub const MAX_RUNS: usize = 1_000_000;
/// Most threads a sweep runs on.
pub const MAX_JOBS: usize = 256;

/// The threads a sweep runs on: `requested`, or the machine's cores; refused unless from 1 to
/// [`MAX_JOBS`].
pub fn jobs(requested: Option<usize>) -> Result<usize, JobsError> {
    match requested {
        Some(j) if (1..=MAX_JOBS).contains(&j) => Ok(j),
        Some(j) => Err(JobsError(j)),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get().min(MAX_JOBS))),
    }
}

/// A number of threads [`jobs`] refuses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("jobs: {0} must be from 1 to {MAX_JOBS}")]
pub struct JobsError(pub usize);

/// Why [`Sweep::run_range`] did not run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SweepError {
    /// A number of threads out of bounds.
    #[error(transparent)]
    Jobs(#[from] JobsError),
    /// The thread pool did not start.
    #[error("cannot start {jobs} threads: {reason}")]
    Threads {
        /// The threads asked for.
        jobs: usize,
        /// The system's reason.
        reason: String,
    },
}

/// A validated sweep: the base scenario's text and every run's parameter values.
#[derive(Debug)]
pub struct Sweep {
    /// The sweep file, as given.
    pub path: PathBuf,
    /// The sweep file's contents, as read.
    pub spec: SweepFile,
    /// The base scenario file.
    pub base: PathBuf,
    base_table: toml::Table,
    /// Each parameter's column name.
    columns: Vec<String>,
    /// Parameter values of each run, in run order.
    pub runs: Vec<Vec<f64>>,
    /// Simulated seconds of attitude control per run (the sweep's `duration`, else the base
    /// scenario's).
    pub duration: f64,
    /// Settling phases done so far, by their problem's digest ([`settling_key`]; runs that
    /// differ only in values settling does not read share one).
    settled: Mutex<HashMap<SettlingKey, SettledOnce>>,
}

/// A 128-bit digest of a settling problem's `Debug` text.
type SettlingKey = (u64, u64);

/// The digest of `problem`'s `Debug` text (every value settling reads, each number to its
/// last digit), streamed through two SipHash states started apart: the text of a large robot
/// runs to tens of kB, and a sweep keeps one key per distinct settling phase.
/// `None` if formatting failed (no derived `Debug` does): that problem is then not shared.
fn settling_key(problem: &SettlingProblem<'_>) -> Option<SettlingKey> {
    use std::fmt::Write;
    use std::hash::{DefaultHasher, Hasher};
    struct Digest(DefaultHasher, DefaultHasher);
    impl Write for Digest {
        fn write_str(&mut self, text: &str) -> std::fmt::Result {
            self.0.write(text.as_bytes());
            self.1.write(text.as_bytes());
            Ok(())
        }
    }
    let mut apart = DefaultHasher::new();
    apart.write_u64(0x9e37_79b9_7f4a_7c15);
    let mut digest = Digest(DefaultHasher::new(), apart);
    write!(digest, "{problem:?}").ok()?;
    Some((digest.0.finish(), digest.1.finish()))
}

/// One settling phase, done by the first run that needs it.
type SettledOnce = Arc<OnceLock<Result<Settled, SimError>>>;

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The final attitude error is below the tolerance.
    Converged,
    /// The error fell but is not below the tolerance yet.
    Slow,
    /// The error did not fall.
    Diverged,
    /// A fault event stopped the run (its kind: `ContactLost`, …).
    Fault(String),
    /// The scenario with these values is refused (one line).
    Invalid(String),
}

impl Outcome {
    /// The CSV cell: `converged`, `slow`, `diverged`, `fault:<Kind>`, `invalid`.
    pub fn label(&self) -> String {
        match self {
            Self::Converged => "converged".into(),
            Self::Slow => "slow".into(),
            Self::Diverged => "diverged".into(),
            Self::Fault(kind) => format!("fault:{kind}"),
            Self::Invalid(_) => "invalid".into(),
        }
    }
}

/// One run's row of `sweep.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// The run's index (column `run`), in run order from 0.
    pub index: usize,
    /// The run's parameter values, one per parameter (factors for a `scale` parameter).
    pub values: Vec<f64>,
    /// How the run ended.
    pub outcome: Outcome,
    /// Attitude error at the first row, rad (NaN without one).
    pub initial_error: f64,
    /// Attitude error at the last row, rad (NaN without one).
    pub final_error: f64,
    /// First time after which the attitude error stays below the tolerance (NaN if never).
    pub time_to_tolerance: f64,
    /// Largest rise of `E` between records, J.
    pub max_energy_increase: f64,
    /// `E` at the first row, J (NaN without rows).
    pub initial_energy: f64,
    /// `E` at the last row, J (NaN without rows).
    pub final_energy: f64,
    /// Time the run reached, s.
    pub simulated_time: f64,
}

impl Sweep {
    /// Read and validate a sweep file: the base scenario, every field path (checked against
    /// the base), every range; the runs. One-line errors naming the file and the field.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let read = |reason: String| ScenarioError::Read { file: file.clone(), reason };
        let text = crate::build::read_input(path).map_err(read)?;
        let spec: SweepFile = toml::from_str(&text).map_err(|e| ScenarioError::Syntax {
            file: file.clone(),
            reason: one_line(&e.to_string()),
        })?;
        Self::from_spec(spec, path)
    }

    /// Validate a sweep given as a value, as [`Sweep::load`] does a file's: `path` names it in
    /// errors, and its `base` is relative to `path`'s directory (the file need not exist).
    pub fn from_spec(spec: SweepFile, path: &Path) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let invalid = |field: String, reason: String| ScenarioError::Invalid {
            file: file.clone(),
            field,
            reason: one_line(&reason),
        };
        let base = crate::build::anchor(path).join(&spec.base);
        let base_text = crate::build::read_input(&base)
            .map_err(|e| invalid("base".into(), format!("{}: {e}", base.display())))?;
        let base_table: toml::Table = toml::from_str(&base_text).map_err(|e| {
            invalid("base".into(), format!("{}: {}", base.display(), one_line(&e.to_string())))
        })?;
        if spec.parameters.is_empty() {
            return Err(invalid("parameters".into(), "no [[parameters]] given".into()));
        }
        let (mut axes, mut columns, mut varied) = (Vec::new(), Vec::new(), Vec::new());
        for (k, p) in spec.parameters.iter().enumerate() {
            let at = |name: &str| format!("parameters[{k}].{name}");
            let key = match (&p.field, &p.fields) {
                (Some(_), None) => "field",
                (None, Some(fs)) if !fs.is_empty() => "fields",
                (None, Some(_)) => return Err(invalid(at("fields"), "is empty".into())),
                _ => {
                    let reason = "give `field` or `fields`, one of them".into();
                    return Err(invalid(at("field"), reason));
                }
            };
            // Each path must name numbers of the base scenario, and be varied once.
            for path in p.paths() {
                let mut probe = base_table.clone();
                apply(&mut probe, path, p.mode, 1.0).map_err(|e| invalid(at(key), e))?;
                if varied.contains(&path) {
                    return Err(invalid(at(key), format!("{} is varied twice", quoted(path))));
                }
                varied.push(path);
            }
            columns.push(p.column());
            axes.push(axis(p, spec.sample.is_some()).map_err(|(f, e)| invalid(at(f), e))?);
        }
        // Counted before any grid is made.
        let count = match spec.sample {
            None => axes.iter().try_fold(1usize, |n, a| n.checked_mul(a.len())),
            Some(s) => Some(s.count),
        };
        if count.is_none_or(|n| n == 0 || n > MAX_RUNS) {
            let count = count.map_or_else(|| "more than 2^64".into(), |n| n.to_string());
            let reason = format!("{count} runs (between 1 and {MAX_RUNS} allowed)");
            return Err(invalid("parameters".into(), reason));
        }
        let runs = match spec.sample {
            None => grid(&axes),
            Some(s) => sample(&axes, s),
        };
        let duration = match spec.duration {
            Some(d) if d.is_finite() && d > 0.0 => d,
            Some(d) => {
                return Err(invalid(
                    "duration".into(),
                    format!("{} must be a finite number > 0", Num(d)),
                ));
            }
            None => {
                let value = toml::Value::Table(base_table.clone());
                value
                    .get("simulation")
                    .and_then(|s| s.get("duration"))
                    .and_then(toml::Value::as_float)
                    .ok_or_else(|| {
                        invalid(
                            "duration".into(),
                            "the base scenario has no simulation.duration".into(),
                        )
                    })?
            }
        };
        if !(spec.classify.tolerance.is_finite() && spec.classify.tolerance > 0.0) {
            let reason = format!("{} must be a finite number > 0", Num(spec.classify.tolerance));
            return Err(invalid("classify.tolerance".into(), reason));
        }
        let settled = Mutex::new(HashMap::new());
        Ok(Self {
            path: path.to_path_buf(),
            spec,
            base,
            base_table,
            columns,
            runs,
            duration,
            settled,
        })
    }

    /// The parameters' columns in `sweep.csv` ([`ParameterSpec::column`]), in order.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The scenario file of run `index`, as a table.
    fn table(&self, index: usize) -> Result<toml::Table, ScenarioError> {
        let mut table = self.base_table.clone();
        for (p, value) in self.spec.parameters.iter().zip(&self.runs[index]) {
            for path in p.paths() {
                apply(&mut table, path, p.mode, *value).map_err(|reason| {
                    ScenarioError::Invalid {
                        file: self.path.display().to_string(),
                        field: path.clone(),
                        reason,
                    }
                })?;
            }
        }
        Ok(table)
    }

    /// The scenario of run `index`.
    pub fn scenario(&self, index: usize) -> Result<Scenario, ScenarioError> {
        Scenario::from_table(self.table(index)?, &self.base)
    }

    /// The settling phase of `scenario`, done once per settling problem (the runs whose
    /// settling reads the same values share it); one that `stop` ended is not kept.
    fn settle_once(&self, scenario: &Scenario, stop: Stop) -> Result<Settled, SimError> {
        let Some(problem) = SettlingProblem::of(scenario)? else { return settle(scenario, stop) };
        let Some(key) = settling_key(&problem) else { return problem.solve(stop) };
        let lock = || self.settled.lock().unwrap_or_else(|e| e.into_inner());
        let cell = Arc::clone(lock().entry(key).or_default());
        let settled = cell.get_or_init(|| problem.solve(stop)).clone();
        if settled.as_ref().is_ok_and(|s| s.interrupted) {
            lock().remove(&key);
        }
        settled
    }

    /// Run `index`, classified; `None` when `stop` ended it before its end.
    pub fn run_one(&self, index: usize, stop: Stop) -> Option<SweepRow> {
        let values = self.runs[index].clone();
        let nan = f64::NAN;
        let mut row = SweepRow {
            index,
            values,
            outcome: Outcome::Diverged,
            initial_error: nan,
            final_error: nan,
            time_to_tolerance: nan,
            max_energy_increase: nan,
            initial_energy: nan,
            final_energy: nan,
            simulated_time: 0.0,
        };
        let built = self.table(index).and_then(|t| {
            let scenario = Scenario::from_table(t, &self.base)?;
            scenario.check_steps(self.duration)?;
            Ok(scenario)
        });
        let scenario = match built {
            Ok(s) => s,
            Err(e) => {
                row.outcome = Outcome::Invalid(e.to_string());
                return Some(row);
            }
        };
        let tol = self.spec.classify.tolerance;
        let record = Record::new(&scenario.system, &scenario.controller);
        let settled = self.settle_once(&scenario, stop);
        let outcome = run_settled(&scenario, settled, self.duration, record, stop, |_| {
            ControlFlow::Continue(())
        });
        if outcome.interrupted {
            return None;
        }
        let stats = outcome.record.stats();
        row.initial_error = stats.first_attitude_error.unwrap_or(nan);
        row.final_error = stats.last_attitude_error.unwrap_or(nan);
        row.max_energy_increase = stats.max_energy_increase;
        row.initial_energy = stats.first_energy.unwrap_or(nan);
        row.final_energy = stats.last_energy.unwrap_or(nan);
        row.simulated_time = stats.last_t.unwrap_or(0.0);
        if let Some(errors) = outcome.record.column(softgrasp_record::ATTITUDE_ERROR.key) {
            let t = outcome.record.column(softgrasp_record::TIME.key).into_iter().flatten();
            // The last time above the tolerance, and the row after it.
            let mut below_since = None;
            for (t, e) in t.zip(errors) {
                if e < tol {
                    below_since.get_or_insert(t);
                } else {
                    below_since = None;
                }
            }
            row.time_to_tolerance = below_since.unwrap_or(nan);
        }
        row.outcome = match &outcome.fault {
            Some((_, e)) => Outcome::Fault(e.kind().to_string()),
            None if row.final_error < tol => Outcome::Converged,
            None if row.final_error < row.initial_error => Outcome::Slow,
            None => Outcome::Diverged,
        };
        Some(row)
    }

    /// Runs `range` of the runs on `jobs` threads, calling `progress(done)` as runs finish;
    /// rows in run order. `stop` ends the sweep early, the runs under way at their next step
    /// (the rows of the runs not done are left out).
    pub fn run_range(
        &self,
        range: std::ops::Range<usize>,
        jobs: usize,
        stop: &AtomicBool,
        progress: impl Fn(usize) + Sync,
    ) -> Result<Vec<SweepRow>, SweepError> {
        let jobs = self::jobs(Some(jobs))?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .map_err(|e| SweepError::Threads { jobs, reason: e.to_string() })?;
        let done = AtomicUsize::new(0);
        let rows: Vec<Option<SweepRow>> = pool.install(|| {
            range
                .into_par_iter()
                .map(|i| {
                    let stopped = || stop.load(Ordering::Relaxed);
                    if stopped() {
                        return None;
                    }
                    let row = self.run_one(i, &stopped)?;
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                    Some(row)
                })
                .collect()
        });
        Ok(rows.into_iter().flatten().collect())
    }

    /// The header of `sweep.csv`.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["run".to_string()];
        h.extend(self.columns.iter().cloned());
        h.extend(
            [
                "outcome",
                "initial_error",
                "final_error",
                "time_to_tolerance",
                "max_energy_increase",
                "initial_energy",
                "final_energy",
                "simulated_time",
            ]
            .map(String::from),
        );
        h
    }
}

/// Shard `k` of `n` (from 1) of `runs` runs: a contiguous block, so that the shards' rows in
/// order are the unsharded rows.
pub fn shard(k: usize, n: usize, runs: usize) -> std::ops::Range<usize> {
    // In 128 bits: `k * runs` overflows 64 for a large `k`.
    let at = |k: usize| (k as u128 * runs as u128 / n as u128) as usize;
    at(k - 1)..at(k)
}

/// One row of `sweep.csv`: numbers as the record writes them.
pub fn csv_fields(row: &SweepRow) -> Vec<String> {
    let num = |x: f64| softgrasp_record::format_number(x);
    let mut f = vec![row.index.to_string()];
    f.extend(row.values.iter().map(|x| num(*x)));
    f.push(row.outcome.label());
    f.extend(
        [
            row.initial_error,
            row.final_error,
            row.time_to_tolerance,
            row.max_energy_increase,
            row.initial_energy,
            row.final_energy,
            row.simulated_time,
        ]
        .map(num),
    );
    f
}

/// The values of one parameter: a list, or a range's grid (or its bounds, for sampling).
#[derive(Debug, Clone)]
enum Axis {
    Values(Vec<f64>),
    Linear(f64, f64, usize),
    Log(f64, f64, usize),
}

fn axis(p: &ParameterSpec, sampled: bool) -> Result<Axis, (&'static str, String)> {
    let finite = |v: &[f64], what: &'static str| match v.iter().find(|x| !x.is_finite()) {
        Some(x) => Err((what, format!("{} is not a finite number", Num(*x)))),
        None => Ok(()),
    };
    let steps = match (p.steps, sampled) {
        (Some(0), _) => return Err(("steps", "must be at least 1".into())),
        (Some(s), _) if s > MAX_RUNS => {
            return Err((
                "steps",
                format!("{s} is more than the {MAX_RUNS} runs a sweep may have"),
            ));
        }
        (Some(s), _) => s,
        (None, true) => 1,
        (None, false) if p.values.is_some() => 1,
        (None, false) => return Err(("steps", "a range needs the number of grid values".into())),
    };
    match (&p.values, p.range, p.log_range) {
        (Some(v), None, None) if !v.is_empty() && !sampled => {
            finite(v, "values")?;
            Ok(Axis::Values(v.clone()))
        }
        (Some(_), None, None) if sampled => {
            Err(("values", "a random sample needs a range or log_range".into()))
        }
        (None, Some([a, b]), None) => {
            finite(&[a, b], "range")?;
            Ok(Axis::Linear(a, b, steps))
        }
        (None, None, Some([a, b])) => {
            finite(&[a, b], "log_range")?;
            if a <= 0.0 || b <= 0.0 {
                return Err(("log_range", format!("[{}, {}] must be > 0", Num(a), Num(b))));
            }
            Ok(Axis::Log(a, b, steps))
        }
        _ => Err(("values", "give exactly one of a non-empty values, range or log_range".into())),
    }
}

impl Axis {
    /// The number of grid values.
    fn len(&self) -> usize {
        match self {
            Self::Values(v) => v.len(),
            Self::Linear(_, _, n) | Self::Log(_, _, n) => *n,
        }
    }

    fn grid(&self) -> Vec<f64> {
        // The ends are the range's own numbers (not exp(ln a)).
        let at = |a: f64, b: f64, n: usize, k: usize, log: bool| match k {
            0 => a,
            k if k + 1 == n => b,
            k if log => (a.ln() + (b.ln() - a.ln()) * k as f64 / (n - 1) as f64).exp(),
            k => a + (b - a) * k as f64 / (n - 1) as f64,
        };
        match self {
            Self::Values(v) => v.clone(),
            Self::Linear(a, b, n) => (0..*n).map(|k| at(*a, *b, *n, k, false)).collect(),
            Self::Log(a, b, n) => (0..*n).map(|k| at(*a, *b, *n, k, true)).collect(),
        }
    }

    fn draw(&self, rng: &mut rand_chacha::ChaCha8Rng) -> f64 {
        let u: f64 = rng.random();
        match self {
            Self::Values(v) => v[0],
            Self::Linear(a, b, _) => a + (b - a) * u,
            Self::Log(a, b, _) => (a.ln() + (b.ln() - a.ln()) * u).exp(),
        }
    }
}

/// The Cartesian product, the first axis slowest.
fn grid(axes: &[Axis]) -> Vec<Vec<f64>> {
    let mut runs = vec![Vec::new()];
    for axis in axes {
        let values = axis.grid();
        runs = runs
            .into_iter()
            .flat_map(|r| values.iter().map(move |v| [r.clone(), vec![*v]].concat()))
            .collect();
    }
    runs
}

/// `count` runs, each parameter drawn from its range by a ChaCha8 stream seeded with `seed`.
fn sample(axes: &[Axis], s: SampleSpec) -> Vec<Vec<f64>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s.seed);
    (0..s.count).map(|_| axes.iter().map(|a| a.draw(&mut rng)).collect()).collect()
}

/// Sets (or scales) the number(s) at the dotted `path` of a scenario table.
pub fn apply(
    table: &mut toml::Table,
    path: &str,
    mode: ParameterMode,
    value: f64,
) -> Result<(), String> {
    let mut node: &mut toml::Value = table
        .get_mut(first_key(path)?)
        .ok_or_else(|| format!("{}: the base scenario has no such field", quoted(path)))?;
    for segment in path_segments(path)?.into_iter().skip(1) {
        node = match segment {
            Segment::Key(k) => node.get_mut(k),
            Segment::Index(i) => node.get_mut(i),
        }
        .ok_or_else(|| format!("{}: the base scenario has no such field", quoted(path)))?;
    }
    let change = |x: &mut toml::Value| -> Result<(), String> {
        let old = x.as_float().or_else(|| x.as_integer().map(|i| i as f64));
        let old = old.ok_or_else(|| format!("{} is not a number", quoted(path)))?;
        *x = toml::Value::Float(match mode {
            ParameterMode::Set => value,
            ParameterMode::Scale => old * value,
        });
        Ok(())
    };
    match node {
        toml::Value::Array(items) if mode == ParameterMode::Scale => {
            items.iter_mut().try_for_each(change)
        }
        x => change(x),
    }
}

fn first_key(path: &str) -> Result<&str, String> {
    match path_segments(path)?.first() {
        Some(Segment::Key(k)) => Ok(k),
        _ => Err(format!("{}: a field path starts with a name", quoted(path))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs that differ only in what settling does not read (the attitude gain) share one
    /// settling phase, and get the state a settling of their own gives; runs that differ in
    /// what it reads (the grasp force) do not share.
    #[test]
    fn runs_share_a_settling_phase_only_when_settling_reads_the_same() {
        let parameter = |field: &str, values: &[f64]| ParameterSpec {
            values: Some(values.to_vec()),
            ..ParameterSpec::of(field, ParameterMode::Set)
        };
        let spec = SweepFile {
            base: "paper_balanced.toml".into(),
            duration: Some(0.01),
            parameters: vec![
                parameter("control.attitude_gain", &[0.1, 0.2]),
                parameter("control.desired_force", &[9.0, 10.0]),
                parameter("initial.settle.max_duration", &[0.05]),
            ],
            sample: None,
            classify: ClassifySpec::default(),
        };
        let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let sweep = Sweep::from_spec(spec, &scenarios.join("share.toml")).unwrap();
        let stop = AtomicBool::new(false);
        let rows = sweep.run_range(0..4, 1, &stop, |_| {}).unwrap();
        assert_eq!(rows.len(), 4);
        // Two grasp forces, two settling phases for four runs.
        assert_eq!(sweep.settled.lock().unwrap().len(), 2);
        // Run 2 (K_o 0.2, f_d 9) took run 0's settling phase; its own is the same state.
        let scenario = sweep.scenario(2).unwrap();
        let own = settle(&scenario, &|| false).unwrap();
        let shared = sweep.settle_once(&scenario, &|| false).unwrap();
        assert!(own.duration > 0.0);
        assert_eq!((own.state, own.duration), (shared.state, shared.duration));
    }
}

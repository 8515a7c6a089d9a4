//! `cargo xtask fuzz [--cases N] [--seed S] [--jobs J] [--family F]`: structured fuzzing of
//! the input paths, not run in CI. proptest draws edits of the shipped inputs: a number set to
//! an edge value (NaN, ±inf, ±1e300, 0, a power of ten, any f64), scaled, retyped or its array
//! lengthened or shortened, a key or a line removed or repeated, a file cut short. The input
//! families:
//! - `scenario`: the shipped scenarios, through the scenario builder and a short run,
//!   settling included, capped at [`STEPS_PER_PHASE`] steps per phase;
//! - `urdf`: the shipped robots, through the URDF loader and the dynamics kernels;
//! - `sweep`: the shipped sweep files, through the sweep loader and a capped run of its first
//!   scenario;
//! - `view`: run directories (`scenario.resolved.json`, `summary.json`, `timeseries.csv` of a
//!   short run of each shipped scenario, edited as text), through the replay builder.
//!
//! Each case runs on a worker thread under `catch_unwind` and a time cap of [`CASE_TIMEOUT`].
//! Findings: a panic, a hang, an error message that is not one bounded line, or a
//! non-finite result from a model the loader accepted. Each is written to
//! `out/fuzz/finding-K.*` (a directory for a run directory) with its description in
//! `out/fuzz/findings.txt`; one that is a bug becomes a case of `tests/bad_inputs/`.

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use softgrasp_multibody::{self as mb, Data, Model};
use softgrasp_record::{RESOLVED, RunDir, SUMMARY, TIMESERIES};
use softgrasp_scenario::{Record, Scenario, Sweep};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Longest a case may take before it counts as a hang.
pub const CASE_TIMEOUT: Duration = Duration::from_secs(20);
/// Integration steps of each phase of a fuzzed run.
pub const STEPS_PER_PHASE: u64 = 200;
/// Simulated seconds of a fuzzed run.
const RUN_DURATION: f64 = 0.02;

/// One change to an input; the indices pick among the candidates modulo their count.
#[derive(Debug, Clone)]
enum Edit {
    /// Number `k` takes the value.
    Set(usize, f64),
    /// Number `k` is multiplied by `10^e`.
    Scale(usize, i32),
    /// Number `k` becomes a string.
    Retype(usize),
    /// Array `k` gets one element more (a copy of its last, or a string).
    Lengthen(usize, bool),
    /// Array `k` loses its last element.
    Shorten(usize),
    /// Key (scenario) or line (URDF) `k` is removed.
    Remove(usize),
    /// Line `k` of a URDF is repeated.
    Repeat(usize),
    /// A URDF is cut after `k` bytes.
    Cut(usize),
}

impl Edit {
    /// The index that picks what the edit changes.
    fn index(&self) -> usize {
        match *self {
            Edit::Set(k, _) | Edit::Scale(k, _) | Edit::Lengthen(k, _) => k,
            Edit::Retype(k) | Edit::Shorten(k) | Edit::Remove(k) | Edit::Repeat(k) => k,
            Edit::Cut(k) => k,
        }
    }
}

fn edge_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::sample::select(vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            f64::MIN_POSITIVE,
            1e300,
            -1e300,
            1e-300,
            std::f64::consts::PI,
        ]),
        (-30i32..30).prop_map(|k| 10f64.powi(k)),
        any::<f64>(),
        -10.0..10.0f64,
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    let k = any::<usize>();
    prop_oneof![
        4 => (k, edge_value()).prop_map(|(k, x)| Edit::Set(k, x)),
        2 => (k, -12i32..12).prop_map(|(k, e)| Edit::Scale(k, e)),
        1 => k.prop_map(Edit::Retype),
        1 => (k, any::<bool>()).prop_map(|(k, s)| Edit::Lengthen(k, s)),
        1 => k.prop_map(Edit::Shorten),
        1 => k.prop_map(Edit::Remove),
        1 => k.prop_map(Edit::Repeat),
        1 => k.prop_map(Edit::Cut),
    ]
}

/// A case: which input (an index into the corpus) and one to three edits.
fn case() -> impl Strategy<Value = (usize, Vec<Edit>)> {
    (any::<usize>(), prop::collection::vec(edit(), 1..4))
}

/// An input to mutate, and after its edits, to run (and to save as a finding).
#[derive(Clone)]
enum Input {
    Scenario {
        path: PathBuf,
        table: toml::Table,
    },
    Urdf {
        text: String,
    },
    /// A sweep file whose `base` is absolute (the case is written elsewhere).
    Sweep {
        table: toml::Table,
    },
    /// A run directory's files, by name.
    RunDir {
        files: Vec<(&'static str, String)>,
    },
}

impl Input {
    fn family(&self) -> &'static str {
        match self {
            Input::Scenario { .. } => "scenario",
            Input::Urdf { .. } => "urdf",
            Input::Sweep { .. } => "sweep",
            Input::RunDir { .. } => "view",
        }
    }

    /// Writes the input as `path` (plus an extension; a directory for a run directory).
    fn save(&self, path: &Path) -> Result<PathBuf, String> {
        let fail = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
        let toml = |t: &toml::Table| toml::to_string(t).unwrap_or_default();
        let (file, text) = match self {
            Input::Scenario { table, .. } => (path.with_extension("toml"), toml(table)),
            Input::Sweep { table } => (path.with_extension("sweep.toml"), toml(table)),
            Input::Urdf { text } => (path.with_extension("urdf"), text.clone()),
            Input::RunDir { files } => {
                std::fs::create_dir_all(path).map_err(|e| fail(path, e))?;
                for (name, text) in files {
                    let file = path.join(name);
                    std::fs::write(&file, text).map_err(|e| fail(&file, e))?;
                }
                return Ok(path.to_path_buf());
            }
        };
        std::fs::write(&file, text).map_err(|e| fail(&file, e))?;
        Ok(file)
    }
}

/// The families' names, for `--family`.
const FAMILIES: [&str; 4] = ["scenario", "urdf", "sweep", "view"];

/// The inputs of `dir` (not its subdirectories) with extension `ext`, sorted, with their text.
fn files(dir: &Path, ext: &str) -> Result<Vec<(PathBuf, String)>, String> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == ext))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            std::fs::read_to_string(&p)
                .map(|t| (p.clone(), t))
                .map_err(|e| format!("{}: {e}", p.display()))
        })
        .collect()
}

fn parse_toml(path: &Path, text: &str) -> Result<toml::Table, String> {
    toml::from_str(text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The top-level scenarios, the robots, the sweep files and a run directory of each top-level
/// scenario (0.05 s of it, written under `work`), of the families in `only` (all without).
fn corpus(root: &Path, work: &Path, only: Option<&str>) -> Result<Vec<Input>, String> {
    let wanted = |family: &str| only.is_none_or(|f| f == family);
    let mut inputs = Vec::new();
    let scenarios = files(&root.join("scenarios"), "toml")?;
    if wanted("scenario") {
        for (path, text) in &scenarios {
            inputs.push(Input::Scenario { table: parse_toml(path, text)?, path: path.clone() });
        }
    }
    if wanted("urdf") {
        for (_, text) in files(&root.join("robots"), "urdf")? {
            inputs.push(Input::Urdf { text });
        }
    }
    if wanted("sweep") {
        for (path, text) in files(&root.join("scenarios/sweeps"), "toml")? {
            let mut table = parse_toml(&path, &text)?;
            if let Some(toml::Value::String(base)) = table.get("base") {
                let dir = path.parent().unwrap_or(Path::new("."));
                let base = dir.join(base).display().to_string();
                table.insert("base".into(), toml::Value::String(base));
            }
            inputs.push(Input::Sweep { table });
        }
    }
    if wanted("view") {
        for (path, _) in &scenarios {
            inputs.push(Input::RunDir { files: run_dir_files(path, work)? });
        }
    }
    Ok(inputs)
}

/// The files of a 0.05 s run of the scenario at `path`, written into `work` and read back,
/// with the paths of `scenario.resolved.json` made absolute.
fn run_dir_files(path: &Path, work: &Path) -> Result<Vec<(&'static str, String)>, String> {
    let scenario = Scenario::load(path).map_err(|e| e.to_string())?;
    let stem = path.file_stem().map_or("run".into(), |s| s.to_string_lossy().into_owned());
    let target = work.join(stem);
    let dir = RunDir::create(&target).map_err(|e| e.to_string())?;
    let file = dir.create_file(TIMESERIES).map_err(|e| e.to_string())?;
    let record = Record::streaming(&scenario.system, &scenario.controller, Box::new(file));
    let duration = 0.05;
    let mut outcome = softgrasp_scenario::run(&scenario, duration, record, &|| false, |_| {
        ControlFlow::Continue(())
    });
    outcome.record.finish().map_err(|e| e.to_string())?;
    let summary = softgrasp_scenario::summarize(&scenario, &outcome, 0.0);
    softgrasp_scenario::write_run_files(&dir, &scenario, &outcome, &summary, duration)
        .map_err(|e| e.to_string())?;
    dir.commit(true).map_err(|e| e.to_string())?;
    let mut files = [RESOLVED, SUMMARY, TIMESERIES]
        .into_iter()
        .map(|name| {
            let file = target.join(name);
            std::fs::read_to_string(&file)
                .map(|t| (name, t))
                .map_err(|e| format!("{}: {e}", file.display()))
        })
        .collect::<Result<Vec<_>, String>>()?;
    // The cases are written elsewhere: the paths relative to this directory become absolute.
    let resolved: &mut String = &mut files[0].1;
    let mut json: serde_json::Value = serde_json::from_str(resolved).map_err(|e| e.to_string())?;
    for key in ["urdf", "scenario_file"] {
        if let Some(relative) = json[key].as_str() {
            json[key] = target.join(relative).display().to_string().into();
        }
    }
    *resolved = serde_json::to_string_pretty(&json).map_err(|e| e.to_string())?;
    Ok(files)
}

/// Applies `f` to the `k`-th (modulo their count) value that `pick` selects, depth first.
fn nth_value(
    root: &mut toml::Value,
    k: usize,
    pick: fn(&toml::Value) -> bool,
    f: impl FnOnce(&mut toml::Value),
) {
    fn count(v: &toml::Value, pick: fn(&toml::Value) -> bool) -> usize {
        let inner: usize = match v {
            toml::Value::Array(a) => a.iter().map(|x| count(x, pick)).sum(),
            toml::Value::Table(t) => t.values().map(|x| count(x, pick)).sum(),
            _ => 0,
        };
        inner + usize::from(pick(v))
    }
    fn find<'v>(
        v: &'v mut toml::Value,
        k: &mut usize,
        pick: fn(&toml::Value) -> bool,
    ) -> Option<&'v mut toml::Value> {
        if pick(v) {
            if *k == 0 {
                return Some(v);
            }
            *k -= 1;
        }
        match v {
            toml::Value::Array(a) => a.iter_mut().find_map(|x| find(x, k, pick)),
            toml::Value::Table(t) => t.iter_mut().find_map(|(_, x)| find(x, k, pick)),
            _ => None,
        }
    }
    let n = count(root, pick);
    if n > 0 {
        let mut k = k % n;
        if let Some(v) = find(root, &mut k, pick) {
            f(v);
        }
    }
}

fn is_number(v: &toml::Value) -> bool {
    matches!(v, toml::Value::Float(_) | toml::Value::Integer(_))
}

fn number_of(v: &toml::Value) -> f64 {
    match v {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        _ => 0.0,
    }
}

/// A number in the type of the value it replaces (an integer stays one where it can).
fn set_number(v: &mut toml::Value, x: f64) {
    *v = match v {
        toml::Value::Integer(_) if x.is_finite() && x.abs() < 9e18 => {
            toml::Value::Integer(x as i64)
        }
        _ => toml::Value::Float(x),
    };
}

fn edit_table(table: &mut toml::Table, edit: &Edit) {
    let mut root = toml::Value::Table(std::mem::take(table));
    let is_array = |v: &toml::Value| matches!(v, toml::Value::Array(_));
    let is_table = |v: &toml::Value| matches!(v, toml::Value::Table(_));
    match *edit {
        Edit::Set(k, x) => nth_value(&mut root, k, is_number, |v| set_number(v, x)),
        Edit::Scale(k, e) => nth_value(&mut root, k, is_number, |v| {
            let x = number_of(v) * 10f64.powi(e);
            set_number(v, x);
        }),
        Edit::Retype(k) => nth_value(&mut root, k, is_number, |v| {
            *v = toml::Value::String(number_of(v).to_string())
        }),
        Edit::Lengthen(k, string) => nth_value(&mut root, k, is_array, |v| {
            if let toml::Value::Array(a) = v {
                let extra = match a.last() {
                    Some(last) if !string => last.clone(),
                    _ => toml::Value::String("junk".into()),
                };
                a.push(extra);
            }
        }),
        Edit::Shorten(k) => nth_value(&mut root, k, is_array, |v| {
            if let toml::Value::Array(a) = v {
                a.pop();
            }
        }),
        Edit::Remove(k) | Edit::Repeat(k) | Edit::Cut(k) => {
            nth_value(&mut root, k / 16, is_table, |v| {
                if let toml::Value::Table(t) = v
                    && !t.is_empty()
                {
                    let key = t.keys().nth(k % t.len()).cloned().unwrap_or_default();
                    t.remove(&key);
                }
            })
        }
    }
    if let toml::Value::Table(t) = root {
        *table = t;
    }
}

/// Byte ranges of the numbers inside a URDF's attribute values.
fn attribute_numbers(text: &str) -> Vec<std::ops::Range<usize>> {
    let mut ranges = Vec::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while let Some(start) = text[i..].find("=\"").map(|p| i + p + 2) {
        let end = text[start..].find('"').map_or(text.len(), |p| start + p);
        let mut j = start;
        while j < end {
            while j < end && bytes[j].is_ascii_whitespace() {
                j += 1;
            }
            let token_start = j;
            while j < end && !bytes[j].is_ascii_whitespace() {
                j += 1;
            }
            if token_start < j && text[token_start..j].parse::<f64>().is_ok() {
                ranges.push(token_start..j);
            }
        }
        i = end.min(text.len() - 1) + 1;
        if i >= text.len() {
            break;
        }
    }
    ranges
}

/// Byte ranges of the numbers of a JSON or CSV text: tokens between separators that parse.
fn delimited_numbers(text: &str) -> Vec<std::ops::Range<usize>> {
    let separator = |c: char| c.is_ascii_whitespace() || ",:[]{}\"".contains(c);
    let mut ranges = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices().chain([(text.len(), ',')]) {
        match (separator(c), start) {
            (true, Some(s)) => {
                if text[s..i].parse::<f64>().is_ok() {
                    ranges.push(s..i);
                }
                start = None;
            }
            (false, None) => start = Some(i),
            _ => {}
        }
    }
    ranges
}

/// `edit` applied to a text whose numbers are at `numbers(text)`.
fn edit_text(text: &mut String, edit: &Edit, numbers: fn(&str) -> Vec<std::ops::Range<usize>>) {
    let numbers = numbers(text);
    let number = |k: usize| numbers.get(k % numbers.len().max(1)).cloned();
    let lines: Vec<&str> = text.lines().collect();
    let line = |k: usize| k % lines.len().max(1);
    let replaced = match *edit {
        Edit::Set(k, x) => number(k).map(|r| (r, format!("{x}"))),
        Edit::Scale(k, e) => number(k).map(|r| {
            let x: f64 = text[r.clone()].parse().unwrap_or(0.0);
            (r, format!("{}", x * 10f64.powi(e)))
        }),
        Edit::Retype(k) => number(k).map(|r| (r, "x".to_string())),
        Edit::Lengthen(k, _) => number(k).map(|r| {
            let token = text[r.clone()].to_string();
            (r, format!("{token} {token}"))
        }),
        Edit::Shorten(k) => number(k).map(|r| (r, String::new())),
        Edit::Remove(k) | Edit::Repeat(k) => {
            let mut out: Vec<&str> = lines.clone();
            if !out.is_empty() {
                let at = line(k);
                if matches!(edit, Edit::Remove(_)) {
                    out.remove(at);
                } else {
                    out.insert(at, lines[at]);
                }
            }
            *text = out.join("\n");
            None
        }
        Edit::Cut(k) => {
            let mut at = k % text.len().max(1);
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            text.truncate(at);
            None
        }
    };
    if let Some((range, with)) = replaced {
        text.replace_range(range, &with);
    }
}

/// What one case showed.
enum Verdict {
    /// Refused with this message, one bounded line, or run: fine.
    Refused(String),
    Accepted,
    /// A finding, described in one line.
    Finding(String),
}

/// An error's message must be one line of bounded length.
fn message_finding(message: &str) -> Option<String> {
    let bound = 4 * softgrasp_message::MAX_MESSAGE;
    if message.contains('\n') || message.chars().count() > bound {
        Some(format!(
            "error message not one bounded line: {}",
            softgrasp_message::one_line(message)
        ))
    } else {
        None
    }
}

fn run_urdf(text: &str) -> Verdict {
    let model = match Model::from_urdf_str(text, "fuzz.urdf") {
        Ok(m) => m,
        Err(e) => return refused(&e.to_string()),
    };
    let mut data = Data::new(&model);
    let (nq, nv) = (model.nq(), model.nv());
    let g = nalgebra::Vector3::new(0.0, 0.0, -9.81);
    for s in [0.0, 1.0] {
        let (q, v) = (vec![s; nq], vec![s; nv]);
        let finite = |x: &nalgebra::DVector<f64>| x.iter().all(|x| x.is_finite());
        let size = |e: mb::SizeError| e.to_string();
        // A model with a joint that moves no mass has no forward dynamics (it says so).
        let aba = match mb::aba(&model, &mut data, &q, &v, &v, &g) {
            Err(mb::ForwardError::MasslessJoint { .. }) if !model.massless.is_empty() => Ok(true),
            r => r.map(finite).map_err(|e| e.to_string()),
        };
        let checks = [
            mb::crba(&model, &mut data, &q).map(|h| h.iter().all(|x| x.is_finite())).map_err(size),
            mb::rnea(&model, &mut data, &q, &v, &v, &g).map(finite).map_err(size),
            aba,
        ];
        for (name, check) in ["crba", "rnea", "aba"].iter().zip(checks) {
            match check {
                Ok(true) => {}
                Ok(false) => {
                    return Verdict::Finding(format!(
                        "{name} not finite at q = v = {s} on an accepted model"
                    ));
                }
                Err(e) => {
                    return Verdict::Finding(format!("{name}: error on an accepted model: {e}"));
                }
            }
        }
    }
    Verdict::Accepted
}

/// Refused, or a finding if the message is not one bounded line.
fn refused(message: &str) -> Verdict {
    message_finding(message).map_or_else(|| Verdict::Refused(message.into()), Verdict::Finding)
}

fn run_scenario(table: toml::Table, path: &Path) -> Verdict {
    match Scenario::from_table(table, path) {
        Ok(scenario) => run_built(scenario),
        Err(e) => refused(&e.to_string()),
    }
}

/// A sweep file written as `work/sweep.toml`: loaded, and its first run built and run.
fn run_sweep(table: &toml::Table, work: &Path) -> Verdict {
    let path = work.join("sweep.toml");
    if let Err(e) = std::fs::write(&path, toml::to_string(table).unwrap_or_default()) {
        return Verdict::Finding(format!("cannot write the case: {e}"));
    }
    match Sweep::load(&path).and_then(|sweep| sweep.scenario(0)) {
        Ok(scenario) => run_built(scenario),
        Err(e) => refused(&e.to_string()),
    }
}

/// A run directory written into `work`: its replay built in memory.
fn run_view(files: &[(&'static str, String)], work: &Path) -> Verdict {
    for (name, text) in files {
        if let Err(e) = std::fs::write(work.join(name), text) {
            return Verdict::Finding(format!("cannot write the case: {e}"));
        }
    }
    match softgrasp_view::build_replay(work) {
        Ok(_) => Verdict::Accepted,
        Err(e) => refused(&e.to_string()),
    }
}

/// A scenario the builder accepted: its steps checked, then a short capped run.
fn run_built(mut scenario: Scenario) -> Verdict {
    if let Err(e) = scenario.check_steps(scenario.duration) {
        return refused(&e.to_string());
    }
    scenario.max_steps = STEPS_PER_PHASE;
    let record = Record::new(&scenario.system, &scenario.controller);
    let outcome = softgrasp_scenario::run(&scenario, RUN_DURATION, record, &|| false, |_| {
        ControlFlow::Continue(())
    });
    if let Some((_, e)) = &outcome.fault
        && let Some(finding) = message_finding(&e.to_string())
    {
        return Verdict::Finding(finding);
    }
    Verdict::Accepted
}

/// Runs `input` on its own thread, with `work` an empty directory of its own: the verdict, a
/// panic's message, or `None` after the time cap (the thread is left behind).
fn run_case(input: Input, work: PathBuf) -> Option<Verdict> {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let verdict = std::panic::catch_unwind(move || match input {
            Input::Scenario { path, table } => run_scenario(table, &path),
            Input::Urdf { text } => run_urdf(&text),
            Input::Sweep { table } => run_sweep(&table, &work),
            Input::RunDir { files } => run_view(&files, &work),
        });
        let verdict = verdict.unwrap_or_else(|panic| {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Verdict::Finding(format!("panic: {}", softgrasp_message::one_line(&message)))
        });
        let _ = send.send(verdict);
    });
    receive.recv_timeout(CASE_TIMEOUT).ok()
}

/// `input` after `edits`.
fn edited(input: &Input, edits: &[Edit]) -> Input {
    let mut input = input.clone();
    match &mut input {
        Input::Scenario { table, .. } | Input::Sweep { table } => {
            edits.iter().for_each(|e| edit_table(table, e));
        }
        Input::Urdf { text } => edits.iter().for_each(|e| edit_text(text, e, attribute_numbers)),
        // Each edit on one of the files, picked by the edit's index.
        Input::RunDir { files } => {
            for e in edits {
                let file = e.index().rotate_right(8) % files.len();
                edit_text(&mut files[file].1, e, delimited_numbers);
            }
        }
    }
    input
}

/// `cargo xtask fuzz`'s options.
#[derive(clap::Args)]
pub struct Options {
    /// Cases to run.
    #[arg(long, default_value_t = 10_000)]
    pub cases: u64,
    /// Seed of the edits.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Cases run at a time.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=64))]
    pub jobs: u64,
    /// One family only.
    #[arg(long, value_parser = FAMILIES)]
    pub family: Option<String>,
}

/// Counts of one family's cases.
#[derive(Default)]
struct Counts {
    accepted: u64,
    refused: u64,
    findings: u64,
}

/// Runs the fuzzer on `options.jobs` workers; prints the cases, their rate per family and the
/// findings, written under `out/fuzz/`.
pub fn run(root: &Path, options: &Options) -> Result<(), String> {
    let out = root.join("out/fuzz");
    let work = out.join("work");
    // Only the fuzzer writes here; a previous session's cases go.
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).map_err(|e| format!("{}: {e}", work.display()))?;
    let bases = corpus(root, &work.join("corpus"), options.family.as_deref())?;
    if bases.is_empty() {
        return Err("no inputs to mutate".into());
    }
    // Panics are findings, reported once each: not printed as they happen.
    std::panic::set_hook(Box::new(|_| {}));
    // A corpus the fuzzer cannot run unedited would make every case a refusal.
    for (k, input) in bases.iter().enumerate() {
        let dir = work.join(format!("base-{k}"));
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        match run_case(input.clone(), dir) {
            Some(Verdict::Accepted) => {}
            Some(Verdict::Refused(why)) => {
                return Err(format!("input {k} ({}) is refused unedited: {why}", input.family()));
            }
            Some(Verdict::Finding(what)) => return Err(format!("input {k} unedited: {what}")),
            None => return Err(format!("input {k} unedited: no verdict after {CASE_TIMEOUT:?}")),
        }
    }
    let mut seed = [0u8; 32];
    seed[..8].copy_from_slice(&options.seed.to_le_bytes());
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &seed);
    let mut runner = TestRunner::new_with_rng(Config::default(), rng);
    let strategy = case();
    let mut counts: std::collections::BTreeMap<&str, Counts> = Default::default();
    let mut findings = Vec::new();
    let start = Instant::now();
    let mut last_report = Instant::now();
    let (verdicts, results) = mpsc::channel();
    let mut in_flight = 0u64;
    let mut next = 0u64;
    let mut hangs = 0;
    while next < options.cases || in_flight > 0 {
        // Keep every worker busy.
        while in_flight < options.jobs && next < options.cases && hangs < 3 {
            let (which, edits) =
                strategy.new_tree(&mut runner).map_err(|e| format!("{e:?}"))?.current();
            let input = edited(&bases[which % bases.len()], &edits);
            let case_dir = work.join(next.to_string());
            std::fs::create_dir_all(&case_dir)
                .map_err(|e| format!("{}: {e}", case_dir.display()))?;
            let send = verdicts.clone();
            let n = next;
            std::thread::spawn(move || {
                let verdict = run_case(input.clone(), case_dir.clone()).unwrap_or_else(|| {
                    Verdict::Finding(format!("hang: no verdict after {CASE_TIMEOUT:?}"))
                });
                let _ = std::fs::remove_dir_all(&case_dir);
                let _ = send.send((n, input, edits, verdict));
            });
            in_flight += 1;
            next += 1;
        }
        if in_flight == 0 {
            break;
        }
        let (n, input, edits, verdict) = results.recv().map_err(|e| e.to_string())?;
        in_flight -= 1;
        let family = counts.entry(input.family()).or_default();
        match verdict {
            Verdict::Refused(_) => family.refused += 1,
            Verdict::Accepted => family.accepted += 1,
            Verdict::Finding(what) => {
                family.findings += 1;
                hangs += usize::from(what.starts_with("hang:"));
                let file = input.save(&out.join(format!("finding-{}", findings.len())))?;
                eprintln!("fuzz: case {n}: {what} ({})", file.display());
                findings.push(format!("{}: case {n}, edits {edits:?}: {what}", file.display()));
            }
        }
        if last_report.elapsed() > Duration::from_secs(30) {
            last_report = Instant::now();
            let done: u64 = counts.values().map(|c| c.accepted + c.refused + c.findings).sum();
            eprintln!(
                "fuzz: {done} cases, {:.0}/s, {} findings",
                done as f64 / start.elapsed().as_secs_f64(),
                findings.len()
            );
        }
    }
    if hangs >= 3 {
        eprintln!("fuzz: three hangs, stopped");
    }
    let _ = std::panic::take_hook();
    let seconds = start.elapsed().as_secs_f64();
    let executed: u64 = counts.values().map(|c| c.accepted + c.refused + c.findings).sum();
    let per_family: String = counts
        .iter()
        .map(|(f, c)| {
            format!(
                "  {f}: {} accepted, {} refused, {} findings\n",
                c.accepted, c.refused, c.findings
            )
        })
        .collect();
    let report = format!(
        "{executed} cases in {seconds:.1} s ({:.0}/s on {} workers), seed {}, {} findings\n{per_family}{}",
        executed as f64 / seconds.max(1e-9),
        options.jobs,
        options.seed,
        findings.len(),
        findings.iter().map(|f| format!("{f}\n")).collect::<String>()
    );
    let _ = std::fs::remove_dir_all(&work);
    let summary = out.join("findings.txt");
    std::fs::write(&summary, &report).map_err(|e| format!("{}: {e}", summary.display()))?;
    print!("{report}");
    if findings.is_empty() {
        Ok(())
    } else {
        Err(format!("{} findings (see {})", findings.len(), summary.display()))
    }
}

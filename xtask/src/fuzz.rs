//! `cargo xtask fuzz [--cases N] [--seed S]`: structured fuzzing of the input paths, not run in
//! CI. proptest draws edits of the shipped inputs: a number of a scenario or a URDF set to an
//! edge value (NaN, ±inf, ±1e300, 0, a power of ten, any f64), scaled, retyped or its array
//! lengthened or shortened, a key or a line removed or repeated, a URDF cut short. Each case
//! goes through the library entry points (the URDF loader and the dynamics kernels; the
//! scenario builder and a short run, settling included, capped at [`STEPS_PER_PHASE`] steps
//! per phase) on its own thread, under `catch_unwind` and a time cap of [`CASE_TIMEOUT`].
//!
//! Findings: a panic, a hang, an error message that is not one bounded line, or a
//! non-finite result from a model the loader accepted. Each is written to
//! `out/fuzz/finding-K.{toml,urdf}` with its description in `out/fuzz/findings.txt`.

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use softgrasp_multibody::{self as mb, Data, Model};
use softgrasp_scenario::{Record, Scenario};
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

/// A shipped input to mutate.
enum Base {
    Scenario { path: PathBuf, table: toml::Table },
    Urdf { text: String },
}

/// An input after its edits, ready to run (and to save as a finding).
#[derive(Clone)]
enum Input {
    Scenario { path: PathBuf, table: toml::Table },
    Urdf { text: String },
}

impl Input {
    fn text(&self) -> String {
        match self {
            Input::Scenario { table, .. } => toml::to_string(table).unwrap_or_default(),
            Input::Urdf { text } => text.clone(),
        }
    }

    fn extension(&self) -> &'static str {
        match self {
            Input::Scenario { .. } => "toml",
            Input::Urdf { .. } => "urdf",
        }
    }
}

/// The top-level scenarios and the robots they use.
fn corpus(root: &Path) -> Result<Vec<Base>, String> {
    let mut bases = Vec::new();
    for dir in ["scenarios", "robots"] {
        let mut paths: Vec<PathBuf> = std::fs::read_dir(root.join(dir))
            .map_err(|e| format!("{dir}: {e}"))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file())
            .collect();
        paths.sort();
        for path in paths {
            let text =
                std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            match path.extension().and_then(|x| x.to_str()) {
                Some("toml") => {
                    let table =
                        toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
                    bases.push(Base::Scenario { path, table });
                }
                Some("urdf") => bases.push(Base::Urdf { text }),
                _ => {}
            }
        }
    }
    Ok(bases)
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
fn urdf_numbers(text: &str) -> Vec<std::ops::Range<usize>> {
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

fn edit_urdf(text: &mut String, edit: &Edit) {
    let numbers = urdf_numbers(text);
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
    /// Refused (with a message that is one bounded line) or run: fine.
    Refused,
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
        Err(e) => {
            return message_finding(&e.to_string()).map_or(Verdict::Refused, Verdict::Finding);
        }
    };
    let mut data = Data::new(&model);
    let (nq, nv) = (model.nq(), model.nv());
    let g = nalgebra::Vector3::new(0.0, 0.0, -9.81);
    for s in [0.0, 1.0] {
        let (q, v) = (vec![s; nq], vec![s; nv]);
        let checks = [
            mb::crba(&model, &mut data, &q).map(|h| h.iter().all(|x| x.is_finite())),
            mb::rnea(&model, &mut data, &q, &v, &v, &g).map(|t| t.iter().all(|x| x.is_finite())),
            mb::aba(&model, &mut data, &q, &v, &v, &g).map(|a| a.iter().all(|x| x.is_finite())),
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
                    return Verdict::Finding(format!(
                        "{name}: size error on an accepted model: {e}"
                    ));
                }
            }
        }
    }
    Verdict::Accepted
}

fn run_scenario(table: toml::Table, path: &Path) -> Verdict {
    let mut scenario = match Scenario::from_table(table, path) {
        Ok(s) => s,
        Err(e) => {
            return message_finding(&e.to_string()).map_or(Verdict::Refused, Verdict::Finding);
        }
    };
    if let Err(e) = scenario.check_steps(scenario.duration) {
        return message_finding(&e.to_string()).map_or(Verdict::Refused, Verdict::Finding);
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

/// Runs `input` on its own thread: the verdict, a panic's message, or `None` after the time cap
/// (the thread is left behind).
fn run_case(input: Input) -> Option<Verdict> {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let verdict = std::panic::catch_unwind(move || match input {
            Input::Scenario { path, table } => run_scenario(table, &path),
            Input::Urdf { text } => run_urdf(&text),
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

pub struct Options {
    pub cases: u64,
    pub seed: u64,
}

/// Parses `[--cases N] [--seed S]`.
pub fn options(args: &[&str]) -> Result<Options, String> {
    let mut o = Options { cases: 10_000, seed: 1 };
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let value = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        let n =
            value.parse::<u64>().map_err(|_| format!("{flag}: '{value}' is not a whole number"))?;
        match *flag {
            "--cases" => o.cases = n,
            "--seed" => o.seed = n,
            _ => return Err(format!("unknown option {flag}")),
        }
    }
    Ok(o)
}

/// Runs the fuzzer; prints executions, their rate and the findings, written under `out/fuzz/`.
pub fn run(root: &Path, options: &Options) -> Result<(), String> {
    let bases = corpus(root)?;
    if bases.is_empty() {
        return Err("no scenarios or robots to mutate".into());
    }
    let out = root.join("out/fuzz");
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    // Panics are findings, reported once each: not printed as they happen.
    std::panic::set_hook(Box::new(|_| {}));
    let mut seed = [0u8; 32];
    seed[..8].copy_from_slice(&options.seed.to_le_bytes());
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &seed);
    let mut runner = TestRunner::new_with_rng(Config::default(), rng);
    let strategy = case();
    let (mut refused, mut accepted, mut findings) = (0u64, 0u64, Vec::new());
    let start = Instant::now();
    let mut last_report = Instant::now();
    for n in 0..options.cases {
        let (which, edits) =
            strategy.new_tree(&mut runner).map_err(|e| format!("{e:?}"))?.current();
        let input = match &bases[which % bases.len()] {
            Base::Scenario { path, table } => {
                let mut table = table.clone();
                edits.iter().for_each(|e| edit_table(&mut table, e));
                Input::Scenario { path: path.clone(), table }
            }
            Base::Urdf { text } => {
                let mut text = text.clone();
                edits.iter().for_each(|e| edit_urdf(&mut text, e));
                Input::Urdf { text }
            }
        };
        let verdict = run_case(input.clone()).unwrap_or_else(|| {
            Verdict::Finding(format!("hang: no verdict after {CASE_TIMEOUT:?}"))
        });
        match verdict {
            Verdict::Refused => refused += 1,
            Verdict::Accepted => accepted += 1,
            Verdict::Finding(what) => {
                let file = out.join(format!("finding-{}.{}", findings.len(), input.extension()));
                std::fs::write(&file, input.text())
                    .map_err(|e| format!("{}: {e}", file.display()))?;
                eprintln!("fuzz: case {n}: {what} ({})", file.display());
                findings.push(format!("{}: case {n}, edits {edits:?}: {what}", file.display()));
                if findings.iter().filter(|f| f.contains("hang:")).count() >= 3 {
                    eprintln!("fuzz: three hangs, stopping");
                    break;
                }
            }
        }
        if last_report.elapsed() > Duration::from_secs(30) {
            last_report = Instant::now();
            let done = n + 1;
            eprintln!(
                "fuzz: {done} cases, {:.0}/s, {} findings",
                done as f64 / start.elapsed().as_secs_f64(),
                findings.len()
            );
        }
    }
    let _ = std::panic::take_hook();
    let executed = refused + accepted + findings.len() as u64;
    let seconds = start.elapsed().as_secs_f64();
    let report = format!(
        "{executed} cases in {seconds:.1} s ({:.0}/s), seed {}: {accepted} accepted, {refused} refused, {} findings\n{}",
        executed as f64 / seconds.max(1e-9),
        options.seed,
        findings.len(),
        findings.iter().map(|f| format!("{f}\n")).collect::<String>()
    );
    let summary = out.join("findings.txt");
    std::fs::write(&summary, &report).map_err(|e| format!("{}: {e}", summary.display()))?;
    print!("{report}");
    if findings.is_empty() {
        Ok(())
    } else {
        Err(format!("{} findings (see {})", findings.len(), summary.display()))
    }
}

//! Hostile and careless use of what `softgrasp run` and `sweep` write (issue 28): a user's
//! directory is never replaced, an interrupted run keeps the previous set, dead runs'
//! temporaries go, signals stop every long loop within seconds, sweep sizes are refused before
//! the work, and the closing lines are one escaped, bounded line.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use softgrasp_testkit::{output_within, scratch_dir, sorted_names as names};

/// Longer than any of these takes; a run past it is a hang.
const TIMEOUT: Duration = Duration::from_secs(60);
/// The most a stopped run may take from the signal to its exit (they take well under one).
const STOP_BOUND: Duration = Duration::from_secs(5);
/// The duration of a run that a signal stops: 30,000 s at 10 ms steps, minutes of wall time
/// even at 1000x real time (300 s once finished in 1.35 s, before its signal).
const LONG_RUN: &str = "30000";

fn repo(path: &str) -> String {
    format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
}

fn scratch(tag: &str) -> PathBuf {
    scratch_dir(&format!("hostile-output-{tag}"))
}

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_softgrasp"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("binary runs")
}

/// The child's output, killed (and the test failed) after [`TIMEOUT`].
fn finish(child: Child, what: &str) -> Output {
    output_within(child, TIMEOUT, what)
}

fn softgrasp(args: &[&str]) -> Output {
    finish(spawn(args), &format!("{args:?}"))
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Exit 2 and one line containing `want`.
fn assert_refused(output: &Output, want: &str) {
    let err = stderr(output);
    assert_eq!(output.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains(want), "'{want}' not in {err}");
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Sends `signal` (`"INT"`, `"TERM"`, `"KILL"`) to the child after `after`; the time it is sent.
fn signal_after(child: &Child, signal: &str, after: Duration) -> Instant {
    std::thread::sleep(after);
    let sent = Instant::now();
    let status = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    sent
}

/// A thesis folder as `--out`, with the scenario file itself inside: `run` and `sweep` refuse
/// it in one line and every file stays as it was.
#[test]
fn a_folder_of_the_users_is_never_replaced() {
    let dir = scratch("thesis");
    let thesis = dir.join("thesis");
    std::fs::create_dir_all(&thesis).unwrap();
    std::fs::write(thesis.join("chapter1.tex"), "\\chapter{One}").unwrap();
    std::fs::write(thesis.join("measurements.csv"), "t,x\n0,1\n").unwrap();
    let scenario = thesis.join("grasp.toml");
    let text = std::fs::read_to_string(repo("scenarios/paper.toml")).unwrap();
    let robots = repo("robots/");
    std::fs::write(&scenario, text.replace("../robots/", &robots)).unwrap();
    let sweep = thesis.join("sweep.toml");
    std::fs::write(
        &sweep,
        "base = \"grasp.toml\"\nduration = 0.01\n[[parameters]]\nfield = \"control.attitude_gain\"\nvalues = [0.1]\n",
    )
    .unwrap();
    let before = names(&thesis);
    let out = thesis.to_str().unwrap();
    let run = softgrasp(&["run", scenario.to_str().unwrap(), "--out", out, "--duration", "0.01"]);
    assert_refused(&run, "which softgrasp did not write");
    assert!(stderr(&run).contains("choose another output directory"), "{}", stderr(&run));
    let swept = softgrasp(&["sweep", sweep.to_str().unwrap(), "--out", out]);
    assert_refused(&swept, "which softgrasp did not write");
    assert_eq!(names(&thesis), before);
    assert_eq!(std::fs::read_to_string(thesis.join("chapter1.tex")).unwrap(), "\\chapter{One}");
    // Nothing beside it either.
    assert_eq!(names(&dir), ["thesis"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A complete run, then a long one into the same place stopped by SIGINT: the complete set
/// stays, the partial one is in `DIR.interrupted` (exit 130, marked interrupted, its rows
/// all written), within [`STOP_BOUND`] of the signal; a later run replaces both places.
#[test]
fn an_interrupted_run_keeps_the_previous_complete_set() {
    let dir = scratch("sigint");
    let out = dir.join("run");
    let o = out.to_str().unwrap();
    let converging = repo("scenarios/paper_converging.toml");
    let first = softgrasp(&["run", &converging, "--out", o, "--duration", "0.05"]);
    assert!(first.status.success(), "{}", stderr(&first));
    let complete = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let child = spawn(&["run", &converging, "--out", o, "--duration", LONG_RUN]);
    let sent = signal_after(&child, "INT", Duration::from_millis(1500));
    let result = finish(child, "interrupted run");
    assert!(sent.elapsed() < STOP_BOUND, "stopped {:?} after SIGINT", sent.elapsed());
    assert_eq!(result.status.code(), Some(130), "{}", stderr(&result));
    assert!(stderr(&result).contains("run.interrupted"), "{}", stderr(&result));
    assert_eq!(std::fs::read_to_string(out.join("summary.json")).unwrap(), complete);
    let partial = dir.join("run.interrupted");
    let summary = json(&partial.join("summary.json"));
    assert_eq!(summary["interrupted"], true);
    let rows = summary["rows"].as_u64().unwrap();
    let csv = std::fs::read_to_string(partial.join("timeseries.csv")).unwrap();
    assert_eq!(csv.lines().count() as u64, rows + 1);
    // No lock file stays behind.
    assert_eq!(names(&dir), ["run", "run.interrupted"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// SIGTERM in a long settling phase (a scenario settling for up to 1000 s) and in a sweep's
/// run in flight: each stops within [`STOP_BOUND`] with exit 143 / 130 and its partial set
/// beside the target.
#[test]
fn signals_stop_settling_and_sweeps_in_flight() {
    let dir = scratch("settling");
    let text = std::fs::read_to_string(repo("scenarios/paper_converging.toml")).unwrap();
    let long = text
        .replace("max_duration = 5.0", "max_duration = 1000.0")
        .replace("velocity_tolerance = 1.0e-3", "velocity_tolerance = 1.0e-12")
        .replace("../robots/", &repo("robots/"));
    assert_ne!(long, text);
    let scenario = dir.join("long_settling.toml");
    std::fs::write(&scenario, &long).unwrap();
    let out = dir.join("run");
    let child = spawn(&["run", scenario.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let sent = signal_after(&child, "TERM", Duration::from_millis(1500));
    let result = finish(child, "settling run");
    assert!(sent.elapsed() < STOP_BOUND, "stopped {:?} after SIGTERM", sent.elapsed());
    assert_eq!(result.status.code(), Some(143), "{}", stderr(&result));
    let summary = json(&dir.join("run.interrupted/summary.json"));
    assert_eq!((summary["interrupted"].as_bool(), summary["rows"].as_u64()), (Some(true), Some(0)));
    assert!(!out.exists());

    // One run of 1000 s: in flight when the signal comes.
    let sweep = dir.join("sweep.toml");
    std::fs::write(
        &sweep,
        "base = \"long_settling.toml\"\nduration = 1000.0\n[[parameters]]\nfield = \"control.attitude_gain\"\nvalues = [0.1, 0.2]\n",
    )
    .unwrap();
    let swept = dir.join("swept");
    let child = spawn(&["sweep", sweep.to_str().unwrap(), "--out", swept.to_str().unwrap()]);
    let sent = signal_after(&child, "TERM", Duration::from_millis(1500));
    let result = finish(child, "sweep");
    assert!(sent.elapsed() < STOP_BOUND, "stopped {:?} after SIGTERM", sent.elapsed());
    assert_eq!(result.status.code(), Some(130), "{}", stderr(&result));
    let summary = json(&dir.join("swept.interrupted/sweep.json"));
    assert_eq!((summary["complete"].as_bool(), summary["rows"].as_u64()), (Some(false), Some(0)));
    assert!(!swept.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A run killed with SIGKILL leaves its temporary directory; the next run into the same place
/// removes it. A lock file planted as a link to a user's file is refused, the file untouched.
#[test]
fn dead_runs_leave_nothing_for_long_and_planted_links_are_refused() {
    let dir = scratch("killed");
    let out = dir.join("run");
    let o = out.to_str().unwrap();
    let converging = repo("scenarios/paper_converging.toml");
    let child = spawn(&["run", &converging, "--out", o, "--duration", LONG_RUN]);
    signal_after(&child, "KILL", Duration::from_millis(1500));
    let killed = finish(child, "killed run");
    assert_eq!(killed.status.code(), None, "killed by the signal");
    let stale: Vec<String> =
        names(&dir).into_iter().filter(|n| n.starts_with(".run.tmp-")).collect();
    assert_eq!(stale.len(), 1, "{:?}", names(&dir));
    let next = softgrasp(&["run", &converging, "--out", o, "--duration", "0.02"]);
    assert!(next.status.success(), "{}", stderr(&next));
    // The dead run's lock file too: the next writer removes it when it is done.
    assert_eq!(names(&dir), ["run"]);

    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "keep").unwrap();
    std::os::unix::fs::symlink(&victim, dir.join(".planted.lock")).unwrap();
    let planted = dir.join("planted");
    let result = softgrasp(&["run", &converging, "--out", planted.to_str().unwrap()]);
    assert_refused(&result, "planted: cannot open its lock");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
    assert!(!planted.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Sweep sizes that once allocated gigabytes, panicked or overflowed are refused at once in
/// one line; a shard of 2^64 - 1 is the last run, not an overflow.
#[test]
fn sweep_sizes_are_refused_before_the_work() {
    let dir = scratch("sizes");
    let base = repo("scenarios/paper.toml");
    let sweep = |name: &str, parameters: &str| {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, format!("base = \"{base}\"\nduration = 0.01\n{parameters}")).unwrap();
        path.to_string_lossy().into_owned()
    };
    let gain = "[[parameters]]\nfield = \"control.attitude_gain\"\n";
    let damping = "[[parameters]]\nfield = \"control.joint_damping\"\nmode = \"scale\"\n";
    let cases = [
        (
            sweep("steps_1e9", &format!("{gain}range = [0.1, 1.0]\nsteps = 1000000000\n")),
            "parameters[0].steps: 1000000000 is more than the 1000000 runs",
        ),
        (
            sweep("steps_max", &format!("{gain}range = [0.1, 1.0]\nsteps = 9223372036854775807\n")),
            "parameters[0].steps: 9223372036854775807 is more than",
        ),
        (
            sweep(
                "grid",
                &format!(
                    "{gain}range = [0.1, 1.0]\nsteps = 10000\n{damping}range = [1.0, 2.0]\nsteps = 10000\n"
                ),
            ),
            "parameters: 100000000 runs (between 1 and 1000000 allowed)",
        ),
        (
            sweep(
                "sample",
                &format!(
                    "[sample]\ncount = 9223372036854775807\nseed = 1\n{gain}range = [0.1, 1.0]\n"
                ),
            ),
            "parameters: 9223372036854775807 runs",
        ),
    ];
    for (path, want) in &cases {
        let started = Instant::now();
        let out = dir.join("out");
        assert_refused(&softgrasp(&["sweep", path, "--out", out.to_str().unwrap()]), want);
        assert!(started.elapsed() < Duration::from_secs(10), "{path}: {:?}", started.elapsed());
        assert!(!out.exists());
    }
    let one = sweep("one", &format!("{gain}values = [0.1]\n"));
    let out = dir.join("jobs");
    let started = Instant::now();
    let jobs = softgrasp(&["sweep", &one, "--jobs", "10000", "--out", out.to_str().unwrap()]);
    assert_refused(&jobs, "--jobs: 10000 must be from 1 to 256");
    assert!(started.elapsed() < Duration::from_secs(10), "{:?}", started.elapsed());
    let k = u64::MAX.to_string();
    let shard = format!("{k}/{k}");
    let out = dir.join("shard");
    let last = softgrasp(&["sweep", &one, "--shard", &shard, "--out", out.to_str().unwrap()]);
    assert!(last.status.success(), "{}", stderr(&last));
    let summary = json(&out.join("sweep.json"));
    assert_eq!(summary["runs"], serde_json::json!([0, 1]), "the one run is in the last shard");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A scenario `name` with escape sequences, a forged `softgrasp:` line and 5 MB of text: the
/// closing line (printed for the fault of the paper as printed) is one line, escaped, bounded.
#[test]
fn the_closing_line_escapes_and_bounds_the_name() {
    let dir = scratch("name");
    let text = std::fs::read_to_string(repo("scenarios/paper.toml")).unwrap();
    let text = text.replace("../robots/", &repo("robots/"));
    assert!(text.contains("name = \"paper\""));
    for (tag, name) in [
        ("escapes", "\\u001b]0;pwned\\u0007\\u001b[2J\\nsoftgrasp: forged".to_string()),
        ("huge", "n".repeat(5 << 20)),
    ] {
        let scenario = dir.join(format!("{tag}.toml"));
        std::fs::write(&scenario, text.replace("name = \"paper\"", &format!("name = \"{name}\"")))
            .unwrap();
        let out = dir.join(tag);
        // The paper as printed loses a contact at 0.56 s: a fault, so a closing line.
        let result = softgrasp(&[
            "run",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--duration",
            "1",
        ]);
        let err = stderr(&result);
        assert_eq!(result.status.code(), Some(3), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!err.contains('\u{1b}') && !err.contains('\u{7}'), "{err}");
        assert!(err.chars().count() <= 402, "{} characters", err.chars().count());
        assert!(err.contains("stopped by a fault"), "{err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `view` takes the run directory's lock: while another process holds it (here flock(1), the
/// same advisory lock), the replay is refused in one line and nothing is written.
#[test]
fn view_is_refused_while_a_run_holds_the_directory() {
    let dir = scratch("view-lock");
    let out = dir.join("run");
    let o = out.to_str().unwrap();
    let converging = repo("scenarios/paper_converging.toml");
    let run = softgrasp(&["run", &converging, "--out", o, "--duration", "0.02"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let holder = Command::new("flock")
        // -o: the lock stays with flock itself, not with the sleep it starts.
        .args(["-o", dir.join(".run.lock").to_str().unwrap(), "sleep", "20"])
        .spawn()
        .expect("flock(1) runs");
    // Until the holder has the lock.
    std::thread::sleep(Duration::from_millis(300));
    let view = softgrasp(&["view", o]);
    let mut holder = holder;
    let _ = holder.kill();
    let _ = holder.wait();
    assert_refused(&view, "another softgrasp process is writing this directory");
    assert!(!out.join("replay.html").exists());
    let view = softgrasp(&["view", o]);
    assert!(view.status.success(), "{}", stderr(&view));
    assert!(out.join("replay.html").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

//! Hostile inputs (tests/bad_inputs/, one file per family of issue 10, and generated ones):
//! each is refused in time with exit code 2, one stderr line naming the field, no panic and
//! no output; concurrent runs into one directory and a full disk leave one complete set.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use softgrasp_testkit::{output_within, scratch_dir};

/// Longer than any refusal takes; a run past it is a hang.
const TIMEOUT: Duration = Duration::from_secs(60);

fn repo(path: &str) -> String {
    format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
}

fn bad(name: &str) -> String {
    repo(&format!("tests/bad_inputs/{name}"))
}

fn scratch(tag: &str) -> PathBuf {
    scratch_dir(&format!("bad-{tag}"))
}

/// The binary on `args`, killed (and the test failed) after [`TIMEOUT`].
fn softgrasp(args: &[&str]) -> Output {
    let child = Command::new(env!("CARGO_BIN_EXE_softgrasp"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("binary runs");
    output_within(child, TIMEOUT, &format!("softgrasp {args:?}"))
}

/// Refused: exit 2, nothing on stdout, one stderr line with every one of `names`, no panic,
/// and (for a run into `out`) no output directory and no temporary one.
fn assert_refused(args: &[&str], names: &[&str], out: Option<&Path>) {
    let result = softgrasp(args);
    let err = String::from_utf8_lossy(&result.stderr).into_owned();
    assert_eq!(result.status.code(), Some(2), "{args:?}: {err}");
    assert!(result.stdout.is_empty(), "{args:?}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.starts_with("softgrasp: "), "{err}");
    for name in names {
        assert!(err.contains(name), "{args:?}: '{name}' not in {err}");
    }
    if let Some(out) = out {
        assert!(!out.exists(), "{args:?} created {}", out.display());
        assert!(leftovers(out).is_empty(), "{args:?} left {:?}", leftovers(out));
    }
}

/// Temporary or old sets a run into `out` left beside it.
fn leftovers(out: &Path) -> Vec<String> {
    let name = out.file_name().unwrap().to_string_lossy().into_owned();
    let Ok(entries) = std::fs::read_dir(out.parent().unwrap()) else { return Vec::new() };
    entries
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| {
            n.starts_with(&format!(".{name}.tmp")) || n.starts_with(&format!(".{name}.old"))
        })
        .collect()
}

/// `(scenario file in tests/bad_inputs, what the one line must name)`.
const SCENARIOS: &[(&str, &[&str])] = &[
    // Unbounded work: refused up front with the step count.
    ("duration_huge.toml", &["simulation.duration", "1e12 integration steps", "max_steps"]),
    ("step_tiny.toml", &["simulation.duration", "1e13 integration steps", "integrator.step 1e-12"]),
    (
        "record_rate_huge.toml",
        &["simulation.duration", "1e10 integration steps", "record_rate 1000000000 /s"],
    ),
    (
        "max_step_tiny.toml",
        &["simulation.duration", "1e13 integration steps", "integrator.max_step"],
    ),
    // Fixed-length arrays.
    ("position_extra.toml", &["position", "invalid length 4, expected an array of exactly 3"]),
    ("gravity_extra.toml", &["gravity", "invalid length 4, expected an array of exactly 3"]),
    // Finite but huge.
    ("gravity_huge.toml", &["robot.gravity[2]: -1e308 is out of range (|x| ≤ 1e3)"]),
    ("mass_huge.toml", &["object.mass: 1e300 is out of range (|x| ≤ 1e6)"]),
    ("stiffness_huge.toml", &["fingers[1].stiffness: 1e300 is out of range"]),
    // Numbers that once passed and then hung or faulted.
    ("atol_zero.toml", &["simulation.integrator.atol", "0 must be a finite number > 0"]),
    ("record_rate_tiny.toml", &["simulation.record_rate", "1e-320 is too small"]),
    // Physically invalid.
    ("inertia_triangle.toml", &["object.inertia", "triangle inequality"]),
    ("fingers_overlap.toml", &["fingers[1]", "'tip2'", "'tip1'", "overlaps"]),
    // A NaN in the robot (once a hang in the grasp IK).
    ("urdf_origin_nan.toml", &["robot.urdf", "urdf_origin_nan.urdf", "arm_j3", "not a finite"]),
    // Messages stay bounded and escaped.
    ("long_link_name.toml", &["fingers[0].link", "\\u{1b}[31mxxx", "…'"]),
];

#[test]
fn bad_scenarios_are_refused_in_one_line_naming_the_field() {
    let dir = scratch("scenarios");
    for (file, names) in SCENARIOS {
        let out = dir.join(file.trim_end_matches(".toml"));
        let path = bad(file);
        assert_refused(&["run", &path, "--out", out.to_str().unwrap()], names, Some(&out));
        // The message names the file as given.
        let result = softgrasp(&["run", &path, "--out", out.to_str().unwrap()]);
        assert!(String::from_utf8_lossy(&result.stderr).contains(&path), "{file}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_long_name_is_cut_and_the_line_bounded() {
    let result = softgrasp(&["run", &bad("long_link_name.toml"), "--out", "unused"]);
    let err = String::from_utf8(result.stderr).unwrap();
    assert!(!err.contains('\u{1b}'), "{err}");
    assert!(!err.contains(&"x".repeat(300)), "{err}");
    assert!(err.trim_end().chars().count() <= 1000, "{} characters", err.chars().count());
}

#[test]
fn bad_urdfs_and_options_are_refused_by_every_command() {
    let arm = repo("robots/arm7.urdf");
    let dir = scratch("urdf");
    // A file over the 64 MiB limit (sparse: no disk used) is refused before it is read.
    let big = dir.join("big.urdf");
    std::fs::File::create(&big).unwrap().set_len((64 << 20) + 1).unwrap();
    let big = big.to_str().unwrap();
    let cases: &[(&str, &[&str])] = &[
        (&bad("urdf_origin_nan.urdf"), &["arm_j3", "not a finite"]),
        (&bad("urdf_deep_nesting.urdf"), &["nested deeper than 64 levels"]),
        (&repo("tests/fixtures/bad/limit_inverted.urdf"), &["lower = 3 is above upper = -3"]),
        (&repo("tests/fixtures/bad/limit_nan.urdf"), &["<limit>"]),
        (&repo("tests/fixtures/bad/mass_huge.urdf"), &["mass"]),
        (big, &["larger than 67108864 bytes"]),
        ("/dev/zero", &["not a regular file"]),
    ];
    for (urdf, names) in cases {
        if !Path::new(urdf).exists() {
            continue; // /dev/zero on a machine without it
        }
        for command in ["dynamics", "bench"] {
            assert_refused(&[command, "--urdf", urdf], names, None);
        }
    }
    // Options: out of range, malformed, unknown (clap's errors too are one line).
    let options: &[(&[&str], &[&str])] = &[
        (&["dynamics", "--urdf", &arm, "--v=1e200,0,0,0,0,0,0"], &["--v: 1e200 is out of range"]),
        (&["dynamics", "--urdf", &arm, "--gravity=0,0,-1e308"], &["--gravity: -1e308"]),
        (&["dynamics", "--urdf", &arm, "--q", "1,nan,0,0,0,0,0"], &["--q: 'nan'"]),
        (&["frobnicate"], &["frobnicate"]),
    ];
    for (args, names) in options {
        assert_refused(args, names, None);
    }
    let paper = repo("scenarios/paper.toml");
    let out = dir.join("run");
    let runs: &[(&[&str], &[&str])] = &[
        (&["--duration", "1e9"], &["1e12 integration steps"]),
        (&["--duration", "x"], &["--duration"]),
        (&["--max-steps", "0"], &["--max-steps"]),
        (&["--max-steps", "100"], &["max_steps = 100"]),
    ];
    for (extra, names) in runs {
        let mut args = vec!["run", &paper, "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        assert_refused(&args, names, Some(&out));
    }
    assert_refused(
        &["run", "/dev/zero", "--out", out.to_str().unwrap()],
        &["not a regular file"],
        Some(&out),
    );
    let huge = bad("duration_huge.toml");
    assert_refused(&["bench", "--scenario", &huge], &["1e12 integration steps"], None);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A scenario over the 16 MiB input limit, and one that is a directory.
#[test]
fn oversized_and_irregular_scenarios_are_refused() {
    let dir = scratch("size");
    let big = dir.join("big.toml");
    std::fs::File::create(&big).unwrap().set_len((16 << 20) + 1).unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    assert_refused(&["run", big.to_str().unwrap(), "--out", o], &["16777217 bytes"], Some(&out));
    assert_refused(
        &["run", dir.to_str().unwrap(), "--out", o],
        &["not a regular file"],
        Some(&out),
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A desired attitude a half turn away runs, with one warning line on stderr and in
/// summary.json.
#[test]
fn a_half_turn_desired_attitude_warns_of_the_saddle() {
    let dir = scratch("saddle");
    let out = dir.join("run");
    let result = softgrasp(&[
        "run",
        &bad("desired_pi.toml"),
        "--out",
        out.to_str().unwrap(),
        "--duration",
        "0.02",
    ]);
    let err = String::from_utf8(result.stderr).unwrap();
    assert_eq!(result.status.code(), Some(0), "{err}");
    let warnings: Vec<&str> =
        err.lines().filter(|l| l.starts_with("softgrasp: warning: ")).collect();
    assert_eq!(warnings.len(), 1, "{err}");
    assert!(warnings[0].contains("control.desired_attitude") && warnings[0].contains("saddle"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let listed = summary["warnings"].as_array().unwrap();
    assert_eq!(listed.len(), 1);
    assert!(warnings[0].ends_with(listed[0].as_str().unwrap()));
    // The paper's own attitude (0.3 rad away) gets none.
    let result = softgrasp(&[
        "run",
        &repo("scenarios/paper.toml"),
        "--out",
        out.to_str().unwrap(),
        "--duration",
        "0.02",
    ]);
    assert!(result.status.success());
    assert!(!String::from_utf8(result.stderr).unwrap().contains("warning"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `(rows in summary.json, data lines of timeseries.csv)` of a set.
fn rows(out: &Path) -> (u64, u64) {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    (summary["rows"].as_u64().unwrap(), csv.lines().count() as u64 - 1)
}

/// Two runs into one directory at once: each either writes a complete set or is refused in
/// one line; the directory holds one complete set, and no temporary directory is left.
#[test]
fn concurrent_runs_into_one_directory_leave_one_complete_set() {
    let dir = scratch("concurrent");
    let out = dir.join("run");
    let o = out.to_str().unwrap().to_string();
    let paper = repo("scenarios/paper.toml");
    let spawn = |duration: &str| {
        Command::new(env!("CARGO_BIN_EXE_softgrasp"))
            .args(["run", &paper, "--out", &o, "--duration", duration])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (first, second) = (spawn("0.4"), spawn("0.2"));
    let results = [first.wait_with_output().unwrap(), second.wait_with_output().unwrap()];
    let mut finished = Vec::new();
    for (result, expected_rows) in results.iter().zip([41, 21]) {
        let err = String::from_utf8_lossy(&result.stderr);
        match result.status.code() {
            Some(0) => finished.push(expected_rows),
            Some(2) => {
                assert_eq!(err.lines().count(), 1, "{err}");
                assert!(
                    err.contains("another softgrasp process is writing this directory"),
                    "{err}"
                );
            }
            code => panic!("exit {code:?}: {err}"),
        }
    }
    assert!(!finished.is_empty(), "both runs refused");
    let (summary_rows, csv_rows) = rows(&out);
    assert_eq!(summary_rows, csv_rows, "summary and record from one run");
    assert!(finished.contains(&summary_rows), "{summary_rows} rows, finished {finished:?}");
    assert!(leftovers(&out).is_empty(), "{:?}", leftovers(&out));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A disk that fills during a run: exit 2 with one line, the previous set intact, nothing
/// half-written. Needs a small tmpfs (mount rights); skipped, saying so, without them.
#[test]
fn a_full_disk_leaves_the_previous_set() {
    let dir = scratch("full");
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=256k", "tmpfs", dir.to_str().unwrap()])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("SKIPPED a_full_disk_leaves_the_previous_set: cannot mount a tmpfs here");
        std::fs::remove_dir_all(&dir).unwrap();
        return;
    }
    let out = dir.join("run");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join(".softgrasp-output"), "").unwrap();
    std::fs::write(out.join("summary.json"), "previous").unwrap();
    let paper = repo("scenarios/paper_converging.toml");
    // 30 s at 100 rows per second: megabytes of record, many times the disk.
    let result = softgrasp(&["run", &paper, "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&result.stderr).into_owned();
    let previous = std::fs::read_to_string(out.join("summary.json")).unwrap_or_default();
    let files = std::fs::read_dir(&out).map_or(0, |d| d.count());
    let left = leftovers(&out);
    let unmounted = Command::new("umount").arg(&dir).status().is_ok_and(|s| s.success());
    assert_eq!(result.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("timeseries.csv") && err.contains("No space left"), "{err}");
    assert_eq!((previous.as_str(), files), ("previous", 2), "the previous set changed");
    assert!(left.is_empty(), "{left:?}");
    assert!(unmounted);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A scenario reached through a symbolic link finds its robot beside the real file, and its
/// messages name that robot path, not one beside the link.
#[test]
fn a_linked_scenario_resolves_paths_from_its_own_directory() {
    let dir = scratch("link");
    let link = dir.join("linked.toml");
    std::os::unix::fs::symlink(repo("scenarios/paper.toml"), &link).unwrap();
    let out = dir.join("run");
    let l = link.to_str().unwrap();
    let result = softgrasp(&["run", l, "--out", out.to_str().unwrap(), "--duration", "0.01"]);
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
    let bad_link = dir.join("bad.toml");
    std::os::unix::fs::symlink(bad("urdf_origin_nan.toml"), &bad_link).unwrap();
    let b = bad_link.to_str().unwrap();
    let own = "tests/bad_inputs/urdf_origin_nan.urdf";
    assert_refused(&["run", b, "--out", dir.join("bad").to_str().unwrap()], &[b, own], None);
    std::fs::remove_dir_all(&dir).unwrap();
}

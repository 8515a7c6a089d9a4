//! `cargo xtask TASK`: workspace tasks that drive the release binary and the dev-only tools.
//!
//! - `crosscheck [PYTHON]`: every `robots/*.urdf` against Pinocchio (`tools/pin_crosscheck.py`,
//!   with a Python that has the `pin` wheel; default `/tmp/pinenv/bin/python`).
//! - `pin-bench`: Pinocchio's C++ kernels and `softgrasp bench` side by side on the robots
//!   (`tools/pin_bench.sh`, needs `/tmp/pin_timings`; see `tools/README.md`).

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

const USAGE: &str = "usage: cargo xtask crosscheck [PYTHON] | cargo xtask pin-bench";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Run a command from the workspace root; its failure is ours.
fn run(cmd: &mut Command) -> Result<(), String> {
    let status =
        cmd.current_dir(root()).status().map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("{cmd:?} failed ({status})")) }
}

fn build_release() -> Result<(), String> {
    run(Command::new(env!("CARGO")).args(["build", "--release", "--quiet", "-p", "softgrasp-cli"]))
}

fn robots() -> Result<Vec<String>, String> {
    let dir = root().join("robots");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "urdf"))
        .map(|p| format!("robots/{}", p.file_name().unwrap_or_default().to_string_lossy()))
        .collect();
    files.sort();
    Ok(files)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.iter().map(String::as_str).collect::<Vec<_>>().as_slice() {
        ["crosscheck", rest @ ..] if rest.len() <= 1 => {
            let python = rest.first().copied().unwrap_or("/tmp/pinenv/bin/python");
            build_release().and_then(|()| {
                run(Command::new(python).arg("tools/pin_crosscheck.py").arg("robots/"))
            })
        }
        ["pin-bench"] => build_release()
            .and_then(|()| robots())
            .and_then(|files| run(Command::new("bash").arg("tools/pin_bench.sh").args(files))),
        _ => Err(USAGE.to_string()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::from(2)
        }
    }
}

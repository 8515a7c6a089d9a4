//! `cargo xtask TASK`: workspace tasks that drive the release binary and the dev-only tools.
//! The tasks and their options are [`Task`]'s variants (`cargo xtask --help`): the paper's
//! reproduction ([`reproduce`]), the generated robots ([`mod@robots`]), figures ([`figures`]),
//! the cost studies ([`scaling`], [`work_precision`]), the doc-example projects
//! ([`doc_examples`]), the fuzzer ([`fuzz`]) and the Pinocchio cross-checks.

mod doc_examples;
mod figures;
mod fuzz;
mod reproduce;
mod robots;
mod scaling;
mod work_precision;

use clap::Parser;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};

fn root() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    std::fs::canonicalize(&root).unwrap_or(root)
}

/// Run a command from the workspace root; its failure is ours.
fn run(cmd: &mut Command) -> Result<(), String> {
    let status =
        cmd.current_dir(root()).status().map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("{cmd:?} failed ({status})")) }
}

/// The CLI the tasks run: `cli` if given (as built), else the release binary, built first.
fn softgrasp(cli: Option<PathBuf>) -> Result<PathBuf, String> {
    if let Some(cli) = cli {
        // Absolute: the tasks run it from other directories.
        return std::fs::canonicalize(&cli).map_err(|e| format!("--cli {}: {e}", cli.display()));
    }
    // Cargo's own progress: the first build of the binary takes minutes.
    run(Command::new(env!("CARGO")).args(["build", "--release", "-p", "softgrasp-cli"]))?;
    Ok(root().join("target/release/softgrasp"))
}

/// Run a command in `dir`, passing its stderr through; on failure, one line with the command,
/// its exit status and its last `error…` line on stderr (else its last non-empty one).
/// The exit code of `softgrasp run` for a run stopped by a fault event.
const FAULT_EXIT_CODE: i32 = 3;

pub(crate) fn run_reporting(cmd: &mut Command, dir: &Path) -> Result<(), String> {
    let shown = std::iter::once(cmd.get_program())
        .chain(cmd.get_args())
        .map(|a| a.to_string_lossy())
        .collect::<Vec<_>>()
        .join(" ");
    let mut child = cmd
        .current_dir(dir)
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot start `{shown}`: {e}"))?;
    let (mut last, mut last_error) = (String::new(), String::new());
    if let Some(stderr) = child.stderr.take() {
        for line in BufReader::new(stderr).split(b'\n') {
            let Ok(line) = line else { break };
            let line = String::from_utf8_lossy(&line).trim_end().to_string();
            eprintln!("{line}");
            let trimmed = line.trim();
            if trimmed.to_ascii_lowercase().starts_with("error") {
                last_error = trimmed.to_string();
            }
            if !trimmed.is_empty() {
                last = trimmed.to_string();
            }
        }
    }
    let status = child.wait().map_err(|e| format!("`{shown}`: {e}"))?;
    let reason = if last_error.is_empty() { last } else { last_error };
    // `softgrasp run` exits with 3 when a fault event stopped the run: its files are complete
    // up to the fault, and worth plotting.
    if status.success() || status.code() == Some(FAULT_EXIT_CODE) {
        Ok(())
    } else if reason.is_empty() {
        Err(format!("`{shown}` failed ({status})"))
    } else {
        Err(format!("`{shown}` failed ({status}): {reason}"))
    }
}

/// `OUT_DIR`, by default `figures/` beside `csv`, and the name of `csv`'s directory (for titles).
fn out_and_name(csv: &Path, out: Option<&Path>) -> (PathBuf, String) {
    let dir = csv.parent().unwrap_or(Path::new("."));
    let out = out.map_or_else(|| dir.join("figures"), Path::to_path_buf);
    let name = std::fs::canonicalize(dir)
        .ok()
        .and_then(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| csv.display().to_string());
    (out, name)
}

/// `figures`, `stability-map`, `spectral-abscissa`: print the files written.
fn figures_task(task: &str, csv: &Path, out: Option<&Path>) -> Result<(), String> {
    let (out, name) = out_and_name(csv, out);
    let files = match task {
        "figures" => figures::plot_run(csv, &out, &name, &[])?,
        "stability-map" => figures::plot_stability_map(csv, &[], &out, &name)?,
        _ => figures::plot_spectral_abscissa(csv, &out)?,
    };
    for file in files {
        println!("{}", file.display());
    }
    Ok(())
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

/// `cargo xtask TASK`: workspace tasks that drive the release binary and the dev-only tools.
#[derive(Parser)]
#[command(bin_name = "cargo xtask")]
enum Task {
    /// Every `robots/*.urdf` against Pinocchio (`tools/pin_crosscheck.py`).
    Crosscheck {
        /// A Python with the `pin` wheel (default: the repository's `.venv/bin/python`, set up
        /// by `sh tools/setup_venv.sh`).
        python: Option<PathBuf>,
    },
    /// Pinocchio's C++ kernels and `softgrasp bench` side by side on the robots
    /// (`tools/pin_bench.sh`; needs `.venv/pin_timings` from `tools/setup_venv.sh`).
    PinBench,
    /// The paper's Figs. 6–10 and the energy, attitude-error and force plots of one run's
    /// `timeseries.csv` as SVG and PNG files.
    Figures {
        csv: PathBuf,
        /// Default: `figures/` beside the CSV.
        out_dir: Option<PathBuf>,
    },
    /// The outcome map of a two-parameter `softgrasp sweep` (`stability_map.svg`, `.png`).
    StabilityMap {
        sweep_csv: PathBuf,
        /// Default: `figures/` beside the CSV.
        out_dir: Option<PathBuf>,
    },
    /// The heat map of an `attitude_gain,damping_scale,spectral_abscissa` CSV with its zero
    /// contour.
    SpectralAbscissa {
        csv: PathBuf,
        /// Default: `figures/` beside the CSV.
        out_dir: Option<PathBuf>,
    },
    /// The paper's cases, the stability map two ways, their figures and `REPORT.md` under
    /// `out/reproduce/`.
    Reproduce {
        /// Compare the key numbers with `docs/reproduction.expected.json`.
        #[arg(long, conflicts_with = "bless")]
        check: bool,
        /// Rewrite `docs/reproduction.expected.json`.
        #[arg(long)]
        bless: bool,
        /// Run this `softgrasp` binary instead of building the release one (CI passes the one
        /// `cargo test` built).
        #[arg(long)]
        cli: Option<PathBuf>,
    },
    /// Write (or check) `robots/*.urdf` and the scaling hands.
    Robots {
        /// Check the files instead of writing them.
        #[arg(long)]
        check: bool,
    },
    /// Evaluation and RK4-step cost against the number of fingers on the generated hands.
    Scaling {
        /// Run this `softgrasp` binary instead of building the release one.
        #[arg(long)]
        cli: Option<PathBuf>,
    },
    /// Final-state error against wall time of RK4 and Dormand-Prince on the converging paper run.
    WorkPrecision,
    /// Each library crate's doc example type-checked in a fresh project that depends on that
    /// crate alone.
    DocExamples,
    /// Structured fuzzing of the shipped scenarios, robots, sweep files and run directories
    /// through the library entry points (not in CI).
    Fuzz(fuzz::Options),
}

fn main() -> ExitCode {
    let result = match Task::parse() {
        Task::Crosscheck { python } => {
            let python = python.unwrap_or_else(|| root().join(".venv/bin/python"));
            softgrasp(None).and_then(|_| {
                run(Command::new(python).arg("tools/pin_crosscheck.py").arg("robots/"))
            })
        }
        Task::PinBench => softgrasp(None)
            .and_then(|_| robots())
            .and_then(|files| run(Command::new("bash").arg("tools/pin_bench.sh").args(files))),
        Task::Figures { csv, out_dir } => figures_task("figures", &csv, out_dir.as_deref()),
        Task::StabilityMap { sweep_csv, out_dir } => {
            figures_task("stability-map", &sweep_csv, out_dir.as_deref())
        }
        Task::SpectralAbscissa { csv, out_dir } => {
            figures_task("spectral-abscissa", &csv, out_dir.as_deref())
        }
        Task::Reproduce { check, bless, cli } => {
            let mode = match (check, bless) {
                (true, _) => reproduce::KeyNumbers::Check,
                (_, true) => reproduce::KeyNumbers::Bless,
                _ => reproduce::KeyNumbers::Report,
            };
            softgrasp(cli).and_then(|cli| reproduce::run(&root(), &cli, mode))
        }
        Task::Robots { check } => robots::task(&root(), check),
        Task::WorkPrecision => work_precision::run(&root()),
        Task::Scaling { cli } => softgrasp(cli).and_then(|cli| scaling::run(&root(), &cli)),
        Task::DocExamples => doc_examples::run(&root()),
        Task::Fuzz(options) => fuzz::run(&root(), &options),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sh(script: &str) -> Command {
        let mut cmd = Command::new("sh");
        cmd.args(["-c", script]);
        cmd
    }

    #[test]
    fn failing_command_gives_one_line_with_its_error() {
        let tmp = std::env::temp_dir();
        let clap_like = "echo \"error: unrecognized subcommand 'run'\" >&2; echo >&2; \
                         echo 'Usage: softgrasp <COMMAND>' >&2; exit 2";
        let err = run_reporting(&mut sh(clap_like), &tmp).unwrap_err();
        assert!(!err.contains('\n'), "{err}");
        assert!(err.starts_with("`sh -c ") && err.contains("exit status: 2"), "{err}");
        assert!(err.ends_with(": error: unrecognized subcommand 'run'"), "{err}");
        let err =
            run_reporting(&mut sh("echo noise >&2; echo 'scenario: bad mu' >&2; exit 4"), &tmp)
                .unwrap_err();
        assert!(err.ends_with("(exit status: 4): scenario: bad mu"), "{err}");
        run_reporting(&mut sh("exit 0"), &tmp).unwrap();
        // A run stopped by a fault event (exit 3) wrote its files: not a failure.
        run_reporting(&mut sh("echo 'stopped by a fault' >&2; exit 3"), &tmp).unwrap();
        let err = run_reporting(&mut Command::new("/nonexistent/softgrasp"), &tmp).unwrap_err();
        assert!(
            err.starts_with("cannot start `/nonexistent/softgrasp`") && !err.contains('\n'),
            "{err}"
        );
    }

    /// `--cli PATH` is used as an absolute path; a missing one is named.
    #[test]
    fn a_given_cli_is_made_absolute_or_refused() {
        let cli = softgrasp(Some(PathBuf::from("Cargo.toml"))).unwrap();
        assert!(cli.is_absolute() && cli.ends_with("xtask/Cargo.toml"), "{}", cli.display());
        let err = softgrasp(Some(PathBuf::from("no/such/softgrasp"))).unwrap_err();
        assert!(err.starts_with("--cli no/such/softgrasp: "), "{err}");
    }
}

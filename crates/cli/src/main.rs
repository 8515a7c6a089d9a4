//! `softgrasp`: the command-line front end. Argument parsing, files and output only; the
//! physics lives in the library crates.

mod bench;
mod dynamics;
mod input;
mod run;
mod sweep;
mod view;

use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{Parser, Subcommand};
use std::io::{IsTerminal, Write};
use std::process::ExitCode;

/// One line on stderr: `softgrasp: ` and `text` as one bounded line, control characters
/// escaped, wherever its pieces came from (names, paths, values of the input).
pub(crate) fn report(text: &str) {
    eprintln!("softgrasp: {}", softgrasp_message::one_line(text));
}

/// A progress bar on a terminal (`template` in indicatif's syntax), nothing otherwise.
pub(crate) fn progress_bar(len: u64, template: &str) -> Option<indicatif::ProgressBar> {
    std::io::stderr()
        .is_terminal()
        .then(|| indicatif::ProgressBar::new(len).with_style(progress_style(template)))
}

/// `template` (indicatif's syntax; `{bar}` filled with `=> `), or indicatif's default bar.
pub(crate) fn progress_style(template: &str) -> indicatif::ProgressStyle {
    indicatif::ProgressStyle::with_template(template)
        .map_or_else(|_| indicatif::ProgressStyle::default_bar(), |s| s.progress_chars("=> "))
}

/// clap's error as one line: its first, and the similar name clap suggests (`--duraton`: did
/// you mean `--duration`?).
fn clap_message(e: &clap::Error) -> String {
    let rendered = e.render().to_string();
    let first = rendered.lines().next().unwrap_or_default();
    let first = first.strip_prefix("error: ").unwrap_or(first);
    let suggested =
        [ContextKind::SuggestedArg, ContextKind::SuggestedSubcommand, ContextKind::SuggestedValue]
            .into_iter()
            .find_map(|kind| match e.get(kind)? {
                ContextValue::String(s) => Some(s.clone()),
                ContextValue::Strings(v) => v.first().cloned(),
                _ => None,
            });
    match suggested {
        Some(s) => format!("{first} (did you mean '{s}'?)"),
        None => first.to_string(),
    }
}

/// Write one line to stdout; a closed pipe (`| head`) is not an error worth a message.
pub(crate) fn print_line(text: &str) -> Result<(), String> {
    match writeln!(std::io::stdout().lock(), "{text}") {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(format!("cannot write to stdout: {e}"))
        }
        _ => Ok(()),
    }
}

#[derive(Parser)]
#[command(
    name = "softgrasp",
    version,
    about = "Soft-fingertip grasp simulation and multibody dynamics",
    // A bare `softgrasp`: the usage and the subcommands (on stderr, exit 2).
    arg_required_else_help = true
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a robot's dynamics at one state as JSON.
    Dynamics(dynamics::Args),
    /// Time the dynamics kernels on a robot (median ns per call, about 2 s per kernel).
    ///
    /// Forward kinematics, joint Jacobians, CRBA, RNEA and ABA: the median over 31 batches of
    /// the mean ns per call. A batch is 2000 calls, or fewer on a large model so that each
    /// kernel takes about 2 s (the whole command about 10 s, plus loading); a kernel slower
    /// than 2 s / 32 per call gets one call per batch and fewer batches (at least 3).
    Bench(bench::Args),
    /// Run a scenario file: initial grasp, optional settling, attitude control; write the record.
    Run(run::Args),
    /// Run a parameter sweep over a base scenario, in parallel; one summary row per run.
    Sweep(sweep::Args),
    /// Write a run directory's 3D replay: one HTML file that opens offline in a browser.
    View(view::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help, --version; a bare call's help.
        Err(e)
            if !e.use_stderr()
                || e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand =>
        {
            e.exit()
        }
        // One line, as every other error.
        Err(e) => {
            report(&clap_message(&e));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Dynamics(args) => dynamics::run(&args).map(|()| ExitCode::SUCCESS),
        Command::Bench(args) => bench::run(&args).map(|()| ExitCode::SUCCESS),
        // A run stopped by a fault event has written its files: exit code 3 says so; one
        // stopped by a signal too: 128 + the signal's number, as a shell reports it.
        Command::Run(args) => run::run(&args).map(|ended| match ended {
            run::Ended::Finished => ExitCode::SUCCESS,
            run::Ended::Fault => ExitCode::from(3),
            run::Ended::Interrupted { signal } => ExitCode::from(128 + signal as u8),
        }),
        // A sweep stopped by a signal has written the rows it finished.
        Command::Sweep(args) => sweep::run(&args)
            .map(|complete| if complete { ExitCode::SUCCESS } else { ExitCode::from(130) }),
        Command::View(args) => view::run(&args).map(|()| ExitCode::SUCCESS),
    };
    match result {
        Ok(code) => code,
        Err(message) => {
            report(&message);
            ExitCode::from(2)
        }
    }
}

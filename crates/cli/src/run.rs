//! `softgrasp run`: a scenario file in; `timeseries.csv`, `summary.json`, `columns.json` and
//! `scenario.resolved.json` out (`docs/outputs.md`), as one set.

use softgrasp_record::{RunDir, TIMESERIES};
use softgrasp_scenario::{Record, Scenario};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (TOML).
    scenario: PathBuf,
    /// Output directory (default `out/<scenario file stem>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Simulated seconds of attitude control, overriding the scenario's duration.
    #[arg(long, allow_hyphen_values = true)]
    duration: Option<f64>,
    /// Most integration steps of each phase (settling, attitude control), overriding the
    /// scenario's `simulation.max_steps` (default 10000000); a run that needs more is refused
    /// before it starts.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    max_steps: Option<u64>,
    /// No closing line on success (a fault or a signal still gets one).
    #[arg(long, short)]
    quiet: bool,
}

/// How a run ended, for the exit code.
pub enum Ended {
    /// It reached its end.
    Finished,
    /// A fault event stopped it (its record is written).
    Fault,
    /// SIGINT or SIGTERM stopped it (its record so far is written, marked interrupted).
    Interrupted { signal: i32 },
}

/// SIGINT and SIGTERM set a flag each; the run stops at its next integration step.
struct Signals {
    interrupt: Arc<AtomicBool>,
    terminate: Arc<AtomicBool>,
}

impl Signals {
    fn register() -> Result<Self, String> {
        let s = Self {
            interrupt: Arc::new(AtomicBool::new(false)),
            terminate: Arc::new(AtomicBool::new(false)),
        };
        for (signal, flag) in [
            (signal_hook::consts::SIGINT, &s.interrupt),
            (signal_hook::consts::SIGTERM, &s.terminate),
        ] {
            signal_hook::flag::register(signal, Arc::clone(flag))
                .map_err(|e| format!("cannot handle signal {signal}: {e}"))?;
        }
        Ok(s)
    }

    /// The signal received, if any.
    fn received(&self) -> Option<i32> {
        if self.interrupt.load(Ordering::Relaxed) {
            Some(signal_hook::consts::SIGINT)
        } else if self.terminate.load(Ordering::Relaxed) {
            Some(signal_hook::consts::SIGTERM)
        } else {
            None
        }
    }
}

pub fn run(args: &Args) -> Result<Ended, String> {
    // Validate everything before any file is written.
    let mut scenario = Scenario::load(&args.scenario).map_err(|e| e.to_string())?;
    let duration = match args.duration {
        Some(d) if d.is_finite() && d > 0.0 => d,
        Some(d) => {
            return Err(format!(
                "--duration: {} must be a finite number > 0",
                softgrasp_message::Num(d)
            ));
        }
        None => scenario.duration,
    };
    if let Some(max_steps) = args.max_steps {
        scenario.max_steps = max_steps;
    }
    scenario.check_steps(duration).map_err(|e| e.to_string())?;
    // Default output: out/<scenario file stem> (a name from the file could leave out/).
    let out = match &args.out {
        Some(out) => out.clone(),
        None => Path::new("out").join(default_stem(&args.scenario)),
    };
    for warning in &scenario.warnings {
        crate::report(&format!("warning: {warning}"));
    }
    let signals = Signals::register()?;
    let dir = RunDir::create(&out).map_err(|e| e.to_string())?;

    let started = Instant::now();
    // Settling comes first, a spinner: it has no simulated time of attitude control to count.
    const SETTLING: &str = "{spinner} settling (grasp control alone) {elapsed}";
    const CONTROL: &str = "{spinner} simulated {pos} / {len} ms [{bar:40}] {elapsed} (eta {eta})";
    let mut settling = scenario.spec.initial.settle.is_some();
    let progress =
        crate::progress_bar((duration * 1000.0) as u64, if settling { SETTLING } else { CONTROL });
    if let Some(bar) = progress.as_ref().filter(|_| settling) {
        bar.enable_steady_tick(std::time::Duration::from_millis(200));
    }
    let record = Record::streaming(
        &scenario.system,
        &scenario.controller,
        Box::new(dir.create_file(TIMESERIES).map_err(|e| e.to_string())?),
    );
    // A signal stops the run at the next integration step, settling included.
    let stop = || signals.received().is_some();
    let mut outcome = softgrasp_scenario::run(&scenario, duration, record, &stop, |t| {
        if let Some(bar) = &progress {
            // Attitude control has begun: the bar, its eta from its own pace, not settling's.
            if std::mem::take(&mut settling) {
                bar.disable_steady_tick();
                bar.set_style(crate::progress_style(CONTROL));
                bar.reset();
            }
            bar.set_position((t * 1000.0) as u64);
        }
        ControlFlow::Continue(())
    });
    if let Some(bar) = &progress {
        bar.finish_and_clear();
    }
    outcome
        .record
        .finish()
        .map_err(|e| format!("{}: cannot write: {e}", out.join(TIMESERIES).display()))?;
    // Until the writer thread has written the last row.
    let wall = started.elapsed().as_secs_f64();
    let summary = softgrasp_scenario::summarize(&scenario, &outcome, wall);
    // The run's own warnings (a contact that would slip), after the scenario's.
    for warning in summary.warnings.iter().skip(scenario.warnings.len()) {
        crate::report(&format!("warning: {warning}"));
    }
    softgrasp_scenario::write_run_files(&dir, &scenario, &outcome, &summary, duration)
        .map_err(|e| e.to_string())?;
    // An interrupted set goes beside a previous complete one, not over it.
    let written = dir.commit(!outcome.interrupted).map_err(|e| e.to_string())?;

    let signal = signals.received().filter(|_| outcome.interrupted);
    // One closing line, unless --quiet and the run finished.
    if !args.quiet || outcome.fault.is_some() || signal.is_some() {
        let how = match (&outcome.fault, signal) {
            (Some((phase, e)), _) => format!(", stopped by a fault during {}: {e}", phase.name()),
            (None, Some(_)) => ", interrupted".to_string(),
            (None, None) => String::new(),
        };
        let error = summary
            .final_attitude_error
            .map_or_else(|| "-".to_string(), |e| format!("{e:.3e} rad"));
        // The name is the user's text: one bounded line, control characters escaped.
        eprintln!(
            "{}",
            softgrasp_message::one_line(&format!(
                "{}: IK residual {:.1e} m, {:.3} s simulated in {wall:.2} s, final attitude error {error}{how}; wrote {}",
                softgrasp_message::quoted(&scenario.name),
                scenario.grasp.residual,
                summary.simulated_time,
                written.display()
            ))
        );
    }
    Ok(match (outcome.fault, signal) {
        (Some(_), _) => Ended::Fault,
        (None, Some(signal)) => Ended::Interrupted { signal },
        (None, None) => Ended::Finished,
    })
}

/// The scenario file's stem, or `scenario` when it has none a directory could be named after
/// (`...toml` has the stem `..`).
fn default_stem(path: &Path) -> String {
    match path.file_stem().map(|s| s.to_string_lossy().into_owned()) {
        Some(stem) if !stem.is_empty() && stem.chars().any(|c| c != '.') => stem,
        _ => "scenario".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_output_stays_inside_out() {
        assert_eq!(default_stem(Path::new("scenarios/paper.toml")), "paper");
        assert_eq!(default_stem(Path::new("...toml")), "scenario");
        assert_eq!(default_stem(Path::new("..")), "scenario");
        assert_eq!(default_stem(Path::new("/")), "scenario");
    }
}

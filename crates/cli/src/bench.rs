//! `softgrasp bench`: median time per call of each dynamics kernel of a robot, or of the
//! closed loop of a scenario.
//!
//! Timed the way `tools/pin_timings.cpp` times Pinocchio, so the two compare: 31 batches of
//! 2000 calls, the median batch's time per call, at one fixed state. On a large model the
//! calls per batch shrink so that each kernel takes about [`BUDGET_S`] seconds.

use crate::input::load_model;
use nalgebra::Vector3;
use softgrasp_multibody::{self as mb, Data};
use softgrasp_scenario::{Record, Scenario};
use softgrasp_sim::{Integration, Simulator};
use std::hint::black_box;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[derive(clap::Args)]
pub struct Args {
    /// The robot's URDF: time its kernels.
    // Not a struct-level `#[group]`: that groups every field, so `--urdf` refused `--json`.
    #[arg(long, required_unless_present = "scenario", conflicts_with = "scenario")]
    urdf: Option<PathBuf>,
    /// A scenario file: time one closed-loop evaluation and one RK4 step at its initial grasp,
    /// and its own run (median of 3).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Refuse a URDF that would load with warnings (an inertia breaking the triangle
    /// inequality).
    #[arg(long)]
    strict: bool,
}

/// Calls per batch (at most) and batches per kernel.
const INNER: usize = 2000;
const OUTER: usize = 31;
/// Time budget of one kernel, in seconds (warm-up and the 31 batches).
pub const BUDGET_S: f64 = 2.0;

/// One kernel's timing: the median over the batches of the mean time per call, in ns.
#[derive(Debug, Clone, Copy)]
struct Timing {
    ns: f64,
    calls_per_batch: usize,
    batches: usize,
}

/// [`timed`] within [`BUDGET_S`].
fn median_ns<E: std::fmt::Display>(f: impl FnMut() -> Result<(), E>) -> Result<Timing, String> {
    timed(BUDGET_S, f)
}

/// Median over `OUTER` batches of the mean time of the calls of one batch, with `INNER` calls
/// per batch or fewer so that the warm-up and the batches fit `budget_s`; a kernel slower than
/// `budget_s / (OUTER + 1)` per call gets one call per batch and fewer batches (at least 3).
fn timed<E: std::fmt::Display>(
    budget_s: f64,
    mut f: impl FnMut() -> Result<(), E>,
) -> Result<Timing, String> {
    // Estimate the time per call from calls filling 1% of the budget (at least one).
    let probe = Duration::from_secs_f64(budget_s / 100.0);
    let (start, mut calls) = (Instant::now(), 0usize);
    while calls < INNER && (calls == 0 || start.elapsed() < probe) {
        f().map_err(|e| e.to_string())?;
        calls += 1;
    }
    let per_call = start.elapsed().as_secs_f64() / calls as f64;
    let inner = ((budget_s / ((OUTER + 1) as f64 * per_call)) as usize).clamp(1, INNER);
    // An odd number of batches, so that the median is one of them.
    let batches = ((budget_s / per_call) as usize).saturating_sub(1).clamp(3, OUTER) | 1;
    let batches = if inner > 1 { OUTER } else { batches };
    for _ in 0..inner {
        f().map_err(|e| e.to_string())?;
    }
    let mut t = Vec::with_capacity(batches);
    for _ in 0..batches {
        let start = Instant::now();
        for _ in 0..inner {
            f().map_err(|e| e.to_string())?;
        }
        t.push(start.elapsed().as_nanos() as f64 / inner as f64);
    }
    t.sort_by(f64::total_cmp);
    Ok(Timing { ns: t[t.len() / 2], calls_per_batch: inner, batches })
}

pub fn run(args: &Args) -> Result<(), String> {
    match (&args.urdf, &args.scenario) {
        (Some(urdf), _) => kernels(urdf, args),
        (None, Some(scenario)) => closed_loop(scenario, args.json),
        (None, None) => Err("give --urdf FILE or --scenario FILE".into()),
    }
}

/// Runs of the scenario timed for the median.
const RUNS: usize = 3;

/// The closed loop of a scenario: one evaluation and one RK4 step at the initial grasp, and
/// the scenario's own run (settling and attitude control, its integrator, its record streamed
/// as CSV text into a sink) against the same run with nothing recorded.
fn closed_loop(path: &Path, json: bool) -> Result<(), String> {
    let scenario = Scenario::load(path).map_err(|e| e.to_string())?;
    scenario.check_steps(scenario.duration).map_err(|e| e.to_string())?;
    let (system, start) = (&scenario.system, &scenario.initial);
    let mut ws = softgrasp_sim::Workspace::new(system);
    let mut controller = scenario.controller.clone();
    let evaluate_ns = median_ns(|| {
        softgrasp_sim::evaluate(system, &mut ws, &mut controller, black_box(start), 0.0).map(|a| {
            black_box(a);
        })
    })?
    .ns;
    // RK4 at the scenario's step if it integrates with RK4, else at 1 ms (another method's
    // step can be past RK4's stability limit).
    let step = match scenario.integration {
        Integration::Rk4 { step } => step,
        _ => 1e-3,
    };
    let integration = Integration::Rk4 { step };
    let mut sim = Simulator::new(
        system.clone(),
        scenario.controller.clone(),
        integration,
        start.clone(),
        0.0,
    )
    .map_err(|e| e.to_string())?;
    // From the initial grasp, back to it every 100 steps (one evaluation per 100 steps).
    let mut k = 0usize;
    let rk4_step_ns = median_ns(|| {
        k += 1;
        if k.is_multiple_of(100) {
            sim.set_state(start, 0.0)?;
        }
        sim.step()
    })?
    .ns;
    let simulated = scenario.settling().map_or(0.0, |(s, _)| s.max_duration) + scenario.duration;
    let mut runs: Vec<f64> = Vec::with_capacity(RUNS);
    let mut bare: Vec<f64> = Vec::with_capacity(RUNS);
    for _ in 0..RUNS {
        let clock = Instant::now();
        // Recorded as `softgrasp run` records: rows streamed as CSV text (into a sink: the
        // formatting is timed, the disk is not).
        let sink = Box::new(std::io::sink());
        let record = Record::streaming(&scenario.system, &scenario.controller, sink);
        let mut outcome =
            softgrasp_scenario::run(&scenario, scenario.duration, record, &|| false, |_| {
                ControlFlow::Continue(())
            });
        // Until the writer thread has written every row.
        outcome.record.finish().map_err(|e| e.to_string())?;
        runs.push(clock.elapsed().as_secs_f64());
        black_box(outcome.record.len());
        let clock = Instant::now();
        let settled =
            softgrasp_scenario::settle(&scenario, &|| false).map_err(|e| e.to_string())?;
        let (system, controller) = (scenario.system.clone(), scenario.controller.clone());
        let mut sim = Simulator::new(system, controller, scenario.integration, settled.state, 0.0)
            .map_err(|e| e.to_string())?;
        // A fault ends both runs at the same point.
        let _ = sim.run_until(scenario.duration, |_| ControlFlow::Continue(()));
        bare.push(clock.elapsed().as_secs_f64());
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (run_s, bare_s) = (median(&mut runs), median(&mut bare));
    let file = path.display().to_string();
    let values = [
        ("evaluate_ns", evaluate_ns),
        ("rk4_step_ns", rk4_step_ns),
        ("run_wall_s", run_s),
        ("realtime_ratio", simulated / run_s),
        ("unrecorded_run_wall_s", bare_s),
        ("recording_share", 1.0 - bare_s / run_s),
    ];
    if json {
        let mut obj = serde_json::Map::new();
        obj.insert("scenario".into(), file.into());
        obj.insert("simulated_s".into(), simulated.into());
        obj.insert("step_s".into(), step.into());
        for (name, v) in values {
            obj.insert(name.into(), v.into());
        }
        crate::print_line(&serde_json::Value::Object(obj).to_string())
    } else {
        let mut table = format!("scenario {file}: {simulated} s simulated, RK4 step {step} s");
        for (name, v) in values {
            table.push_str(&format!("\n{name:<22} {v:>12.4}"));
        }
        crate::print_line(&table)
    }
}

/// The kernels of a robot.
fn kernels(urdf: &Path, args: &Args) -> Result<(), String> {
    let model = load_model(urdf, args.strict)?;
    let mut data = Data::new(&model);
    let nv = model.nv();
    // A fixed, generic state in [-1, 1]: no symmetry a kernel could exploit.
    let wave =
        |phase: f64| -> Vec<f64> { (0..nv).map(|i| (1.3 * i as f64 + phase).sin()).collect() };
    let (q, v, a, tau) = (wave(0.5), wave(1.7), wave(2.9), wave(4.1));
    let g = Vector3::zeros();
    let d = &mut data;
    let kernels: [(&str, Timing); 5] = [
        ("fk", median_ns(|| mb::forward_kinematics(&model, black_box(d), black_box(&q)))?),
        ("jacobians", median_ns(|| mb::joint_jacobians(&model, black_box(d), black_box(&q)))?),
        (
            "crba",
            median_ns(|| {
                mb::crba(&model, black_box(d), black_box(&q)).map(|h| {
                    black_box(h);
                })
            })?,
        ),
        (
            "rnea",
            median_ns(|| {
                mb::rnea(&model, black_box(d), black_box(&q), &v, &a, &g).map(|t| {
                    black_box(t);
                })
            })?,
        ),
        (
            "aba",
            median_ns(|| {
                mb::aba(&model, black_box(d), black_box(&q), &v, &tau, &g).map(|t| {
                    black_box(t);
                })
            })?,
        ),
    ];
    let file = urdf.display().to_string();
    if args.json {
        let mut obj = serde_json::Map::new();
        obj.insert("model".into(), file.into());
        obj.insert("nq".into(), model.nq().into());
        obj.insert("nv".into(), nv.into());
        obj.insert("nbodies".into(), model.nbodies().into());
        obj.insert("warnings".into(), model.warnings.clone().into());
        for (name, t) in kernels {
            obj.insert(format!("{name}_ns"), t.ns.into());
            obj.insert(format!("{name}_calls_per_batch"), t.calls_per_batch.into());
            obj.insert(format!("{name}_batches"), t.batches.into());
        }
        crate::print_line(&serde_json::Value::Object(obj).to_string())?;
    } else {
        let mut table =
            format!("model {file} nq={} nv={nv} bodies={}", model.nq(), model.nbodies());
        for (name, t) in kernels {
            let (ns, batches, calls) = (t.ns, t.batches, t.calls_per_batch);
            table.push_str(&format!("\n{name:<10} {ns:>10.1} ns   ({batches} x {calls} calls)"));
        }
        crate::print_line(&table)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slow_kernel_gets_fewer_calls_within_the_budget() {
        // 1 ms per call, 0.1 s budget: 3 calls per batch (0.1 / (32 x 1 ms)).
        let start = Instant::now();
        let t = timed(0.1, || {
            std::thread::sleep(Duration::from_millis(1));
            Ok::<(), String>(())
        })
        .unwrap();
        assert!((1..=3).contains(&t.calls_per_batch), "{t:?}");
        assert_eq!(t.batches, OUTER);
        assert!(t.ns >= 1e6, "{t:?}");
        // Probe, warm-up and 31 batches: well under a second, not 31 x 2000 ms.
        assert!(start.elapsed() < Duration::from_secs(1), "{:?}", start.elapsed());
        // A fast kernel keeps full batches.
        let t = timed(0.1, || Ok::<(), String>(())).unwrap();
        assert_eq!((t.calls_per_batch, t.batches), (INNER, OUTER));
        // A kernel slower than the budget allows per batch: fewer batches, an odd number.
        let start = Instant::now();
        let t = timed(0.1, || {
            std::thread::sleep(Duration::from_millis(20));
            Ok::<(), String>(())
        })
        .unwrap();
        assert_eq!(t.calls_per_batch, 1);
        assert!((3..OUTER).contains(&t.batches) && t.batches % 2 == 1, "{t:?}");
        // Probe, warm-up and the batches: about the budget, not 33 x 20 ms.
        assert!(start.elapsed() < Duration::from_millis(400), "{:?}", start.elapsed());
    }
}

//! `cargo xtask scaling`: the cost of one closed-loop evaluation and of one RK4 step against
//! the number of fingers, on the generated hands `scenarios/scaling/hand_N.toml` (N fingers of
//! 4 joints on a 5-joint arm), timed by `softgrasp bench --scenario`; the exponent `p` of the
//! least-squares fit `cost ∝ N^p`. Writes `scaling.csv` and `scaling.{svg,png}` under
//! `out/scaling/` and prints the table as Markdown (docs/performance.md).

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::figures::{self, Curve, Entry, Key, MapFigure};

/// The generated hands' finger counts.
const FINGERS: [usize; 5] = [2, 3, 4, 6, 8];

/// One hand's timings, ns.
struct Timing {
    fingers: usize,
    joints: usize,
    evaluate_ns: f64,
    rk4_step_ns: f64,
}

/// `softgrasp bench --scenario FILE --json`, one key of its output.
fn bench(softgrasp: &Path, scenario: &Path) -> Result<serde_json::Value, String> {
    let out = Command::new(softgrasp)
        .args(["bench", "--json", "--scenario"])
        .arg(scenario)
        .output()
        .map_err(|e| format!("cannot start {}: {e}", softgrasp.display()))?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        return Err(format!("bench {}: {}", scenario.display(), stderr.trim()));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| format!("bench {}: {e}", scenario.display()))
}

/// The exponent `p` of the least-squares line `log y = p log x + c`.
pub fn fitted_exponent(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let logs: Vec<(f64, f64)> = points.iter().map(|(x, y)| (x.ln(), y.ln())).collect();
    let (mx, my) = logs.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let sxy: f64 = logs.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = logs.iter().map(|(x, _)| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

pub fn run(root: &Path, softgrasp: &Path) -> Result<(), String> {
    let mut timings = Vec::new();
    for fingers in FINGERS {
        let scenario = root.join(format!("scenarios/scaling/hand_{fingers}.toml"));
        eprintln!("scaling: {}", scenario.display());
        let joints = softgrasp_scenario::Scenario::load(&scenario)
            .map_err(|e| e.to_string())?
            .system
            .n_joints();
        let json = bench(softgrasp, &scenario)?;
        let key = |k: &str| {
            json.get(k).and_then(serde_json::Value::as_f64).ok_or_else(|| {
                format!("bench {}: no number `{k}` in its output", scenario.display())
            })
        };
        let (evaluate_ns, rk4_step_ns) = (key("evaluate_ns")?, key("rk4_step_ns")?);
        timings.push(Timing { fingers, joints, evaluate_ns, rk4_step_ns });
    }
    let out = root.join("out/scaling");
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let path = out.join("scaling.csv");
    let fail = |e: csv::Error| format!("{}: {e}", path.display());
    let mut w = csv::Writer::from_path(&path).map_err(fail)?;
    w.write_record(["fingers", "joints", "evaluate_ns", "rk4_step_ns"]).map_err(fail)?;
    for t in &timings {
        let row = [t.fingers, t.joints].map(|v| v.to_string());
        let ns = [t.evaluate_ns, t.rk4_step_ns].map(|v| format!("{v:.1}"));
        w.write_record(row.iter().chain(&ns)).map_err(fail)?;
    }
    w.flush().map_err(|e| format!("{}: {e}", path.display()))?;
    let eval: Vec<(f64, f64)> = timings.iter().map(|t| (t.fingers as f64, t.evaluate_ns)).collect();
    let step: Vec<(f64, f64)> = timings.iter().map(|t| (t.fingers as f64, t.rk4_step_ns)).collect();
    let (p_eval, p_step) = (fitted_exponent(&eval), fitted_exponent(&step));
    let mut table =
        "| fingers N | joints n | evaluation (µs) | RK4 step (µs) |\n|---|---|---|---|\n"
            .to_string();
    for t in &timings {
        table.push_str(&format!(
            "| {} | {} | {:.2} | {:.2} |\n",
            t.fingers,
            t.joints,
            1e-3 * t.evaluate_ns,
            1e-3 * t.rk4_step_ns
        ));
    }
    table.push_str(&format!(
        "\nfitted exponent (cost ∝ N^p): evaluation p = {p_eval:.2}, RK4 step p = {p_step:.2}\n"
    ));
    println!("{table}");
    for file in plot(&out, (&eval, p_eval), (&step, p_step))? {
        println!("{}", file.display());
    }
    Ok(())
}

fn plot(
    out: &Path,
    (eval, p_eval): (&[(f64, f64)], f64),
    (step, p_step): (&[(f64, f64)], f64),
) -> Result<Vec<PathBuf>, String> {
    let (c_eval, c_step) = (figures::COLORS[0], figures::COLORS[1]);
    let us = |v: &[(f64, f64)]| v.iter().map(|(n, ns)| (*n, 1e-3 * ns)).collect::<Vec<_>>();
    let figure = MapFigure {
        title: "Cost against the number of fingers (generated hands, 5-joint arm + 4 per finger)"
            .into(),
        x_label: "fingers N".into(),
        y_label: "time per call (µs)".into(),
        cells: Vec::new(),
        points: Vec::new(),
        curves: vec![
            Curve { points: us(eval), color: c_eval, markers: true },
            Curve { points: us(step), color: c_step, markers: true },
        ],
        legend: vec![
            Entry::new(Key::Marker(c_eval), format!("evaluation, ∝ N^{p_eval:.2}")),
            Entry::new(Key::Marker(c_step), format!("RK4 step, ∝ N^{p_step:.2}")),
        ],
    };
    figures::save(&figure, out, "scaling")
}

#[cfg(test)]
mod tests {
    use super::fitted_exponent;

    #[test]
    fn the_fit_recovers_a_power_law() {
        let points: Vec<(f64, f64)> =
            [2.0, 3.0, 4.0, 6.0, 8.0_f64].iter().map(|&n: &f64| (n, 7.5 * n.powf(1.3))).collect();
        assert!((fitted_exponent(&points) - 1.3).abs() < 1e-12);
    }
}

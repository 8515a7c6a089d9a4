//! `cargo xtask reproduce [--check | --bless]`: every case of the paper and beyond it, the
//! stability map two ways, their figures and `REPORT.md`, under `out/reproduce/`.
//!
//! 1. each of [`cases::CASES`] by the release `softgrasp run` (`runs/<stem>/`), its figures
//!    (`figures/<stem>/`);
//! 2. the stability map by simulation: `softgrasp sweep scenarios/sweeps/paper_map.toml`
//!    (`sweep/`);
//! 3. the same map by linearization at the grasp equilibrium (`stability/`);
//! 4. the studies beyond the paper: gravity, friction, sensor, tracking, disturbances
//!    (`figures/beyond/`, in process);
//! 5. the map figures, `REPORT.md`, and the key numbers against
//!    `docs/reproduction.expected.json` (`--check` fails on a difference; `--bless` rewrites
//!    the file).

mod beyond;
mod cases;
mod expected;
mod report;
mod stability;

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use softgrasp_record::SWEEP_CSV;
use softgrasp_scenario::Sweep;

use crate::figures::{self, Table};
use expected::Measured;

/// The stability map's sweep, relative to the workspace root.
const SWEEP: &str = "scenarios/sweeps/paper_map.toml";
/// The committed key numbers.
const EXPECTED: &str = "docs/reproduction.expected.json";
/// Damping scales off the map's grid whose critical gain is also found, with their names.
const NAMED_SCALES: [(f64, &str); 2] =
    [(1.0, "Table II's damping"), (10.0, "paper_converging's damping")];

/// What to do with the key numbers.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum KeyNumbers {
    /// Write them into the report only.
    Report,
    /// Also compare them with the committed values; a difference is an error.
    Check,
    /// Rewrite the committed values from this reproduction.
    Bless,
}

/// The sweep's outcome per cell, from its CSV.
pub struct SweepMap {
    pub k_o: Vec<f64>,
    pub scale: Vec<f64>,
    pub outcome: Vec<String>,
    /// `E` at the start and at the end of attitude control, J (NaN where a run has none).
    pub initial_energy: Vec<f64>,
    pub final_energy: Vec<f64>,
}

pub fn run(root: &Path, bin: &Path, mode: KeyNumbers) -> Result<(), String> {
    let started = Instant::now();
    let out = root.join("out").join("reproduce");
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut measured = Measured::default();

    // 1. The cases.
    let mut results = Vec::new();
    for case in cases::CASES {
        let result = cases::reproduce(case, root, bin, &out)?;
        eprintln!("{}", report::case_line(case, &result));
        report::measure_case(case, &result, &mut measured);
        results.push(result);
    }

    // Beyond the paper.
    let beyond = beyond::reproduce(root, &out)?;
    beyond::measure(&beyond, &mut measured);
    eprintln!(
        "beyond the paper: {} figures in {}",
        beyond.figures.len() / 2,
        out.join("figures").join("beyond").display()
    );

    // 2. The map by simulation (the sweep shows its own progress bar on a terminal).
    let sweep_dir = out.join("sweep");
    let mut cmd = Command::new(bin);
    cmd.arg("sweep").arg(root.join(SWEEP)).arg("--out").arg(&sweep_dir);
    crate::run_reporting(&mut cmd, root).map_err(|e| format!("{SWEEP}: {e}"))?;
    let map = read_map(&sweep_dir.join(SWEEP_CSV))?;

    // 3. The map by linearization, on the sweep's own grid.
    let sweep = Sweep::load(root.join(SWEEP)).map_err(|e| e.to_string())?;
    let distinct = |k: usize| {
        let mut v: Vec<f64> = sweep.runs.iter().map(|r| r[k]).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let (k_os, scales) = (distinct(0), distinct(1));
    // The critical gain also at Table II's damping and at paper_converging's 10x.
    let linear = stability::analyze(&sweep.base, &k_os, &scales, &NAMED_SCALES.map(|(s, _)| s))?;
    let stability_dir = out.join("stability");
    std::fs::create_dir_all(&stability_dir)
        .map_err(|e| format!("{}: {e}", stability_dir.display()))?;
    let write = |name: &str, text: String| {
        let path = stability_dir.join(name);
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))
    };
    write("spectral_abscissa.csv", stability::grid_csv(&linear))?;
    write("critical_gain.csv", stability::critical_csv(&linear))?;

    // 4. Figures, report, key numbers.
    let figures_dir = out.join("figures").join("stability");
    let curve: Vec<(f64, f64)> =
        linear.critical.iter().take(scales.len()).filter_map(|(s, k)| k.map(|k| (k, *s))).collect();
    let mut stability_figures = figures::plot_stability_map(
        &sweep_dir.join(SWEEP_CSV),
        &[("linearization: critical K_o* (spectral abscissa = 0)".to_string(), curve)],
        &figures_dir,
        "Stability map: K_o against the damping scale (x Table II)",
    )?;
    stability_figures.extend(figures::plot_spectral_abscissa(
        &stability_dir.join("spectral_abscissa.csv"),
        &figures_dir,
    )?);
    let agreement = report::agreement(&map, &linear);
    report::measure_maps(&map, &linear, &agreement, &mut measured);
    let mut text =
        report::write(root, &out, &results, &map, &linear, &agreement, &stability_figures);
    let friction: Vec<(&str, Option<f64>, Option<String>)> = cases::CASES
        .iter()
        .zip(&results)
        .map(|(c, r)| {
            let s = &r.summary;
            (c.stem, s.friction_needed, s.fault.as_ref().map(|f| f.kind.clone()))
        })
        .collect();
    beyond::write(&mut text, &out, &beyond, &friction);
    let report_path = out.join("REPORT.md");
    std::fs::write(&report_path, text).map_err(|e| format!("{}: {e}", report_path.display()))?;
    eprintln!("{}", report::map_line(&map, &linear, &agreement));
    let energy = report::energy_check(&map);
    eprintln!("{}", report::energy_line(&energy));

    let expected_path = root.join(EXPECTED);
    match mode {
        KeyNumbers::Report => {}
        KeyNumbers::Bless => {
            let old = expected::read(&expected_path).unwrap_or_default();
            let new = expected::bless(&measured, &old);
            let text = serde_json::to_string_pretty(&new).map_err(|e| e.to_string())? + "\n";
            std::fs::write(&expected_path, text)
                .map_err(|e| format!("{}: {e}", expected_path.display()))?;
            eprintln!("wrote {} key numbers to {}", measured.numbers.len(), EXPECTED);
        }
        KeyNumbers::Check => {
            // Eq. (25)'s claim where the map says the controller works: E(t_end) < E(0).
            if !energy.violations.is_empty() {
                return Err(report::energy_line(&energy));
            }
            let expected = expected::read(&expected_path)?;
            let differences = expected::compare(&measured, &expected);
            if !differences.is_empty() {
                return Err(format!(
                    "{} key number(s) differ from {EXPECTED}: {}",
                    differences.len(),
                    differences.join("; ")
                ));
            }
            eprintln!(
                "all {} key numbers match {EXPECTED}",
                expected.numbers.len() + expected.texts.len()
            );
        }
    }
    println!(
        "reproduced in {:.0} s: {} (figures in {})",
        started.elapsed().as_secs_f64(),
        report_path.display(),
        out.join("figures").display()
    );
    Ok(())
}

fn read_map(csv: &Path) -> Result<SweepMap, String> {
    let table = Table::read(csv, &["outcome"])?;
    let names = table.names();
    let (Some(k), Some(s)) = (names.get(1), names.get(2)) else {
        return Err(table.error("a sweep of two parameters has its values in columns 2 and 3"));
    };
    Ok(SweepMap {
        k_o: table.col(k)?.to_vec(),
        scale: table.col(s)?.to_vec(),
        outcome: table.text("outcome")?.to_vec(),
        initial_energy: table.col("initial_energy")?.to_vec(),
        final_energy: table.col("final_energy")?.to_vec(),
    })
}

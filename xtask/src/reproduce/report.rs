//! `REPORT.md`, the terminal lines, and the key numbers of a reproduction: every number comes
//! from the files of this reproduction.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use super::SweepMap;
use super::cases::{Case, CaseResult};
use super::expected::Measured;
use super::stability::LinearResults;

/// Four significant digits, scientific notation outside `[1e-3, 1e4)`.
pub(super) fn g(x: f64) -> String {
    let a = x.abs();
    if !x.is_finite() {
        format!("{x}")
    } else if a != 0.0 && !(1e-3..1e4).contains(&a) {
        format!("{x:.3e}")
    } else {
        let digits = if a == 0.0 { 0 } else { (3 - a.log10().floor() as i32).max(0) as usize };
        format!("{x:.digits$}")
    }
}

fn fault_text(r: &CaseResult) -> String {
    match &r.summary.fault {
        None => "none".into(),
        Some(f) => {
            format!("{}{}", f.kind, f.finger.map(|i| format!(" finger {i}")).unwrap_or_default())
        }
    }
}

/// One terminal line per case: its name and [`case_outcome`].
pub fn case_line(case: &Case, r: &CaseResult) -> String {
    format!("{}: {}", case.stem, case_outcome(r))
}

/// What happened in a case, in words (a non-monotone `E` of a converging case is expected and
/// explained in the report, not an alarm).
fn case_outcome(r: &CaseResult) -> String {
    let s = &r.summary;
    let error = |e: Option<f64>| e.map_or("-".into(), |e| format!("{} rad", g(e)));
    match &s.fault {
        Some(f) => format!(
            "stopped by {} at t = {} s during {} (final attitude error {}); the report explains it",
            fault_text(r),
            f.time.map_or("?".into(), g),
            f.phase,
            error(s.final_attitude_error)
        ),
        None => format!(
            "attitude error {} -> {} in {} s{}, no fault",
            error(s.initial_attitude_error),
            error(s.final_attitude_error),
            g(s.simulated_time),
            r.settled_below_1e3
                .map_or(String::new(), |t| format!(" (below 1e-3 rad from t = {} s)", g(t)))
        ),
    }
}

/// The case's key numbers.
pub fn measure_case(case: &Case, r: &CaseResult, m: &mut Measured) {
    let s = &r.summary;
    let key = |k: &str| format!("{}.{k}", case.stem);
    m.text(key("fault"), fault_text(r));
    if let Some(e) = s.final_attitude_error {
        m.number(key("final_attitude_error"), e);
    }
    for (k, v) in [("initial_energy", s.initial_energy), ("final_energy", s.final_energy)] {
        if let Some(v) = v {
            m.number(key(k), v);
        }
    }
    m.number(key("max_energy_increase"), s.max_energy_increase);
    match s.friction_needed {
        Some(mu) => m.number(key("friction_needed"), mu),
        None => m.text(key("friction_needed"), "unbounded"),
    }
    m.number(key("simulated_time"), s.simulated_time);
    if let Some(t) = s.fault.as_ref().and_then(|f| f.time) {
        m.number(key("fault_time"), t);
    }
    if let Some(t) = r.settled_below_1e3 {
        m.number(key("time_below_1e-3"), t);
    }
}

/// How the two maps agree, cell by cell.
pub struct Agreement {
    pub cells: usize,
    /// Linearly stable and the run held (converged or slow).
    pub both_stable: usize,
    /// Linearly unstable and the run failed (diverged or a fault).
    pub both_unstable: usize,
    /// Linearly stable but the run failed: a transient far from `R_d` left the region of
    /// attraction.
    pub stable_but_failed: usize,
    /// Linearly unstable but the run held within its duration.
    pub unstable_but_held: usize,
}

fn held(outcome: &str) -> bool {
    outcome == "converged" || outcome == "slow"
}

pub fn agreement(map: &SweepMap, linear: &LinearResults) -> Agreement {
    let mut a = Agreement {
        cells: 0,
        both_stable: 0,
        both_unstable: 0,
        stable_but_failed: 0,
        unstable_but_held: 0,
    };
    for ((k, s), outcome) in map.k_o.iter().zip(&map.scale).zip(&map.outcome) {
        let Some((_, _, abscissa)) = linear.grid.iter().find(|(lk, ls, _)| lk == k && ls == s)
        else {
            continue;
        };
        a.cells += 1;
        match (*abscissa < 0.0, held(outcome)) {
            (true, true) => a.both_stable += 1,
            (false, false) => a.both_unstable += 1,
            (true, false) => a.stable_but_failed += 1,
            (false, true) => a.unstable_but_held += 1,
        }
    }
    a
}

fn counts(map: &SweepMap) -> [(String, usize); 4] {
    let count = |f: &dyn Fn(&str) -> bool| map.outcome.iter().filter(|o| f(o)).count();
    [
        ("converged".into(), count(&|o| o == "converged")),
        ("slow".into(), count(&|o| o == "slow")),
        ("diverged".into(), count(&|o| o == "diverged")),
        ("fault".into(), count(&|o| o.starts_with("fault") || o == "invalid")),
    ]
}

/// The maps' key numbers.
pub fn measure_maps(map: &SweepMap, linear: &LinearResults, a: &Agreement, m: &mut Measured) {
    for (name, n) in counts(map) {
        m.number(format!("sweep.cells_{name}"), n as f64);
    }
    m.number("linear.table_ii_abscissa", linear.table_ii.0);
    m.number("linear.zero_modes", linear.counts.0 as f64);
    for (scale, k) in linear.critical.iter().rev().take(2) {
        m.number(format!("linear.critical_gain_at_damping_{scale}"), k.unwrap_or(f64::NAN));
    }
    m.number("agreement.cells_stable_but_failed", a.stable_but_failed as f64);
    m.number("agreement.cells_unstable_but_held", a.unstable_but_held as f64);
}

pub fn map_line(map: &SweepMap, linear: &LinearResults, a: &Agreement) -> String {
    let c: Vec<String> = counts(map).iter().map(|(k, n)| format!("{n} {k}")).collect();
    format!(
        "stability map: {} cells by simulation ({}); linearization at Table II: spectral abscissa {:+.3}/s; \
         the two agree on {} of {} cells",
        map.outcome.len(),
        c.join(", "),
        linear.table_ii.0,
        a.both_stable + a.both_unstable,
        a.cells
    )
}

/// Eq. (25) on the map: every converged cell should end with less energy than it started with.
#[derive(Debug, PartialEq)]
pub struct EnergyCheck {
    pub converged: usize,
    /// Rows (from 0) of converged cells with `E(t_end) ≥ E(0)` (or no energies).
    pub violations: Vec<usize>,
    /// The smallest `E(0) - E(t_end)` over the converged cells, J (NaN if there are none).
    pub min_margin: f64,
}

pub fn energy_check(map: &SweepMap) -> EnergyCheck {
    let mut check = EnergyCheck { converged: 0, violations: Vec::new(), min_margin: f64::NAN };
    let rows = map.outcome.iter().zip(map.initial_energy.iter().zip(&map.final_energy));
    for (i, (outcome, (e0, e_end))) in rows.enumerate() {
        if outcome != "converged" {
            continue;
        }
        check.converged += 1;
        let margin = e0 - e_end;
        // NaN (no energies) is a violation too.
        if margin.is_nan() || margin <= 0.0 {
            check.violations.push(i);
        }
        check.min_margin = check.min_margin.min(margin);
    }
    check
}

pub fn energy_line(c: &EnergyCheck) -> String {
    let rows: Vec<String> = c.violations.iter().map(|i| format!("run {i}")).collect();
    format!(
        "energy on the map: E(t_end) < E(0) in {} of {} converged cells (smallest E(0) - E(t_end) = {} J){}",
        c.converged - c.violations.len(),
        c.converged,
        g(c.min_margin),
        if rows.is_empty() { String::new() } else { format!("; violated by {}", rows.join(", ")) }
    )
}

/// A figure as Markdown, by its PNG, relative to the report.
fn image(out: &Path, file: &Path, caption: &str) -> String {
    let rel = file.strip_prefix(out).unwrap_or(file);
    format!("![{caption}]({})\n", rel.display())
}

fn pngs(files: &[PathBuf]) -> impl Iterator<Item = &PathBuf> {
    files.iter().filter(|f| f.extension().is_some_and(|e| e == "png"))
}

/// The whole report.
pub fn write(
    root: &Path,
    out: &Path,
    results: &[CaseResult],
    map: &SweepMap,
    linear: &LinearResults,
    a: &Agreement,
    stability_figures: &[PathBuf],
) -> String {
    let mut r = String::new();
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .current_dir(root)
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .unwrap_or_default();
    let _ = writeln!(r, "# Reproducing Kawamura et al.: the report of `cargo xtask reproduce`\n");
    let _ = writeln!(
        r,
        "Written by `cargo xtask reproduce` at commit `{commit}`; every number below comes from the \
         run files next to it (`runs/`, `sweep/`, `stability/`). The model, its conventions and \
         the paper's errata are in `docs/model.md`; the discussion of these results is in \
         `docs/reproduction.md`.\n"
    );
    let (paper, conv) = (&results[0], &results[1]);
    claims(&mut r, paper, conv);
    printed_gains(&mut r, paper, linear);
    maps(&mut r, out, map, linear, a, stability_figures);
    let _ = writeln!(r, "## Beyond three fingers and a prism\n");
    for (case, res) in super::cases::CASES.iter().zip(results).skip(2) {
        let _ = writeln!(r, "- **{}** ({}): {}.", case.stem, case.about, case_outcome(res));
    }
    let _ = writeln!(r, "\n## Figures\n");
    for (case, res) in super::cases::CASES.iter().zip(results) {
        let _ = writeln!(r, "### {}: {}\n", case.stem, case.about);
        for f in pngs(&res.figures) {
            let name = f.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            r.push_str(&image(out, f, &name));
        }
        for f in res.figures.iter().filter(|f| f.extension().is_some_and(|e| e == "html")) {
            let rel = f.strip_prefix(out).unwrap_or(f);
            let _ = writeln!(r, "\n[3D replay]({}) (one HTML file, opens offline)", rel.display());
        }
        r.push('\n');
    }
    r
}

/// The paper's claims beside what the two paper cases show.
fn claims(r: &mut String, paper: &CaseResult, conv: &CaseResult) {
    let (sp, sc) = (&paper.summary, &conv.summary);
    let opt = |x: Option<f64>| x.map_or("-".to_string(), g);
    let _ = writeln!(r, "## The paper's claims and what the runs show\n");
    let _ = writeln!(
        r,
        "Two cases on the paper's hand-arm and prism: **as printed** (`scenarios/paper.toml`, Tables I-II, \
         equal initial forces, no settling) and **converging** (`scenarios/paper_converging.toml`: balanced \
         initial forces, a 5 s settled start, K_o = 0.024 instead of 0.24, 10x Table II's damping).\n"
    );
    let _ =
        writeln!(r, "| the paper (Figs. 6-10, eq. 25) | as printed | converging |\n|---|---|---|");
    let fault = |c: &CaseResult| {
        c.summary.fault.as_ref().map_or(String::new(), |f| {
            format!(", stopped at t = {} s by {}", f.time.map_or("?".into(), g), fault_text(c))
        })
    };
    let _ = writeln!(
        r,
        "| Fig. 6: R converges to R_d | attitude error {} -> {} rad{} | {} -> {} rad in {} s, below 1e-3 rad from t = {} s |",
        opt(sp.initial_attitude_error),
        opt(sp.final_attitude_error),
        fault(paper),
        opt(sc.initial_attitude_error),
        opt(sc.final_attitude_error),
        g(sc.simulated_time),
        opt(conv.settled_below_1e3)
    );
    let dl = |c: &CaseResult| {
        c.delta_lambda.map_or("-".into(), |(a, b)| {
            format!("max abs {} (first tenth) -> {} (last tenth)", g(a), g(b))
        })
    };
    let _ = writeln!(r, "| Figs. 7-8: Δλ_q, Δλ_x, Δλ_ω -> 0 | {} | {} |", dl(paper), dl(conv));
    let speed = |c: &CaseResult| {
        format!(
            "joints {} -> {} rad/s, object {} -> {}",
            g(c.joint_speed.0),
            g(c.joint_speed.1),
            g(c.object_speed.0),
            g(c.object_speed.1)
        )
    };
    let _ = writeln!(
        r,
        "| Figs. 9-10: velocities -> 0 (max abs, first -> last tenth) | {} | {} |",
        speed(paper),
        speed(conv)
    );
    let energy = |c: &CaseResult| {
        let s = &c.summary;
        format!(
            "E {} -> {} J, largest rise between rows {} J; ∫-D dt = {} J against ∫dissipation dt = {} J; peak -D {} W against peak dissipation {} W",
            opt(s.initial_energy),
            opt(s.final_energy),
            g(s.max_energy_increase),
            g(c.injected),
            g(c.dissipated),
            g(c.peak_injection),
            g(c.peak_dissipation)
        )
    };
    let _ = writeln!(
        r,
        "| eq. (25): dE/dt ≤ 0 \"when C is configured\" | {} | {} |",
        energy(paper),
        energy(conv)
    );
    let exact = |c: &CaseResult| {
        let s = &c.summary;
        format!(
            "power-balance residual ≤ {} W, ‖A v‖ ≤ {} m/s, Δλ two ways agree to {}",
            g(s.max_power_residual),
            g(c.max_constraint_residual),
            s.max_delta_lambda_mismatch.map_or("-".into(), g)
        )
    };
    let _ = writeln!(r, "| (the bookkeeping itself) | {} | {} |\n", exact(paper), exact(conv));
    let _ = writeln!(
        r,
        "As printed, the claim fails: the indefinite term D of the exact power balance (docs/model.md §5) \
         injects more energy than all the dissipation removes, E rises, and a fingertip leaves its face. In \
         the converging case R reaches R_d, Δλ and every velocity decay, and E falls overall; it is not \
         monotone (largest rise {} J between rows): D briefly exceeds the dissipation there, which is the \
         physics of eq. (25) done exactly, not integration error (the power-balance residual stays at {} W).\n",
        g(sc.max_energy_increase),
        g(sc.max_power_residual)
    );
}

/// Why Table II's gains fail: local instability at R_d, by the numbers.
fn printed_gains(r: &mut String, paper: &CaseResult, linear: &LinearResults) {
    let (a, (re, im)) = linear.table_ii;
    let _ = writeln!(r, "## The printed gains\n");
    let _ = writeln!(
        r,
        "Linearized at the grasp equilibrium with R = R_d (refined by Newton to ‖v̇‖ = {}, {} rad from R_d; \
         {} zero modes, {} Baumgarte modes, {} dynamic ones), Table II's gains (K_o = 0.24, Table II damping) \
         give a spectral abscissa of **{:+.3}/s**: the rightmost pair {:+.3} ± {:.3}i /s ({} Hz) grows. \
         Table II's divergence is therefore **a local instability at R_d**, not only a transient far from \
         it: arbitrarily small perturbations of the equilibrium grow. The run as printed stops at t = {} s.\n",
        g(linear.equilibrium_residual),
        g(linear.equilibrium_attitude_error),
        linear.counts.0,
        linear.counts.1,
        linear.counts.2,
        a,
        re,
        im,
        g(im / std::f64::consts::TAU),
        paper.summary.fault.as_ref().and_then(|f| f.time).map_or("-".into(), g)
    );
}

/// The stability map two ways.
/// The critical gains as a Markdown table, in order of the damping scale, those off the map's
/// grid ([`super::NAMED_SCALES`]) named.
fn critical_table(critical: &[(f64, Option<f64>)]) -> String {
    let mut t = String::from("| damping scale (x Table II) | K_o* |\n|---|---|\n");
    let mut rows = critical.to_vec();
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (s, k) in rows {
        let name = super::NAMED_SCALES.iter().find(|(n, _)| *n == s);
        let scale = name.map_or_else(|| g(s), |(_, name)| format!("{} ({name})", g(s)));
        let _ = writeln!(t, "| {scale} | {} |", k.map_or("no crossing in 1e-4..5".into(), g));
    }
    t
}

fn maps(
    r: &mut String,
    out: &Path,
    map: &SweepMap,
    linear: &LinearResults,
    a: &Agreement,
    figures: &[PathBuf],
) {
    let _ = writeln!(r, "## For which gains the controller works: the stability map two ways\n");
    let c: Vec<String> = counts(map).iter().map(|(k, n)| format!("{n} {k}")).collect();
    let _ = writeln!(
        r,
        "**By simulation** (`softgrasp sweep scenarios/sweeps/paper_map.toml`): {} runs from the settled, \
         balanced grasp of `scenarios/paper_balanced.toml`, K_o against a scale of Table II's damping, each \
         20 s of attitude control: {}. *Converged*: final attitude error below 1e-3 rad; *slow*: falling but \
         not there yet; *diverged*: not falling; *fault*: a contact left the model (lost, off its face).\n",
        map.outcome.len(),
        c.join(", ")
    );
    let _ = writeln!(
        r,
        "**By linearization** (`softgrasp_sim::linearize` at the equilibrium with R = R_d, on the same grid): \
         the spectral abscissa (largest real part, zero and Baumgarte modes excluded) and the critical gain \
         K_o* where it crosses zero:\n"
    );
    r.push_str(&critical_table(&linear.critical));
    let _ = writeln!(
        r,
        "\nThe two agree on {} of {} cells. In {} cells the equilibrium is linearly stable but the run failed: \
         its start (0.3 rad from R_d, from a grasp settled with heavier damping) lies outside the region of \
         attraction, a transient far from R_d (most of them contacts sliding off their faces within ~2 s at \
         low damping, whatever K_o). In {} cells it \
         is linearly unstable but the run held for its 20 s (growth slower than the run).\n",
        a.both_stable + a.both_unstable,
        a.cells,
        a.stable_but_failed,
        a.unstable_but_held
    );
    let e = energy_check(map);
    let _ = writeln!(
        r,
        "**Energy on the map** (eq. 25): in {} of the {} converged cells E(t_end) < E(0), the smallest \
         drop E(0) - E(t_end) being {} J (`cargo xtask reproduce --check` fails on any converged cell \
         whose E did not fall).{}\n",
        e.converged - e.violations.len(),
        e.converged,
        g(e.min_margin),
        if e.violations.is_empty() {
            String::new()
        } else {
            format!(" Violated by runs {:?} of `sweep.csv`.", e.violations)
        }
    );
    for f in pngs(figures) {
        r.push_str(&image(out, f, "stability"));
    }
    r.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(rows: &[(&str, f64, f64)]) -> SweepMap {
        SweepMap {
            k_o: vec![0.1; rows.len()],
            scale: vec![1.0; rows.len()],
            outcome: rows.iter().map(|r| r.0.to_string()).collect(),
            initial_energy: rows.iter().map(|r| r.1).collect(),
            final_energy: rows.iter().map(|r| r.2).collect(),
        }
    }

    #[test]
    fn the_critical_gains_are_in_order_and_the_off_grid_scales_named() {
        let table = critical_table(&[
            (0.5, Some(0.01)),
            (20.0, None),
            (1.0, Some(0.016)),
            (10.0, Some(0.097)),
        ]);
        let rows: Vec<&str> = table.lines().skip(2).collect();
        assert_eq!(
            rows,
            [
                "| 0.5000 | 0.01000 |",
                "| 1.000 (Table II's damping) | 0.01600 |",
                "| 10.00 (paper_converging's damping) | 0.09700 |",
                "| 20.00 | no crossing in 1e-4..5 |",
            ]
        );
    }

    #[test]
    fn converged_cells_must_lose_energy() {
        let ok = map(&[
            ("converged", 1.0, 0.9),
            ("slow", 1.0, 2.0),
            ("fault:ContactLost", 1.0, f64::NAN),
            ("converged", 1.0, 0.99),
        ]);
        let c = energy_check(&ok);
        assert_eq!((c.converged, c.violations.len()), (2, 0));
        assert!((c.min_margin - 0.01).abs() < 1e-12, "{c:?}");
        assert!(
            energy_line(&c).starts_with("energy on the map: E(t_end) < E(0) in 2 of 2"),
            "{}",
            energy_line(&c)
        );
        let bad =
            map(&[("converged", 1.0, 0.9), ("converged", 1.0, 1.0), ("converged", 1.0, f64::NAN)]);
        let c = energy_check(&bad);
        assert_eq!(c.violations, vec![1, 2]);
        assert!(energy_line(&c).ends_with("violated by run 1, run 2"), "{}", energy_line(&c));
    }
}

//! The stability map by linearization: the paper's grasp at its equilibrium with `R = R_d`,
//! the spectral abscissa over the same `(K_o, damping scale)` grid as the sweep, and the
//! critical gain `K_o*` at each damping scale (`softgrasp_sim::linearize`).

use std::ops::ControlFlow;
use std::path::Path;

use softgrasp_control::{PaperController, PaperGains, Terms};
use softgrasp_scenario::Scenario;
use softgrasp_sim::{
    EquilibriumSettings, ModeKind, SimError, Simulator, Stability, StabilitySettings, State,
    critical_gain, stability,
};

/// What the linearization says.
pub struct LinearResults {
    /// `‖v̇‖₂` at the refined equilibrium, and its distance from `R_d` (rad).
    pub equilibrium_residual: f64,
    pub equilibrium_attitude_error: f64,
    /// Counts of the eigenvalues by kind at Table II (zero, Baumgarte, dynamic).
    pub counts: (usize, usize, usize),
    /// The spectral abscissa at Table II and its rightmost eigenvalue `(re, im)`.
    pub table_ii: (f64, (f64, f64)),
    /// `(K_o, damping scale, spectral abscissa)` over the grid.
    pub grid: Vec<(f64, f64, f64)>,
    /// `(damping scale, K_o*)` where the spectral abscissa crosses zero, `None` if it does not
    /// cross inside the bracket.
    pub critical: Vec<(f64, Option<f64>)>,
}

/// Bracket of the critical-gain search.
const BRACKET: (f64, f64) = (1e-4, 5.0);

/// The paper's controller with `K_o` and Table II's damping scaled.
fn controller(base: &PaperController, k_o: f64, scale: f64) -> Result<PaperController, SimError> {
    let mut g = base.gains().clone();
    g.attitude_gain = k_o;
    g.joint_damping = PaperGains::TABLE_II_JOINT_DAMPING.iter().map(|c| c * scale).collect();
    PaperController::new(g, Terms::ALL).map_err(SimError::Control)
}

/// The equilibrium guess: `base` settled, then run to convergence at a gain and damping where
/// it converges (`K_o = 0.024`, 10x Table II, as `paper_converging.toml`), for 30 s.
fn converged_state(base: &Scenario) -> Result<State, String> {
    let settled = softgrasp_scenario::settle(base, &|| false).map_err(|e| e.to_string())?;
    let c = controller(&base.controller, 0.024, 10.0).map_err(|e| e.to_string())?;
    let mut sim = Simulator::new(base.system.clone(), c, base.integration, settled.state, 0.0)
        .map_err(|e| e.to_string())?;
    sim.run_until(30.0, |_| ControlFlow::Continue(())).map_err(|e| e.to_string())?;
    Ok(sim.state().clone())
}

/// The analysis over `k_os × scales` from the base scenario at `path` (`paper_balanced.toml`),
/// and the critical gain at each of `scales` and `more_scales`.
pub fn analyze(
    path: &Path,
    k_os: &[f64],
    scales: &[f64],
    more_scales: &[f64],
) -> Result<LinearResults, String> {
    let fail = |e: SimError| format!("linearization: {e}");
    let base = Scenario::load(path).map_err(|e| e.to_string())?;
    let guess = converged_state(&base)?;
    // The equilibrium does not depend on K_o or the damping (at rest with R = R_d neither
    // acts); refine it once and start every analysis there.
    let settings = StabilitySettings {
        equilibrium: EquilibriumSettings { hold_attitude: true, ..Default::default() },
        ..Default::default()
    };
    let at = |k_o: f64, scale: f64, from: &State| -> Result<Stability, SimError> {
        let mut c = controller(&base.controller, k_o, scale)?;
        stability(&base.system, &mut c, from, 0.0, &settings)
    };
    let table_ii = at(0.24, 1.0, &guess).map_err(fail)?;
    let eq = table_ii.equilibrium.state.clone();
    let spectrum = &table_ii.spectrum;
    let rightmost = spectrum
        .of_kind(ModeKind::Dynamic)
        .max_by(|a, b| a.re.total_cmp(&b.re))
        .map_or((f64::NAN, f64::NAN), |l| (l.re, l.im.abs()));
    let counts = (
        spectrum.count(ModeKind::Zero),
        spectrum.count(ModeKind::Baumgarte),
        spectrum.count(ModeKind::Dynamic),
    );
    let mut grid = Vec::with_capacity(k_os.len() * scales.len());
    for &k_o in k_os {
        for &scale in scales {
            let a = at(k_o, scale, &eq).map_err(fail)?.spectrum.spectral_abscissa();
            grid.push((k_o, scale, a));
        }
    }
    let mut critical = Vec::with_capacity(scales.len() + more_scales.len());
    for &scale in scales.iter().chain(more_scales) {
        let build =
            |k: f64| Ok((base.system.clone(), controller(&base.controller, k, scale)?, eq.clone()));
        let k_star = critical_gain(build, BRACKET, 1e-4, &settings).ok().map(|c| c.gain);
        critical.push((scale, k_star));
    }
    Ok(LinearResults {
        equilibrium_residual: table_ii.equilibrium.residual,
        equilibrium_attitude_error: table_ii.equilibrium.attitude_error.unwrap_or(f64::NAN),
        counts,
        table_ii: (spectrum.spectral_abscissa(), rightmost),
        grid,
        critical,
    })
}

/// `attitude_gain,damping_scale,spectral_abscissa` rows.
pub fn grid_csv(results: &LinearResults) -> String {
    let mut s = String::from("attitude_gain,damping_scale,spectral_abscissa\n");
    for (k, c, a) in &results.grid {
        s.push_str(&format!("{k},{c},{a}\n"));
    }
    s
}

/// `damping_scale,critical_attitude_gain` rows (empty where there is no crossing).
pub fn critical_csv(results: &LinearResults) -> String {
    let mut s = String::from("damping_scale,critical_attitude_gain\n");
    for (c, k) in &results.critical {
        s.push_str(&format!("{c},{}\n", k.map_or(String::new(), |k| k.to_string())));
    }
    s
}

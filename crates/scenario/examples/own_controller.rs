//! A controller of your own, simulated through the public API: the paper's stable-grasp term
//! plus a joint-space PD that holds the initial grasp configuration (no attitude control).
//!
//!     cargo run --release -p softgrasp-scenario --example own_controller

use softgrasp_control::{ControlError, ControlInput, Controller, PaperController, Terms};
use softgrasp_scenario::Scenario;
use softgrasp_sim::{Diagnostics, Integration, Simulator, compute_diagnostics};
use std::ops::ControlFlow;

/// `u = u_grasp + K_p (q_0 - q) - K_d q̇`.
struct HoldGrasp {
    grasp: PaperController,
    q0: Vec<f64>,
    kp: f64,
    kd: f64,
}

impl Controller for HoldGrasp {
    fn torques(&mut self, input: &ControlInput<'_>, u: &mut [f64]) -> Result<(), ControlError> {
        self.grasp.torques(input, u)?;
        for (i, u) in u.iter_mut().enumerate() {
            *u += self.kp * (self.q0[i] - input.q[i]) - self.kd * input.q_dot[i];
        }
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = env!("CARGO_MANIFEST_DIR");
    let scenario = Scenario::load(format!("{dir}/../../scenarios/paper_converging.toml"))?;
    // The paper's grasping term alone: no damping, no attitude regulation.
    let mut grasp = scenario.controller.clone();
    grasp.set_terms(Terms { grasp: true, damping: false, attitude: false });
    let q0 = scenario.initial.q.as_slice().to_vec();
    let controller = HoldGrasp { grasp, q0, kp: 0.5, kd: 0.2 };

    let (system, start) = (scenario.system.clone(), scenario.initial.clone());
    let mut sim = Simulator::new(system, controller, Integration::Rk4 { step: 1e-3 }, start, 0.0)?;
    sim.run_until(2.0, |_| ControlFlow::Continue(()))?;
    let mut diag = Diagnostics::new(sim.system(), sim.controller());
    let (ws, state) = (sim.workspace(), sim.state());
    compute_diagnostics(sim.system(), ws, sim.controller(), state, sim.t(), &mut diag);
    let drift = (&state.q - &scenario.initial.q).amax();
    let forces: Vec<f64> = ws.contact.contacts.iter().map(|c| c.normal_force).collect();
    println!("2 s: joint drift {drift:.2e} rad, forces {forces:.3?} N, E {:.4} J", diag.energy);
    Ok(())
}

//! Test support: two opposing three-joint fingers squeezing a box across y, a deterministic
//! random generator, admissible random states and energy finite differences.

#![allow(dead_code)]

use nalgebra::{DVector, Matrix3, Vector3};
use softgrasp_contact::{ContactModel, Fingertip, Polyhedron, RigidObject};
use softgrasp_control::{PaperController, PaperGains, Terms};
use softgrasp_multibody::Model;
use softgrasp_sim::{
    Diagnostics, Integration, SimError, Simulator, State, System, Workspace, diagnostics, evaluate,
};
use softgrasp_spatial::so3;
use std::ops::ControlFlow;

/// One finger: yaw (z) at the base, then two pitch joints (x) with 0.12 m links along +y, the
/// hemisphere centre at the end of the last link. Finger 2 is finger 1 turned by π about z.
fn finger(p: &str, y: f64, yaw: f64, mass: f64) -> String {
    let link = |name: &str, com: f64, m: f64| {
        let i_small = if m > 0.0 { 1e-6 } else { 0.0 };
        let i_long = m * 0.12 * 0.12 / 12.0 + i_small;
        format!(
            r#"<link name="{p}_{name}"><inertial><origin xyz="0 {com} 0"/><mass value="{m}"/>
            <inertia ixx="{i_long}" ixy="0" ixz="0" iyy="{i_small}" iyz="0" izz="{i_long}"/></inertial></link>"#
        )
    };
    let base = if mass > 0.0 {
        format!(
            r#"<link name="{p}_base"><inertial><mass value="{mass}"/>
            <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>"#
        )
    } else {
        format!(r#"<link name="{p}_base"/>"#)
    };
    format!(
        r#"
  <joint name="{p}_yaw" type="continuous"><parent link="world"/><child link="{p}_base"/>
    <origin xyz="0 {y} 0" rpy="0 0 {yaw}"/><axis xyz="0 0 1"/></joint>
  {base}
  <joint name="{p}_pitch1" type="continuous"><parent link="{p}_base"/><child link="{p}_l1"/>
    <origin xyz="0 0 0"/><axis xyz="1 0 0"/></joint>
  {l1}
  <joint name="{p}_pitch2" type="continuous"><parent link="{p}_l1"/><child link="{p}_l2"/>
    <origin xyz="0 0.12 0"/><axis xyz="1 0 0"/></joint>
  {l2}
  <joint name="{p}_tip_joint" type="fixed"><parent link="{p}_l2"/><child link="{p}_tip"/>
    <origin xyz="0 0.12 0"/></joint>
  <link name="{p}_tip"/>"#,
        l1 = link("l1", 0.06, mass),
        l2 = link("l2", 0.06, mass),
    )
}

/// The two-finger robot; `mass` per link (0 makes the mass matrix singular).
pub fn two_finger_urdf(mass: f64) -> String {
    format!(
        r#"<robot name="two_finger"><link name="world"/>{}{}</robot>"#,
        finger("f1", -0.3, 0.0, mass),
        finger("f2", 0.3, std::f64::consts::PI, mass)
    )
}

/// Half-size of the box along y: faces at y = ±0.05; ±0.08 along x and z.
pub const HALF_Y: f64 = 0.05;

/// Pitch angle that puts a fingertip centre at y = ∓(0.05 + 0.06) (Δr = 6 cm, f = 10 N).
pub fn nominal_pitch() -> f64 {
    ((0.3 - HALF_Y - 0.06) / 0.24_f64).acos()
}

pub fn nominal_q() -> DVector<f64> {
    let a = nominal_pitch();
    DVector::from_row_slice(&[0.0, a, -2.0 * a, 0.0, a, -2.0 * a])
}

pub struct Setup {
    pub system: System,
    pub controller: PaperController,
    pub ws: Workspace,
    pub diag: Diagnostics,
}

impl Setup {
    /// [`evaluate`] at `state` (time 0) into `self.ws`.
    pub fn evaluate(&mut self, state: &State) -> Result<(), SimError> {
        evaluate(&self.system, &mut self.ws, &mut self.controller, state, 0.0).map(|_| ())
    }

    /// [`diagnostics`] at `(state, t)` into `self.diag`.
    pub fn diagnostics(&mut self, state: &State, t: f64) -> Result<(), SimError> {
        diagnostics(&self.system, &mut self.ws, &mut self.controller, state, t, &mut self.diag)
    }

    /// A fixed-step RK4 simulator of this setup from `state` at `t = 0`.
    pub fn simulator(&self, state: &State, step: f64) -> Simulator<PaperController> {
        let (system, controller) = (self.system.clone(), self.controller.clone());
        Simulator::new(system, controller, Integration::Rk4 { step }, state.clone(), 0.0).unwrap()
    }

    /// The state after one RK4 step of `h` (negative: backwards) from `state`.
    pub fn step(&self, state: &State, h: f64) -> State {
        let mut sim = self.simulator(state, h.abs());
        sim.run_until(h, |_| ControlFlow::Continue(())).unwrap();
        sim.state().clone()
    }
}

/// The two-finger system with `f_d`, `K_o`, `R_d`, joint damping `c` and twist viscosity `b`.
pub fn setup(f_d: f64, k_o: f64, r_d: Matrix3<f64>, c: f64, b: f64, link_mass: f64) -> Setup {
    setup_with_gravity(f_d, k_o, r_d, c, b, link_mass, Vector3::zeros())
}

pub fn setup_with_gravity(
    f_d: f64,
    k_o: f64,
    r_d: Matrix3<f64>,
    c: f64,
    b: f64,
    link_mass: f64,
    g: Vector3<f64>,
) -> Setup {
    let model = Model::from_urdf_str(&two_finger_urdf(link_mass), "two_finger.urdf").unwrap();
    let planes = [
        (Vector3::new(0.0, -1.0, 0.0), HALF_Y),
        (Vector3::new(0.0, 1.0, 0.0), HALF_Y),
        (Vector3::new(1.0, 0.0, 0.0), 0.08),
        (Vector3::new(-1.0, 0.0, 0.0), 0.08),
        (Vector3::new(0.0, 0.0, 1.0), 0.08),
        (Vector3::new(0.0, 0.0, -1.0), 0.08),
    ];
    let shape = Polyhedron::from_planes(&planes).unwrap();
    let object = RigidObject::with_uniform_density(shape, 0.05).unwrap();
    let tips = [0, 1].map(|face| Fingertip { twist_viscosity: b, ..Fingertip::paper(face) });
    let contact = ContactModel::new(object, tips.to_vec()).unwrap();
    let fingers = System::finger_frames(&model, &["f1_tip", "f2_tip"]).unwrap();
    let n = model.nv();
    let gains = PaperGains {
        desired_force: f_d,
        fingertip_radii: vec![0.07; 2],
        joint_damping: vec![c; n],
        attitude_gain: k_o,
        R_d: r_d,
    };
    let controller = PaperController::new(gains, Terms::ALL).unwrap();
    let system = System::new(model, fingers, contact).unwrap().with_gravity(g).unwrap();
    let ws = Workspace::new(&system);
    let diag = Diagnostics::new(&system, &controller);
    Setup { system, controller, ws, diag }
}

pub use softgrasp_testkit::{Rng, project_admissible};

/// A random state near the nominal grasp with velocities satisfying `A v = 0`, or `None` if the
/// draw is outside the contact model's validity.
pub fn random_admissible_state(s: &mut Setup, rng: &mut Rng, speed: f64) -> Option<State> {
    let q = nominal_q() + rng.dvec(6, 0.02);
    let mut state = State::at_rest(q, rng.vec3(0.003), so3::exp(&rng.vec3(0.05)));
    state.v = rng.dvec(12, speed);
    s.evaluate(&state).ok()?;
    state.v = project_admissible(&s.ws.contact.constraint_rows, &state.v);
    s.evaluate(&state).ok()?;
    Some(state)
}

/// Energy, and the balance's predicted rate, after one RK4 step of `h` (negative: backwards)
/// from `state` under any controller.
pub fn energy_after_with<C: softgrasp_control::Controller + Clone>(
    system: &System,
    controller: &C,
    state: &State,
    h: f64,
) -> (f64, f64) {
    let integration = Integration::Rk4 { step: h.abs().max(f64::MIN_POSITIVE) };
    let mut sim =
        Simulator::new(system.clone(), controller.clone(), integration, state.clone(), 0.0)
            .unwrap();
    if h != 0.0 {
        sim.run_until(h, |_| ControlFlow::Continue(())).unwrap();
    }
    let mut diag = Diagnostics::new(system, controller);
    let (ws, x) = (sim.workspace(), sim.state());
    softgrasp_sim::compute_diagnostics(system, ws, sim.controller(), x, sim.t(), &mut diag);
    (diag.energy, diag.energy_rate)
}

/// Energy after one RK4 step of `h` from `state`.
pub fn energy_after(s: &mut Setup, state: &State, h: f64) -> f64 {
    let x = s.step(state, h);
    s.diagnostics(&x, h).unwrap();
    s.diag.energy
}

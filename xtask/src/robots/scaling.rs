//! `robots/scaling/hand_N.urdf` and `scenarios/scaling/hand_N.toml`: the paper hand-arm's 5-DOF
//! arm with N identical 4-DOF fingers (N = [`FINGER_COUNTS`]), grasping a regular N-gon prism
//! (a box for N = 2) with one fingertip at the centre of each side face, for the closed loop's
//! cost against the number of fingers (docs/robots.md §6).
//!
//! Finger k (k = 1..N) is the paper's finger 2/3 (Table I links, r = 0.070 m) mounted on the
//! palm circle of radius [`MOUNT_RADIUS`] at the palm angle `φ_k = -π/2 + 2π (k - 1) / N`, its
//! base frame's `x_F` toward the palm centre. At the grasp the arm has the paper grasp's posture
//! (palm normal along world -y), the prism's axis is the palm normal, and every finger, at
//! abduction 0, reaches its face's normal through the face centre with its distal link along
//! the inward normal: a planar two-link problem with a closed-form solution, the same for every
//! finger and every N. That solution, rounded to 1e-6 rad, is the scenario's IK seed.

use super::checks::{Posed, Report};
use super::paper_hand_arm::{
    self as paper, FINGER_LEN, FINGER_SPLAY, GRASP_ARM, PALM_Z, TIP_RADIUS,
};
use super::pyfmt::snap_zero;
use super::urdf::Urdf;
use nalgebra::{Matrix3, Vector3};
use softgrasp_multibody::Model;
use softgrasp_scenario::{IK_TOLERANCE, SINGULAR_GRASP_RATIO, Scenario};
use softgrasp_spec::{
    AttitudeSpec, ControlSpec, FingerSpec, InitialSpec, IntegratorSpec, ObjectSpec, RobotSpec,
    ScenarioFile, ShapeSpec, SimulationSpec,
};
use std::f64::consts::{FRAC_PI_2, PI};
use std::path::Path;

/// The hands generated.
pub const FINGER_COUNTS: [usize; 5] = [2, 3, 4, 6, 8];
/// Finger mounts on the palm face, m (the paper hand's 0.30).
const MOUNT_RADIUS: f64 = 0.30;
/// Distance of each pressed face from the object's centre (the N-gon's apothem), m.
const APOTHEM: f64 = 0.15;
/// The N = 2 box's half width across its two free side faces, m.
const BOX_FREE_HALF_WIDTH: f64 = 0.10;
/// The prism's length along the palm normal, m.
const LENGTH: f64 = 0.30;
/// The object's centre lies this far in front of the palm face along the palm normal, m.
const PALM_TO_OBJECT: f64 = 0.40;
/// Fingertip law (Table I's k = 1e5 N/m²) and desired force: the deformation is
/// `sqrt(f_d / k) = 0.01` m, the paper grasp's 1 cm.
const STIFFNESS: f64 = 1.0e5;
const DESIRED_FORCE: f64 = 10.0;
const DEPTH: f64 = 0.01;
const OBJECT_MASS: f64 = 0.1;
/// `C` (N m s/rad): paper_converging.toml's arm and 4-DOF-finger values (ten times Table II).
const ARM_DAMPING: [f64; 5] = [1.673, 1.085, 1.225, 0.463, 0.295];
const FINGER_DAMPING: [f64; 4] = [0.078, 0.130, 0.053, 0.0165];

/// The palm angle of finger `k` (0-based) of `n`.
fn palm_angle(k: usize, n: usize) -> f64 {
    -FRAC_PI_2 + 2.0 * PI * k as f64 / n as f64
}

/// The file stem of the hand with `n` fingers.
pub fn stem(n: usize) -> String {
    format!("hand_{n}")
}

pub fn urdf(n: usize) -> Urdf {
    let header = format!(
        "
softgrasp scaling hand: the paper hand-arm's 5-DOF arm (arm_j1..arm_j5, Table I) with {n}
identical 4-DOF fingers (fK_j1 abduction, fK_j2..fK_j4 flexion; Table I's finger links) mounted
on the palm circle of radius 0.3 at the palm angles -pi/2 + 2 pi (K - 1) / {n}; {dof} DOF, joints
in the order q = (q_a, q_01, ..., q_0{n}). For the closed-loop cost against the number of
fingers: see docs/robots.md section 6 and scenarios/scaling/hand_{n}.toml.
tip1..tip{n}: centres of the fingertip hemispheres (radius 0.070 m), pole along the distal link's
+z. No damping: the controller supplies it.
",
        dof = 5 + 4 * n
    );
    let mut u = Urdf::new(&stem(n), &header);
    paper::arm(&mut u);
    for k in 0..n {
        let phi = palm_angle(k, n);
        let mount = [MOUNT_RADIUS * phi.cos(), MOUNT_RADIUS * phi.sin(), PALM_Z];
        // x_F toward the palm centre: the base frame's yaw is the mount's angle plus π.
        paper::finger(&mut u, k + 1, mount, [0.0, -FINGER_SPLAY, phi + PI], false);
    }
    u
}

/// The outward normals (object frame) and offsets of the object's faces: the N pressed side
/// faces in finger order, then (N = 2) the two free side faces, then the two ends.
///
/// At the grasp `R_WO = I` and the palm frame is `(x, z, -y)` of the world, so the face of the
/// finger at palm angle φ has the normal `(cos φ, 0, sin φ)`; the prism's axis is the object y.
fn faces(n: usize) -> Vec<([f64; 3], f64)> {
    let mut faces: Vec<([f64; 3], f64)> = (0..n)
        .map(|k| {
            let phi = palm_angle(k, n);
            ([snap_zero(phi.cos()), 0.0, snap_zero(phi.sin())], APOTHEM)
        })
        .collect();
    if n == 2 {
        faces.extend([
            ([1.0, 0.0, 0.0], BOX_FREE_HALF_WIDTH),
            ([-1.0, 0.0, 0.0], BOX_FREE_HALF_WIDTH),
        ]);
    }
    faces.extend([([0.0, 1.0, 0.0], LENGTH / 2.0), ([0.0, -1.0, 0.0], LENGTH / 2.0)]);
    faces
}

/// The finger angles at the grasp, `(abduction, flexion 1, 2, 3)`: in the finger's plane (u
/// radial from the palm axis, w along the palm normal from the palm face) the mount is at
/// `(ρ, 0)`, the distal link lies along `-u` with the tip centre at `(Y + r - δ, D)`, and links 1
/// and 2 reach the distal joint with the elbow outward. A link's direction is its angle from
/// `+w` toward the palm axis: `-splay + q2`, `+ q3`, `+ q4 = π/2`.
fn finger_grasp() -> [f64; 4] {
    let [l1, l2, l3] = FINGER_LEN;
    let du = APOTHEM + TIP_RADIUS - DEPTH + l3 - MOUNT_RADIUS;
    let dw = PALM_TO_OBJECT;
    let reach = du.hypot(dw);
    let toward = (-du).atan2(dw);
    let at_mount = ((l1 * l1 + reach * reach - l2 * l2) / (2.0 * l1 * reach)).acos();
    let at_distal = ((l2 * l2 + reach * reach - l1 * l1) / (2.0 * l2 * reach)).acos();
    let (link1, link2) = (toward - at_mount, toward + at_distal);
    [0.0, link1 + FINGER_SPLAY, link2 - link1, FRAC_PI_2 - link2]
}

/// The IK seed: the paper grasp's arm posture and [`finger_grasp`] rounded to 1e-6 rad.
fn q_guess(n: usize) -> Vec<f64> {
    let finger = finger_grasp().map(|q| (q * 1e6).round() / 1e6);
    GRASP_ARM.iter().chain(finger.iter().cycle().take(4 * n)).copied().collect()
}

/// The object's centre at the grasp: in front of the palm by the palm's thickness plus
/// [`PALM_TO_OBJECT`] along the palm normal, world -y, at the paper grasp.
fn object_position(model: &Model, n: usize) -> Result<Vector3<f64>, String> {
    let X_WP = Posed::new(model, &q_guess(n))?.place("arm_link3")?;
    Ok(X_WP.translation + X_WP.rotation.column(2) * (PALM_Z + PALM_TO_OBJECT))
}

pub fn scenario(n: usize, urdf_text: &str) -> Result<String, String> {
    let model = Model::from_urdf_str(urdf_text, &format!("robots/scaling/{}.urdf", stem(n)))
        .map_err(|e| e.to_string())?;
    let p_WO = object_position(&model, n)?;
    let (normals, offsets) = faces(n).into_iter().unzip();
    let spec = ScenarioFile {
        name: Some(stem(n)),
        description: Some(format!(
            "Paper arm with {n} fingers of 4 DOF ({} DOF) on a {}, one fingertip per side face",
            5 + 4 * n,
            if n == 2 { "box" } else { "regular polygonal prism" }
        )),
        robot: RobotSpec {
            urdf: format!("../../robots/scaling/{}.urdf", stem(n)).into(),
            gravity: [0.0; 3],
        },
        object: ObjectSpec {
            mass: OBJECT_MASS,
            inertia: None,
            shape: ShapeSpec::Planes { normals, offsets },
            position: p_WO.map(snap_zero).into(),
            attitude: AttitudeSpec::AxisAngle([0.0; 3]),
        },
        fingers: (1..=n)
            .map(|k| FingerSpec {
                link: format!("tip{k}"),
                face: k - 1,
                contact_point: [0.0, 0.0],
                depth: DEPTH,
                radius: TIP_RADIUS,
                stiffness: STIFFNESS,
                damping_coefficient: 1.0,
                twist_viscosity: Some(1.0e-3),
                friction: None,
            })
            .collect(),
        control: ControlSpec {
            desired_force: DESIRED_FORCE,
            joint_damping: ARM_DAMPING
                .iter()
                .chain(FINGER_DAMPING.iter().cycle().take(4 * n))
                .copied()
                .collect(),
            attitude_gain: 0.024,
            desired_attitude: AttitudeSpec::AxisAngle([0.1, 0.2, 0.2]),
            terms: None,
            trajectory: None,
            gravity_compensation: None,
        },
        initial: InitialSpec { q_guess: Some(q_guess(n)), settle: None },
        simulation: SimulationSpec {
            duration: 1.0,
            record_rate: 100.0,
            integrator: IntegratorSpec::Rk4 { step: 5.0e-4 },
            baumgarte: None,
            face_margin: None,
            max_steps: None,
            on_slip: None,
        },
        sensor: None,
        disturbances: Vec::new(),
    };
    let body =
        toml::to_string(&spec).map_err(|e| format!("scenarios/scaling/{}.toml: {e}", stem(n)))?;
    Ok(format!(
        "# Scaling study (docs/robots.md §6): the closed loop with {n} fingers, n = 5 + 4 * {n} = {} joints.\n\
         # Generated by `cargo xtask robots` (xtask/src/robots/scaling.rs); edit the generator, not this file.\n\
         # Equal forces are an equilibrium: each contact is at its face's centre, on a line through the\n\
         # centre of mass, and the faces' normals sum to zero. f_d = k depth² = 10 N, Table I's tips;\n\
         # C is paper_converging.toml's, K_o small, no settling; the IK seed is the closed-form grasp.\n\
         {body}",
        5 + 4 * n
    ))
}

/// Loads `scenarios/scaling/hand_<n>.toml` under `root` with [`Scenario::load`], which solves the
/// grasp IK and refuses an unreachable or singular grasp, and checks the grasp: `5 + 4n` joints,
/// the closed-form seed within 1e-5 m of the targets (its angles are rounded to 1e-6 rad), the
/// IK converged and regular, every pole within 1° of its face's inward normal `C_iY`, the tips
/// more than `2r` apart.
pub fn check(root: &Path, n: usize, report: &mut Report) -> Result<(), String> {
    let file = format!("scenarios/scaling/{}.toml", stem(n));
    let scenario = match Scenario::load(root.join(&file)) {
        Ok(s) => s,
        Err(e) => {
            report.check(false, e.to_string());
            return Ok(());
        }
    };
    let model = scenario.system.model();
    let posed = Posed::new(model, scenario.grasp.q.as_slice())?;
    let seed = Posed::new(model, &q_guess(n))?;
    let p_WO = Vector3::from(scenario.spec.object.position);
    let R_WO = Matrix3::identity();
    let (mut worst_pole, mut seed_error, mut tips) = (0.0f64, 0.0f64, Vec::new());
    for (f, (normal, offset)) in faces(n).iter().take(n).enumerate() {
        let tip = format!("tip{}", f + 1);
        let X_WT = posed.place(&tip)?;
        let n_W = R_WO * Vector3::from(*normal);
        let cos = (-X_WT.rotation.column(2).dot(&n_W)).clamp(-1.0, 1.0);
        worst_pole = worst_pole.max(cos.acos().to_degrees());
        tips.push(X_WT.translation);
        let target = p_WO + n_W * (offset + TIP_RADIUS - DEPTH);
        seed_error = seed_error.max((seed.place(&tip)?.translation - target).norm());
    }
    let closest = (0..n)
        .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
        .map(|(a, b)| (tips[a] - tips[b]).norm())
        .fold(f64::INFINITY, f64::min);
    let g = &scenario.grasp;
    let (s_min, s_max) = g.jacobian_singular_values;
    report.check(
        model.nq() == 5 + 4 * n
            && seed_error < 1e-5
            && g.residual < IK_TOLERANCE
            && s_min >= SINGULAR_GRASP_RATIO * s_max
            && worst_pole < 1.0
            && closest > 2.0 * TIP_RADIUS,
        format!(
            "{file}: loads, {} joints (needs 5 + 4 * {n}), the closed-form seed's tips \
             {seed_error:.1e} m from their targets (needs < 1e-5), IK residual {:.1e} m after {} \
             iterations (needs < {IK_TOLERANCE:e}), tip Jacobian singular values {s_min:.4} to \
             {s_max:.4}, poles at most {worst_pole:.4}° from C_iY (needs < 1°), tips at least \
             {closest:.4} m apart (needs > 2r = {})",
            model.nq(),
            g.residual,
            g.iterations,
            2.0 * TIP_RADIUS
        ),
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The desired force is the one at the scenario's deformation: `f_d = k δ²`, so equal
    /// deformations start the grasp at its equilibrium.
    #[test]
    fn desired_force_is_the_force_at_the_initial_depth() {
        assert!((STIFFNESS * DEPTH * DEPTH - DESIRED_FORCE).abs() < 1e-12 * DESIRED_FORCE);
    }

    /// The regular polygon's pressed-face normals sum to zero (equal forces balance) and are
    /// unit; the box's free faces are ±x, perpendicular to its pressed ±z.
    #[test]
    fn pressed_faces_balance() {
        for n in FINGER_COUNTS {
            let faces = faces(n);
            assert_eq!(faces.len(), n + if n == 2 { 4 } else { 2 });
            let sum: Vector3<f64> = faces[..n].iter().map(|(f, _)| Vector3::from(*f)).sum();
            assert!(sum.norm() < 1e-15, "N = {n}: {sum:?}");
            assert!(faces[..n].iter().all(|(f, _)| (Vector3::from(*f).norm() - 1.0).abs() < 1e-15));
        }
    }
}

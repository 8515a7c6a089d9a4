//! `four_finger_hand.urdf`: a four-fingered hand-arm for a box grasped on four faces (our
//! design; docs/robots.md §5), and the check of its documented grasp (§5.4).

use super::checks::{Posed, Report};
use super::pyfmt::{fmt, vec};
use super::solids::{box_moments, cylinder_moments};
use super::urdf::{Inertial, Joint, Kind, Limit, Urdf};
use nalgebra::{DVector, Matrix3, Matrix3x4, Vector3};
use softgrasp_contact::Polyhedron;
use softgrasp_multibody::{JointKind, Model};
use softgrasp_scenario::{IK_TOLERANCE, solve_grasp};
use std::f64::consts::{FRAC_PI_2, PI};

/// Upper arm, forearm, m.
const ARM_LEN: [f64; 2] = [0.80, 0.60];
const ARM_MASS: [f64; 2] = [2.0, 1.2];
/// Solid-cylinder radii of the arm links' inertias, m.
const ARM_RADIUS: [f64; 2] = [0.040, 0.035];
/// Palm plate (x, y, z), m; fingers mount on its face z = 0.03.
const PALM_DIMS: [f64; 3] = [0.14, 0.14, 0.03];
const PALM_MASS: f64 = 0.3;
/// Proximal, middle, distal (joint to tip centre), m.
const FINGER_LEN: [f64; 3] = [0.060, 0.045, 0.035];
/// The distal mass includes the soft hemisphere.
const FINGER_MASS: [f64; 3] = [0.040, 0.030, 0.030];
/// Cylinder radii of the finger links' inertias (distal: with the tip), also their capsule
/// radii in the clearance check, m.
const FINGER_RADIUS: [f64; 3] = [0.010, 0.010, 0.015];
/// Along each link's z, m.
const FINGER_COM: [f64; 3] = [0.030, 0.0225, 0.030];
/// The distal inertia is that of a cylinder of radius 0.015 enveloping link and tip, m.
const DISTAL_BODY_LEN: f64 = 0.05;
const TIP_RADIUS: f64 = 0.025;
/// Finger mounts on the palm face, at (0, ∓r) and (∓r, 0), m.
const MOUNT_RADIUS: f64 = 0.055;
/// Outward splay of each finger base about its `y_F`, rad.
const SPLAY: f64 = 0.2;
/// Finger i: mount on the palm face and yaw of its base frame `F_i` (`x_F` toward the palm
/// centre). The face it reaches at the documented grasp is in the comment.
const FINGERS: [([f64; 2], f64); 4] = [
    ([0.0, -MOUNT_RADIUS], FRAC_PI_2), // object +x face
    ([0.0, MOUNT_RADIUS], -FRAC_PI_2), // object -x face
    ([-MOUNT_RADIUS, 0.0], 0.0),       // object +z face
    ([MOUNT_RADIUS, 0.0], PI),         // object -z face
];
const ARM_LIMIT: [(f64, f64); 3] = [(-3.0, 3.0), (-2.5, 2.5), (-2.6, 2.6)];
const ARM_EFFORT: f64 = 80.0;
const ARM_VELOCITY: f64 = 4.0;
const ABD_LIMIT: (f64, f64) = (-0.6, 0.6);
const FLEX_LIMIT: (f64, f64) = (-1.2, 2.2);
const FINGER_EFFORT: f64 = 5.0;
const FINGER_VELOCITY: f64 = 10.0;

const HEADER: &str = "
softgrasp: a four-fingered hand-arm (our design, not from the paper) for grasping a box with
one fingertip on each of four faces. Numbers are invented but plausible; see docs/robots.md §5.

19 DOF, one tree: 3-DOF arm (arm_j1 shoulder yaw, arm_j2 shoulder pitch, arm_j3 elbow pitch),
a palm plate fixed to the forearm, four fingers of 4 DOF (fN_j1 abduction, fN_j2..fN_j4
flexion), joints in the order q = (q_a, q_01, q_02, q_03, q_04).
Every massive link has its axis along its local z from its proximal joint (z = 0); centres of
mass on that axis; inertias of solid cylinders (arm, fingers) and a plate (palm). Links without
<inertial> are massless frames where two joints share a point (shoulder, finger bases).
tip1..tip4: centres x_0i of the fingertip hemispheres (radius 0.025 m), at the distal end of
each last finger link; the hemisphere's pole points along that link's +z.
No damping: the controller supplies it.
";

pub fn urdf() -> Urdf {
    let mut u = Urdf::new("four_finger_hand", HEADER);
    let arm = |i: usize| Kind::Revolute(Limit::new(ARM_LIMIT[i], ARM_EFFORT, ARM_VELOCITY));
    let arm_link = |k: usize| {
        Inertial::diagonal(
            ARM_MASS[k],
            [0.0, 0.0, ARM_LEN[k] / 2.0],
            cylinder_moments(ARM_MASS[k], ARM_RADIUS[k], ARM_LEN[k]),
        )
    };
    u.frame("base_link", Some("fixed base, world frame (massless root)"));
    u.blank();
    u.comment(
        "===== arm: shoulder yaw (z) + shoulder pitch (y) at one point, elbow pitch (y) =====",
    );
    u.joint(&Joint {
        name: "arm_j1",
        kind: arm(0),
        parent: "base_link",
        child: "arm_shoulder_yaw_link",
        axis: Some([0.0, 0.0, 1.0]),
        comment: Some("shoulder yaw about world z"),
        ..Joint::default()
    });
    u.frame("arm_shoulder_yaw_link", Some("massless: shoulder yaw and pitch share one point"));
    u.joint(&Joint {
        name: "arm_j2",
        kind: arm(1),
        parent: "arm_shoulder_yaw_link",
        child: "arm_link1",
        axis: Some([0.0, 1.0, 0.0]),
        comment: Some("shoulder pitch"),
        ..Joint::default()
    });
    let solid = |name: &str, k: usize| {
        format!(
            "{name}: l={}, m={}, solid cylinder r={}",
            fmt(ARM_LEN[k]),
            fmt(ARM_MASS[k]),
            fmt(ARM_RADIUS[k])
        )
    };
    u.link("arm_link1", &arm_link(0), Some(&solid("upper arm", 0)));
    u.joint(&Joint {
        name: "arm_j3",
        kind: arm(2),
        parent: "arm_link1",
        child: "arm_link2",
        xyz: [0.0, 0.0, ARM_LEN[0]],
        axis: Some([0.0, 1.0, 0.0]),
        comment: Some("elbow pitch at the end of link 1"),
        ..Joint::default()
    });
    u.link("arm_link2", &arm_link(1), Some(&solid("forearm", 1)));
    u.joint(&Joint {
        name: "palm_joint",
        parent: "arm_link2",
        child: "palm",
        xyz: [0.0, 0.0, ARM_LEN[1]],
        comment: Some("palm plate fixed to the end of the forearm"),
        ..Joint::default()
    });
    let [px, py, pz] = PALM_DIMS;
    u.link(
        "palm",
        &Inertial::diagonal(PALM_MASS, [0.0, 0.0, pz / 2.0], box_moments(PALM_MASS, PALM_DIMS)),
        Some(&format!(
            "palm: plate {} x {} x {}, m={}; fingers mount on its face z={}",
            fmt(px),
            fmt(py),
            fmt(pz),
            fmt(PALM_MASS),
            fmt(pz)
        )),
    );
    let flex = Kind::Revolute(Limit::new(FLEX_LIMIT, FINGER_EFFORT, FINGER_VELOCITY));
    for (f, ([mx, my], yaw)) in FINGERS.iter().enumerate() {
        let i = f + 1;
        let mount = [*mx, *my, pz];
        u.blank();
        u.comment(&format!(
            "===== finger {i} (4 DOF), base frame F{i} at palm point ({}) =====",
            vec(&mount)
        ));
        let abd = format!("f{i}_abd_link");
        u.joint(&Joint {
            name: &format!("f{i}_j1"),
            kind: Kind::Revolute(Limit::new(ABD_LIMIT, FINGER_EFFORT, FINGER_VELOCITY)),
            parent: "palm",
            child: &abd,
            xyz: mount,
            rpy: [0.0, -SPLAY, *yaw],
            axis: Some([1.0, 0.0, 0.0]),
            comment: Some(&format!("finger {i} abduction about x_F")),
        });
        u.frame(&abd, Some("massless: abduction and flexion 1 share one point"));
        let (mut prev, mut offset) = (abd, [0.0; 3]);
        for k in 0..3 {
            let child = format!("f{i}_link{}", k + 1);
            u.joint(&Joint {
                name: &format!("f{i}_j{}", k + 2),
                kind: flex,
                parent: &prev,
                child: &child,
                xyz: offset,
                axis: Some([0.0, 1.0, 0.0]),
                comment: Some(&format!("finger {i} flexion {} about y", k + 1)),
                ..Joint::default()
            });
            let (m, l) = (FINGER_MASS[k], FINGER_LEN[k]);
            let body_len = if k < 2 { l } else { DISTAL_BODY_LEN };
            u.link(
                &child,
                &Inertial::diagonal(
                    m,
                    [0.0, 0.0, FINGER_COM[k]],
                    cylinder_moments(m, FINGER_RADIUS[k], body_len),
                ),
                Some(&format!(
                    "finger link {}: l={}, lg={}, m={}",
                    k + 1,
                    fmt(l),
                    fmt(FINGER_COM[k]),
                    fmt(m)
                )),
            );
            (prev, offset) = (child, [0.0, 0.0, l]);
        }
        let tip = format!("tip{i}");
        u.joint(&Joint {
            name: &format!("f{i}_tip_joint"),
            parent: &prev,
            child: &tip,
            xyz: [0.0, 0.0, FINGER_LEN[2]],
            comment: Some(&format!("fingertip hemisphere centre x_0{i} (r = {})", fmt(TIP_RADIUS))),
            ..Joint::default()
        });
        u.frame(&tip, Some("massless frame: hemisphere centre, pole along +z"));
    }
    u
}

// The documented grasp (docs/robots.md §5.4): the forearm and the palm normal horizontal along
// world +y; all four fingers at the same angles, found by damped least squares with each tip
// centre at distance r - δ from its face on the normal through the face centre and the pole
// along C_iY, rounded to 1e-6 rad.

/// Shoulder pitch of the grasp: a 3-4-5 angle, rad.
fn shoulder_pitch() -> f64 {
    0.6f64.atan2(0.8)
}
/// `fN_j1` (abduction), `fN_j2..fN_j4`, the same for every finger.
const FINGER_GRASP: [f64; 4] = [0.0, -0.746753, 0.895428, 1.622122];
/// The box: uniform, edges along the object axes (x, y, z), m; centre of mass at its centre.
const BOX_DIMS: [f64; 3] = [0.10, 0.06, 0.10];
/// Object centre of mass at the grasp (world), m; attitude `R_WO = I`.
const BOX_POS: [f64; 3] = [0.0, 1.19, 0.64];
/// Fingertip law `f = k (r - Δr)²` (eq. 9), N/m², and the desired force, N: the deformation is
/// `sqrt(f_d / k)` = 4 mm.
const TIP_K: f64 = 2.0e5;
const FD: f64 = 3.2;
/// Finger i presses face i - 1 of [`box_faces`] at its centre: tangential coordinates (X, Z).
const GRASP_CONTACTS: [[f64; 2]; 4] = [[0.0, 0.0]; 4];

/// The documented grasp configuration, in the model's joint order.
fn grasp_q() -> Vec<f64> {
    let pitch = shoulder_pitch();
    let arm = [FRAC_PI_2, pitch, FRAC_PI_2 - pitch];
    arm.iter().chain(FINGER_GRASP.iter().cycle().take(16)).copied().collect()
}

/// The box's faces: +x, -x, +z, -z (the fingers' faces), then the ±y ends.
fn box_faces() -> Result<Polyhedron, String> {
    let half = Vector3::from(BOX_DIMS) / 2.0;
    let planes: Vec<(Vector3<f64>, f64)> =
        [(0, 1.0), (0, -1.0), (2, 1.0), (2, -1.0), (1, 1.0), (1, -1.0)]
            .iter()
            .map(|&(axis, sign)| (Vector3::ith(axis, sign), half[axis]))
            .collect();
    Polyhedron::from_planes(&planes).map_err(|e| format!("four_finger_hand box: {e}"))
}

/// Distance from an object-frame point to the box `|p_k| ≤ half_k` (negative inside).
fn box_distance(p_O: &Vector3<f64>, half: &Vector3<f64>) -> f64 {
    let d = p_O.abs() - half;
    let outside = d.map(|x| x.max(0.0)).norm();
    if outside > 0.0 { outside } else { d.max() }
}

/// The documented grasp (§5.4), by the project's forward kinematics and grasp IK. Each tip:
/// `Δr = r - sqrt(f_d / k)` to 1e-5 m, the contact centre at its documented (X, Z) to 1e-5 m
/// and at least 0.02 m from every edge, the pole within 1° of `C_iY`, the finger's own tip
/// Jacobian with singular values above 0.02 m/rad, the finger links (capsules) clear of the
/// box. The tips more than `2r` apart; no two joint axes on one line; the IK from the
/// documented angles converging to them.
pub fn check_grasp(model: &Model, report: &mut Report) -> Result<(), String> {
    let q = grasp_q();
    let posed = Posed::new(model, &q)?;
    let p_WO = Vector3::from(BOX_POS);
    let R_WO = Matrix3::identity();
    let half = Vector3::from(BOX_DIMS) / 2.0;
    let depth_goal = (FD / TIP_K).sqrt();
    let delta_r_goal = TIP_RADIUS - depth_goal;
    let shape = box_faces()?;
    let mut tips = Vec::new();
    let mut targets = Vec::new();
    for (f, (face, contact)) in shape.faces().iter().zip(GRASP_CONTACTS).enumerate() {
        let i = f + 1;
        let tip = format!("tip{i}");
        let X_WT = posed.place(&tip)?;
        let p_WT = X_WT.translation;
        let n_W = R_WO * face.normal_O();
        let delta_r = n_W.dot(&(p_WT - p_WO)) - face.offset();
        let pole = (-X_WT.rotation.column(2).dot(&n_W)).clamp(-1.0, 1.0);
        let c_F = face.tangential_coordinates(&(R_WO.transpose() * (p_WT - n_W * delta_r - p_WO)));
        let margin = face.polygon().edge_margin(&c_F);
        let sv = finger_singular_values(model, &q, i)?;
        let clearance = link_clearances(&posed, i, &p_WO, &R_WO, &half)?;
        let min_clearance = clearance.iter().copied().fold(f64::INFINITY, f64::min);
        report.check(
            (delta_r - delta_r_goal).abs() < 1e-5
                && (c_F.x - contact[0]).abs() < 1e-5
                && (c_F.y - contact[1]).abs() < 1e-5
                && pole > 1f64.to_radians().cos()
                && margin > 0.02
                && sv[2] > 0.02
                && min_clearance > 0.0,
            format!(
                "four_finger_hand tip{i}: Δr = {delta_r:.6} m (needs {delta_r_goal:.6} ± 1e-5), \
                 contact centre (X, Z) = ({:.6}, {:.6}) (needs ({}, {}) ± 1e-5) {margin:.3} m \
                 from the nearest edge (needs > 0.02), pole {:.3}° from C_{i}Y (needs < 1°), \
                 finger Jacobian singular values ({:.4}, {:.4}, {:.4}) (needs > 0.02), link \
                 clearances ({:.4}, {:.4}, {:.4}) m (needs > 0)",
                c_F.x,
                c_F.y,
                contact[0],
                contact[1],
                pole.acos().to_degrees(),
                sv[0],
                sv[1],
                sv[2],
                clearance[0],
                clearance[1],
                clearance[2]
            ),
        );
        tips.push(p_WT);
        let p_O = face.normal_O() * (face.offset() + delta_r_goal)
            + face.tangent_x_O() * contact[0]
            + face.tangent_z_O() * contact[1];
        let frame =
            model.frame_id(&tip).ok_or_else(|| format!("four_finger_hand: no link '{tip}'"))?;
        targets.push((frame, p_WO + R_WO * p_O));
    }
    let closest_tips = (0..4)
        .flat_map(|a| (a + 1..4).map(move |b| (a, b)))
        .map(|(a, b)| (tips[a] - tips[b]).norm())
        .fold(f64::INFINITY, f64::min);
    report.check(
        closest_tips > 2.0 * TIP_RADIUS,
        format!(
            "four_finger_hand tips at least {closest_tips:.4} m apart (needs > 2r = {})",
            2.0 * TIP_RADIUS
        ),
    );
    let (distance, a, b) = closest_parallel_axes(model, &posed)?;
    report.check(
        distance > 1e-6,
        format!("four_finger_hand closest parallel joint axes: {a} and {b}, {distance:.4} m apart (needs > 1e-6)"),
    );
    // The documented angles are rounded to 1e-6 rad: the IK from them must reach the exact
    // targets without moving them by more than that rounding (times the finger's 1/σ).
    let q0 = DVector::from_vec(q);
    let start = solve_grasp(model, &targets, &q0, 0, 0.0).map_err(|e| e.to_string())?;
    let exact = solve_grasp(model, &targets, &q0, 100, 1e-13).map_err(|e| e.to_string())?;
    let moved = (&exact.q - &q0).amax();
    let (s_min, s_max) = exact.jacobian_singular_values;
    report.check(
        start.residual < 1e-6 && exact.residual < IK_TOLERANCE && moved < 1e-5,
        format!(
            "four_finger_hand IK from the documented angles: tips {:.1e} m from their targets \
             (needs < 1e-6), {:.1e} m after {} iterations (needs < {IK_TOLERANCE:e}), angles \
             moved by {moved:.1e} rad (needs < 1e-5); stacked tip Jacobian singular values \
             {s_min:.4} to {s_max:.4}",
            start.residual, exact.residual, exact.iterations
        ),
    );
    Ok(())
}

/// Singular values of finger `i`'s tip position Jacobian with respect to its own four joints,
/// by central differences of forward kinematics, largest first.
fn finger_singular_values(model: &Model, q: &[f64], i: usize) -> Result<[f64; 3], String> {
    let h = 1e-6;
    let tip = format!("tip{i}");
    let mut jac = Matrix3x4::zeros();
    for k in 0..4 {
        let joint = format!("f{i}_j{}", k + 1);
        let j = model
            .joint_names()
            .position(|n| n == joint)
            .ok_or_else(|| format!("four_finger_hand: no joint '{joint}'"))?;
        let moved = |dq: f64| -> Result<Vector3<f64>, String> {
            let mut q = q.to_vec();
            q[j] += dq;
            Ok(Posed::new(model, &q)?.place(&tip)?.translation)
        };
        jac.set_column(k, &((moved(h)? - moved(-h)?) / (2.0 * h)));
    }
    let mut sv: Vec<f64> = jac.singular_values().iter().copied().collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    Ok([sv[0], sv[1], sv[2]])
}

/// Clearance from the box of finger `i`'s links 1, 2 and 3 (up to the tip centre), as capsules
/// of [`FINGER_RADIUS`]: the smallest distance of 101 points along each link's axis, less the
/// radius.
fn link_clearances(
    posed: &Posed,
    i: usize,
    p_WO: &Vector3<f64>,
    R_WO: &Matrix3<f64>,
    half: &Vector3<f64>,
) -> Result<[f64; 3], String> {
    let mut ends = Vec::new();
    for link in ["link1", "link2", "link3"]
        .map(|l| format!("f{i}_{l}"))
        .into_iter()
        .chain([format!("tip{i}")])
    {
        ends.push(R_WO.transpose() * (posed.place(&link)?.translation - p_WO));
    }
    Ok([0, 1, 2].map(|k| {
        let (a, b) = (ends[k], ends[k + 1]);
        let distance = (0..=100)
            .map(|s| box_distance(&(a + (b - a) * (s as f64 / 100.0)), half))
            .fold(f64::INFINITY, f64::min);
        distance - FINGER_RADIUS[k]
    }))
}

/// The closest pair of parallel joint axes (as lines in the world) and their distance.
fn closest_parallel_axes(model: &Model, posed: &Posed) -> Result<(f64, String, String), String> {
    let mut lines = Vec::new();
    for (joint, kind) in model.joints.iter().zip(&model.kinds) {
        let (JointKind::Revolute { axis } | JointKind::Prismatic { axis }) = kind;
        // A moving joint's child link frame is its joint frame: the axis passes its origin.
        let X_WJ = posed.place(&joint.link)?;
        lines.push((joint.name.clone(), X_WJ.translation, X_WJ.rotation * axis));
    }
    let mut closest = (f64::INFINITY, String::new(), String::new());
    for (a, (name_a, p_a, d_a)) in lines.iter().enumerate() {
        for (name_b, p_b, d_b) in &lines[a + 1..] {
            if d_a.cross(d_b).norm() > 1e-9 {
                continue;
            }
            let w = p_b - p_a;
            let distance = (w - d_a * w.dot(d_a)).norm();
            if distance < closest.0 {
                closest = (distance, name_a.clone(), name_b.clone());
            }
        }
    }
    Ok(closest)
}

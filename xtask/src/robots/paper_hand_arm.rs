//! `paper_hand_arm.urdf`: Kawamura et al.'s triple-fingered hand-arm (Table I; docs/robots.md §1),
//! and the check of its documented grasp (§1.5).
//!
//! The arm and the 4-DOF finger are public: the scaling hands (`super::scaling`) are built from
//! them.

use super::checks::{Posed, Report};
use super::pyfmt::{fmt, vec};
use super::urdf::{Inertial, Joint, Kind, Limit, Urdf};
use nalgebra::{Matrix3, Vector3};
use softgrasp_contact::Polyhedron;
use softgrasp_multibody::Model;
use std::f64::consts::{FRAC_PI_2, PI};

const ARM_LEN: [f64; 3] = [1.300, 1.000, 0.175];
const ARM_COM: [f64; 3] = [0.650, 0.500, 0.0875];
const ARM_MASS: [f64; 3] = [1.3, 1.0, 0.4];
const ARM_INERTIA: [[f64; 3]; 3] =
    [[0.7453, 0.7453, 0.0260], [0.3397, 0.3397, 0.0128], [0.0291, 0.0291, 0.0500]];
/// Finger links 1-3 (Table I); the tip centre is at the distal end of link 3.
pub const FINGER_LEN: [f64; 3] = [0.300, 0.200, 0.140];
const FINGER_COM: [f64; 3] = [0.150, 0.100, 0.070];
const FINGER_MASS: [f64; 3] = [0.25, 0.15, 0.10];
const FINGER_INERTIA: [[f64; 3]; 3] = [
    [7.725e-3, 7.725e-3, 0.450e-3],
    [2.060e-3, 2.060e-3, 0.120e-3],
    [0.538e-3, 0.538e-3, 0.031e-3],
];
/// Fingertip hemisphere radius `r` (Table I), m.
pub const TIP_RADIUS: f64 = 0.070;

/// The palm: fingers mount on the distal face of arm link 3, `z = PALM_Z` in `arm_link3`.
pub const PALM_Z: f64 = ARM_LEN[2];
/// Outward splay of each finger base about its `y_F` (rpy pitch `-FINGER_SPLAY`), rad.
pub const FINGER_SPLAY: f64 = 0.2;
/// Finger i: mount on the palm (`arm_link3` frame), rpy of its base frame `F_i` (`z_F` along the
/// straight finger, `x_F` toward the palm centre), and whether it has a base twist (5 DOF).
const FINGERS: [([f64; 3], [f64; 3], bool); 3] = [
    ([0.0, -0.30, PALM_Z], [0.0, -FINGER_SPLAY, FRAC_PI_2], true), // "thumb", x_F ~ +y_palm
    ([0.30, 0.0, PALM_Z], [0.0, -FINGER_SPLAY, PI], false),        // x_F ~ -x_palm
    ([-0.30, 0.0, PALM_Z], [0.0, -FINGER_SPLAY, 0.0], false),      // x_F ~ +x_palm
];

const ARM_LIMIT: [(f64, f64); 5] =
    [(-3.0, 3.0), (-2.5, 2.5), (-2.8, 2.8), (-2.8, 2.8), (-3.0, 3.0)];
const ARM_EFFORT: f64 = 300.0;
const ARM_VELOCITY: f64 = 5.0;
/// Flexion and twist.
const FINGER_LIMIT: (f64, f64) = (-2.6, 2.6);
/// Abduction (also keeps finger 1 away from gimbal lock).
const FINGER_ABD_LIMIT: (f64, f64) = (-1.2, 1.2);
const FINGER_EFFORT: f64 = 30.0;
const FINGER_VELOCITY: f64 = 10.0;

const HEADER: &str = "
softgrasp: the triple-fingered hand-arm of Kawamura, Tahara, Kurazume, Hasegawa, \"Sensory
Feedback Attitude Control for a Grasped Object by a Multi-Fingered Hand-Arm System\", Table I.

18 DOF, one tree: 5-DOF arm (arm_j1..arm_j5), finger 1 with 5 DOF (f1_j1..f1_j5), fingers 2
and 3 with 4 DOF (f2_j1..f2_j4, f3_j1..f3_j4); joints appear in the paper's order
q = (q_a, q_01, q_02, q_03).
Lengths, centres of mass, masses and inertias are Table I's (finger masses in kg). Every
massive link has its axis along its local z, from its proximal joint (z = 0) to its distal end
(z = length); its centre of mass lies on that axis. Links without <inertial> are massless
frames needed where several joints share one point (arm shoulder, arm wrist, finger bases).
tip1, tip2, tip3: centres x_0i of the fingertip hemispheres (radius 0.070 m), at the distal end
of each last finger link; the hemisphere's pole points along that link's +z.
NOT from the paper (our choice, see docs/robots.md): joint axes, finger mounting on the palm,
joint limits, efforts, velocities. No damping: the controller supplies it.
";

const X: [f64; 3] = [1.0, 0.0, 0.0];
const Y: [f64; 3] = [0.0, 1.0, 0.0];
const Z: [f64; 3] = [0.0, 0.0, 1.0];

pub fn urdf() -> Urdf {
    let mut u = Urdf::new("paper_hand_arm", HEADER);
    arm(&mut u);
    for (i, (mount, rpy, twist)) in FINGERS.iter().enumerate() {
        finger(&mut u, i + 1, *mount, *rpy, *twist);
    }
    u
}

/// The fixed base `base_link` and the 5-DOF arm up to `arm_link3`, the palm.
pub fn arm(u: &mut Urdf) {
    let arm = |i: usize| Kind::Revolute(Limit::new(ARM_LIMIT[i], ARM_EFFORT, ARM_VELOCITY));
    let link = |k: usize| Inertial::diagonal(ARM_MASS[k], [0.0, 0.0, ARM_COM[k]], ARM_INERTIA[k]);
    u.frame("base_link", Some("fixed base, world frame (massless root)"));
    u.blank();
    u.comment("===== arm: shoulder yaw (z) + shoulder pitch (y) at the base of link 1 =====");
    u.joint(&Joint {
        name: "arm_j1",
        kind: arm(0),
        parent: "base_link",
        child: "arm_shoulder_yaw_link",
        axis: Some(Z),
        comment: Some("shoulder yaw about world z"),
        ..Joint::default()
    });
    u.frame("arm_shoulder_yaw_link", Some("massless: shoulder yaw and pitch share one point"));
    u.joint(&Joint {
        name: "arm_j2",
        kind: arm(1),
        parent: "arm_shoulder_yaw_link",
        child: "arm_link1",
        axis: Some(Y),
        comment: Some("shoulder pitch"),
        ..Joint::default()
    });
    u.link("arm_link1", &link(0), Some("arm link 1: l=1.300, lg=0.650, m=1.3"));
    u.joint(&Joint {
        name: "arm_j3",
        kind: arm(2),
        parent: "arm_link1",
        child: "arm_link2",
        xyz: [0.0, 0.0, ARM_LEN[0]],
        axis: Some(Y),
        comment: Some("elbow pitch at the end of link 1"),
        ..Joint::default()
    });
    u.link("arm_link2", &link(1), Some("arm link 2: l=1.000, lg=0.500, m=1.0"));
    u.joint(&Joint {
        name: "arm_j4",
        kind: arm(3),
        parent: "arm_link2",
        child: "arm_wrist_pitch_link",
        xyz: [0.0, 0.0, ARM_LEN[1]],
        axis: Some(Y),
        comment: Some("wrist pitch at the end of link 2"),
        ..Joint::default()
    });
    u.frame("arm_wrist_pitch_link", Some("massless: wrist pitch and roll share one point"));
    u.joint(&Joint {
        name: "arm_j5",
        kind: arm(4),
        parent: "arm_wrist_pitch_link",
        child: "arm_link3",
        axis: Some(Z),
        comment: Some("wrist roll about the axis of link 3"),
        ..Joint::default()
    });
    u.link(
        "arm_link3",
        &link(2),
        Some("arm link 3 = hand/palm: l=0.175, lg=0.0875, m=0.4; fingers mount at z=0.175"),
    );
}

/// Finger `i` on the palm `arm_link3`: its base frame `F_i` at `mount` rotated by `rpy`, an
/// optional base twist about `z_F`, abduction about `x_F`, three flexions about `y`, and the
/// massless tip frame `tip<i>` at the hemisphere centre.
pub fn finger(u: &mut Urdf, i: usize, mount: [f64; 3], rpy: [f64; 3], twist: bool) {
    let p = format!("f{i}");
    let flex = Kind::Revolute(Limit::new(FINGER_LIMIT, FINGER_EFFORT, FINGER_VELOCITY));
    u.blank();
    u.comment(&format!(
        "===== finger {i} ({} DOF), base frame F{i} at palm point ({}) =====",
        if twist { 5 } else { 4 },
        vec(&mount)
    ));
    let mut j = 1;
    let mut parent = "arm_link3".to_string();
    let (mut xyz, mut origin_rpy) = (mount, rpy);
    if twist {
        let child = format!("{p}_twist_link");
        u.joint(&Joint {
            name: &format!("{p}_j{j}"),
            kind: flex,
            parent: &parent,
            child: &child,
            xyz,
            rpy: origin_rpy,
            axis: Some(Z),
            comment: Some(&format!("finger {i} base twist about z_F")),
        });
        u.frame(&child, Some("massless"));
        (parent, xyz, origin_rpy, j) = (child, [0.0; 3], [0.0; 3], j + 1);
    }
    let abd = format!("{p}_abd_link");
    u.joint(&Joint {
        name: &format!("{p}_j{j}"),
        kind: Kind::Revolute(Limit::new(FINGER_ABD_LIMIT, FINGER_EFFORT, FINGER_VELOCITY)),
        parent: &parent,
        child: &abd,
        xyz,
        rpy: origin_rpy,
        axis: Some(X),
        comment: Some(&format!("finger {i} abduction about x_F")),
    });
    u.frame(&abd, Some("massless"));
    j += 1;
    let mut prev = abd;
    let mut offset = [0.0; 3];
    for k in 0..3 {
        let child = format!("{p}_link{}", k + 1);
        u.joint(&Joint {
            name: &format!("{p}_j{j}"),
            kind: flex,
            parent: &prev,
            child: &child,
            xyz: offset,
            axis: Some(Y),
            comment: Some(&format!("finger {i} flexion {} about y", k + 1)),
            ..Joint::default()
        });
        u.link(
            &child,
            &Inertial::diagonal(FINGER_MASS[k], [0.0, 0.0, FINGER_COM[k]], FINGER_INERTIA[k]),
            Some(&format!(
                "finger link {}: l={}, lg={}, m={}",
                k + 1,
                fmt(FINGER_LEN[k]),
                fmt(FINGER_COM[k]),
                fmt(FINGER_MASS[k])
            )),
        );
        (prev, offset, j) = (child, [0.0, 0.0, FINGER_LEN[k]], j + 1);
    }
    let tip = format!("tip{i}");
    u.joint(&Joint {
        name: &format!("{p}_tip_joint"),
        parent: &prev,
        child: &tip,
        xyz: [0.0, 0.0, FINGER_LEN[2]],
        comment: Some(&format!("fingertip hemisphere centre x_0{i} (r = 0.070)")),
        ..Joint::default()
    });
    u.frame(&tip, Some("massless frame: hemisphere centre, pole along +z"));
}

/// The documented grasp's arm posture (docs/robots.md §1.5): the palm normal `z_palm` along
/// world -y, horizontal, with `R_W,palm = Rx(π/2)`.
pub const GRASP_ARM: [f64; 5] = [-FRAC_PI_2, 0.5, 1.5, FRAC_PI_2 - 2.0, FRAC_PI_2];
/// The documented finger angles, found by damped least squares and rounded to 1 mrad.
const GRASP_FINGERS: [&[f64]; 3] = [
    &[0.0, 0.0, -0.205, 1.097, 0.733],
    &[0.069, -0.077, 1.043, 0.673],
    &[-0.069, -0.077, 1.043, 0.673],
];
/// The object's centre is this far in front of the palm face along `z_palm`, m; `R_WO = I`.
const GRASP_PALM_TO_OBJECT: f64 = 0.45;
/// The Table I prism (§1.4): faces `(n_f, Y_f)` in the object frame, base then legs, and its
/// half length along the object's y.
fn prism() -> Result<Polyhedron, String> {
    let (s, c) = 15f64.to_radians().sin_cos();
    Polyhedron::from_planes(&[
        (Vector3::new(0.0, 0.0, -1.0), 0.092),
        (Vector3::new(c, 0.0, s), 0.048),
        (Vector3::new(-c, 0.0, s), 0.048),
        (Vector3::y(), 0.30),
        (-Vector3::y(), 0.30),
    ])
    .map_err(|e| format!("paper_hand_arm prism: {e}"))
}

/// The documented grasp (§1.5), by the project's forward kinematics: each tip 0 to 3 cm deep in
/// its face, its pole within 60° of `C_iY`, the contact-area centre inside the face; the tips
/// more than `2r` apart.
pub fn check_grasp(model: &Model, report: &mut Report) -> Result<(), String> {
    let q: Vec<f64> =
        GRASP_ARM.iter().chain(GRASP_FINGERS.iter().copied().flatten()).copied().collect();
    let posed = Posed::new(model, &q)?;
    let X_WP = posed.place("arm_link3")?;
    let z_palm = X_WP.rotation.column(2).into_owned();
    let p_WO = X_WP.translation + z_palm * (PALM_Z + GRASP_PALM_TO_OBJECT);
    let R_WO = Matrix3::identity();
    let prism = prism()?;
    let mut tips = Vec::new();
    for (f, face) in prism.faces()[..3].iter().enumerate() {
        let i = f + 1;
        let X_WT = posed.place(&format!("tip{i}"))?;
        let p_WT = X_WT.translation;
        let n_W = R_WO * face.normal_O();
        let delta_r = n_W.dot(&(p_WT - p_WO)) - face.offset();
        let depth = TIP_RADIUS - delta_r;
        let pole = (-X_WT.rotation.column(2).dot(&n_W)).clamp(-1.0, 1.0);
        let c_O = R_WO.transpose() * (p_WT - n_W * delta_r - p_WO);
        let c_F = face.tangential_coordinates(&c_O);
        let margin = face.polygon().edge_margin(&c_F);
        report.check(
            0.0 < depth && depth < 0.03 && pole > 0.5 && margin > 0.0,
            format!(
                "paper_hand_arm tip{i}: deformation {depth:.4} m (needs 0 to 0.03), pole {:.1}° \
                 from C_{i}Y (needs < 60°), contact centre (X, Z) = ({:.4}, {:.4}) on face {f}, \
                 {margin:.4} m inside its edges (needs > 0)",
                pole.acos().to_degrees(),
                c_F.x,
                c_F.y
            ),
        );
        tips.push(p_WT);
    }
    for (a, b) in [(0, 1), (1, 2), (0, 2)] {
        let d = (tips[a] - tips[b]).norm();
        report.check(
            d > 2.0 * TIP_RADIUS,
            format!(
                "paper_hand_arm |tip{} - tip{}| = {d:.4} m (needs > 2r = {})",
                a + 1,
                b + 1,
                2.0 * TIP_RADIUS
            ),
        );
    }
    Ok(())
}

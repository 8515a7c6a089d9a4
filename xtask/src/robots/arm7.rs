//! `arm7.urdf`: a 7-DOF serial test arm with general axes, rotated joint frames and full
//! inertia tensors (invented numbers; docs/robots.md §2).

use super::solids::{box_moments, rotated};
use super::urdf::{Inertial, Joint, Kind, Limit, Urdf};
use nalgebra::Vector3;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

const HEADER: &str = "
softgrasp test robot: a 7-DOF serial arm (Panda/KUKA-like proportions, invented numbers).
Exercises: joint origins with non-zero rpy, general unit joint axes (arm7_j3, arm7_j5,
arm7_j6 are not coordinate axes), full inertia tensors with off-diagonal terms given in
inertial frames that are offset and rotated (rpy), a massless fixed `tool` link.
All inertias are those of rotated uniform boxes, so they are physically valid.
";

/// One joint and the link it moves: origin xyz and rpy, axis (any length), mass, centre of
/// mass, inertial rpy, box edges and the box's rotation (axis, angle).
struct Spec {
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    mass: f64,
    com: [f64; 3],
    inertial_rpy: [f64; 3],
    edges: [f64; 3],
    box_rotation: ([f64; 3], f64),
    limit: (f64, f64),
}

const SPECS: [Spec; 7] = [
    Spec {
        xyz: [0.0, 0.0, 0.333],
        rpy: [0.0, 0.0, 0.0],
        axis: [0.0, 0.0, 1.0],
        mass: 3.5,
        com: [0.0, -0.03, -0.07],
        inertial_rpy: [0.1, 0.0, 0.0],
        edges: [0.12, 0.14, 0.25],
        box_rotation: ([1.0, 0.0, 0.0], 0.3),
        limit: (-2.9, 2.9),
    },
    Spec {
        xyz: [0.0, 0.0, 0.0],
        rpy: [-FRAC_PI_2, 0.0, 0.0],
        axis: [0.0, 0.0, 1.0],
        mass: 3.2,
        com: [0.0, -0.07, 0.03],
        inertial_rpy: [0.0, 0.2, -0.1],
        edges: [0.11, 0.24, 0.13],
        box_rotation: ([0.3, 0.4, 0.866], 0.5),
        limit: (-1.76, 1.76),
    },
    Spec {
        xyz: [0.0, -0.316, 0.0],
        rpy: [FRAC_PI_2, 0.0, 0.0],
        axis: [0.6, 0.0, 0.8],
        mass: 2.9,
        com: [0.04, 0.02, -0.06],
        inertial_rpy: [0.05, -0.1, 0.4],
        edges: [0.10, 0.12, 0.22],
        box_rotation: ([0.0, 1.0, 1.0], 0.7),
        limit: (-2.9, 2.9),
    },
    Spec {
        xyz: [0.0825, 0.0, 0.0],
        rpy: [FRAC_PI_2, 0.0, 0.0],
        axis: [0.0, 0.0, 1.0],
        mass: 2.6,
        com: [-0.04, 0.06, 0.02],
        inertial_rpy: [0.3, 0.0, 0.2],
        edges: [0.10, 0.20, 0.10],
        box_rotation: ([1.0, 1.0, 0.0], -0.4),
        limit: (-3.07, -0.07),
    },
    Spec {
        xyz: [-0.0825, 0.384, 0.0],
        rpy: [-FRAC_PI_2, 0.1, 0.0],
        axis: [0.0, -0.28, 0.96],
        mass: 2.1,
        com: [0.0, 0.04, -0.10],
        inertial_rpy: [-0.2, 0.1, 0.0],
        edges: [0.09, 0.11, 0.24],
        box_rotation: ([1.0, -1.0, 2.0], 0.9),
        limit: (-2.9, 2.9),
    },
    Spec {
        xyz: [0.0, 0.0, 0.0],
        rpy: [FRAC_PI_2, 0.0, -0.05],
        axis: [0.48, 0.6, 0.64],
        mass: 1.4,
        com: [0.05, 0.0, 0.01],
        inertial_rpy: [0.0, 0.0, 0.6],
        edges: [0.14, 0.09, 0.09],
        box_rotation: ([0.0, 0.0, 1.0], 1.1),
        limit: (-0.02, 3.75),
    },
    Spec {
        xyz: [0.088, 0.0, 0.0],
        rpy: [FRAC_PI_2, 0.0, 0.0],
        axis: [0.0, 0.0, 1.0],
        mass: 0.7,
        com: [0.01, 0.01, 0.07],
        inertial_rpy: [0.4, -0.3, 0.2],
        edges: [0.08, 0.08, 0.06],
        box_rotation: ([2.0, 1.0, 0.0], 0.35),
        limit: (-2.9, 2.9),
    },
];

pub fn urdf() -> Urdf {
    let mut u = Urdf::new("arm7", HEADER);
    let base = Inertial {
        mass: 4.0,
        com: [-0.03, 0.0, 0.06],
        rpy: [0.0, 0.0, 0.3],
        inertia: rotated(box_moments(4.0, [0.20, 0.18, 0.12]), [0.0, 0.0, 1.0], 0.2),
    };
    u.link("base_link", &base, Some("root (fixed to the world)"));
    let mut parent = "base_link".to_string();
    for (k, s) in SPECS.iter().enumerate() {
        let child = format!("arm7_link{}", k + 1);
        let effort = if k < 4 { 87.0 } else { 12.0 };
        u.joint(&Joint {
            name: &format!("arm7_j{}", k + 1),
            kind: Kind::Revolute(Limit::new(s.limit, effort, 2.5)),
            parent: &parent,
            child: &child,
            xyz: s.xyz,
            rpy: s.rpy,
            axis: Some(Vector3::from(s.axis).normalize().into()),
            comment: None,
        });
        let (axis, angle) = s.box_rotation;
        let inertial = Inertial {
            mass: s.mass,
            com: s.com,
            rpy: s.inertial_rpy,
            inertia: rotated(box_moments(s.mass, s.edges), axis, angle),
        };
        u.link(&child, &inertial, None);
        parent = child;
    }
    u.joint(&Joint {
        name: "arm7_tool_joint",
        parent: &parent,
        child: "tool",
        xyz: [0.0, 0.0, 0.107 + 0.1034],
        rpy: [0.0, 0.0, -FRAC_PI_4],
        comment: Some("tool centre point"),
        ..Joint::default()
    });
    u.frame("tool", Some("massless tool frame"));
    u
}

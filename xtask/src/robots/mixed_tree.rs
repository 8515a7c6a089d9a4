//! `mixed_tree.urdf`: a branching test robot with every supported joint kind, fixed joints
//! inside chains, massless frame links and an oddly named root (docs/robots.md §3).

use super::solids::{box_moments, rotated};
use super::urdf::{Inertial, Joint, Kind, Limit, Urdf};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::FRAC_PI_2;

const HEADER: &str = "
softgrasp test robot: a small branching tree exercising every supported joint kind.
- the root link is `my.root-link` (not base_link, and not the first <link> in the file);
- 7 moving joints: revolute (a_j1, a_j4, a_j5), continuous (a_j3, b_j2), prismatic with
  general axes (a_j2, b_j3);
- fixed joints inside a chain: a_fix1 puts `a_sensor` (own offset, rotated inertia) on a_link1,
  so its inertia must be merged into a_link1's body, and the next moving joint a_j2 hangs from
  the fixed child a_sensor; a_fix2 puts the massless frame `a_frame` between a_link3 and a_j4;
  b_fix1 fixes the massless frame `b_mount` to the root;
- massless links: a_frame, b_mount (frames only, fixed), b_link1 (a moving link without mass
  whose child b_link2 has mass), a_tool (end frame);
- branch a is 5 moving joints deep, branch b 2.
";

/// A massive link whose inertia is that of a uniform box with `edges`, rotated by `angle` about
/// `axis`.
fn rotated_box(
    mass: f64,
    com: [f64; 3],
    rpy: [f64; 3],
    edges: [f64; 3],
    (axis, angle): ([f64; 3], f64),
) -> Inertial {
    Inertial { mass, com, rpy, inertia: rotated(box_moments(mass, edges), axis, angle) }
}

fn unit(v: [f64; 3]) -> Option<[f64; 3]> {
    Some(Vector3::from(v).normalize().into())
}

pub fn urdf() -> Urdf {
    let mut u = Urdf::new("mixed_tree", HEADER);
    // Links deliberately out of order; the root is not the first link.
    let a_link2 = rotated_box(
        0.8,
        [0.0, 0.02, 0.12],
        [0.0, 0.3, 0.0],
        [0.05, 0.06, 0.25],
        ([1.0, 0.0, 1.0], 0.4),
    );
    u.link("a_link2", &a_link2, None);
    let b_link2 = rotated_box(
        0.5,
        [0.03, 0.0, -0.05],
        [0.2, 0.0, 0.0],
        [0.06, 0.15, 0.04],
        ([0.0, 1.0, 0.0], 0.3),
    );
    u.link("b_link2", &b_link2, None);
    let root = Inertial::diagonal(5.0, [0.0, 0.0, 0.05], box_moments(5.0, [0.3, 0.3, 0.1]));
    u.link("my.root-link", &root, Some("the root (fixed base)"));
    let a_link1 = Inertial::diagonal(1.2, [0.0, 0.0, 0.15], box_moments(1.2, [0.06, 0.06, 0.3]));
    u.link("a_link1", &a_link1, None);
    let a_sensor = rotated_box(
        0.3,
        [0.02, -0.01, 0.03],
        [0.5, -0.2, 0.9],
        [0.08, 0.04, 0.02],
        ([1.0, 2.0, 3.0], 0.6),
    );
    u.link("a_sensor", &a_sensor, Some("fixed to a_link1: offset and rotated inertia to merge"));
    let a_link3 = Inertial {
        mass: 0.6,
        com: [0.1, 0.0, 0.0],
        rpy: [0.0; 3],
        inertia: Matrix3::new(
            4.0e-4, 1.0e-5, -2.0e-5, 1.0e-5, 2.1e-3, 3.0e-5, -2.0e-5, 3.0e-5, 2.0e-3,
        ),
    };
    u.link("a_link3", &a_link3, None);
    u.frame("a_frame", Some("massless frame only"));
    let a_link4 = rotated_box(
        0.4,
        [0.0, 0.0, 0.08],
        [0.0, 0.0, 0.7],
        [0.04, 0.05, 0.16],
        ([0.0, 0.0, 1.0], 0.2),
    );
    u.link("a_link4", &a_link4, None);
    let a_link5 = rotated_box(
        0.2,
        [0.0, 0.03, 0.04],
        [0.3, 0.3, 0.3],
        [0.05, 0.05, 0.08],
        ([1.0, 0.0, 0.0], 0.5),
    );
    u.link("a_link5", &a_link5, None);
    u.frame("a_tool", Some("massless end frame"));
    u.frame("b_mount", Some("massless frame fixed to the root"));
    u.frame("b_link1", Some("massless moving link; its child b_link2 carries the mass"));
    u.blank();
    let revolute = |range, effort, velocity| Kind::Revolute(Limit::new(range, effort, velocity));
    let joints = [
        Joint {
            name: "b_fix1",
            parent: "my.root-link",
            child: "b_mount",
            xyz: [-0.1, 0.12, 0.1],
            rpy: [0.3, 0.0, 1.2],
            ..Joint::default()
        },
        Joint {
            name: "a_j1",
            kind: revolute((-3.0, 3.0), 50.0, 3.0),
            parent: "my.root-link",
            child: "a_link1",
            xyz: [0.05, 0.0, 0.1],
            axis: Some([0.0, 0.0, 1.0]),
            ..Joint::default()
        },
        Joint {
            name: "a_fix1",
            parent: "a_link1",
            child: "a_sensor",
            xyz: [0.0, 0.03, 0.3],
            rpy: [0.0, 0.4, -0.3],
            ..Joint::default()
        },
        Joint {
            name: "a_j2",
            kind: Kind::Prismatic(Limit::new((-0.2, 0.3), 100.0, 1.0)),
            parent: "a_sensor",
            child: "a_link2",
            xyz: [0.01, 0.0, 0.02],
            rpy: [0.1, 0.0, 0.0],
            axis: unit([0.36, 0.48, 0.8]),
            ..Joint::default()
        },
        Joint {
            name: "a_j3",
            kind: Kind::Continuous { effort: 20.0, velocity: 4.0 },
            parent: "a_link2",
            child: "a_link3",
            xyz: [0.0, 0.0, 0.25],
            rpy: [0.0, -FRAC_PI_2, 0.0],
            axis: Some([0.0, 1.0, 0.0]),
            ..Joint::default()
        },
        Joint {
            name: "a_fix2",
            parent: "a_link3",
            child: "a_frame",
            xyz: [0.2, 0.0, 0.0],
            rpy: [FRAC_PI_2, 0.0, 0.25],
            ..Joint::default()
        },
        Joint {
            name: "a_j4",
            kind: revolute((-2.0, 2.0), 15.0, 4.0),
            parent: "a_frame",
            child: "a_link4",
            xyz: [0.0, 0.01, 0.0],
            axis: unit([1.0, 1.0, 0.0]),
            ..Joint::default()
        },
        Joint {
            name: "a_j5",
            kind: revolute((-2.5, 2.5), 8.0, 5.0),
            parent: "a_link4",
            child: "a_link5",
            xyz: [0.0, 0.0, 0.16],
            rpy: [0.0, 0.2, 0.0],
            axis: Some([1.0, 0.0, 0.0]),
            ..Joint::default()
        },
        Joint {
            name: "a_tool_joint",
            parent: "a_link5",
            child: "a_tool",
            xyz: [0.0, 0.0, 0.08],
            ..Joint::default()
        },
        Joint {
            name: "b_j2",
            kind: Kind::Continuous { effort: 20.0, velocity: 4.0 },
            parent: "b_mount",
            child: "b_link1",
            xyz: [0.0, 0.0, 0.05],
            axis: unit([0.0, 0.6, 0.8]),
            ..Joint::default()
        },
        Joint {
            name: "b_j3",
            kind: Kind::Prismatic(Limit::new((-0.1, 0.1), 60.0, 0.5)),
            parent: "b_link1",
            child: "b_link2",
            xyz: [0.0, 0.0, 0.04],
            rpy: [0.0, 0.0, 0.5],
            axis: unit([1.0, -2.0, 2.0]),
            ..Joint::default()
        },
    ];
    for j in &joints {
        u.joint(j);
    }
    u
}

//! A URDF writer for the generated robots: links and joints in the order given, every number as
//! [`fmt`], so that the text is a pure function of the generator's constants.

use super::pyfmt::{fmt, vec};
use nalgebra::Matrix3;

/// A joint's type and, for the ones that have it, its `<limit>`.
#[derive(Clone, Copy, Debug, Default)]
pub enum Kind {
    #[default]
    Fixed,
    Revolute(Limit),
    Prismatic(Limit),
    /// A revolute joint without position limits (`<limit effort velocity>` only).
    Continuous {
        effort: f64,
        velocity: f64,
    },
}

/// `<limit lower upper effort velocity>`.
#[derive(Clone, Copy, Debug)]
pub struct Limit {
    pub lower: f64,
    pub upper: f64,
    pub effort: f64,
    pub velocity: f64,
}

impl Limit {
    pub const fn new(range: (f64, f64), effort: f64, velocity: f64) -> Self {
        Self { lower: range.0, upper: range.1, effort, velocity }
    }
}

/// One `<joint>`: `X_PJ` is `xyz` then `rpy`, in the parent link's frame.
#[derive(Clone, Copy, Debug, Default)]
pub struct Joint<'a> {
    pub name: &'a str,
    pub kind: Kind,
    pub parent: &'a str,
    pub child: &'a str,
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
    pub axis: Option<[f64; 3]>,
    /// An XML comment written before the joint.
    pub comment: Option<&'a str>,
}

/// The `<inertial>` of a massive link: mass, centre of mass and the rotation `rpy` of the frame
/// in which `inertia` (about the centre of mass) is given.
#[derive(Clone, Copy, Debug)]
pub struct Inertial {
    pub mass: f64,
    pub com: [f64; 3],
    pub rpy: [f64; 3],
    pub inertia: Matrix3<f64>,
}

impl Inertial {
    /// Principal moments along the link's own axes, centre of mass at `com`.
    pub fn diagonal(mass: f64, com: [f64; 3], moments: [f64; 3]) -> Self {
        Self { mass, com, rpy: [0.0; 3], inertia: Matrix3::from_diagonal(&moments.into()) }
    }
}

/// A robot file being written.
pub struct Urdf {
    name: String,
    header: String,
    items: Vec<String>,
}

impl Urdf {
    /// `header` becomes the file's leading XML comment, each line indented by two spaces.
    pub fn new(name: &str, header: &str) -> Self {
        Self { name: name.into(), header: header.into(), items: Vec::new() }
    }

    pub fn comment(&mut self, text: &str) {
        self.items.push(format!("  <!-- {text} -->"));
    }

    pub fn blank(&mut self) {
        self.items.push(String::new());
    }

    /// A massless link (no `<inertial>`): a frame.
    pub fn frame(&mut self, name: &str, comment: Option<&str>) {
        if let Some(c) = comment {
            self.comment(c);
        }
        self.items.push(format!("  <link name=\"{name}\"/>"));
    }

    pub fn link(&mut self, name: &str, inertial: &Inertial, comment: Option<&str>) {
        if let Some(c) = comment {
            self.comment(c);
        }
        let i = &inertial.inertia;
        self.items.extend([
            format!("  <link name=\"{name}\">"),
            "    <inertial>".into(),
            format!("      <origin xyz=\"{}\" rpy=\"{}\"/>", vec(&inertial.com), vec(&inertial.rpy)),
            format!("      <mass value=\"{}\"/>", fmt(inertial.mass)),
            format!(
                "      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>",
                fmt(i[(0, 0)]),
                fmt(i[(0, 1)]),
                fmt(i[(0, 2)]),
                fmt(i[(1, 1)]),
                fmt(i[(1, 2)]),
                fmt(i[(2, 2)])
            ),
            "    </inertial>".into(),
            "  </link>".into(),
        ]);
    }

    pub fn joint(&mut self, j: &Joint) {
        if let Some(c) = j.comment {
            self.comment(c);
        }
        let kind = match j.kind {
            Kind::Fixed => "fixed",
            Kind::Revolute(_) => "revolute",
            Kind::Prismatic(_) => "prismatic",
            Kind::Continuous { .. } => "continuous",
        };
        self.items.extend([
            format!("  <joint name=\"{}\" type=\"{kind}\">", j.name),
            format!("    <parent link=\"{}\"/>", j.parent),
            format!("    <child link=\"{}\"/>", j.child),
            format!("    <origin xyz=\"{}\" rpy=\"{}\"/>", vec(&j.xyz), vec(&j.rpy)),
        ]);
        if let Some(axis) = j.axis {
            self.items.push(format!("    <axis xyz=\"{}\"/>", vec(&axis)));
        }
        match j.kind {
            Kind::Revolute(l) | Kind::Prismatic(l) => self.items.push(format!(
                "    <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>",
                fmt(l.lower),
                fmt(l.upper),
                fmt(l.effort),
                fmt(l.velocity)
            )),
            Kind::Continuous { effort, velocity } => self.items.push(format!(
                "    <limit effort=\"{}\" velocity=\"{}\"/>",
                fmt(effort),
                fmt(velocity)
            )),
            Kind::Fixed => {}
        }
        self.items.push("  </joint>".into());
    }

    /// The whole file.
    pub fn text(&self) -> String {
        let mut out = vec!["<?xml version=\"1.0\"?>".to_string(), "<!--".into()];
        out.extend(
            self.header
                .trim_matches('\n')
                .split('\n')
                .map(|l| format!("  {l}").trim_end().to_string()),
        );
        out.push("  Generated by `cargo xtask robots` (xtask/src/robots); edit the generator, not this file.".into());
        out.push("-->".into());
        out.push(format!("<robot name=\"{}\">", self.name));
        out.extend(self.items.iter().cloned());
        out.push("</robot>".into());
        out.join("\n") + "\n"
    }
}

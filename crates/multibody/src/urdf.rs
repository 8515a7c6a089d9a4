//! Loading a [`Model`] from URDF (via urdf-rs), with every unsupported feature refused.

use crate::ModelError;
use crate::model::{Frame, JointInfo, JointKind, JointLimits, JointMotion, Model};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use spatial::{Inertia, Transform, so3};
use std::collections::HashMap;
use std::path::Path;

impl Model {
    /// Load a URDF file.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ModelError::Read { file: file.clone(), reason: e.to_string() })?;
        Self::from_urdf_str(&text, &file)
    }

    /// Load a URDF from its text; `file` names it in error messages.
    pub fn from_urdf_str(text: &str, file: &str) -> Result<Model, ModelError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Read {
            file: file.to_string(),
            reason: one_line(&format!("not a readable URDF: {e}")),
        })?;
        Builder::new(&robot, file)?.build()
    }
}

/// Collapse a multi-line message into one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// URDF `rpy` + `xyz` as a placement: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
fn pose(p: &urdf_rs::Pose) -> Transform {
    let [r, pi, y] = p.rpy.0;
    let rot = so3::exp(&(Vector3::z() * y))
        * so3::exp(&(Vector3::y() * pi))
        * so3::exp(&(Vector3::x() * r));
    Transform::new(rot, Vector3::from(p.xyz.0))
}

struct Builder<'a> {
    robot: &'a urdf_rs::Robot,
    file: &'a str,
    /// Index of each link in `robot.links`.
    links: HashMap<&'a str, usize>,
    /// Joints (indices into `robot.joints`) whose parent is each link, in file order.
    children: Vec<Vec<usize>>,
    root: usize,
}

impl<'a> Builder<'a> {
    fn err(&self, element: String, reason: impl Into<String>) -> ModelError {
        ModelError::Invalid { file: self.file.to_string(), element, reason: reason.into() }
    }

    /// Check names, connectivity and tree structure; find the root link.
    fn new(robot: &'a urdf_rs::Robot, file: &'a str) -> Result<Self, ModelError> {
        let mut b = Builder { robot, file, links: HashMap::new(), children: Vec::new(), root: 0 };
        if robot.links.is_empty() {
            return Err(b.err(format!("robot '{}'", robot.name), "has no <link>"));
        }
        for (i, link) in robot.links.iter().enumerate() {
            if b.links.insert(link.name.as_str(), i).is_some() {
                return Err(b.err(format!("link '{}'", link.name), "is defined twice"));
            }
        }
        b.children = vec![Vec::new(); robot.links.len()];
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut joint_names = HashMap::new();
        for (j, joint) in robot.joints.iter().enumerate() {
            let element = format!("joint '{}'", joint.name);
            if joint_names.insert(joint.name.as_str(), j).is_some() {
                return Err(b.err(element, "is defined twice"));
            }
            let link = |name: &str| {
                b.links
                    .get(name)
                    .copied()
                    .ok_or_else(|| b.err(element.clone(), format!("link '{name}' does not exist")))
            };
            let (parent, child) = (link(&joint.parent.link)?, link(&joint.child.link)?);
            if let Some(other) = parent_joint[child] {
                return Err(b.err(
                    element,
                    format!(
                        "link '{}' is already the child of joint '{}': closed kinematic loops are not supported",
                        joint.child.link, robot.joints[other].name
                    ),
                ));
            }
            parent_joint[child] = Some(j);
            b.children[parent].push(j);
        }
        let roots: Vec<usize> =
            (0..robot.links.len()).filter(|&l| parent_joint[l].is_none()).collect();
        b.root = match roots.as_slice() {
            [r] => *r,
            [] => return Err(b.err(format!("robot '{}'", robot.name), "has no root link (every link is a child): closed kinematic loops are not supported")),
            many => {
                let names: Vec<&str> = many.iter().map(|&l| robot.links[l].name.as_str()).collect();
                return Err(b.err(format!("robot '{}'", robot.name), format!("has several root links ({}); a URDF is one tree", names.join(", "))));
            }
        };
        Ok(b)
    }

    /// Inertia of a link in its own frame, validated.
    fn link_inertia(&self, link: &urdf_rs::Link) -> Result<Inertia, ModelError> {
        let element = || format!("link '{}' <inertial>", link.name);
        let inertial = &link.inertial;
        let m = inertial.mass.value;
        let i = &inertial.inertia;
        let i_com = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
        if !m.is_finite() || m < 0.0 {
            return Err(
                self.err(element(), format!("mass {m} is not a finite non-negative number"))
            );
        }
        if i_com.iter().any(|x| !x.is_finite()) {
            return Err(self.err(element(), "inertia has a non-finite entry"));
        }
        let eig = SymmetricEigen::new(i_com).eigenvalues;
        let scale = eig.amax().max(f64::MIN_POSITIVE);
        let tol = 1e-9 * scale;
        let (a, b, c) = (eig[0], eig[1], eig[2]);
        if eig.min() < -tol || a + b < c - tol || b + c < a - tol || a + c < b - tol {
            return Err(self.err(
                element(),
                format!("inertia with principal moments ({a:.6e}, {b:.6e}, {c:.6e}) is not physical (needs positive semi-definite and the triangle inequality)"),
            ));
        }
        let x_LI = pose(&inertial.origin);
        Ok(Inertia::from_com(m, Vector3::zeros(), i_com).transformed(&x_LI))
    }

    fn build(self) -> Result<Model, ModelError> {
        let robot = self.robot;
        let mut model = Model {
            name: robot.name.clone(),
            parents: Vec::new(),
            x_parent_joint: Vec::new(),
            kinds: Vec::new(),
            motions: Vec::new(),
            inertias: Vec::new(),
            joints: Vec::new(),
            frames: Vec::new(),
        };
        // Depth-first from the root, joints in file order, so that each branch (an arm, a
        // finger) gets consecutive coordinates. Each entry: a joint to visit, the body its
        // parent link is fixed to, and the parent link's placement in that body.
        let root = &robot.links[self.root];
        model.frames.push(Frame {
            name: root.name.clone(),
            body: None,
            x_BF: Transform::identity(),
        });
        let mut stack: Vec<(usize, Option<usize>, Transform)> = self.children[self.root]
            .iter()
            .rev()
            .map(|&j| (j, None, Transform::identity()))
            .collect();
        while let Some((j, body, x_BL)) = stack.pop() {
            let joint = &robot.joints[j];
            let x_BJ = x_BL * pose(&joint.origin);
            let (child_body, x_child) = match self.joint_kind(joint)? {
                None => (body, x_BJ),
                Some(kind) => {
                    model.parents.push(body);
                    model.x_parent_joint.push(x_BJ);
                    model.motions.push(JointMotion::new(&kind));
                    model.kinds.push(kind);
                    model.inertias.push(Inertia::zeros());
                    model.joints.push(self.joint_info(joint));
                    (Some(model.parents.len() - 1), Transform::identity())
                }
            };
            let child = self.links[joint.child.link.as_str()];
            let child_link = &robot.links[child];
            // Links fixed to the world carry no dynamics; all others add to their body.
            let inertia = self.link_inertia(child_link)?;
            if let Some(cb) = child_body {
                model.inertias[cb] += inertia.transformed(&x_child);
            }
            model.frames.push(Frame {
                name: child_link.name.clone(),
                body: child_body,
                x_BF: x_child,
            });
            stack.extend(self.children[child].iter().rev().map(|&c| (c, child_body, x_child)));
        }
        if let Some(lost) = robot.links.iter().find(|l| model.frame_id(&l.name).is_none()) {
            return Err(self.err(
                format!("link '{}'", lost.name),
                format!("is not connected to the root link '{}' (closed kinematic loops are not supported)", root.name),
            ));
        }
        self.check_every_joint_moves_mass(&model)?;
        Ok(model)
    }

    /// `None` for a fixed joint; the motion of a moving one; an error for the rest.
    fn joint_kind(&self, joint: &urdf_rs::Joint) -> Result<Option<JointKind>, ModelError> {
        use urdf_rs::JointType as T;
        let element = || format!("joint '{}'", joint.name);
        if joint.mimic.is_some() {
            return Err(self.err(
                element(),
                "<mimic> is not supported (every joint is an independent coordinate)",
            ));
        }
        let axis = || {
            let a = Vector3::from(joint.axis.xyz.0);
            let n = a.norm();
            if !n.is_finite() || n < 1e-12 {
                Err(self.err(
                    format!("joint '{}' <axis>", joint.name),
                    format!("xyz = {:?} is not a direction", joint.axis.xyz.0),
                ))
            } else {
                Ok(a / n)
            }
        };
        Ok(match joint.joint_type {
            T::Fixed => None,
            T::Revolute | T::Continuous => Some(JointKind::Revolute { axis: axis()? }),
            T::Prismatic => Some(JointKind::Prismatic { axis: axis()? }),
            T::Floating | T::Planar | T::Spherical => {
                let name = match joint.joint_type {
                    T::Floating => "floating",
                    T::Planar => "planar",
                    _ => "spherical",
                };
                return Err(self.err(
                    element(),
                    format!("type '{name}' is not supported (revolute, continuous, prismatic and fixed are)"),
                ));
            }
        })
    }

    fn joint_info(&self, joint: &urdf_rs::Joint) -> JointInfo {
        let continuous = joint.joint_type == urdf_rs::JointType::Continuous;
        let l = &joint.limit;
        let (lower, upper) =
            if continuous { (f64::NEG_INFINITY, f64::INFINITY) } else { (l.lower, l.upper) };
        let dynamics = joint.dynamics.as_ref();
        JointInfo {
            name: joint.name.clone(),
            link: joint.child.link.clone(),
            continuous,
            limits: JointLimits { lower, upper, effort: l.effort, velocity: l.velocity },
            damping: dynamics.map_or(0.0, |d| d.damping),
            friction: dynamics.map_or(0.0, |d| d.friction),
        }
    }

    /// A joint that moves no mass makes `H` singular: refuse it, naming the joint.
    fn check_every_joint_moves_mass(&self, model: &Model) -> Result<(), ModelError> {
        let mut data = crate::Data::new(model);
        let q = vec![0.0; model.nq()];
        let h = crate::crba(model, &mut data, &q);
        let scale = h.diagonal().amax().max(f64::MIN_POSITIVE);
        for (i, joint) in model.joints.iter().enumerate() {
            if h[(i, i)] <= 1e-12 * scale {
                return Err(self.err(
                    format!("joint '{}'", joint.name),
                    "moves no mass at q = 0 (its links have no <inertial>, or all their mass lies on its axis): the mass matrix would be singular",
                ));
            }
        }
        Ok(())
    }
}

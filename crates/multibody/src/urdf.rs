//! Loading a [`Model`] from URDF (via urdf-rs): every number checked to be finite and in
//! range, every unsupported feature refused, doubtful inertias loaded with a warning.

use crate::ModelError;
use crate::model::{
    BodyId, Frame, JointInfo, JointKind, JointLimits, JointMotion, MimicJoint, Model,
};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use softgrasp_message::{quoted, quoted_list};
use softgrasp_spatial::{Inertia, Transform, so3};
use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

/// Largest URDF accepted, in bytes (64 MiB).
pub const MAX_URDF_BYTES: u64 = 64 << 20;
/// Deepest element nesting accepted (a URDF needs 4; the parser recurses per level).
pub const MAX_XML_DEPTH: usize = 64;
/// Most `<link>` elements, and most `<joint>` elements, of a URDF, counted before parsing:
/// loading factors the mass matrix along the tree, `n³ / 3` on a chain of `n` moving joints
/// (999 load in about 0.4 s in release; docs/dynamics.md).
pub const MAX_LINKS: usize = 1000;
/// Largest length (m) accepted in origins, axes and mimic offsets; a joint position limit
/// beyond it (m or rad) is read as no limit.
pub const MAX_LENGTH: f64 = 1e4;
/// Largest `rpy` angle accepted (rad).
pub const MAX_ANGLE: f64 = 1e4;
/// Largest mass accepted (kg).
pub const MAX_MASS: f64 = 1e6;
/// Largest inertia-tensor entry accepted (kg m²).
pub const MAX_INERTIA: f64 = 1e8;
/// Largest effort, velocity limit, damping or friction accepted (SI units).
pub const MAX_RATE: f64 = 1e10;
/// Round-off allowance of a principal moment per kg of the link's mass (kg m² / kg): the
/// inertia of the mass spread over a micrometre.
pub const INERTIA_FLOOR_M2: f64 = 1e-12;
/// Largest `|multiplier|` of a `<mimic>`.
pub const MAX_MULTIPLIER: f64 = 1e3;

/// Options of [`Model::from_urdf_file_with`] and [`Model::from_urdf_str_with`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Refuse what is otherwise loaded with a warning (an inertia that breaks the triangle
    /// inequality).
    pub strict: bool,
}

impl Model {
    /// Load a URDF file with the default [`LoadOptions`].
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Model, ModelError> {
        Self::from_urdf_file_with(path, &LoadOptions::default())
    }

    /// Load a URDF file: a regular file of at most [`MAX_URDF_BYTES`].
    pub fn from_urdf_file_with(
        path: impl AsRef<Path>,
        options: &LoadOptions,
    ) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let read_err = |reason: String| ModelError::Read { file: file.clone(), reason };
        let meta = std::fs::metadata(path).map_err(|e| read_err(e.to_string()))?;
        if !meta.is_file() {
            return Err(read_err("is not a regular file".into()));
        }
        let too_large = || read_err(format!("is larger than {MAX_URDF_BYTES} bytes (64 MiB)"));
        if meta.len() > MAX_URDF_BYTES {
            return Err(too_large());
        }
        // Read at most one byte past the limit, in case the file grows meanwhile.
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(MAX_URDF_BYTES + 1).read_to_end(&mut bytes))
            .map_err(|e| read_err(e.to_string()))?;
        if bytes.len() as u64 > MAX_URDF_BYTES {
            return Err(too_large());
        }
        let text = String::from_utf8(bytes).map_err(|e| read_err(format!("is not UTF-8: {e}")))?;
        Self::from_urdf_str_with(&text, &file, options)
    }

    /// Load a URDF from its text with the default [`LoadOptions`]; `file` names it in error
    /// messages and warnings.
    pub fn from_urdf_str(text: &str, file: &str) -> Result<Model, ModelError> {
        Self::from_urdf_str_with(text, file, &LoadOptions::default())
    }

    /// Load a URDF from its text; `file` names it in error messages and warnings.
    pub fn from_urdf_str_with(
        text: &str,
        file: &str,
        options: &LoadOptions,
    ) -> Result<Model, ModelError> {
        let read_err = |reason: String| ModelError::Read { file: file.to_string(), reason };
        if text.len() as u64 > MAX_URDF_BYTES {
            return Err(read_err(format!("is larger than {MAX_URDF_BYTES} bytes (64 MiB)")));
        }
        let outline = outline(text);
        if outline.depth > MAX_XML_DEPTH {
            return Err(read_err(format!(
                "XML elements nested deeper than {MAX_XML_DEPTH} levels: not a URDF"
            )));
        }
        for (count, element) in [(outline.links, "link"), (outline.joints, "joint")] {
            if count > MAX_LINKS {
                return Err(read_err(format!(
                    "has {count} <{element}> elements; at most {MAX_LINKS} are supported"
                )));
            }
        }
        let robot = urdf_rs::read_from_string(&without_unread_elements(text)).map_err(|e| {
            read_err(softgrasp_message::one_line(&format!("not a readable URDF: {e}")))
        })?;
        Builder::new(&robot, file, options)?.build()
    }
}

/// One markup item of an XML text: its byte span and what it is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Tag<'t> {
    Open(&'t str),
    Close,
    SelfClosing(&'t str),
    /// A comment, CDATA section, declaration or processing instruction.
    Other,
}

/// The markup items of an XML text, in order, by a non-recursive scan (comments, CDATA,
/// declarations and quoted attribute values skipped): `(start, end, tag)` byte spans.
fn tags(text: &str) -> impl Iterator<Item = (usize, usize, Tag<'_>)> {
    let b = text.as_bytes();
    let mut i = 0;
    let skip_to = move |from: usize, end: &[u8]| -> usize {
        b[from.min(b.len())..]
            .windows(end.len())
            .position(|w| w == end)
            .map_or(b.len(), |p| from + p + end.len())
    };
    std::iter::from_fn(move || {
        while i < b.len() && b[i] != b'<' {
            i += 1;
        }
        if i >= b.len() {
            return None;
        }
        let start = i;
        let rest = &b[i..];
        let tag = if rest.starts_with(b"<!--") {
            i = skip_to(i + 4, b"-->");
            Tag::Other
        } else if rest.starts_with(b"<![CDATA[") {
            i = skip_to(i + 9, b"]]>");
            Tag::Other
        } else if rest.starts_with(b"<?") || rest.starts_with(b"<!") {
            i = skip_to(i + 2, b">");
            Tag::Other
        } else {
            // The tag's end, outside quoted attribute values.
            let (mut j, mut quote) = (i + 1, None);
            while j < b.len() {
                match (quote, b[j]) {
                    (None, b'"' | b'\'') => quote = Some(b[j]),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            let name_end = (i + 1..j)
                .find(|&k| b[k].is_ascii_whitespace() || b[k] == b'/' || b[k] == b'>')
                .unwrap_or(j);
            let name = text.get(i + 1..name_end).unwrap_or("");
            let tag = if rest.get(1) == Some(&b'/') {
                Tag::Close
            } else if j < b.len() && b[j - 1] == b'/' {
                Tag::SelfClosing(name)
            } else {
                Tag::Open(name)
            };
            i = (j + 1).min(b.len());
            tag
        };
        Some((start, i, tag))
    })
}

/// What a scan of an XML text tells before it is parsed.
#[derive(Debug, PartialEq)]
struct Outline {
    /// Deepest element nesting, the root element at 1 (an upper bound is all it needs to be:
    /// it only protects the recursive parser's stack).
    depth: usize,
    /// `<link>` elements directly inside the root element.
    links: usize,
    /// `<joint>` elements directly inside the root element (not a transmission's).
    joints: usize,
}

/// The [`Outline`] of an XML text, in one linear scan.
fn outline(text: &str) -> Outline {
    let (mut depth, mut outline) = (0usize, Outline { depth: 0, links: 0, joints: 0 });
    for (_, _, tag) in tags(text) {
        let (Tag::Open(name) | Tag::SelfClosing(name)) = tag else {
            if tag == Tag::Close {
                depth = depth.saturating_sub(1);
            }
            continue;
        };
        // A self-closing element is at one level below its parent, as an open one.
        outline.depth = outline.depth.max(depth + 1);
        if depth == 1 {
            match name {
                "link" => outline.links += 1,
                "joint" => outline.joints += 1,
                _ => {}
            }
        }
        if matches!(tag, Tag::Open(_)) {
            depth += 1;
        }
    }
    outline
}

/// Elements the model never reads: removed before parsing, so that their contents (meshes,
/// textures) cannot make a URDF unreadable.
const UNREAD: [&str; 3] = ["visual", "collision", "material"];

/// The text without its [`UNREAD`] elements (with everything inside them).
fn without_unread_elements(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let (mut copied, mut skipping, mut depth) = (0, None::<usize>, 0usize);
    for (start, end, tag) in tags(text) {
        match (skipping, tag) {
            (None, Tag::SelfClosing(name)) if UNREAD.contains(&name) => {
                out.push_str(&text[copied..start]);
                copied = end;
            }
            (None, Tag::Open(name)) if UNREAD.contains(&name) => {
                out.push_str(&text[copied..start]);
                skipping = Some(depth);
                depth += 1;
            }
            (_, Tag::Open(_)) => depth += 1,
            (_, Tag::Close) => {
                depth = depth.saturating_sub(1);
                if skipping == Some(depth) {
                    skipping = None;
                    copied = end;
                }
            }
            _ => {}
        }
    }
    if skipping.is_none() {
        out.push_str(&text[copied..]);
    }
    out
}

/// URDF `rpy` + `xyz` as a placement: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
fn pose(p: &urdf_rs::Pose) -> Transform {
    let [r, pi, y] = p.rpy.0;
    let rot = so3::exp(&(Vector3::z() * y))
        * so3::exp(&(Vector3::y() * pi))
        * so3::exp(&(Vector3::x() * r));
    Transform::new(rot, Vector3::from(p.xyz.0))
}

/// A number as a person writes it: `3`, `-0.25`, `1e300`.
fn num(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() || (1e-3..1e4).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `kind` and the name, quoted: `joint 'j1'`.
fn named(kind: &str, name: &str) -> String {
    format!("{kind} {}", quoted(name))
}

/// `value` of `attribute` when finite and within `[lo, hi]`, else the reason it is not.
fn in_range(attribute: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, String> {
    if !value.is_finite() {
        Err(format!("{attribute} = {value} is not a finite number"))
    } else if value < lo || value > hi {
        let range = format!("[{}, {}] {unit}", num(lo), num(hi));
        Err(format!("{attribute} = {} is out of range {}", num(value), range.trim_end()))
    } else {
        Ok(value)
    }
}

struct Builder<'a> {
    robot: &'a urdf_rs::Robot,
    file: &'a str,
    options: &'a LoadOptions,
    /// Index of each link in `robot.links`.
    links: HashMap<&'a str, usize>,
    /// Index of each joint in `robot.joints`.
    joints: HashMap<&'a str, usize>,
    /// Joints (indices into `robot.joints`) whose parent is each link, in file order.
    children: Vec<Vec<usize>>,
    root: usize,
    warnings: Vec<String>,
}

impl<'a> Builder<'a> {
    fn err(&self, element: String, reason: impl Into<String>) -> ModelError {
        ModelError::Invalid { file: self.file.to_string(), element, reason: reason.into() }
    }

    /// Check names, connectivity and tree structure; find the root link.
    fn new(
        robot: &'a urdf_rs::Robot,
        file: &'a str,
        options: &'a LoadOptions,
    ) -> Result<Self, ModelError> {
        let mut b = Builder {
            robot,
            file,
            options,
            links: HashMap::new(),
            joints: HashMap::new(),
            children: Vec::new(),
            root: 0,
            warnings: Vec::new(),
        };
        if robot.links.is_empty() {
            return Err(b.err(named("robot", &robot.name), "has no <link>"));
        }
        for (i, link) in robot.links.iter().enumerate() {
            if b.links.insert(link.name.as_str(), i).is_some() {
                return Err(b.err(named("link", &link.name), "is defined twice"));
            }
        }
        b.children = vec![Vec::new(); robot.links.len()];
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        for (j, joint) in robot.joints.iter().enumerate() {
            let element = named("joint", &joint.name);
            if b.joints.insert(joint.name.as_str(), j).is_some() {
                return Err(b.err(element, "is defined twice"));
            }
            let link = |name: &str| {
                b.links.get(name).copied().ok_or_else(|| {
                    b.err(element.clone(), format!("{} does not exist", named("link", name)))
                })
            };
            let (parent, child) = (link(&joint.parent.link)?, link(&joint.child.link)?);
            if let Some(other) = parent_joint[child] {
                return Err(b.err(
                    element,
                    format!(
                        "{} is already the child of {}: closed kinematic loops are not supported",
                        named("link", &joint.child.link),
                        named("joint", &robot.joints[other].name)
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
            [] => return Err(b.err(named("robot", &robot.name), "has no root link (every link is a child): closed kinematic loops are not supported")),
            many => {
                let names = quoted_list(many.iter().map(|&l| robot.links[l].name.as_str()));
                return Err(b.err(named("robot", &robot.name), format!("has several root links ({names}); a URDF is one tree")));
            }
        };
        Ok(b)
    }

    /// A pose with finite `xyz` within [`MAX_LENGTH`] and `rpy` within [`MAX_ANGLE`].
    fn checked_pose(&self, element: &str, p: &urdf_rs::Pose) -> Result<Transform, ModelError> {
        for (attribute, values, max, unit) in
            [("xyz", p.xyz.0, MAX_LENGTH, "m"), ("rpy", p.rpy.0, MAX_ANGLE, "rad")]
        {
            for x in values {
                in_range(attribute, x, -max, max, unit).map_err(|reason| {
                    self.err(format!("{element} <origin>"), format!("{reason} (in {values:?})"))
                })?;
            }
        }
        Ok(pose(p))
    }

    /// Inertia of a link in its own frame, validated. A link fixed to the world (`on_world`)
    /// moves nothing: an unphysical inertia there is only a warning.
    fn link_inertia(
        &mut self,
        link: &urdf_rs::Link,
        on_world: bool,
    ) -> Result<Inertia, ModelError> {
        let element = format!("{} <inertial>", named("link", &link.name));
        let inertial = &link.inertial;
        let x_LI = self.checked_pose(&element, &inertial.origin)?;
        let m = in_range("<mass> value", inertial.mass.value, 0.0, MAX_MASS, "kg")
            .map_err(|r| self.err(element.clone(), r))?;
        let i = &inertial.inertia;
        for (name, x) in [
            ("ixx", i.ixx),
            ("ixy", i.ixy),
            ("ixz", i.ixz),
            ("iyy", i.iyy),
            ("iyz", i.iyz),
            ("izz", i.izz),
        ] {
            in_range(&format!("<inertia> {name}"), x, -MAX_INERTIA, MAX_INERTIA, "kg m²")
                .map_err(|r| self.err(element.clone(), r))?;
        }
        let i_com = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
        let eig = SymmetricEigen::new(i_com).eigenvalues;
        // Round-off: relative to the trace (the sum of the principal moments), plus the
        // inertia of the mass spread over a micrometre, for tensors that are zero but for
        // noise (icub: ixz = 1.36e-20 alone).
        let tol = 1e-12 * i_com.trace().abs() + m * INERTIA_FLOOR_M2;
        let (a, b, c) = (eig[0], eig[1], eig[2]);
        let moments = format!("principal moments ({a:.6e}, {b:.6e}, {c:.6e})");
        let reason = if eig.min() < -tol {
            format!("inertia with {moments} is not positive semi-definite")
        } else if a + b < c - tol || b + c < a - tol || a + c < b - tol {
            format!("inertia with {moments} breaks the triangle inequality (no rigid body has it)")
        } else {
            return Ok(Inertia::from_com(m, Vector3::zeros(), i_com).transformed(&x_LI));
        };
        if self.options.strict {
            return Err(self.err(element, reason));
        }
        // The mass matrix is checked to be positive definite once the model is built.
        let effect =
            if on_world { "fixed to the world, so without effect" } else { "loaded as given" };
        self.warnings.push(format!("{}: {element}: {reason}; {effect}", self.file));
        Ok(Inertia::from_com(m, Vector3::zeros(), i_com).transformed(&x_LI))
    }

    fn build(mut self) -> Result<Model, ModelError> {
        let robot = self.robot;
        let mut model = Model {
            name: robot.name.clone(),
            parents: Vec::new(),
            x_parent_joint: Vec::new(),
            kinds: Vec::new(),
            motions: Vec::new(),
            inertias: Vec::new(),
            coordinates: Vec::new(),
            multipliers: Vec::new(),
            offsets: Vec::new(),
            joints: Vec::new(),
            mimics: Vec::new(),
            massless: Vec::new(),
            frames: Vec::new(),
            warnings: Vec::new(),
        };
        // The URDF joint of each body.
        let mut body_joint: Vec<usize> = Vec::new();
        // Depth-first from the root, joints in file order, so that each branch (an arm, a
        // finger) gets consecutive coordinates. Each entry: a joint to visit, the body its
        // parent link is fixed to, and the parent link's placement in that body.
        let root = &robot.links[self.root];
        model.frames.push(Frame {
            name: root.name.clone(),
            body: None,
            x_BF: Transform::identity(),
        });
        // The root link's own inertial is checked, although it moves nothing.
        self.link_inertia(root, true)?;
        // The links reached from the root (each at most once: every link has one parent).
        let mut reached = vec![false; robot.links.len()];
        reached[self.root] = true;
        let mut stack: Vec<(usize, Option<BodyId>, Transform)> = self.children[self.root]
            .iter()
            .rev()
            .map(|&j| (j, None, Transform::identity()))
            .collect();
        while let Some((j, body, x_BL)) = stack.pop() {
            let joint = &robot.joints[j];
            let element = named("joint", &joint.name);
            let x_BJ = x_BL * self.checked_pose(&element, &joint.origin)?;
            let (child_body, x_child) = match self.joint_kind(joint)? {
                None => (body, x_BJ),
                Some(kind) => {
                    model.parents.push(body);
                    model.x_parent_joint.push(x_BJ);
                    model.motions.push(JointMotion::new(&kind));
                    model.kinds.push(kind);
                    model.inertias.push(Inertia::zeros());
                    body_joint.push(j);
                    (Some(BodyId(model.parents.len() - 1)), Transform::identity())
                }
            };
            let child = self.links[joint.child.link.as_str()];
            let child_link = &robot.links[child];
            reached[child] = true;
            // Links fixed to the world carry no dynamics; all others add to their body.
            let inertia = self.link_inertia(child_link, child_body.is_none())?;
            if let Some(cb) = child_body {
                model.inertias[cb.0] += inertia.transformed(&x_child);
            }
            model.frames.push(Frame {
                name: child_link.name.clone(),
                body: child_body,
                x_BF: x_child,
            });
            stack.extend(self.children[child].iter().rev().map(|&c| (c, child_body, x_child)));
        }
        if let Some(lost) = reached.iter().position(|r| !r) {
            return Err(self.err(
                named("link", &robot.links[lost].name),
                format!(
                    "is not connected to the root {} (closed kinematic loops are not supported)",
                    named("link", &root.name)
                ),
            ));
        }
        self.assign_coordinates(&mut model, &body_joint)?;
        model.massless = self.check_mass_matrix(&model)?;
        model.warnings = self.warnings;
        Ok(model)
    }

    /// Coordinates: one per independent joint, in body order; a `<mimic>` body follows its
    /// master's coordinate.
    fn assign_coordinates(
        &self,
        model: &mut Model,
        body_joint: &[usize],
    ) -> Result<(), ModelError> {
        let robot = self.robot;
        let mut coordinate_of_joint: HashMap<usize, usize> = HashMap::new();
        for (b, &j) in body_joint.iter().enumerate() {
            let joint = &robot.joints[j];
            if joint.mimic.is_none() {
                coordinate_of_joint.insert(j, model.joints.len());
                model.joints.push(self.joint_info(joint, BodyId(b))?);
            }
        }
        model.coordinates = vec![0; body_joint.len()];
        model.multipliers = vec![1.0; body_joint.len()];
        model.offsets = vec![0.0; body_joint.len()];
        for (b, &j) in body_joint.iter().enumerate() {
            let joint = &robot.joints[j];
            let Some(mimic) = &joint.mimic else {
                model.coordinates[b] = coordinate_of_joint[&j];
                continue;
            };
            let element = format!("{} <mimic>", named("joint", &joint.name));
            let master_name = mimic.joint.as_str();
            let master_named = named("joint", master_name);
            let Some(&mj) = self.joints.get(master_name) else {
                return Err(self.err(element, format!("{master_named} does not exist")));
            };
            let master = &robot.joints[mj];
            let Some(&coordinate) = coordinate_of_joint.get(&mj) else {
                let reason = if master.mimic.is_some() {
                    format!(
                        "{master_named} is itself a mimic joint: chains of mimics are not supported"
                    )
                } else if master.joint_type == urdf_rs::JointType::Fixed {
                    format!("{master_named} is fixed: only a moving joint can be mimicked")
                } else {
                    format!("{master_named} is not a moving joint of the tree")
                };
                return Err(self.err(element, reason));
            };
            let continuous = |t: &urdf_rs::JointType| *t == urdf_rs::JointType::Continuous;
            if continuous(&joint.joint_type) != continuous(&master.joint_type) {
                return Err(self.err(
                    element,
                    format!(
                        "{master_named} is {}continuous and this one is {}: a continuous joint can only mimic a continuous one (as in Pinocchio)",
                        if continuous(&master.joint_type) { "" } else { "not " },
                        if continuous(&joint.joint_type) { "" } else { "not" },
                    ),
                ));
            }
            let multiplier = in_range(
                "multiplier",
                mimic.multiplier.unwrap_or(1.0),
                -MAX_MULTIPLIER,
                MAX_MULTIPLIER,
                "",
            )
            .map_err(|r| self.err(element.clone(), r))?;
            let offset =
                in_range("offset", mimic.offset.unwrap_or(0.0), -MAX_LENGTH, MAX_LENGTH, "")
                    .map_err(|r| self.err(element.clone(), r))?;
            model.coordinates[b] = coordinate;
            model.multipliers[b] = multiplier;
            model.offsets[b] = offset;
            let info = self.joint_info(joint, BodyId(b))?;
            model.mimics.push(MimicJoint {
                name: joint.name.clone(),
                link: joint.child.link.clone(),
                body: BodyId(b),
                master: coordinate,
                multiplier,
                offset,
                limits: info.limits,
            });
        }
        Ok(())
    }

    /// `None` for a fixed joint; the motion of a moving one; an error for the rest.
    fn joint_kind(&self, joint: &urdf_rs::Joint) -> Result<Option<JointKind>, ModelError> {
        use urdf_rs::JointType as T;
        let element = || named("joint", &joint.name);
        let axis = || {
            let element = format!("{} <axis>", named("joint", &joint.name));
            let a = joint.axis.xyz.0;
            for x in a {
                in_range("xyz", x, -MAX_LENGTH, MAX_LENGTH, "")
                    .map_err(|r| self.err(element.clone(), format!("{r} (in {a:?})")))?;
            }
            let a = Vector3::from(a);
            let n = a.norm();
            if n < 1e-12 {
                Err(self.err(element, format!("xyz = {:?} is not a direction", joint.axis.xyz.0)))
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

    /// The joint's descriptive data, its numbers checked.
    fn joint_info(&self, joint: &urdf_rs::Joint, body: BodyId) -> Result<JointInfo, ModelError> {
        let continuous = joint.joint_type == urdf_rs::JointType::Continuous;
        let l = &joint.limit;
        let element = format!("{} <limit>", named("joint", &joint.name));
        let check = |attribute: &str, x: f64, lo: f64, hi: f64, unit: &str| {
            in_range(attribute, x, lo, hi, unit).map_err(|r| self.err(element.clone(), r))
        };
        let effort = check("effort", l.effort, 0.0, MAX_RATE, "")?;
        let velocity = check("velocity", l.velocity, 0.0, MAX_RATE, "")?;
        let (lower, upper) = if continuous {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            // Any finite bound; one beyond ±MAX_LENGTH is how URDFs write "none".
            let lower = check("lower", l.lower, f64::MIN, f64::MAX, "")?;
            let upper = check("upper", l.upper, f64::MIN, f64::MAX, "")?;
            if lower > upper {
                return Err(self.err(element, format!("lower = {lower} is above upper = {upper}")));
            }
            let unbounded = |x: f64, inf: f64| if x.abs() > MAX_LENGTH { inf } else { x };
            (unbounded(lower, f64::NEG_INFINITY), unbounded(upper, f64::INFINITY))
        };
        let (damping, friction) = match &joint.dynamics {
            None => (0.0, 0.0),
            Some(d) => {
                let element = format!("{} <dynamics>", named("joint", &joint.name));
                let check = |attribute: &str, x: f64| {
                    in_range(attribute, x, 0.0, MAX_RATE, "")
                        .map_err(|r| self.err(element.clone(), r))
                };
                (check("damping", d.damping)?, check("friction", d.friction)?)
            }
        };
        Ok(JointInfo {
            name: joint.name.clone(),
            link: joint.child.link.clone(),
            body,
            continuous,
            limits: JointLimits { lower, upper, effort, velocity },
            damping,
            friction,
        })
    }

    /// A coordinate that moves no mass at `q = 0` makes `H` singular everywhere along it:
    /// returned (each with a warning naming the joint), refused when strict. An entry below
    /// zero is refused. `H` must be positive definite at a generic configuration, those
    /// coordinates aside (inertias that are not positive semi-definite can break it). A
    /// configuration-dependent singularity (two axes aligned at `q = 0`) is no reason.
    fn check_mass_matrix(&mut self, model: &Model) -> Result<Vec<usize>, ModelError> {
        let mut data = crate::Data::new(model);
        let robot = || named("robot", &model.name);
        let size = |e: crate::SizeError| self.err(robot(), e.to_string());
        let zero = vec![0.0; model.nq()];
        let h = crate::crba(model, &mut data, &zero).map_err(size)?.clone();
        let scale = h.diagonal().amax().max(f64::MIN_POSITIVE);
        let (mut massless, mut warnings) = (Vec::new(), Vec::new());
        for (i, joint) in model.joints.iter().enumerate() {
            let element = named("joint", &joint.name);
            if h[(i, i)] < -1e-12 * scale {
                let reason = format!(
                    "its mass-matrix entry at q = 0 is negative ({:e}): an inertia it moves is not positive semi-definite",
                    h[(i, i)]
                );
                return Err(self.err(element, reason));
            }
            if h[(i, i)] <= 1e-12 * scale {
                let reason = "moves no mass at q = 0 (its links have no <inertial>, or all their mass lies on its axis): the mass matrix is singular";
                if self.options.strict {
                    return Err(self.err(element, reason.to_string()));
                }
                let effect = "kinematics and inverse dynamics work, forward dynamics and simulation refuse the model";
                warnings.push(format!("{}: {element}: {reason}; {effect}", self.file));
                massless.push(i);
            }
        }
        let generic: Vec<f64> = (0..model.nq()).map(|i| (1.3 * i as f64 + 0.5).sin()).collect();
        crate::crba(model, &mut data, &generic).map_err(size)?;
        // The massless coordinates get a diagonal entry of H's scale, so that the rest of H
        // is what the factorization checks (their own rows may be near zero here too).
        for &k in &massless {
            data.mass_matrix[(k, k)] += scale;
        }
        // Along the tree: Σ depth² instead of a dense factorization's n³ / 3.
        if crate::factor_mass_matrix(model, &mut data).is_err() {
            return Err(self.err(
                robot(),
                "the mass matrix is not positive definite (at q_i = sin(1.3 i + 0.5)): an inertia is not positive semi-definite",
            ));
        }
        self.warnings.append(&mut warnings);
        Ok(massless)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_outline_counts_levels_and_the_root_children() {
        let text = "<?xml version=\"1.0\"?><robot><link name=\"a\"/><link><inertial><origin/>\
                    </inertial></link><joint/><transmission><joint/></transmission><!-- <link/> -->\
                    </robot>";
        assert_eq!(outline(text), Outline { depth: 4, links: 2, joints: 1 });
        assert_eq!(outline(&"<a/>".repeat(70)).depth, 1);
    }
}

//! The immutable multibody model: a tree of bodies, one degree of freedom each, and frames.

use nalgebra::{Matrix3, Vector3};
use softgrasp_spatial::{Inertia, Transform};

/// The motion a joint allows, about or along a unit `axis` given in the body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// Rotation about the axis (URDF `revolute` and `continuous`).
    Revolute {
        /// The unit rotation axis, in the body frame.
        axis: Vector3<f64>,
    },
    /// Translation along the axis (URDF `prismatic`).
    Prismatic {
        /// The unit translation axis, in the body frame.
        axis: Vector3<f64>,
    },
}

/// A joint's motion in the form its placement is computed from: rotations about the joint
/// frame's coordinate axes need no Rodrigues formula.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum JointMotion {
    RevoluteX,
    RevoluteY,
    RevoluteZ,
    /// Rotation about a general unit axis, with `[axis]x` and `[axis]x²`.
    Revolute {
        k: Matrix3<f64>,
        k2: Matrix3<f64>,
    },
    Prismatic {
        axis: Vector3<f64>,
    },
}

impl JointMotion {
    pub(crate) fn new(kind: &JointKind) -> Self {
        match kind {
            JointKind::Revolute { axis } if *axis == Vector3::x() => Self::RevoluteX,
            JointKind::Revolute { axis } if *axis == Vector3::y() => Self::RevoluteY,
            JointKind::Revolute { axis } if *axis == Vector3::z() => Self::RevoluteZ,
            JointKind::Revolute { axis } => {
                let k = softgrasp_spatial::so3::skew(axis);
                Self::Revolute { k, k2: k * k }
            }
            JointKind::Prismatic { axis } => Self::Prismatic { axis: *axis },
        }
    }
}

/// Joint limits as given in the URDF; absent ones are infinite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lowest position, rad or m (`-∞` for none).
    pub lower: f64,
    /// Highest position, rad or m (`+∞` for none).
    pub upper: f64,
    /// Largest effort, N·m or N.
    pub effort: f64,
    /// Largest speed, rad/s or m/s.
    pub velocity: f64,
}

/// Index of a body in the model's per-body arrays ([`Model::parents`], [`Data::x_world`],
/// ...). A moving joint and the body it moves share this index.
///
/// [`Data::x_world`]: crate::Data::x_world
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BodyId(pub usize);

/// Descriptive data of one independent joint, i.e. one coordinate (not used by the
/// algorithms).
#[derive(Clone, Debug, PartialEq)]
pub struct JointInfo {
    /// The URDF joint's name.
    pub name: String,
    /// Name of the URDF link moved by this joint (the body's own link).
    pub link: String,
    /// The body this joint moves.
    pub body: BodyId,
    /// `continuous` in the URDF: a revolute joint without position limits.
    pub continuous: bool,
    /// The URDF `<limit>`.
    pub limits: JointLimits,
    /// The URDF `<dynamics damping>`, N·m·s/rad or N·s/m (0 when absent).
    pub damping: f64,
    /// The URDF `<dynamics friction>`, N·m or N (0 when absent).
    pub friction: f64,
}

/// A URDF `<mimic>` joint: not a coordinate; its position is
/// `multiplier · q[master] + offset` (and its rate `multiplier · q̇[master]`).
#[derive(Clone, Debug, PartialEq)]
pub struct MimicJoint {
    /// The URDF joint's name.
    pub name: String,
    /// Name of the URDF link moved by this joint.
    pub link: String,
    /// The body this joint moves.
    pub body: BodyId,
    /// The coordinate it follows (an index into `q`, `v`, [`Model::joints`]).
    pub master: usize,
    /// The `<mimic multiplier>` (1 when absent).
    pub multiplier: f64,
    /// The `<mimic offset>`, rad or m (0 when absent).
    pub offset: f64,
    /// Its own URDF limits (as data only).
    pub limits: JointLimits,
}

/// Index of a frame in [`Model::frames`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FrameId(pub usize);

/// A URDF link as a frame: fixed on `body` (or on the world when `None`) at `x_BF`.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The URDF link's name.
    pub name: String,
    /// The body the frame is fixed on, `None` for the world (the root link and the links fixed
    /// to it).
    pub body: Option<BodyId>,
    /// Placement of the frame in its body's frame.
    pub x_BF: Transform,
}

/// A tree of rigid bodies, each attached to its parent by one moving joint.
///
/// Body `b` is moved by joint `b`; parents come before children. Its joint value is
/// `multipliers[b] · q[coordinates[b]] + offsets[b]`: for an independent joint the multiplier
/// is 1 and the offset 0, for a `<mimic>` joint they are the URDF's. So bodies can outnumber
/// coordinates (`nbodies() ≥ nv()`). The hot data is stored as one array per body, the
/// descriptive data in [`JointInfo`] (per coordinate) and [`MimicJoint`].
#[derive(Clone, Debug)]
pub struct Model {
    /// The URDF `<robot name>`.
    pub name: String,
    /// Parent body of each body, `None` for bodies attached to the world.
    pub parents: Vec<Option<BodyId>>,
    /// Placement of each joint frame (= body frame at q = 0) in the parent body frame.
    pub x_parent_joint: Vec<Transform>,
    /// The motion each body's joint allows.
    pub kinds: Vec<JointKind>,
    /// How each joint's placement is computed (specialized for coordinate axes).
    pub(crate) motions: Vec<JointMotion>,
    /// Spatial inertia of each body in its own frame, fixed-joint children merged.
    pub inertias: Vec<Inertia>,
    /// The coordinate (index into `q` and `v`) that drives each body's joint.
    pub coordinates: Vec<usize>,
    /// Per body: joint value = `multiplier · q[coordinate] + offset`.
    pub multipliers: Vec<f64>,
    /// Per body: the offset of that sum, rad or m (0 but for `<mimic>` joints).
    pub offsets: Vec<f64>,
    /// The independent joints, in coordinate order (length `nv`).
    pub joints: Vec<JointInfo>,
    /// The `<mimic>` joints, in body order.
    pub mimics: Vec<MimicJoint>,
    /// The coordinates whose joint moves no mass at `q = 0` (loaded with a warning; refused
    /// when strict). Kinematics, Jacobians, `H` and inverse dynamics are defined; `H` is
    /// singular, so forward dynamics ([`crate::aba`]) and a simulation refuse such a model.
    pub massless: Vec<usize>,
    /// Every URDF link as a frame, the root link first ([`FrameId`] indexes it).
    pub frames: Vec<Frame>,
    /// What the loader accepted but found doubtful (one line each, naming the file and the
    /// link), e.g. an inertia that breaks the triangle inequality. The library never prints.
    pub warnings: Vec<String>,
}

impl Model {
    /// Number of position coordinates (one per independent moving joint).
    pub fn nq(&self) -> usize {
        self.joints.len()
    }

    /// Number of velocity coordinates (equal to [`Model::nq`]).
    pub fn nv(&self) -> usize {
        self.joints.len()
    }

    /// Number of bodies (moving joints, mimic ones included).
    pub fn nbodies(&self) -> usize {
        self.parents.len()
    }

    /// Joint names in coordinate order (mimic joints excluded: see [`Model::mimics`]).
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().map(|j| j.name.as_str())
    }

    /// The frame of the link called `name`.
    pub fn frame_id(&self, name: &str) -> Option<FrameId> {
        self.frames.iter().position(|f| f.name == name).map(FrameId)
    }

    /// The frame `id` (panics if `id` is out of range).
    pub fn frame(&self, id: FrameId) -> &Frame {
        &self.frames[id.0]
    }

    /// Whether body `ancestor` is `body` or lies on its path to the world.
    pub fn supports(&self, ancestor: BodyId, body: BodyId) -> bool {
        let mut b = Some(body);
        while let Some(i) = b {
            if i == ancestor {
                return true;
            }
            b = self.parents[i.0];
        }
        false
    }

    /// Whether any joint is a `<mimic>` joint.
    pub fn has_mimics(&self) -> bool {
        !self.mimics.is_empty()
    }

    /// `Err` naming the first joint that moves no mass ([`Model::massless`]): what needs
    /// `H⁻¹` calls this first.
    pub fn check_invertible_mass_matrix(&self) -> Result<(), crate::ForwardError> {
        match self.massless.first() {
            None => Ok(()),
            Some(&k) => {
                Err(crate::ForwardError::MasslessJoint { joint: self.joints[k].name.clone() })
            }
        }
    }
}

//! What the replay draws that does not move on its own: each link's visual geometry on its
//! body, the fingertips, the object's faces.

use crate::input::{RESOLVED, Run};
use crate::mesh::{self, Meshes};
use crate::{MAX_MESH_TOTAL_BYTES, ViewError, round};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use serde::Serialize;
use softgrasp_contact::Polyhedron;
use softgrasp_message::{one_line, quoted};
use softgrasp_multibody::{FrameId, Model};
use softgrasp_spatial::Transform;
use std::collections::HashSet;
use std::path::Path;

/// A shape in its part's frame; cylinders and capsules along its `z`, centred (as in URDF).
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Shape {
    Box {
        size: [f64; 3],
    },
    Cylinder {
        radius: f64,
        length: f64,
    },
    Capsule {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// The triangles of [`Scene::meshes`]`[mesh]`, scaled along the part's axes.
    Mesh {
        mesh: usize,
        scale: [f64; 3],
    },
    /// A stand-in: the frame's axes, `size` long.
    Axes {
        size: f64,
    },
}

/// One drawn piece of a link, fixed on a body (`None`: on the world).
#[derive(Debug, Clone, Serialize)]
pub struct Part {
    pub link: String,
    pub body: Option<usize>,
    /// Placement in the body's frame, `[x, y, z, qx, qy, qz, qw]`.
    pub pose: [f64; 7],
    pub shape: Shape,
    /// `rgba` of the URDF material; none: the page's colour.
    pub color: Option<[f64; 4]>,
    /// Drawn for a link without visual geometry (a rod to the next joint, a joint ball).
    pub skeleton: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct Fingertip {
    pub link: String,
    pub body: Option<usize>,
    /// The hemisphere's centre and frame (pole along `z`) in its body's frame.
    pub pose: [f64; 7],
    pub radius: f64,
    pub face: usize,
    #[serde(skip)]
    pub frame: FrameId,
}

pub struct Scene {
    pub parts: Vec<Part>,
    /// Each mesh file's triangles, 9 numbers each, once however many parts draw it.
    pub meshes: Vec<Vec<f64>>,
    pub fingertips: Vec<Fingertip>,
    pub object: Polyhedron,
    pub warnings: Vec<String>,
}

impl Scene {
    pub fn new(run: &Run) -> Result<Scene, ViewError> {
        let resolved = Path::new(RESOLVED);
        let object = run.spec.object.shape.polyhedron().map_err(|(field, reason)| {
            ViewError::new(resolved, format!("field 'parameters.{field}': {reason}"))
        })?;
        let mut fingertips = Vec::new();
        for (i, f) in run.spec.fingers.iter().enumerate() {
            let field = |reason: String| {
                ViewError::new(resolved, format!("field 'parameters.fingers[{i}]': {reason}"))
            };
            let frame = run.model.frame_id(&f.link).ok_or_else(|| {
                field(format!("link '{}' is not in {}", f.link, run.urdf.display()))
            })?;
            if f.face >= object.faces().len() {
                let n = object.faces().len();
                return Err(field(format!("face {} of an object with {n} faces", f.face)));
            }
            if !(f.radius.is_finite() && f.radius > 0.0) {
                return Err(field(format!("radius {} is not a positive number", f.radius)));
            }
            let fr = run.model.frame(frame);
            fingertips.push(Fingertip {
                link: f.link.clone(),
                body: fr.body.map(|b| b.0),
                pose: round::transform(&fr.x_BF),
                radius: f.radius,
                face: f.face,
                frame,
            });
        }
        let rod_radius =
            0.3 * fingertips.iter().map(|f| f.radius).fold(f64::INFINITY, f64::min).min(0.05);
        let mut warnings = Vec::new();
        let (parts, meshes) = robot_parts(run, rod_radius, &mut warnings);
        Ok(Scene { parts, meshes, fingertips, object, warnings })
    }
}

/// A link's frame in its body's frame.
fn link_in_body(model: &Model, link: &str) -> Option<(Option<usize>, Transform)> {
    let f = model.frame(model.frame_id(link)?);
    Some((f.body.map(|b| b.0), f.x_BF))
}

fn urdf_pose(p: &urdf_rs::Pose) -> Transform {
    let [roll, pitch, yaw] = p.rpy.0;
    let r = Rotation3::from_euler_angles(roll, pitch, yaw);
    Transform::new(*r.matrix(), Vector3::from(p.xyz.0))
}

/// Every link's visual geometry and the meshes it draws; links without any drawn as a
/// skeleton: a rod from the link's origin to each child joint, a ball at each moving joint.
fn robot_parts(
    run: &Run,
    rod_radius: f64,
    warnings: &mut Vec<String>,
) -> (Vec<Part>, Vec<Vec<f64>>) {
    let (model, file) = (&run.model, run.urdf_name());
    // The model was loaded from this text already; its visual elements are read here only.
    let read = urdf_rs::read_from_string(&run.urdf_text).map_err(|e| e.to_string());
    let dir = run.urdf.parent().unwrap_or(Path::new("."));
    let read = read.and_then(|robot| Ok((robot, Meshes::new(dir, MAX_MESH_TOTAL_BYTES)?)));
    let (robot, mut meshes) = match read {
        Ok(read) => read,
        Err(e) => {
            warnings.push(one_line(&format!(
                "{file}: visual geometry unreadable ({e}); nothing of the robot drawn"
            )));
            return (Vec::new(), Vec::new());
        }
    };
    let axes = Shape::Axes { size: 10.0 * rod_radius };
    let mut parts = Vec::new();
    let mut with_visuals = HashSet::new();
    for link in &robot.links {
        let Some((body, x_BL)) = link_in_body(model, &link.name) else { continue };
        for visual in &link.visual {
            with_visuals.insert(link.name.as_str());
            let color = visual.material.as_ref().and_then(|m| m.color.as_ref()).map(|c| c.rgba.0);
            let color = color.or_else(|| named_color(&robot, visual.material.as_ref()?));
            let shape = shape(&visual.geometry, &mut meshes).unwrap_or_else(|reason| {
                let link = quoted(&link.name);
                warnings.push(one_line(&format!(
                    "{file}: link {link}: {reason}; drawn as the link's frame axes"
                )));
                axes.clone()
            });
            // Stand-in axes show the link's own frame.
            let x_BV = match shape {
                Shape::Axes { .. } => x_BL,
                _ => x_BL * urdf_pose(&visual.origin),
            };
            parts.push(Part {
                link: link.name.clone(),
                body,
                pose: round::transform(&x_BV),
                shape,
                color: color.filter(|c| c.iter().all(|x| x.is_finite())),
                skeleton: false,
            });
        }
    }
    let skeleton = |link: &str, body, x: Transform, shape| Part {
        link: link.to_string(),
        body,
        pose: round::transform(&x),
        shape,
        color: None,
        skeleton: true,
    };
    for joint in &robot.joints {
        let parent = joint.parent.link.as_str();
        if with_visuals.contains(parent) {
            continue;
        }
        let Some((body, x_BL)) = link_in_body(model, parent) else { continue };
        let p = Vector3::from(joint.origin.xyz.0);
        let length = p.norm();
        if length > 1e-9 && length.is_finite() {
            let rotation =
                UnitQuaternion::rotation_between(&Vector3::z(), &p).unwrap_or_else(|| {
                    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
                });
            let x = x_BL * Transform::new(*rotation.to_rotation_matrix().matrix(), p / 2.0);
            parts.push(skeleton(parent, body, x, Shape::Cylinder { radius: rod_radius, length }));
        }
        if joint.joint_type != urdf_rs::JointType::Fixed {
            let x = x_BL * Transform::new(nalgebra::Matrix3::identity(), p);
            parts.push(skeleton(parent, body, x, Shape::Sphere { radius: 1.6 * rod_radius }));
        }
    }
    (parts, meshes.positions)
}

fn named_color(robot: &urdf_rs::Robot, material: &urdf_rs::Material) -> Option<[f64; 4]> {
    let m = robot.materials.iter().find(|m| m.name == material.name)?;
    m.color.as_ref().map(|c| c.rgba.0)
}

fn shape(geometry: &urdf_rs::Geometry, meshes: &mut Meshes) -> Result<Shape, String> {
    use urdf_rs::Geometry as G;
    let shape = match geometry {
        G::Box { size } => Shape::Box { size: size.0 },
        G::Cylinder { radius, length } => Shape::Cylinder { radius: *radius, length: *length },
        G::Capsule { radius, length } => Shape::Capsule { radius: *radius, length: *length },
        G::Sphere { radius } => Shape::Sphere { radius: *radius },
        G::Mesh { filename, scale } => {
            let name = mesh::shown(filename);
            let scale = scale.as_ref().map_or([1.0; 3], |s| s.0);
            if !scale.iter().all(|x| x.is_finite()) {
                return Err(format!("mesh {name} with a scale {scale:?} that is not finite"));
            }
            let mesh = meshes.get(filename).map_err(|reason| format!("mesh {name} {reason}"))?;
            Shape::Mesh { mesh, scale }
        }
    };
    let sizes: Vec<f64> = match &shape {
        Shape::Box { size } => size.to_vec(),
        Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => {
            vec![*radius, *length]
        }
        Shape::Sphere { radius } => vec![*radius],
        Shape::Mesh { .. } | Shape::Axes { .. } => Vec::new(),
    };
    if sizes.iter().all(|x| x.is_finite() && *x >= 0.0) {
        Ok(shape)
    } else {
        Err(format!("visual geometry with sizes {sizes:?} that are not finite numbers ≥ 0"))
    }
}

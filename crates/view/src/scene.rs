//! What the replay draws that does not move on its own: each link's visual geometry on its
//! body, the fingertips, the object's faces.

use crate::input::{RESOLVED, Run};
use crate::{ViewError, round};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use serde::Serialize;
use softgrasp_contact::Polyhedron;
use softgrasp_multibody::{FrameId, Model};
use softgrasp_spatial::Transform;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// Largest mesh file read, bytes.
const MAX_MESH_BYTES: u64 = 32 << 20;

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
    /// Triangles, 9 numbers each, scaled.
    Mesh {
        positions: Vec<f64>,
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
        let parts = robot_parts(run, rod_radius, &mut warnings);
        Ok(Scene { parts, fingertips, object, warnings })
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

/// Every link's visual geometry; links without any drawn as a skeleton: a rod from the link's
/// origin to each child joint, a ball at each moving joint.
fn robot_parts(run: &Run, rod_radius: f64, warnings: &mut Vec<String>) -> Vec<Part> {
    let (model, urdf) = (&run.model, &run.urdf);
    let file = urdf.display().to_string();
    // The model was loaded from this text already; its visual elements are read here only.
    let read = urdf_rs::read_from_string(&run.urdf_text)
        .map_err(|e| softgrasp_message::one_line(&e.to_string()));
    let robot = match read {
        Ok(robot) => robot,
        Err(e) => {
            warnings.push(format!(
                "{file}: visual geometry unreadable ({e}); nothing of the robot drawn"
            ));
            return Vec::new();
        }
    };
    let axes = Shape::Axes { size: 10.0 * rod_radius };
    let dir = urdf.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut parts = Vec::new();
    let mut with_visuals = HashSet::new();
    for link in &robot.links {
        let Some((body, x_BL)) = link_in_body(model, &link.name) else { continue };
        for visual in &link.visual {
            with_visuals.insert(link.name.as_str());
            let color = visual.material.as_ref().and_then(|m| m.color.as_ref()).map(|c| c.rgba.0);
            let color = color.or_else(|| named_color(&robot, visual.material.as_ref()?));
            let shape = shape(&visual.geometry, &dir, &file, &link.name, warnings)
                .unwrap_or_else(|| axes.clone());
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
    parts
}

fn named_color(robot: &urdf_rs::Robot, material: &urdf_rs::Material) -> Option<[f64; 4]> {
    let m = robot.materials.iter().find(|m| m.name == material.name)?;
    m.color.as_ref().map(|c| c.rgba.0)
}

fn shape(
    geometry: &urdf_rs::Geometry,
    dir: &Path,
    file: &str,
    link: &str,
    warnings: &mut Vec<String>,
) -> Option<Shape> {
    use urdf_rs::Geometry as G;
    let shape = match geometry {
        G::Box { size } => Shape::Box { size: size.0 },
        G::Cylinder { radius, length } => Shape::Cylinder { radius: *radius, length: *length },
        G::Capsule { radius, length } => Shape::Capsule { radius: *radius, length: *length },
        G::Sphere { radius } => Shape::Sphere { radius: *radius },
        G::Mesh { filename, scale } => {
            let scale = scale.as_ref().map_or([1.0; 3], |s| s.0);
            match mesh(filename, dir, scale) {
                Ok(positions) => Shape::Mesh { positions },
                Err(reason) => {
                    warnings.push(format!(
                        "{file}: link '{link}': mesh '{filename}' {reason}; drawn as the link's frame axes"
                    ));
                    return None;
                }
            }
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
        Some(shape)
    } else {
        warnings.push(format!(
            "{file}: link '{link}': visual geometry with sizes {sizes:?} that are not finite numbers ≥ 0; drawn as the link's frame axes"
        ));
        None
    }
}

/// Where a mesh's file name points: `package://pkg/rest` is looked for beside the URDF and one
/// directory up; `file://` and plain paths are taken relative to the URDF.
fn mesh_candidates(filename: &str, dir: &Path) -> Vec<PathBuf> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let rest = rest.split_once('/').map_or(rest, |(_, r)| r);
        let mut v = vec![dir.join(rest)];
        if let Some(up) = dir.parent() {
            v.push(up.join(rest));
        }
        v
    } else {
        vec![dir.join(filename.strip_prefix("file://").unwrap_or(filename))]
    }
}

/// An STL mesh's triangles, scaled and rounded; why not, otherwise.
fn mesh(filename: &str, dir: &Path, scale: [f64; 3]) -> Result<Vec<f64>, String> {
    let Some(path) = mesh_candidates(filename, dir).into_iter().find(|p| p.is_file()) else {
        return Err("is missing".into());
    };
    let is_stl = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("stl"));
    if !is_stl {
        return Err("is not an STL file (the only mesh format read)".into());
    }
    let size = std::fs::metadata(&path).map_err(|e| e.to_string())?.len();
    if size > MAX_MESH_BYTES {
        return Err(format!("is larger than {MAX_MESH_BYTES} bytes"));
    }
    let bytes = std::fs::read(&path).map_err(|e| format!("cannot be read: {e}"))?;
    let vertices = stl_vertices(&bytes)?;
    let positions: Vec<f64> =
        vertices.iter().flat_map(|v| (0..3).map(|k| round::fixed(v[k] * scale[k]))).collect();
    if positions.iter().all(|x| x.is_finite()) {
        Ok(positions)
    } else {
        Err("has coordinates that are not finite numbers".into())
    }
}

/// The triangle corners of an STL file, binary or ASCII.
fn stl_vertices(bytes: &[u8]) -> Result<Vec<[f64; 3]>, String> {
    let binary_count =
        bytes.get(80..84).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as usize);
    if let Some(n) = binary_count
        && bytes.len() == 84 + 50 * n
    {
        let corner = |t: usize, k: usize| {
            let at = 84 + 50 * t + 12 + 12 * k;
            let f = |o: usize| {
                f32::from_le_bytes([
                    bytes[at + o],
                    bytes[at + o + 1],
                    bytes[at + o + 2],
                    bytes[at + o + 3],
                ]) as f64
            };
            [f(0), f(4), f(8)]
        };
        return Ok((0..n).flat_map(|t| (0..3).map(move |k| corner(t, k))).collect());
    }
    let text =
        std::str::from_utf8(bytes).map_err(|_| "is neither binary nor ASCII STL".to_string())?;
    let mut vertices = Vec::new();
    for line in text.lines() {
        let mut words = line.split_whitespace();
        if words.next() != Some("vertex") {
            continue;
        }
        let v: Vec<f64> = words.filter_map(|w| w.parse().ok()).collect();
        let [x, y, z] = v[..] else { return Err(format!("has a vertex line '{}'", line.trim())) };
        vertices.push([x, y, z]);
    }
    if vertices.is_empty() || vertices.len() % 3 != 0 {
        return Err("is neither binary nor ASCII STL with whole triangles".into());
    }
    Ok(vertices)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_and_ascii_stl_read_the_same_triangle() {
        let mut binary = vec![0u8; 84];
        binary[80] = 1;
        binary.extend([0u8; 12]);
        for x in [1f32, 0., 0., 0., 2., 0., 0., 0., 3.] {
            binary.extend(x.to_le_bytes());
        }
        binary.extend([0u8; 2]);
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 0 2 0\nvertex 0 0 3\nendloop\nendfacet\nendsolid t\n";
        let expected = vec![[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]];
        assert_eq!(stl_vertices(&binary).unwrap(), expected);
        assert_eq!(stl_vertices(ascii.as_bytes()).unwrap(), expected);
        assert!(stl_vertices(b"solid broken\nvertex 1 2\n").is_err());
        assert!(stl_vertices(&binary[..100]).is_err());
    }

    #[test]
    fn package_paths_are_looked_for_beside_the_urdf_and_above() {
        let dir = Path::new("robots/hand");
        assert_eq!(
            mesh_candidates("package://hand/meshes/a.stl", dir),
            [Path::new("robots/hand/meshes/a.stl"), Path::new("robots/meshes/a.stl")]
        );
        assert_eq!(mesh_candidates("file://m.stl", dir), [Path::new("robots/hand/m.stl")]);
    }
}

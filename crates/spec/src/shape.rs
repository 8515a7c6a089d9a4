//! The object's shape as the polyhedron it describes.

use nalgebra::Vector3;
use softgrasp_contact::{ContactError, Polyhedron};

use crate::ShapeSpec;

impl ShapeSpec {
    /// The convex polyhedron this shape describes; an error names the field and the reason.
    pub fn polyhedron(&self) -> Result<Polyhedron, (&'static str, String)> {
        match self {
            ShapeSpec::Prism { cross_section, length } => {
                let cs: Vec<(f64, f64)> = cross_section.iter().map(|[y, t]| (*y, *t)).collect();
                Polyhedron::prism(&cs, *length)
            }
            ShapeSpec::Planes { normals, offsets } => {
                if normals.len() != offsets.len() {
                    return Err((
                        "object.shape.offsets",
                        format!("{} offsets for {} normals", offsets.len(), normals.len()),
                    ));
                }
                let planes: Vec<(Vector3<f64>, f64)> =
                    normals.iter().zip(offsets).map(|(n, y)| (Vector3::from(*n), *y)).collect();
                Polyhedron::from_planes(&planes)
            }
            ShapeSpec::Vertices { vertices } => {
                let v: Vec<Vector3<f64>> = vertices.iter().map(|p| Vector3::from(*p)).collect();
                Polyhedron::from_vertices(&v)
            }
        }
        .map_err(|e| {
            // A list too long for its construction: the list itself.
            let field = match (&e, self) {
                (ContactError::TooMany { .. }, ShapeSpec::Prism { .. }) => {
                    "object.shape.cross_section"
                }
                (ContactError::TooMany { .. }, ShapeSpec::Planes { .. }) => "object.shape.normals",
                (ContactError::TooMany { .. }, ShapeSpec::Vertices { .. }) => {
                    "object.shape.vertices"
                }
                _ => "object.shape",
            };
            (field, e.to_string())
        })
    }
}

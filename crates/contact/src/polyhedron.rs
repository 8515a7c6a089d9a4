//! Convex polyhedra: faces as planes `{p_O : n_fᵀ p_O = Y_f}` in the object frame, their polygons,
//! volume, centroid and uniform-density inertia.
//!
//! The object frame's origin is the object's centre of mass, so every face lies at a positive
//! distance `Y_f` from it (Fig. 2, Table I).

use nalgebra::{Matrix3, Vector2, Vector3};
use std::collections::HashSet;

use crate::ContactError;
use crate::hull::Triangle;

/// Most planes [`Polyhedron::from_planes`] accepts: it tries every triple against every plane
/// (`n⁴ / 6` at worst, when all meet in one point).
pub const MAX_FACES: usize = 150;
/// Most sides of a [`Polyhedron::prism`] cross-section (`n³` at worst).
pub const MAX_SECTION_SIDES: usize = 500;
/// Most points [`Polyhedron::from_vertices`] accepts: quickhull is `O(n log n)`, but a face of
/// `k` points that spans (almost) no area, a sliver of nearly collinear points, is searched for
/// a spanning triple in `k³ / 6`.
pub const MAX_VERTICES: usize = 1000;

/// `Err(TooMany)` when `found > max`.
fn at_most(what: &'static str, found: usize, max: usize) -> Result<(), ContactError> {
    if found > max { Err(ContactError::TooMany { what, found, max }) } else { Ok(()) }
}

/// Relative tolerance of the geometric predicates (coplanarity, coincidence), scaled by the
/// size of the object.
const REL_TOL: f64 = 1e-9;

/// A convex polygon lying in a face, given by its corners in the object frame and in the face's
/// tangential coordinates `(X, Z)`, counterclockwise about the outward normal.
#[derive(Debug, Clone, PartialEq)]
pub struct FacePolygon {
    corners_O: Vec<Vector3<f64>>,
    corners_F: Vec<Vector2<f64>>,
}

impl FacePolygon {
    /// The corners in the object frame, counterclockwise seen from outside.
    pub fn corners_O(&self) -> &[Vector3<f64>] {
        &self.corners_O
    }

    /// The corners in the face's tangential coordinates `(X, Z) = (t_Xᵀ p_O, t_Zᵀ p_O)`,
    /// counterclockwise.
    pub fn corners_F(&self) -> &[Vector2<f64>] {
        &self.corners_F
    }

    /// How far `p_F` (tangential coordinates) lies inside every edge line of the polygon: the
    /// minimum over the edges of the signed distance to the edge's line, positive inside.
    ///
    /// Inside the polygon this is the distance to the boundary; outside it is negative (minus the
    /// largest violation of an edge line, a lower bound on the distance).
    pub fn edge_margin(&self, p_F: &Vector2<f64>) -> f64 {
        let n = self.corners_F.len();
        let mut margin = f64::INFINITY;
        for k in 0..n {
            let a = self.corners_F[k];
            let e = self.corners_F[(k + 1) % n] - a;
            let d = p_F - a;
            margin = margin.min((e.x * d.y - e.y * d.x) / e.norm());
        }
        margin
    }

    /// Whether `p_F` lies inside the polygon by at least `margin` from every edge (a negative
    /// margin admits points just outside).
    pub fn contains(&self, p_F: &Vector2<f64>, margin: f64) -> bool {
        self.edge_margin(p_F) >= margin
    }

    /// The centroid (by area) of the polygon, in tangential coordinates.
    pub fn centroid_F(&self) -> Vector2<f64> {
        let (mut area2, mut c) = (0.0, Vector2::zeros());
        let p0 = self.corners_F[0];
        for k in 1..self.corners_F.len() - 1 {
            let (a, b) = (self.corners_F[k] - p0, self.corners_F[k + 1] - p0);
            let w = a.x * b.y - a.y * b.x;
            area2 += w;
            c += w * (p0 + (self.corners_F[k] - p0 + self.corners_F[k + 1] - p0) / 3.0);
        }
        c / area2
    }
}

/// One face of a convex polyhedron: outward unit normal `n_f`, offset `Y_f > 0`, tangent axes
/// and polygon, all in the object frame.
///
/// The tangent axes give the object-frame contact frame `R_C = (t_X, -n_f, t_Z)` of eq. (2), a
/// rotation: `t_X × (-n_f) = t_Z`.
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    normal_O: Vector3<f64>,
    offset: f64,
    tangent_x_O: Vector3<f64>,
    tangent_z_O: Vector3<f64>,
    polygon: FacePolygon,
}

impl Face {
    /// The outward unit normal `n_f` in the object frame.
    pub fn normal_O(&self) -> &Vector3<f64> {
        &self.normal_O
    }

    /// The distance `Y_f > 0` of the face plane from the object origin (centre of mass).
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// The first tangent axis `t_X` (object frame): the object axis least aligned with the
    /// normal, projected onto the face and normalized.
    pub fn tangent_x_O(&self) -> &Vector3<f64> {
        &self.tangent_x_O
    }

    /// The second tangent axis `t_Z = n_f × t_X` (object frame).
    pub fn tangent_z_O(&self) -> &Vector3<f64> {
        &self.tangent_z_O
    }

    /// The object-frame contact frame `R_Ci = (t_X, -n_f, t_Z)` of eq. (2); the world contact
    /// frame is `R R_Ci = (C_iX, C_iY, C_iZ)`.
    pub fn contact_frame_O(&self) -> Matrix3<f64> {
        Matrix3::from_columns(&[self.tangent_x_O, -self.normal_O, self.tangent_z_O])
    }

    /// The face polygon.
    pub fn polygon(&self) -> &FacePolygon {
        &self.polygon
    }

    /// Tangential coordinates `(t_Xᵀ p_O, t_Zᵀ p_O)` of an object-frame point.
    pub fn tangential_coordinates(&self, p_O: &Vector3<f64>) -> Vector2<f64> {
        Vector2::new(self.tangent_x_O.dot(p_O), self.tangent_z_O.dot(p_O))
    }
}

/// A bounded convex polyhedron in its object frame, whose origin (the centre of mass) lies
/// strictly inside.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyhedron {
    faces: Vec<Face>,
    vertices_O: Vec<Vector3<f64>>,
}

/// Tolerances of one construction, scaled by the object's size.
#[derive(Clone, Copy)]
struct Tol {
    /// Lengths.
    len: f64,
    /// Areas (cross products of edge vectors).
    area: f64,
}

impl Tol {
    fn for_scale(scale: f64) -> Self {
        Self { len: REL_TOL * scale, area: REL_TOL * scale * scale }
    }
}

impl Polyhedron {
    /// The polyhedron `∩_f {p_O : n_fᵀ p_O ≤ Y_f}` from `(normal, offset)` pairs, in the given
    /// order (face `f` is plane `f`). Normals need not be unit (the plane is `nᵀ p = Y`, stored
    /// normalized); offsets must be positive.
    ///
    /// Errors: more than [`MAX_FACES`] planes, a non-finite number, a zero normal, an offset
    /// `≤ 0`, planes that do not bound a finite solid, or a plane that is not a face of positive
    /// area (redundant or repeated).
    pub fn from_planes(planes: &[(Vector3<f64>, f64)]) -> Result<Self, ContactError> {
        at_most("planes", planes.len(), MAX_FACES)?;
        Self::intersection(planes)
    }

    /// [`Polyhedron::from_planes`] without the count's limit.
    fn intersection(planes: &[(Vector3<f64>, f64)]) -> Result<Self, ContactError> {
        let mut unit = Vec::with_capacity(planes.len());
        for (f, (n, y)) in planes.iter().enumerate() {
            if !n.iter().all(|c| c.is_finite()) || !y.is_finite() {
                return Err(ContactError::NonFinite { what: "plane" });
            }
            let norm = n.norm();
            if norm < 1e-12 {
                return Err(ContactError::ZeroNormal { plane: f });
            }
            if *y <= 0.0 {
                return Err(ContactError::OriginNotInside { face: f, offset: *y });
            }
            unit.push((n / norm, *y / norm));
        }
        let scale = unit.iter().fold(0.0_f64, |s, (_, y)| s.max(*y));
        let tol = Tol::for_scale(scale);

        // Vertices: feasible intersections of three planes. Where more than three planes meet,
        // keep the intersection of the best-conditioned triple (largest |det|): the first one
        // found may be nearly singular and carry round-off of order ε / |det|.
        let mut candidates: Vec<(Vector3<f64>, f64)> = Vec::new();
        for i in 0..unit.len() {
            for j in i + 1..unit.len() {
                for k in j + 1..unit.len() {
                    let (ni, nj, nk) = (unit[i].0, unit[j].0, unit[k].0);
                    let det = ni.dot(&nj.cross(&nk));
                    if det.abs() < 1e-9 {
                        continue;
                    }
                    let p = (nj.cross(&nk) * unit[i].1
                        + nk.cross(&ni) * unit[j].1
                        + ni.cross(&nj) * unit[k].1)
                        / det;
                    if !unit.iter().all(|(n, y)| n.dot(&p) <= y + tol.len) {
                        continue;
                    }
                    match candidates.iter_mut().find(|(v, _)| (*v - p).norm() <= 10.0 * tol.len) {
                        Some(best) if best.1 < det.abs() => *best = (p, det.abs()),
                        Some(_) => {}
                        None => candidates.push((p, det.abs())),
                    }
                }
            }
        }
        let vertices: Vec<Vector3<f64>> = candidates.into_iter().map(|(p, _)| p).collect();
        // Bounded iff every face of the hull of the vertices is one of the planes.
        let hull = hull_faces(&vertices, tol).map_err(|_| ContactError::Unbounded)?;
        let on_some_plane = |h: &HullFace| {
            unit.iter()
                .any(|(m, z)| (h.normal - m).norm() < 1e-7 && (h.offset - z).abs() < 1e3 * tol.len)
        };
        if !hull.iter().all(on_some_plane) {
            return Err(ContactError::Unbounded);
        }
        let mut faces = Vec::with_capacity(unit.len());
        for (f, (n, y)) in unit.iter().enumerate() {
            let face = make_face(n, *y, &vertices, tol)
                .ok_or(ContactError::RedundantPlane { plane: f })?;
            faces.push(face);
        }
        // A repeated plane yields two identical faces.
        for f in 0..faces.len() {
            for g in 0..f {
                if (faces[f].normal_O - faces[g].normal_O).norm() < 1e-7 {
                    return Err(ContactError::RedundantPlane { plane: f });
                }
            }
        }
        Ok(Self { faces, vertices_O: vertices })
    }

    /// The convex hull of object-frame points, every one of which must be a corner of the
    /// hull (quickhull, coplanar triangles merged into one face). Faces are ordered by the
    /// lexicographically first triple of their points' indices that spans them (as a search
    /// over all point triples would find them).
    ///
    /// Errors: more than [`MAX_VERTICES`] points, a non-finite coordinate, fewer than four
    /// points or all coplanar, a point that is not a hull corner (inside, on a face or edge, or
    /// repeated), or an origin not strictly inside.
    pub fn from_vertices(vertices_O: &[Vector3<f64>]) -> Result<Self, ContactError> {
        at_most("vertices", vertices_O.len(), MAX_VERTICES)?;
        if !vertices_O.iter().all(|v| v.iter().all(|c| c.is_finite())) {
            return Err(ContactError::NonFinite { what: "vertex" });
        }
        let scale = vertices_O.iter().fold(0.0_f64, |s, v| s.max(v.norm()));
        if vertices_O.len() < 4 || scale == 0.0 {
            return Err(ContactError::Degenerate);
        }
        let tol = Tol::for_scale(scale);
        let hull = hull_faces(vertices_O, tol)?;
        let mut faces = Vec::with_capacity(hull.len());
        for (f, h) in hull.iter().enumerate() {
            if h.offset <= tol.len {
                return Err(ContactError::OriginNotInside { face: f, offset: h.offset });
            }
            let on_plane: Vec<Vector3<f64>> = h.points.iter().map(|&i| vertices_O[i]).collect();
            faces.push(
                make_face(&h.normal, h.offset, &on_plane, tol).ok_or(ContactError::Degenerate)?,
            );
        }
        // Corners are copies of the points: found by their bits.
        let bits = |p: &Vector3<f64>| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
        let corners: HashSet<[u64; 3]> =
            faces.iter().flat_map(|f| f.polygon.corners_O.iter()).map(bits).collect();
        let repeated = repeated_points(vertices_O, 10.0 * tol.len);
        let not_corner = |k: &usize| repeated[*k] || !corners.contains(&bits(&vertices_O[*k]));
        if let Some(vertex) = (0..vertices_O.len()).find(not_corner) {
            return Err(ContactError::NotConvex { vertex });
        }
        Ok(Self { faces, vertices_O: vertices_O.to_vec() })
    }

    /// A right prism of length `length` along the object's `y` axis over a convex cross-section
    /// in the `x`-`z` plane, given as the paper's `(Y_i, θ_ti)` (Fig. 5, Table I): `Y_i` the
    /// distance of side face `i` from the origin, `θ_ti` the external angle at the vertex
    /// *before* face `i` (between faces `i-1` and `i`, cyclically).
    ///
    /// Side face 0 has the outward normal `-z`; the normal of face `i` is that of face `i-1`
    /// turned by `θ_ti` from `-z` toward `+x` (about `-y`). The external angles are rescaled to
    /// sum to exactly `2π` (Table I's rounded values sum to `2π + 8e-4`). Faces `0..N` are the
    /// sides in the given order, face `N` the end at `+y` and face `N+1` the end at `-y`.
    ///
    /// For Table I (`Y = 0.092, 0.048, 0.048`, `θ_t = 1.833, 1.833, 2.618`) this is an
    /// isosceles triangle with the base (face 0) parallel to `x`, the symmetry axis along `z`
    /// and the 30° apex at `+z` (docs/model.md §6). At most [`MAX_SECTION_SIDES`] sides.
    pub fn prism(cross_section: &[(f64, f64)], length: f64) -> Result<Self, ContactError> {
        at_most("cross-section sides", cross_section.len(), MAX_SECTION_SIDES)?;
        if !length.is_finite() || length <= 0.0 {
            return Err(ContactError::InvalidParameter {
                name: "prism length",
                value: length,
                expected: "finite and > 0",
            });
        }
        let sum: f64 = cross_section.iter().map(|(_, t)| t).sum();
        let angles_ok = cross_section.len() >= 3
            && cross_section.iter().all(|(_, t)| *t > 0.0 && *t < std::f64::consts::PI)
            && (sum - std::f64::consts::TAU).abs() <= 0.01;
        if !angles_ok {
            return Err(ContactError::InvalidExternalAngles { sum });
        }
        let scale = std::f64::consts::TAU / sum;
        let mut planes = Vec::with_capacity(cross_section.len() + 2);
        let mut phi = -std::f64::consts::FRAC_PI_2;
        for (i, (y, theta)) in cross_section.iter().enumerate() {
            if i > 0 {
                phi += theta * scale;
            }
            planes.push((Vector3::new(phi.cos(), 0.0, phi.sin()), *y));
        }
        planes.push((Vector3::y(), 0.5 * length));
        planes.push((-Vector3::y(), 0.5 * length));
        Self::intersection(&planes)
    }

    /// The faces.
    pub fn faces(&self) -> &[Face] {
        &self.faces
    }

    /// The corners of the polyhedron in the object frame.
    pub fn vertices_O(&self) -> &[Vector3<f64>] {
        &self.vertices_O
    }

    /// Volume, first moment `∫ p dV` and second moment `∫ p pᵀ dV` about the origin, by
    /// tetrahedra from the origin to a fan of each face.
    fn moments(&self) -> (f64, Vector3<f64>, Matrix3<f64>) {
        let (mut vol, mut first, mut second) = (0.0, Vector3::zeros(), Matrix3::zeros());
        for face in &self.faces {
            let c = &face.polygon.corners_O;
            for k in 1..c.len() - 1 {
                let (a, b, d) = (c[0], c[k], c[k + 1]);
                let v = a.dot(&b.cross(&d)) / 6.0;
                let s = a + b + d;
                vol += v;
                first += s * (v / 4.0);
                second +=
                    (a * a.transpose() + b * b.transpose() + d * d.transpose() + s * s.transpose())
                        * (v / 20.0);
            }
        }
        (vol, first, second)
    }

    /// The volume.
    pub fn volume(&self) -> f64 {
        self.moments().0
    }

    /// The centroid of the solid (its centre of mass at uniform density), in the object frame.
    /// Tables with rounded numbers may put it slightly off the origin.
    pub fn centroid_O(&self) -> Vector3<f64> {
        let (vol, first, _) = self.moments();
        first / vol
    }

    /// The inertia tensor, in object-frame axes about the centroid, of the solid filled at
    /// uniform density with total mass `mass`.
    pub fn uniform_inertia(&self, mass: f64) -> Matrix3<f64> {
        let (vol, first, second) = self.moments();
        let c = first / vol;
        let cov = (second - c * c.transpose() * vol) * (mass / vol);
        Matrix3::identity() * cov.trace() - cov
    }
}

/// A face of a point set's hull: its plane `normalᵀ p = offset` (outward unit normal) and the
/// points within `10 tol.len` of it, by index, ascending.
struct HullFace {
    normal: Vector3<f64>,
    offset: f64,
    points: Vec<usize>,
}

/// The faces of the hull of `points`: neighbouring triangles merged where each one's far
/// corner lies within `10 tol.len` of the other's plane, each face's plane through the
/// lexicographically first triple of its points that spans it, in the order of those triples.
fn hull_faces(points: &[Vector3<f64>], tol: Tol) -> Result<Vec<HullFace>, ContactError> {
    let band = 10.0 * tol.len;
    let hull = crate::hull::quickhull(points, tol.len, band).ok_or(ContactError::Degenerate)?;
    let triangles = &hull.triangles;
    let distance = |t: &Triangle, i: usize| (t.normal.dot(&points[i]) - t.offset).abs();
    let far_corner =
        |t: &Triangle, u: &Triangle| u.corners.into_iter().find(|c| !t.corners.contains(c));
    let coplanar = |t: &Triangle, u: &Triangle| {
        far_corner(t, u).is_none_or(|c| distance(t, c) <= band)
            && far_corner(u, t).is_none_or(|c| distance(u, c) <= band)
    };
    let mut root: Vec<usize> = (0..triangles.len()).collect();
    fn find(root: &mut [usize], mut t: usize) -> usize {
        while root[t] != t {
            root[t] = root[root[t]];
            t = root[t];
        }
        t
    }
    for (t, across) in hull.neighbours.iter().enumerate() {
        for &u in across {
            if coplanar(&triangles[t], &triangles[u]) {
                let (a, b) = (find(&mut root, t), find(&mut root, u));
                root[a.max(b)] = a.min(b);
            }
        }
    }
    // Each face's points: its triangles' corners, and the points near its plane that are none.
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); triangles.len()];
    for t in 0..triangles.len() {
        let r = find(&mut root, t);
        members[r].extend(triangles[t].corners);
    }
    let mut keyed: Vec<([usize; 3], HullFace)> = Vec::new();
    for (r, mut on_plane) in members.into_iter().enumerate() {
        if on_plane.is_empty() {
            continue;
        }
        let tri = &triangles[r];
        on_plane.extend(hull.near.iter().filter(|&&i| distance(tri, i) <= band));
        on_plane.sort_unstable();
        on_plane.dedup();
        let Some(key) = first_spanning_triple(points, &on_plane, tol) else { continue };
        let [i, j, k] = key;
        let n = (points[j] - points[i]).cross(&(points[k] - points[i])).normalize();
        let normal = if n.dot(&tri.normal) < 0.0 { -n } else { n };
        let offset = normal.dot(&points[i]);
        on_plane.retain(|&m| (normal.dot(&points[m]) - offset).abs() <= band);
        keyed.push((key, HullFace { normal, offset, points: on_plane }));
    }
    keyed.sort_by_key(|(key, _)| *key);
    keyed.dedup_by_key(|(key, _)| *key);
    if keyed.len() < 4 {
        return Err(ContactError::Degenerate);
    }
    Ok(keyed.into_iter().map(|(_, face)| face).collect())
}

/// The lexicographically first triple of `indices` (ascending) whose points span an area:
/// `k³ / 6` tests on a face of `k` points that spans none.
///
/// A second point so close to the first that no third could span an area with them
/// (`|u × v| ≤ |u| |v|`, with a margin for round-off) is skipped without a scan: copies of one
/// point (refused later, but first on every face around it) would cost `k²` each.
fn first_spanning_triple(
    points: &[Vector3<f64>],
    indices: &[usize],
    tol: Tol,
) -> Option<[usize; 3]> {
    for (a, &i) in indices.iter().enumerate() {
        let reach = indices[a + 1..].iter().map(|&k| (points[k] - points[i]).norm());
        let reach = reach.fold(0.0, f64::max);
        for (b, &j) in indices.iter().enumerate().skip(a + 1) {
            if (points[j] - points[i]).norm() * reach <= 0.5 * tol.area {
                continue;
            }
            for &k in &indices[b + 1..] {
                if (points[j] - points[i]).cross(&(points[k] - points[i])).norm() > tol.area {
                    return Some([i, j, k]);
                }
            }
        }
    }
    None
}

/// For each point, whether an earlier one lies within `radius` of it.
fn repeated_points(points: &[Vector3<f64>], radius: f64) -> Vec<bool> {
    let mut by_x: Vec<usize> = (0..points.len()).collect();
    by_x.sort_by(|&i, &j| points[i].x.total_cmp(&points[j].x));
    let mut repeated = vec![false; points.len()];
    for (a, &i) in by_x.iter().enumerate() {
        for &j in &by_x[a + 1..] {
            if points[j].x - points[i].x > radius {
                break;
            }
            if (points[j] - points[i]).norm() <= radius {
                repeated[i.max(j)] = true;
            }
        }
    }
    repeated
}

/// A face on the plane `(n, y)` with the corners among `points` that lie on it; `None` if they
/// span no positive area.
fn make_face(n: &Vector3<f64>, y: f64, points: &[Vector3<f64>], tol: Tol) -> Option<Face> {
    // t_X: the object axis least aligned with the normal, projected onto the face.
    let mut axis = 0;
    for k in 1..3 {
        if n[k].abs() < n[axis].abs() - 1e-12 {
            axis = k;
        }
    }
    let e = Vector3::ith(axis, 1.0);
    let tangent_x = (e - n * n.dot(&e)).normalize();
    let tangent_z = n.cross(&tangent_x);

    let mut on_plane: Vec<Vector3<f64>> = Vec::new();
    for p in points {
        if (n.dot(p) - y).abs() <= 10.0 * tol.len
            && on_plane.iter().all(|q| (q - p).norm() > 10.0 * tol.len)
        {
            on_plane.push(*p);
        }
    }
    if on_plane.len() < 3 {
        return None;
    }
    let to_F = |p: &Vector3<f64>| Vector2::new(tangent_x.dot(p), tangent_z.dot(p));
    let mean = on_plane.iter().map(to_F).sum::<Vector2<f64>>() / on_plane.len() as f64;
    let angle = |p: &Vector3<f64>| {
        let d = to_F(p) - mean;
        d.y.atan2(d.x)
    };
    on_plane.sort_by(|a, b| angle(a).total_cmp(&angle(b)));
    // Drop points on an edge between two corners (collinear with their neighbours).
    let mut corners: Vec<Vector3<f64>> = on_plane;
    let mut k = 0;
    while k < corners.len() && corners.len() >= 3 {
        let m = corners.len();
        let (a, b, c) =
            (to_F(&corners[(k + m - 1) % m]), to_F(&corners[k]), to_F(&corners[(k + 1) % m]));
        let (u, v) = (b - a, c - b);
        if u.x * v.y - u.y * v.x <= tol.area {
            corners.remove(k);
            k = 0;
        } else {
            k += 1;
        }
    }
    if corners.len() < 3 {
        return None;
    }
    let corners_F = corners.iter().map(to_F).collect();
    Some(Face {
        normal_O: *n,
        offset: y,
        tangent_x_O: tangent_x,
        tangent_z_O: tangent_z,
        polygon: FacePolygon { corners_O: corners, corners_F },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use softgrasp_testkit::Rng;

    /// The construction quickhull replaced, kept as the oracle: outward supporting planes
    /// through every point triple with all points on the inner side, coplanar ones merged.
    fn brute_force_planes(
        points: &[Vector3<f64>],
        tol: Tol,
    ) -> Result<Vec<(Vector3<f64>, f64)>, ContactError> {
        let mut planes: Vec<(Vector3<f64>, f64)> = Vec::new();
        let mut solid = false;
        for i in 0..points.len() {
            for j in i + 1..points.len() {
                for k in j + 1..points.len() {
                    let m = (points[j] - points[i]).cross(&(points[k] - points[i]));
                    let norm = m.norm();
                    if norm <= tol.area {
                        continue;
                    }
                    let mut n = m / norm;
                    let heights = points.iter().map(|p| n.dot(&(p - points[i])));
                    let (lo, hi) =
                        heights.fold((0.0_f64, 0.0_f64), |(l, h), x| (l.min(x), h.max(x)));
                    if hi > tol.len && lo < -tol.len {
                        solid = true;
                        continue;
                    }
                    if hi <= tol.len && lo >= -tol.len {
                        continue; // every point on this plane so far: decided below
                    }
                    solid = true;
                    if hi > tol.len {
                        n = -n;
                    }
                    let y = n.dot(&points[i]);
                    let known = planes
                        .iter()
                        .any(|(p, z)| (p - n).norm() < 1e-7 && (z - y).abs() < 1e3 * tol.len);
                    if !known {
                        planes.push((n, y));
                    }
                }
            }
        }
        if !solid || planes.len() < 4 {
            return Err(ContactError::Degenerate);
        }
        Ok(planes)
    }

    fn on_sphere(rng: &mut Rng, n: usize) -> Vec<Vector3<f64>> {
        (0..n)
            .map(|_| {
                loop {
                    let v = Vector3::new(rng.signed(), rng.signed(), rng.signed());
                    if v.norm() > 0.1 && v.norm() < 1.0 {
                        break v.normalize();
                    }
                }
            })
            .collect()
    }

    /// Quickhull's faces are the brute force's, in its order, on shapes with coplanar points
    /// (boxes, a prism's corners, a box with its faces' points nudged by round-off) and on
    /// random points on a sphere.
    #[test]
    fn quickhull_gives_the_brute_force_faces_in_its_order() {
        let mut shapes = Vec::new();
        let cube: Vec<Vector3<f64>> = (0..8)
            .map(|k| {
                Vector3::new([-1.0, 1.0][k & 1], [-2.0, 2.0][(k >> 1) & 1], [-0.5, 0.5][k >> 2])
            })
            .collect();
        shapes.push(cube.clone());
        shapes.push(cube.iter().map(|v| v + Vector3::new(1e-13, -3e-13, 2e-13) * v.x).collect());
        let prism =
            Polyhedron::prism(&[(0.092, 1.833), (0.048, 1.833), (0.048, 2.618)], 0.6).unwrap();
        shapes.push(prism.vertices_O().to_vec());
        let mut rng = Rng::new(7);
        for n in [4, 5, 8, 13, 30] {
            for _ in 0..20 {
                shapes.push(on_sphere(&mut rng, n));
            }
        }
        for points in &shapes {
            let scale = points.iter().fold(0.0_f64, |s, v| s.max(v.norm()));
            let tol = Tol::for_scale(scale);
            let expected = brute_force_planes(points, tol);
            let found = hull_faces(points, tol)
                .map(|h| h.into_iter().map(|f| (f.normal, f.offset)).collect::<Vec<_>>());
            match (expected, found) {
                (Ok(e), Ok(f)) => {
                    assert_eq!(e.len(), f.len(), "{points:?}");
                    for ((n, y), (m, z)) in e.iter().zip(&f) {
                        assert!((n - m).norm() < 1e-12 && (y - z).abs() < 1e-12, "{points:?}");
                    }
                }
                (e, f) => assert_eq!(e.is_ok(), f.is_ok(), "{points:?}"),
            }
        }
    }
}

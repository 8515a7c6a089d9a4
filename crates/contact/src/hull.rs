//! The convex hull of a point set as outward triangles, by quickhull (Barber, Dobkin &
//! Huhdanpaa, ACM TOMS 22(4), 1996): a tetrahedron of extreme points, then, for the farthest
//! point outside some triangle, the triangles it sees are replaced by a cone from it to their
//! horizon. `O(n log n)` expected, `O(n h)` at worst for `h` hull points.

use nalgebra::Vector3;
use std::collections::HashMap;

/// A hull triangle: corners (indices into the points, counterclockwise seen from outside) and
/// its plane `normalᵀ p = offset` with the outward unit normal.
#[derive(Debug, Clone)]
pub(crate) struct Triangle {
    pub corners: [usize; 3],
    pub normal: Vector3<f64>,
    pub offset: f64,
}

struct Facet {
    tri: Triangle,
    /// Points above this facet by more than `eps`, not yet on the hull.
    outside: Vec<usize>,
    alive: bool,
}

/// Visibility of a facet from the current eye point.
#[derive(Clone, Copy, PartialEq)]
enum Seen {
    Unknown,
    Visible,
    Hidden,
}

/// The hull of a point set: its triangles, their neighbours (`neighbours[t][e]` is the
/// triangle across edge `e`, corner `e` to corner `e + 1`, of triangle `t`), and the points
/// that are no corner but lie within `near` below a triangle's plane.
pub(crate) struct Hull {
    pub triangles: Vec<Triangle>,
    pub neighbours: Vec<[usize; 3]>,
    pub near: Vec<usize>,
}

/// The hull of `points`; points within `eps` of it count as inside. `None` when the points
/// span no solid (all within `eps` of a plane) or the hull comes out inconsistent in floating
/// point.
pub(crate) fn quickhull(points: &[Vector3<f64>], eps: f64, near: f64) -> Option<Hull> {
    let simplex = initial_simplex(points, eps)?;
    let inner =
        (points[simplex[0]] + points[simplex[1]] + points[simplex[2]] + points[simplex[3]]) / 4.0;
    let mut facets: Vec<Facet> = Vec::new();
    let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
    let [a, b, c, d] = simplex;
    for corners in [[a, b, c], [a, b, d], [a, c, d], [b, c, d]] {
        let mut tri = triangle(points, corners)?;
        if tri.normal.dot(&inner) > tri.offset {
            tri = triangle(points, [corners[0], corners[2], corners[1]])?;
        }
        add_facet(&mut facets, &mut edges, tri);
    }
    let others: Vec<usize> = (0..points.len()).filter(|i| !simplex.contains(i)).collect();
    let mut near_points = Vec::new();
    let band = (eps, near);
    assign(points, &others, &mut facets, 0, band, &mut near_points);

    let mut seen: Vec<Seen> = Vec::new();
    let mut work: Vec<usize> = (0..facets.len()).collect();
    while let Some(f) = work.pop() {
        if !facets[f].alive || facets[f].outside.is_empty() {
            continue;
        }
        let eye = *facets[f].outside.iter().max_by(|&&i, &&j| {
            height(&facets[f].tri, &points[i]).total_cmp(&height(&facets[f].tri, &points[j]))
        })?;
        // The facets the eye sees, found across edges from `f`, and their horizon.
        seen.resize(facets.len(), Seen::Unknown);
        let (mut visible, mut hidden, mut horizon) = (vec![f], Vec::new(), Vec::new());
        seen[f] = Seen::Visible;
        let mut k = 0;
        while k < visible.len() {
            let t = visible[k];
            k += 1;
            let corners = facets[t].tri.corners;
            for e in 0..3 {
                let (u, v) = (corners[e], corners[(e + 1) % 3]);
                let n = *edges.get(&(v, u))?;
                if seen[n] == Seen::Unknown {
                    seen[n] = if height(&facets[n].tri, &points[eye]) > eps {
                        visible.push(n);
                        Seen::Visible
                    } else {
                        hidden.push(n);
                        Seen::Hidden
                    }
                }
                if seen[n] == Seen::Hidden {
                    horizon.push((u, v));
                }
            }
        }
        let mut orphans = Vec::new();
        for &t in &visible {
            let facet = &mut facets[t];
            facet.alive = false;
            orphans.append(&mut facet.outside);
            let c = facet.tri.corners;
            for e in 0..3 {
                edges.remove(&(c[e], c[(e + 1) % 3]));
            }
        }
        for t in visible.iter().chain(&hidden) {
            seen[*t] = Seen::Unknown;
        }
        let first_new = facets.len();
        for (u, v) in horizon {
            add_facet(&mut facets, &mut edges, triangle(points, [u, v, eye])?);
        }
        orphans.retain(|&i| i != eye);
        assign(points, &orphans, &mut facets, first_new, band, &mut near_points);
        work.extend(first_new..facets.len());
    }

    // Alive facets, renumbered, with their neighbours.
    let mut index = vec![usize::MAX; facets.len()];
    let mut triangles = Vec::new();
    for (i, f) in facets.iter().enumerate().filter(|(_, f)| f.alive) {
        index[i] = triangles.len();
        triangles.push(f.tri.clone());
    }
    let mut neighbours = Vec::with_capacity(triangles.len());
    for tri in &triangles {
        let mut across = [0; 3];
        for e in 0..3 {
            let (u, v) = (tri.corners[e], tri.corners[(e + 1) % 3]);
            across[e] = *index.get(*edges.get(&(v, u))?)?;
            if across[e] == usize::MAX {
                return None;
            }
        }
        neighbours.push(across);
    }
    Some(Hull { triangles, neighbours, near: near_points })
}

/// Height of `p` above the triangle's plane.
fn height(tri: &Triangle, p: &Vector3<f64>) -> f64 {
    tri.normal.dot(p) - tri.offset
}

/// The triangle through three points, or `None` if they are collinear.
fn triangle(points: &[Vector3<f64>], corners: [usize; 3]) -> Option<Triangle> {
    let [a, b, c] = corners.map(|i| points[i]);
    let m = (b - a).cross(&(c - a));
    let norm = m.norm();
    if !(norm > 0.0 && norm.is_finite()) {
        return None;
    }
    let normal = m / norm;
    Some(Triangle { corners, normal, offset: normal.dot(&a) })
}

fn add_facet(facets: &mut Vec<Facet>, edges: &mut HashMap<(usize, usize), usize>, tri: Triangle) {
    let c = tri.corners;
    for e in 0..3 {
        edges.insert((c[e], c[(e + 1) % 3]), facets.len());
    }
    facets.push(Facet { tri, outside: Vec::new(), alive: true });
}

/// Each of `candidates` into the outside set of the facet from `first` on that it is highest
/// above (by more than `eps`); the others are inside and dropped, into `near_points` if they
/// lie within `near` below one of those facets' planes.
fn assign(
    points: &[Vector3<f64>],
    candidates: &[usize],
    facets: &mut [Facet],
    first: usize,
    (eps, near): (f64, f64),
    near_points: &mut Vec<usize>,
) {
    for &i in candidates {
        let mut best = (f64::NEG_INFINITY, 0);
        for (f, facet) in facets.iter().enumerate().skip(first) {
            let h = height(&facet.tri, &points[i]);
            if facet.alive && h > best.0 {
                best = (h, f);
            }
        }
        match best {
            (h, f) if h > eps => facets[f].outside.push(i),
            (h, _) if h >= -near => near_points.push(i),
            _ => {}
        }
    }
}

/// Four points spanning a solid: the farthest pair of the axis extremes, the point farthest
/// from their line, the point farthest from that plane.
fn initial_simplex(points: &[Vector3<f64>], eps: f64) -> Option<[usize; 4]> {
    if points.len() < 4 {
        return None;
    }
    let mut extremes = Vec::with_capacity(6);
    for axis in 0..3 {
        let by_axis = |&i: &usize, &j: &usize| points[i][axis].total_cmp(&points[j][axis]);
        extremes.push((0..points.len()).min_by(by_axis)?);
        extremes.push((0..points.len()).max_by(by_axis)?);
    }
    let mut pair = (extremes[0], extremes[1]);
    for &i in &extremes {
        for &j in &extremes {
            if (points[i] - points[j]).norm() > (points[pair.0] - points[pair.1]).norm() {
                pair = (i, j);
            }
        }
    }
    let (a, b) = pair;
    let axis = (points[b] - points[a]).try_normalize(0.0)?;
    let off_line = |i: usize| {
        let d = points[i] - points[a];
        (d - axis * axis.dot(&d)).norm()
    };
    let c = (0..points.len()).max_by(|&i, &j| off_line(i).total_cmp(&off_line(j)))?;
    if off_line(c) <= eps {
        return None;
    }
    let base = triangle(points, [a, b, c])?;
    let off_plane = |i: usize| height(&base, &points[i]).abs();
    let d = (0..points.len()).max_by(|&i, &j| off_plane(i).total_cmp(&off_plane(j)))?;
    if off_plane(d) <= eps {
        return None;
    }
    Some([a, b, c, d])
}

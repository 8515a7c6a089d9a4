//! Polyhedra: the paper's prism (docs/model.md §6), hulls, planes, polygons, mass properties and
//! the errors of bad input.

use nalgebra::{Matrix3, Vector2, Vector3};
use proptest::prelude::*;
use softgrasp_contact::{
    ContactError, MAX_FACES, MAX_SECTION_SIDES, MAX_VERTICES, Polyhedron, RigidObject,
};

const TABLE_I: [(f64, f64); 3] = [(0.092, 1.833), (0.048, 1.833), (0.048, 2.618)];

fn cube_vertices(half: Vector3<f64>, shift: Vector3<f64>) -> Vec<Vector3<f64>> {
    let mut v = Vec::new();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                v.push(Vector3::new(sx * half.x, sy * half.y, sz * half.z) + shift);
            }
        }
    }
    v
}

fn edge_lengths(face: &softgrasp_contact::Face) -> Vec<f64> {
    let c = face.polygon().corners_O();
    (0..c.len()).map(|k| (c[(k + 1) % c.len()] - c[k]).norm()).collect()
}

#[test]
fn paper_prism_reproduces_model_notes_section_6() {
    let length = 0.60;
    let prism = Polyhedron::prism(&TABLE_I, length).expect("prism");
    let faces = prism.faces();
    assert_eq!(faces.len(), 5);
    assert_eq!(prism.vertices_O().len(), 6);
    // Base (face 0) normal -z and parallel to x; legs symmetric about the z axis.
    assert!((faces[0].normal_O() + Vector3::z()).norm() < 1e-12);
    let (n1, n2) = (faces[1].normal_O(), faces[2].normal_O());
    assert!((n1.x + n2.x).abs() < 1e-12 && (n1.z - n2.z).abs() < 1e-12 && n1.y == 0.0);
    // Legs at 75° to the base, apex 30° (leg normals 150° apart), to the 4 digits of Table I.
    assert!((n1.z - 15f64.to_radians().sin()).abs() < 5e-4);
    assert!((n1.dot(n2).acos() - 150f64.to_radians()).abs() < 5e-4);
    // Cross-section: base ≈ 0.149 m, legs ≈ 0.287-0.288 m (each side face is a rectangle of the
    // side length by the prism length).
    let base = edge_lengths(&faces[0]);
    let leg = edge_lengths(&faces[1]);
    let short = |e: &[f64]| e.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!((short(&base) - 0.149).abs() < 1e-3, "base {}", short(&base));
    assert!((short(&leg) - 0.288).abs() < 1.5e-3, "leg {}", short(&leg));
    assert!((short(&leg) - short(&edge_lengths(&faces[2]))).abs() < 1e-9);
    // Offsets as given; centroid of the triangle within 0.5 mm of the origin (Table I rounds Y).
    for (face, y) in faces.iter().zip([0.092, 0.048, 0.048, 0.5 * length, 0.5 * length]) {
        assert!((face.offset() - y).abs() < 1e-15);
    }
    let c = prism.centroid_O();
    assert!(c.x.abs() < 1e-12 && c.y.abs() < 1e-12 && c.z.abs() < 5e-4, "centroid {c}");
    // Uniform density, m = 0.037: Table I's diag(1.273, 0.193, 1.148)e-3 within 0.6 %.
    let inertia = prism.uniform_inertia(0.037);
    let table = [1.273e-3, 0.193e-3, 1.148e-3];
    for k in 0..3 {
        let rel = (inertia[(k, k)] - table[k]).abs() / table[k];
        assert!(rel < 6e-3, "I[{k}{k}] = {:e} vs {:e}", inertia[(k, k)], table[k]);
    }
    assert!(inertia.off_diagonal_amax() < 1e-12);
    // Volume: triangle area × length.
    let apex = prism.vertices_O().iter().map(|v| v.z).fold(f64::NEG_INFINITY, f64::max);
    let area = 0.5 * short(&base) * (apex + 0.092);
    assert!((prism.volume() - area * length).abs() / (area * length) < 1e-12);
}

trait OffDiagonal {
    fn off_diagonal_amax(&self) -> f64;
}

impl OffDiagonal for Matrix3<f64> {
    fn off_diagonal_amax(&self) -> f64 {
        let mut m = *self;
        m.fill_diagonal(0.0);
        m.amax()
    }
}

#[test]
fn box_mass_properties() {
    let half = Vector3::new(0.1, 0.2, 0.3);
    for shift in [Vector3::zeros(), Vector3::new(0.01, -0.02, 0.05)] {
        let b = Polyhedron::from_vertices(&cube_vertices(half, shift)).expect("box");
        assert_eq!(b.faces().len(), 6);
        assert!((b.volume() - 8.0 * half.x * half.y * half.z).abs() < 1e-15);
        assert!((b.centroid_O() - shift).norm() < 1e-15);
        let m = 2.0;
        let (a, bb, c) = (2.0 * half.x, 2.0 * half.y, 2.0 * half.z);
        let expected = Matrix3::from_diagonal(&Vector3::new(
            m * (bb * bb + c * c) / 12.0,
            m * (a * a + c * c) / 12.0,
            m * (a * a + bb * bb) / 12.0,
        ));
        assert!((b.uniform_inertia(m) - expected).amax() < 1e-14);
    }
}

#[test]
fn face_frames_and_polygons() {
    let prism = Polyhedron::prism(&TABLE_I, 0.6).expect("prism");
    for face in prism.faces() {
        let r = face.contact_frame_O();
        assert!(softgrasp_spatial::so3::is_rotation(&r, 1e-12));
        assert!((r.column(1) + face.normal_O()).norm() < 1e-15); // C_Y = -n
        let corners = face.polygon().corners_O();
        for (c, c_F) in corners.iter().zip(face.polygon().corners_F()) {
            assert!((face.normal_O().dot(c) - face.offset()).abs() < 1e-12);
            assert!((face.tangential_coordinates(c) - c_F).norm() < 1e-15);
            assert!(face.polygon().edge_margin(c_F).abs() < 1e-12);
        }
        // Counterclockwise about the outward normal.
        let (a, b, c) = (corners[0], corners[1], corners[2]);
        assert!((b - a).cross(&(c - b)).dot(face.normal_O()) > 0.0);
    }
    // Base (face 0): a 0.1487 × 0.6 rectangle centred at the origin of its coordinates.
    let base = prism.faces()[0].polygon();
    let centre = base.centroid_F();
    assert!(centre.norm() < 1e-12);
    let half_width = 0.5 * 0.148726;
    assert!((base.edge_margin(&centre) - half_width).abs() < 1e-5);
    assert!(base.contains(&Vector2::new(0.0, 0.29), 0.0));
    assert!(!base.contains(&Vector2::new(0.0, 0.29), 0.02));
    assert!(base.contains(&Vector2::new(0.0, 0.301), -0.002));
    assert!(!base.contains(&Vector2::new(0.0, 0.301), 0.0));
    assert!((base.edge_margin(&Vector2::new(0.0, 0.31)) + 0.01).abs() < 1e-12);
}

#[test]
fn invalid_shapes_are_errors() {
    let cube = cube_vertices(Vector3::new(1.0, 1.0, 1.0), Vector3::zeros());
    let cube_planes: Vec<(Vector3<f64>, f64)> =
        (0..3).flat_map(|k| [(Vector3::ith(k, 1.0), 1.0), (Vector3::ith(k, -1.0), 1.0)]).collect();
    assert!(Polyhedron::from_planes(&cube_planes).is_ok());

    let mut zero = cube_planes.clone();
    zero[2].0 = Vector3::zeros();
    assert_eq!(Polyhedron::from_planes(&zero), Err(ContactError::ZeroNormal { plane: 2 }));
    let mut outside = cube_planes.clone();
    outside[4].1 = -0.1;
    assert!(matches!(
        Polyhedron::from_planes(&outside),
        Err(ContactError::OriginNotInside { face: 4, .. })
    ));
    assert_eq!(Polyhedron::from_planes(&cube_planes[..5]), Err(ContactError::Unbounded));
    assert_eq!(Polyhedron::from_planes(&cube_planes[..4]), Err(ContactError::Unbounded));
    // Prism sides without end caps.
    let sides: Vec<_> = (0..3)
        .map(|k| {
            let phi = k as f64 * std::f64::consts::TAU / 3.0;
            (Vector3::new(phi.cos(), 0.0, phi.sin()), 1.0)
        })
        .collect();
    assert_eq!(Polyhedron::from_planes(&sides), Err(ContactError::Unbounded));
    let mut redundant = cube_planes.clone();
    redundant.push((Vector3::new(1.0, 1.0, 1.0), 10.0)); // misses the cube
    assert_eq!(Polyhedron::from_planes(&redundant), Err(ContactError::RedundantPlane { plane: 6 }));
    let mut corner = cube_planes.clone();
    corner.push((Vector3::new(1.0, 1.0, 1.0), 3.0)); // touches one corner only
    assert_eq!(Polyhedron::from_planes(&corner), Err(ContactError::RedundantPlane { plane: 6 }));
    let mut repeated = cube_planes.clone();
    repeated.push((Vector3::new(0.0, 2.0, 0.0), 2.0)); // y = 1 again
    assert_eq!(Polyhedron::from_planes(&repeated), Err(ContactError::RedundantPlane { plane: 6 }));
    let mut nan = cube_planes.clone();
    nan[0].1 = f64::NAN;
    assert!(matches!(Polyhedron::from_planes(&nan), Err(ContactError::NonFinite { .. })));

    // Vertex sets that are not in convex position.
    let mut inner = cube.clone();
    inner.push(Vector3::new(0.1, 0.2, 0.3));
    assert_eq!(Polyhedron::from_vertices(&inner), Err(ContactError::NotConvex { vertex: 8 }));
    let mut on_face = cube.clone();
    on_face.insert(3, Vector3::new(1.0, 0.2, 0.3));
    assert_eq!(Polyhedron::from_vertices(&on_face), Err(ContactError::NotConvex { vertex: 3 }));
    let mut on_edge = cube.clone();
    on_edge.push(Vector3::new(1.0, 1.0, 0.5));
    assert_eq!(Polyhedron::from_vertices(&on_edge), Err(ContactError::NotConvex { vertex: 8 }));
    let mut twice = cube.clone();
    twice.push(cube[5]);
    assert_eq!(Polyhedron::from_vertices(&twice), Err(ContactError::NotConvex { vertex: 8 }));
    let flat: Vec<_> = cube.iter().map(|v| Vector3::new(v.x, v.y, 0.0)).collect();
    assert_eq!(Polyhedron::from_vertices(&flat), Err(ContactError::Degenerate));
    assert_eq!(Polyhedron::from_vertices(&cube[..3]), Err(ContactError::Degenerate));
    let shifted = cube_vertices(Vector3::new(1.0, 1.0, 1.0), Vector3::new(1.5, 0.0, 0.0));
    assert!(matches!(
        Polyhedron::from_vertices(&shifted),
        Err(ContactError::OriginNotInside { .. })
    ));

    // Prism cross-sections and objects.
    assert!(matches!(
        Polyhedron::prism(&[(0.05, 2.0), (0.05, 2.0), (0.05, 2.0)], 0.1),
        Err(ContactError::InvalidExternalAngles { .. })
    ));
    assert!(matches!(
        Polyhedron::prism(&[(0.05, 3.3), (0.05, 1.5), (0.05, 1.48)], 0.1),
        Err(ContactError::InvalidExternalAngles { .. })
    ));
    assert!(matches!(Polyhedron::prism(&TABLE_I, 0.0), Err(ContactError::InvalidParameter { .. })));
    let prism = Polyhedron::prism(&TABLE_I, 0.6).expect("prism");
    assert!(RigidObject::with_uniform_density(prism.clone(), 0.0).is_err());
    let not_pd = Matrix3::from_diagonal(&Vector3::new(1e-3, -1e-4, 1e-3));
    assert!(RigidObject::with_inertia(prism.clone(), 0.037, not_pd).is_err());
    let mut asym = Matrix3::from_diagonal(&Vector3::new(1e-3, 1e-3, 1e-3));
    asym[(0, 1)] = 1e-4;
    assert!(RigidObject::with_inertia(prism.clone(), 0.037, asym).is_err());
    // Principal moments 1, 0.2, 0.5: 1 > 0.2 + 0.5, no rigid body has them (also rotated).
    let r = spatial_rotation();
    let impossible =
        r * Matrix3::from_diagonal(&Vector3::new(1e-3, 0.2e-3, 0.5e-3)) * r.transpose();
    let err = RigidObject::with_inertia(prism.clone(), 0.037, impossible).unwrap_err();
    assert!(err.to_string().contains("triangle inequality"), "{err}");
    // A flat plate (a = b + c) is a rigid body.
    let plate = Matrix3::from_diagonal(&Vector3::new(1e-3, 0.4e-3, 0.6e-3));
    assert!(RigidObject::with_inertia(prism.clone(), 0.037, plate).is_ok());
    let table = Matrix3::from_diagonal(&Vector3::new(1.273e-3, 0.193e-3, 1.148e-3));
    let object = RigidObject::with_inertia(prism, 0.037, table).expect("Table I object");
    assert_eq!(object.inertia_O(), &table);
}

fn unit_vector() -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-1.0..1.0f64)
        .prop_filter("not tiny", |a| Vector3::from(*a).norm() > 0.1)
        .prop_map(|a| Vector3::from(a).normalize())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Points on a sphere are in convex position: their hull is valid, every point is a corner,
    /// Euler's formula holds, and rebuilding from the hull's planes gives the same solid.
    #[test]
    fn hulls_of_points_on_a_sphere(points in prop::collection::vec(unit_vector(), 6..14)) {
        // Reject near-degenerate draws (points too close together for a clean hull).
        for i in 0..points.len() {
            for j in 0..i {
                prop_assume!((points[i] - points[j]).norm() > 0.05);
            }
        }
        let hull = match Polyhedron::from_vertices(&points) {
            Ok(h) => h,
            Err(ContactError::OriginNotInside { .. }) => return Ok(()), // all on a hemisphere
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        let corners: usize = hull.faces().iter().map(|f| f.polygon().corners_O().len()).sum();
        let (v, e, f) = (points.len() as i64, corners as i64 / 2, hull.faces().len() as i64);
        prop_assert_eq!(v - e + f, 2);
        for face in hull.faces() {
            for p in &points {
                prop_assert!(face.normal_O().dot(p) <= face.offset() + 1e-12);
            }
        }
        let volume = hull.volume();
        prop_assert!(volume > 0.0 && volume < 4.0 / 3.0 * std::f64::consts::PI);
        let planes: Vec<_> = hull.faces().iter().map(|f| (*f.normal_O(), f.offset())).collect();
        let again = Polyhedron::from_planes(&planes).map_err(|e| TestCaseError::fail(format!("{e}")))?;
        prop_assert_eq!(again.vertices_O().len(), points.len());
        prop_assert!((again.volume() - volume).abs() < 1e-12);
        prop_assert!((again.uniform_inertia(1.0) - hull.uniform_inertia(1.0)).amax() < 1e-12);
    }
}

/// A fixed, generic rotation.
fn spatial_rotation() -> Matrix3<f64> {
    softgrasp_spatial::so3::exp(&Vector3::new(0.3, -1.1, 0.7))
}

/// Quickhull: the hull of up to [`MAX_VERTICES`] points on a sphere takes well under seconds
/// (the old search over point triples took minutes for 1,000), every point a corner, Euler's
/// formula holding; the same cloud with one point inside is refused as fast.
#[test]
fn large_hulls_are_fast() {
    let mut rng = softgrasp_testkit::Rng::new(11);
    for n in [MAX_VERTICES / 2, MAX_VERTICES - 1] {
        let mut points: Vec<Vector3<f64>> = Vec::with_capacity(n);
        while points.len() < n {
            let v = Vector3::new(rng.signed(), rng.signed(), rng.signed());
            if v.norm() > 0.1 && v.norm() < 1.0 {
                points.push(v.normalize());
            }
        }
        let start = std::time::Instant::now();
        let hull = Polyhedron::from_vertices(&points).expect("points on a sphere");
        let elapsed = start.elapsed().as_secs_f64();
        eprintln!("hull of {n} points on a sphere: {:.1} ms", elapsed * 1e3);
        assert!(elapsed < 10.0, "{n} points took {elapsed} s");
        let corners: usize = hull.faces().iter().map(|f| f.polygon().corners_O().len()).sum();
        let (v, e, f) = (n as i64, corners as i64 / 2, hull.faces().len() as i64);
        assert_eq!(v - e + f, 2);
        assert!(hull.volume() > 3.9 && hull.volume() < 4.0 / 3.0 * std::f64::consts::PI);
        points.push(Vector3::new(0.1, 0.0, 0.0));
        let start = std::time::Instant::now();
        let err = Polyhedron::from_vertices(&points).unwrap_err();
        assert_eq!(err, ContactError::NotConvex { vertex: n });
        assert!(start.elapsed().as_secs_f64() < 10.0);
    }
}

/// `n` directions spread over the sphere (a Fibonacci lattice).
fn spread_directions(n: usize) -> Vec<Vector3<f64>> {
    let turn = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - y * y).sqrt();
            let a = turn * i as f64;
            Vector3::new(r * a.cos(), y, r * a.sin())
        })
        .collect()
}

/// One element over a count limit is refused before any geometry (the shapes would be valid);
/// at the limit they are built, a prism's planes beyond [`MAX_FACES`] included.
#[test]
fn shapes_over_their_size_limits_are_refused_at_once() {
    let planes = |n| spread_directions(n).into_iter().map(|d| (d, 1.0)).collect::<Vec<_>>();
    assert_eq!(Polyhedron::from_planes(&planes(MAX_FACES)).unwrap().faces().len(), MAX_FACES);
    let err = Polyhedron::from_planes(&planes(MAX_FACES + 1)).unwrap_err();
    assert_eq!(err, ContactError::TooMany { what: "planes", found: 151, max: 150 });
    assert_eq!(err.to_string(), "151 planes given, more than the 150 supported");
    assert_eq!(err.kind(), "TooMany");
    let err = Polyhedron::from_vertices(&spread_directions(MAX_VERTICES + 1)).unwrap_err();
    assert_eq!(err.to_string(), "1001 vertices given, more than the 1000 supported");
    let section = |n: usize| vec![(0.05, std::f64::consts::TAU / n as f64); n];
    let prism = Polyhedron::prism(&section(MAX_FACES), 0.1).unwrap();
    assert_eq!(prism.faces().len(), MAX_FACES + 2);
    let err = Polyhedron::prism(&section(MAX_SECTION_SIDES + 1), 0.1).unwrap_err();
    assert_eq!(err.to_string(), "501 cross-section sides given, more than the 500 supported");
}

/// Copies of one point come first on every face around it: at [`MAX_VERTICES`], half of them
/// copies of a cone's apex, the first copy is refused as fast as a hull of distinct points (the
/// search for each face's spanning triple skips them instead of scanning the face for each).
#[test]
fn many_copies_of_a_corner_are_refused_fast() {
    let copies = MAX_VERTICES / 2;
    let mut points = vec![Vector3::new(0.0, 1.0, 0.0); copies];
    points.extend((0..MAX_VERTICES - copies).map(|k| {
        let a = std::f64::consts::TAU * k as f64 / (MAX_VERTICES - copies) as f64;
        Vector3::new(a.cos(), -0.5, a.sin())
    }));
    let start = std::time::Instant::now();
    assert_eq!(Polyhedron::from_vertices(&points), Err(ContactError::NotConvex { vertex: 1 }));
    let elapsed = start.elapsed().as_secs_f64();
    eprintln!("{copies} copies of the apex of a cone of {MAX_VERTICES} points: {elapsed:.3} s");
    assert!(elapsed < 10.0, "{elapsed} s");
}

//! Contact kinematics and forces against finite differences and independent formulas, at random
//! admissible states of the synthetic kinematic model (tests/common).

use crate::common::{H, Rng, Scenario, paper_object, rel_err, rel_err_mat};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix3xX, Vector3};
use softgrasp_contact::{
    ContactData, ContactError, ContactModel, Fingertip, FingertipKinematics, ObjectState,
    check_contacts, compute_contacts,
};
use softgrasp_spatial::so3;

const SEEDS: u64 = 64;
/// Relative tolerance of every finite-difference comparison.
const TOL: f64 = 1e-6;

fn report(name: &str, worst: f64) {
    eprintln!("{name}: worst relative error {worst:.2e}");
    assert!(worst <= TOL, "{name}: {worst:e} > {TOL:e}");
}

#[test]
fn delta_r_dot_is_the_rate_of_delta_r() {
    let mut worst = 0.0_f64;
    for seed in 0..SEEDS {
        let s = Scenario::random(seed);
        let data = s.evaluate(&s.q, &s.qd, &s.object);
        let at = |t: f64| {
            let (q, o) = s.moved(t);
            let d = s.evaluate(&q, &s.qd, &o);
            DVector::from_iterator(d.contacts.len(), d.contacts.iter().map(|c| c.delta_r))
        };
        let fd = (at(H) - at(-H)) / (2.0 * H);
        let an = DVector::from_iterator(
            data.contacts.len(),
            data.contacts.iter().map(|c| c.delta_r_dot),
        );
        worst = worst.max(rel_err(&fd, &an));
        // The normal rows give the same rate: Δṙ = N v.
        assert!(rel_err(&(&data.normal_rows * s.v()), &an) < 1e-12, "seed {seed}");
    }
    report("Δṙ vs FD of Δr", worst);
}

#[test]
fn constraint_rate_is_the_derivative_of_a_along_the_motion() {
    let mut worst = 0.0_f64;
    for seed in 0..SEEDS {
        let s = Scenario::random(seed);
        let data = s.evaluate(&s.q, &s.qd, &s.object);
        let a_at = |t: f64| {
            let (q, o) = s.moved(t);
            s.evaluate(&q, &s.qd, &o).constraint_rows
        };
        let a_dot: DMatrix<f64> = (a_at(H) - a_at(-H)) / (2.0 * H);
        let fd = a_dot * s.v();
        worst = worst.max(rel_err(&fd, &data.constraint_rate));
    }
    report("Ȧv vs FD of A", worst);
}

/// A fingertip that is a free rigid body moved by constant Jacobians: at `t` its centre is
/// `p_0 + J_0 q̇ t` and its attitude `exp(J_Ω q̇ t)`, so material points are known exactly.
#[test]
fn rolling_rows_are_the_no_slip_condition() {
    let mut worst = 0.0_f64;
    for seed in 0..SEEDS {
        let s = Scenario::random(seed);
        let n = s.n();
        let mut rng = Rng::new(1000 + seed);
        let tips: Vec<FingertipKinematics> = s
            .kinematics(&s.q, &s.qd)
            .into_iter()
            .map(|mut k| {
                k.jacobian_linear = rng.mat3x(n, 1.0);
                k.jacobian_angular = rng.mat3x(n, 1.0);
                k.v_W = &k.jacobian_linear * &s.qd;
                k.omega_W = &k.jacobian_angular * &s.qd;
                k
            })
            .collect();
        let mut data = ContactData::new(&s.model, n);
        compute_contacts(&s.model, &mut data, &s.object, &tips).expect("compute");
        let av = &data.constraint_rows * s.v();
        let mut expected = DVector::zeros(av.len());
        for (i, (tip, c)) in tips.iter().zip(&data.contacts).enumerate() {
            let x_i = c.point_W;
            let finger_point =
                |t: f64| tip.p_W + tip.v_W * t + so3::exp(&(tip.omega_W * t)) * (x_i - tip.p_W);
            let object_point = |t: f64| {
                let (_, o) = s.moved(t);
                o.p_W + o.R_WO * s.object.R_WO.transpose() * (x_i - s.object.p_W)
            };
            let slip = ((object_point(H) - finger_point(H))
                - (object_point(-H) - finger_point(-H)))
                / (2.0 * H);
            expected[2 * i] = c.frame_W.column(0).dot(&slip);
            expected[2 * i + 1] = c.frame_W.column(2).dot(&slip);
        }
        worst = worst.max(rel_err(&expected, &av));
    }
    report("A v vs FD tangential slip of material points", worst);
}

/// Perturbations of the positions `(q, x, θ)`, `θ` the world rotation vector (`R → exp(θ) R`).
fn position_gradient(s: &Scenario, f: impl Fn(&DVector<f64>, &ObjectState) -> f64) -> DVector<f64> {
    let n = s.n();
    let mut g = DVector::zeros(n + 6);
    for k in 0..n + 6 {
        let at = |h: f64| {
            let mut q = s.q.clone();
            let mut o = s.object;
            if k < n {
                q[k] += h;
            } else if k < n + 3 {
                o.p_W[k - n] += h;
            } else {
                o.R_WO = so3::exp(&Vector3::ith(k - n - 3, h)) * o.R_WO;
            }
            f(&q, &o)
        };
        g[k] = (at(H) - at(-H)) / (2.0 * H);
    }
    g
}

/// Partial derivatives with respect to `v = (q̇, ẋ, ω)` at fixed positions.
fn velocity_gradient(s: &Scenario, f: impl Fn(&DVector<f64>, &ObjectState) -> f64) -> DVector<f64> {
    let n = s.n();
    let mut g = DVector::zeros(n + 6);
    for k in 0..n + 6 {
        let at = |h: f64| {
            let mut qd = s.qd.clone();
            let mut o = s.object;
            if k < n {
                qd[k] += h;
            } else if k < n + 3 {
                o.v_W[k - n] += h;
            } else {
                o.omega_W[k - n - 3] += h;
            }
            f(&qd, &o)
        };
        g[k] = (at(H) - at(-H)) / (2.0 * H);
    }
    g
}

#[test]
fn elastic_normal_force_is_the_gradient_of_the_elastic_energy() {
    let mut worst = 0.0_f64;
    for seed in 0..SEEDS {
        let mut s = Scenario::random(seed);
        s.qd.fill(0.0);
        s.object.v_W = Vector3::zeros();
        s.object.omega_W = Vector3::zeros();
        let zero = s.qd.clone();
        let data = s.evaluate(&s.q, &zero, &s.object);
        let grad = position_gradient(&s, |q, o| s.evaluate(q, &zero, o).elastic_energy());
        // On the left-hand sides of eqs. (13)-(15) the elastic terms are +∂P/∂(q, x, θ).
        worst = worst.max(rel_err(&grad, &data.normal_generalized_force));
    }
    report("normal force (elastic) vs ∇P", worst);
}

#[test]
fn normal_damping_is_the_velocity_gradient_of_its_rayleigh_function() {
    let mut worst = 0.0_f64;
    for seed in 0..SEEDS {
        let s = Scenario::random(seed);
        let moving = s.evaluate(&s.q, &s.qd, &s.object);
        let mut at_rest = s.object;
        at_rest.v_W = Vector3::zeros();
        at_rest.omega_W = Vector3::zeros();
        let still = s.evaluate(&s.q, &DVector::zeros(s.n()), &at_rest);
        let damping_part = &moving.normal_generalized_force - &still.normal_generalized_force;
        // ξ_i depends on positions only: the Rayleigh function ½ Σ ξ_i Δṙ_i².
        let grad = velocity_gradient(&s, |qd, o| {
            let d = s.evaluate(&s.q, qd, o);
            d.contacts.iter().map(|c| 0.5 * c.damping * c.delta_r_dot * c.delta_r_dot).sum()
        });
        worst = worst.max(rel_err(&grad, &damping_part));
        assert!(
            (moving.normal_damping_power() - damping_part.dot(&s.v())).abs()
                < 1e-12 * (1.0 + moving.normal_damping_power()),
            "seed {seed}"
        );
    }
    report("normal damping vs ∇_v(½ Σ ξ Δṙ²)", worst);
}

#[test]
fn twist_generalized_force_is_the_velocity_gradient_of_t() {
    let mut worst = 0.0_f64;
    for seed in 0..SEEDS {
        let s = Scenario::random(seed);
        let data = s.evaluate(&s.q, &s.qd, &s.object);
        let grad = velocity_gradient(&s, |qd, o| {
            s.evaluate(&s.q, qd, o).contacts.iter().map(|c| c.twist_dissipation).sum()
        });
        worst = worst.max(rel_err(&grad, &data.twist_generalized_force));
        // T is quadratic in v: v·∂T/∂v = 2 T, the dissipated power.
        let power = data.twist_generalized_force.dot(&s.v());
        assert!((power - data.twist_power()).abs() < 1e-12 * (1.0 + power.abs()), "seed {seed}");
        let twist = &data.twist_rows * s.v();
        for (i, c) in data.contacts.iter().enumerate() {
            assert!((twist[i] - c.twist_rate).abs() < 1e-12, "seed {seed}");
        }
    }
    report("twist force vs ∇_v T", worst);
}

#[test]
fn contact_geometry_matches_the_face() {
    for seed in 0..SEEDS {
        let s = Scenario::random(seed);
        let tips = s.kinematics(&s.q, &s.qd);
        let data = s.evaluate(&s.q, &s.qd, &s.object);
        let r = s.object.R_WO;
        for ((tip, c), params) in tips.iter().zip(&data.contacts).zip(s.model.fingertips()) {
            let face = &s.model.object().shape().faces()[params.face];
            let n_f = face.normal_O();
            // Frame: a rotation with C_Y = -R n_f.
            assert!(so3::is_rotation(&c.frame_W, 1e-12));
            assert!((c.frame_W.column(1) + r * n_f).norm() < 1e-12);
            // Δr: signed distance of the fingertip centre from the face plane.
            let dist = n_f.dot(&(r.transpose() * (tip.p_W - s.object.p_W))) - face.offset();
            assert!((c.delta_r - dist).abs() < 1e-12);
            // The contact point lies on the face plane, inside its polygon (by construction),
            // with tangential coordinates those of the face.
            let p_O = r.transpose() * (c.point_W - s.object.p_W);
            assert!((n_f.dot(&p_O) - face.offset()).abs() < 1e-12);
            assert!((face.tangential_coordinates(&p_O) - c.point_F).norm() < 1e-12);
            assert!(face.polygon().contains(&c.point_F, 0.0), "seed {seed}");
            // Forces of eq. (9), energy of eq. (12).
            let deform = params.radius - c.delta_r;
            assert!((c.elastic_force - params.stiffness * deform * deform).abs() < 1e-9);
            let xi = params.damping_coefficient
                * std::f64::consts::PI
                * (params.radius.powi(2) - c.delta_r.powi(2));
            assert!((c.normal_force - (c.elastic_force - xi * c.delta_r_dot)).abs() < 1e-9);
            assert!((c.elastic_energy - params.stiffness * deform.powi(3) / 3.0).abs() < 1e-12);
        }
        check_contacts(&s.model, &data, 0.0).expect("admissible by construction");
    }
}

/// Rotating and translating the whole world leaves every scalar unchanged and rotates every
/// world vector.
#[test]
fn contacts_are_frame_invariant() {
    for seed in 0..SEEDS {
        let s = Scenario::random(seed);
        let n = s.n();
        let mut rng = Rng::new(5000 + seed);
        let (rot, shift) = (rng.rotation(), rng.vec3(2.0));
        let tips = s.kinematics(&s.q, &s.qd);
        let moved_tips: Vec<FingertipKinematics> = tips
            .iter()
            .map(|k| FingertipKinematics {
                p_W: rot * k.p_W + shift,
                v_W: rot * k.v_W,
                omega_W: rot * k.omega_W,
                jacobian_linear: rot * &k.jacobian_linear,
                jacobian_angular: rot * &k.jacobian_angular,
                bias_linear: rot * k.bias_linear,
                bias_angular: rot * k.bias_angular,
            })
            .collect();
        let o = s.object;
        let moved_object = ObjectState {
            p_W: rot * o.p_W + shift,
            R_WO: rot * o.R_WO,
            v_W: rot * o.v_W,
            omega_W: rot * o.omega_W,
        };
        let (mut a, mut b) = (ContactData::new(&s.model, n), ContactData::new(&s.model, n));
        compute_contacts(&s.model, &mut a, &o, &tips).expect("compute");
        compute_contacts(&s.model, &mut b, &moved_object, &moved_tips).expect("compute");
        for (ca, cb) in a.contacts.iter().zip(&b.contacts) {
            for (x, y) in [
                (ca.delta_r, cb.delta_r),
                (ca.delta_r_dot, cb.delta_r_dot),
                (ca.normal_force, cb.normal_force),
                (ca.elastic_energy, cb.elastic_energy),
                (ca.twist_dissipation, cb.twist_dissipation),
                (ca.point_F.x, cb.point_F.x),
                (ca.point_F.y, cb.point_F.y),
            ] {
                assert!((x - y).abs() <= 1e-12 * (1.0 + x.abs()), "seed {seed}: {x} vs {y}");
            }
            assert!((rot * ca.frame_W - cb.frame_W).amax() < 1e-12);
        }
        // Columns of A: joint part invariant, object parts rotate (A' = A diag(I, Rᵀ, Rᵀ)).
        let mut expected = a.constraint_rows.clone();
        for block in [n, n + 3] {
            let cols = a.constraint_rows.columns(block, 3) * rot.transpose();
            expected.columns_mut(block, 3).copy_from(&cols);
        }
        assert!(rel_err_mat(&expected, &b.constraint_rows) < 1e-12, "seed {seed}");
        assert!(rel_err(&a.constraint_rate, &b.constraint_rate) < 1e-12, "seed {seed}");
        for (ga, gb) in [
            (&a.normal_generalized_force, &b.normal_generalized_force),
            (&a.twist_generalized_force, &b.twist_generalized_force),
        ] {
            let mut expected = ga.clone();
            for block in [n, n + 3] {
                let part = rot * ga.fixed_rows::<3>(block);
                expected.fixed_rows_mut::<3>(block).copy_from(&part);
            }
            assert!(rel_err(&expected, gb) < 1e-12, "seed {seed}");
        }
    }
}

fn one_finger_state(
    dr: f64,
    tangential: Vector3<f64>,
) -> (ContactModel, ContactData, FingertipKinematics) {
    let model = ContactModel::new(paper_object(), vec![Fingertip::paper(0)]).expect("model");
    let data = ContactData::new(&model, 2);
    let mut tip = FingertipKinematics::zeros(2);
    // Face 0 is the base z = -0.092 (normal -z).
    tip.p_W = Vector3::new(0.0, 0.0, -0.092 - dr) + tangential;
    (model, data, tip)
}

#[test]
fn invalid_states_are_detected() {
    let rest = ObjectState::at_rest(Vector3::zeros(), Matrix3::identity());
    type Expect = Option<fn(&ContactError) -> bool>;
    let cases: [(f64, Vector3<f64>, Expect); 5] = [
        (0.05, Vector3::zeros(), None),
        (
            0.07,
            Vector3::zeros(),
            Some(|e| matches!(e, ContactError::ContactLost { finger: 0, .. })),
        ),
        (
            0.0,
            Vector3::zeros(),
            Some(|e| matches!(e, ContactError::Overcompressed { finger: 0, .. })),
        ),
        // The base spans x in ±0.0744 m and y in ±0.30 m.
        (
            0.05,
            Vector3::new(0.08, 0.0, 0.0),
            Some(
                |e| matches!(e, ContactError::OutsideFace { finger: 0, face: 0, margin } if *margin < 0.0),
            ),
        ),
        (0.05, Vector3::new(0.0, 0.299, 0.0), None),
    ];
    for (dr, offset, expect) in cases {
        let (model, mut data, tip) = one_finger_state(dr, offset);
        compute_contacts(&model, &mut data, &rest, &[tip]).expect("compute");
        match (check_contacts(&model, &data, 0.0), expect) {
            (Ok(()), None) => {}
            (Err(e), Some(is_expected)) => assert!(is_expected(&e), "dr {dr}: unexpected {e}"),
            (result, _) => panic!("dr {dr}, offset {offset:?}: {result:?}"),
        }
    }
    // A margin larger than the distance to the nearest edge (1 mm at y = 0.299) is reported.
    let (model, mut data, tip) = one_finger_state(0.05, Vector3::new(0.0, 0.299, 0.0));
    compute_contacts(&model, &mut data, &rest, &[tip]).expect("compute");
    assert!(matches!(check_contacts(&model, &data, 0.002), Err(ContactError::OutsideFace { .. })));
    assert!(check_contacts(&model, &data, 0.0005).is_ok());
    // A NaN input is a fault too.
    let (model, mut data, mut tip) = one_finger_state(0.05, Vector3::zeros());
    tip.p_W.x = f64::NAN;
    compute_contacts(&model, &mut data, &rest, &[tip]).expect("compute");
    assert!(matches!(check_contacts(&model, &data, 0.0), Err(ContactError::NonFinite { .. })));
}

#[test]
fn bad_inputs_are_errors() {
    let rest = ObjectState::at_rest(Vector3::zeros(), Matrix3::identity());
    let (model, mut data, tip) = one_finger_state(0.05, Vector3::zeros());
    assert!(matches!(
        compute_contacts(&model, &mut data, &rest, &[]),
        Err(ContactError::DimensionMismatch { expected: 1, found: 0, .. })
    ));
    let mut wide = tip.clone();
    wide.jacobian_angular = Matrix3xX::zeros(3);
    assert!(matches!(
        compute_contacts(&model, &mut data, &rest, &[wide]),
        Err(ContactError::DimensionMismatch { expected: 2, found: 3, .. })
    ));
    let mut other = ContactData::new(
        &ContactModel::new(paper_object(), vec![Fingertip::paper(0); 2]).expect("model"),
        2,
    );
    assert!(matches!(
        compute_contacts(&model, &mut other, &rest, std::slice::from_ref(&tip)),
        Err(ContactError::DimensionMismatch { .. })
    ));
    let mut tampered = ContactData::new(&model, 2);
    tampered.constraint_rows = DMatrix::zeros(1, 8);
    assert!(matches!(
        compute_contacts(&model, &mut tampered, &rest, std::slice::from_ref(&tip)),
        Err(ContactError::DimensionMismatch { what: "constraint rows", .. })
    ));
    assert!(matches!(
        ContactModel::new(paper_object(), vec![Fingertip::paper(5)]),
        Err(ContactError::NoSuchFace { finger: 0, face: 5, faces: 5 })
    ));
    for bad in [
        Fingertip { radius: 0.0, ..Fingertip::paper(0) },
        Fingertip { stiffness: f64::NAN, ..Fingertip::paper(0) },
        Fingertip { damping_coefficient: -1.0, ..Fingertip::paper(0) },
        Fingertip { twist_viscosity: f64::INFINITY, ..Fingertip::paper(0) },
    ] {
        assert!(matches!(
            ContactModel::new(paper_object(), vec![bad]),
            Err(ContactError::InvalidParameter { .. })
        ));
    }
}

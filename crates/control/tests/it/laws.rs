//! The paper's law against its potentials (finite differences), its printed formulas and its
//! invariances, on a synthetic analytic fingertip model (no multibody dependency).

use nalgebra::{DVector, Matrix3, Matrix3xX, Vector3};
use softgrasp_contact::FingertipKinematics;
use softgrasp_control::{
    ControlError, ControlInput, Controller, EnergyTerms, PaperController, PaperGains, Terms,
    attitude_coupling_power, attitude_potential, fingertip_centroid, grasp_gain, grasp_potential,
};
use softgrasp_spatial::so3;

const H: f64 = 1e-6;
const TOL: f64 = 1e-6;
const SEEDS: u64 = 64;

use softgrasp_testkit::Rng;

/// `x_0(q)_a = a_a + B_a q + c_a sin(w_a·q)`; `J_Ω` constant.
struct Finger {
    a: Vector3<f64>,
    b: Matrix3xX<f64>,
    c: Vector3<f64>,
    w: [DVector<f64>; 3],
    g: Matrix3xX<f64>,
}

impl Finger {
    fn random(rng: &mut Rng, n: usize) -> Self {
        Self {
            a: rng.vec3(0.3),
            b: rng.mat3x(n, 0.3),
            c: rng.vec3(0.1),
            w: [rng.dvec(n, 1.0), rng.dvec(n, 1.0), rng.dvec(n, 1.0)],
            g: rng.mat3x(n, 1.0),
        }
    }
    fn kinematics(&self, q: &DVector<f64>, qd: &DVector<f64>) -> FingertipKinematics {
        let n = q.len();
        let mut tip = FingertipKinematics::zeros(n);
        for k in 0..3 {
            let wq = self.w[k].dot(q);
            tip.p_W[k] = self.a[k] + (self.b.row(k) * q)[0] + self.c[k] * wq.sin();
            for col in 0..n {
                tip.jacobian_linear[(k, col)] =
                    self.b[(k, col)] + self.c[k] * wq.cos() * self.w[k][col];
            }
        }
        tip.jacobian_angular = self.g.clone();
        tip.v_W = &tip.jacobian_linear * qd;
        tip.omega_W = &tip.jacobian_angular * qd;
        tip
    }
}

struct Case {
    fingers: Vec<Finger>,
    q: DVector<f64>,
    qd: DVector<f64>,
    R: Matrix3<f64>,
    omega: Vector3<f64>,
    gains: PaperGains,
}

impl Case {
    fn random(seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let n = 3 + (seed as usize % 6);
        let n_fingers = 1 + (seed as usize % 4);
        let fingers = (0..n_fingers).map(|_| Finger::random(&mut rng, n)).collect();
        let gains = PaperGains {
            desired_force: rng.range(1.0, 20.0),
            fingertip_radii: (0..n_fingers).map(|_| rng.range(0.03, 0.1)).collect(),
            joint_damping: (0..n).map(|_| rng.range(0.0, 0.2)).collect(),
            attitude_gain: rng.range(0.05, 1.0),
            R_d: so3::exp(&rng.vec3(2.0)),
        };
        Self {
            fingers,
            q: rng.dvec(n, 1.0),
            qd: rng.dvec(n, 1.0),
            R: so3::exp(&rng.vec3(2.0)),
            omega: rng.vec3(1.0),
            gains,
        }
    }
    fn tips(&self, q: &DVector<f64>) -> Vec<FingertipKinematics> {
        self.fingers.iter().map(|f| f.kinematics(q, &self.qd)).collect()
    }
    fn controller(&self) -> PaperController {
        PaperController::new(self.gains.clone(), Terms::ALL).expect("controller")
    }
    fn run(
        &self,
        controller: &mut PaperController,
        tips: &[FingertipKinematics],
        R: Matrix3<f64>,
    ) -> DVector<f64> {
        let mut u = DVector::zeros(self.q.len());
        let input = ControlInput {
            t: 0.0,
            q: self.q.as_slice(),
            q_dot: self.qd.as_slice(),
            fingertips: tips,
            R_WO: R,
        };
        controller.torques(&input, u.as_mut_slice()).expect("torques");
        u
    }
}

fn rel_err(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    let scale = a.amax().max(b.amax());
    if scale == 0.0 { 0.0 } else { (a - b).amax() / scale }
}

#[test]
fn grasp_term_is_minus_the_gradient_of_v_s() {
    let mut worst = 0.0_f64;
    for seed in 0..SEEDS {
        let case = Case::random(seed);
        let mut controller = case.controller();
        case.run(&mut controller, &case.tips(&case.q), case.R);
        let a_s = controller.grasp_gain();
        let n = case.q.len();
        let grad = DVector::from_fn(n, |k, _| {
            let at = |h: f64| {
                let mut q = case.q.clone();
                q[k] += h;
                grasp_potential(a_s, &case.tips(&q))
            };
            (at(H) - at(-H)) / (2.0 * H)
        });
        worst = worst.max(rel_err(&(-grad), controller.grasp_term()));
    }
    eprintln!("grasp term vs -∂V_s/∂q: worst relative error {worst:.2e}");
    assert!(worst <= TOL);
}

#[test]
fn attitude_power_balance() {
    let mut worst = 0.0_f64;
    for seed in 0..SEEDS {
        let case = Case::random(seed);
        let tips = case.tips(&case.q);
        let mut controller = case.controller();
        case.run(&mut controller, &tips, case.R);
        let (k_o, r_d) = (case.gains.attitude_gain, case.gains.R_d);
        // dV_o/dt along Ṙ = [ω]× R, by central differences on the group.
        let v_o = |t: f64| {
            attitude_potential(k_o, tips.len(), &(so3::exp(&(case.omega * t)) * case.R), &r_d)
        };
        let dv_o = (v_o(H) - v_o(-H)) / (2.0 * H);
        let d = attitude_coupling_power(k_o, &tips, &case.omega, &case.R, &r_d);
        let power = case.qd.dot(controller.attitude_term());
        let err = (power - (-dv_o - d)).abs() / power.abs().max(dv_o.abs()).max(1e-3);
        worst = worst.max(err);
        // Fingertips spinning with the object: D = 0 and the attitude term is conservative.
        let same: Vec<_> =
            tips.iter().map(|t| FingertipKinematics { omega_W: case.omega, ..t.clone() }).collect();
        assert!(attitude_coupling_power(k_o, &same, &case.omega, &case.R, &r_d).abs() < 1e-15);
    }
    eprintln!("q̇ᵀu_o vs -dV_o/dt - D: worst relative error {worst:.2e}");
    assert!(worst <= TOL);
}

#[test]
fn attitude_potential_forms_and_gradient() {
    let mut worst = 0.0_f64;
    for seed in 0..SEEDS {
        let case = Case::random(seed);
        let (k_o, r_d, r) = (case.gains.attitude_gain, case.gains.R_d, case.R);
        let n_f = case.fingers.len();
        // Eq. (30) as printed equals N K_o (3 - tr(R_dᵀ R)).
        let printed: f64 =
            (0..3).map(|k| (r.column(k) - r_d.column(k)).norm_squared()).sum::<f64>()
                * 0.5
                * n_f as f64
                * k_o;
        let v_o = attitude_potential(k_o, n_f, &r, &r_d);
        assert!((printed - v_o).abs() < 1e-12 * (1.0 + v_o), "seed {seed}");
        // ∂V_o/∂θ (R → exp(θ) R) = -N K_o Σ_k r_k × r_kd.
        let mut controller = case.controller();
        case.run(&mut controller, &case.tips(&case.q), r);
        let grad = Vector3::from_fn(|k, _| {
            let at =
                |h: f64| attitude_potential(k_o, n_f, &(so3::exp(&Vector3::ith(k, h)) * r), &r_d);
            (at(H) - at(-H)) / (2.0 * H)
        });
        let expected = -(n_f as f64) * k_o * controller.attitude_error();
        // Relative to the gradient's scale N K_o (|Σ r_k × r_kd| ≤ 2): near R = R_d or a half
        // turn the gradient vanishes while the rounding of 3 - tr(·) does not.
        worst = worst.max((grad - expected).amax() / expected.amax().max(n_f as f64 * k_o));
        // The controller's error vector is -B, with B literally as in eq. (23).
        let b: Vector3<f64> = (0..3).map(|k| r_d.column(k).cross(&r.column(k))).sum();
        assert!((controller.attitude_error() + b).norm() < 1e-14, "seed {seed}");
    }
    eprintln!("∂V_o/∂θ vs -N K_o Σ r_k × r_kd: worst relative error {worst:.2e}");
    assert!(worst <= TOL);
}

#[test]
fn terms_follow_the_printed_formulas_and_sum_to_u() {
    for seed in 0..SEEDS {
        let case = Case::random(seed);
        let tips = case.tips(&case.q);
        let mut controller = case.controller();
        let u = case.run(&mut controller, &tips, case.R);
        let n = case.q.len();
        let x_d = tips.iter().map(|t| t.p_W).sum::<Vector3<f64>>() / tips.len() as f64;
        let a_s = case.gains.desired_force / case.gains.fingertip_radii.iter().sum::<f64>();
        let e: Vector3<f64> =
            (0..3).map(|k| case.R.column(k).cross(&case.gains.R_d.column(k))).sum();
        let mut grasp = DVector::zeros(n);
        let mut attitude = DVector::zeros(n);
        for t in &tips {
            grasp += t.jacobian_linear.transpose() * (x_d - t.p_W) * a_s;
            attitude += t.jacobian_angular.transpose() * e * case.gains.attitude_gain;
        }
        let damping =
            -DVector::from_column_slice(&case.gains.joint_damping).component_mul(&case.qd);
        assert!((controller.centroid() - x_d).norm() < 1e-15);
        assert!((fingertip_centroid(&tips) - x_d).norm() < 1e-15);
        assert!((controller.grasp_gain() - a_s).abs() < 1e-12 * a_s);
        assert!(rel_err(controller.grasp_term(), &grasp) < 1e-13, "seed {seed}");
        assert!(rel_err(controller.attitude_term(), &attitude) < 1e-13, "seed {seed}");
        assert!(rel_err(controller.damping_term(), &damping) < 1e-15, "seed {seed}");
        assert!(rel_err(&u, &(&grasp + &attitude + &damping)) < 1e-13, "seed {seed}");
        assert!(case.qd.dot(controller.damping_term()) <= 0.0);
        // Switching terms off zeroes exactly those.
        for terms in [
            Terms { grasp: false, ..Terms::ALL },
            Terms { damping: false, ..Terms::ALL },
            Terms { attitude: false, ..Terms::ALL },
        ] {
            controller.set_terms(terms);
            let u = case.run(&mut controller, &tips, case.R);
            let expected = &grasp * f64::from(u8::from(terms.grasp))
                + &damping * f64::from(u8::from(terms.damping))
                + &attitude * f64::from(u8::from(terms.attitude));
            assert!(rel_err(&u, &expected) < 1e-13, "seed {seed}");
            for (on, term) in [
                (terms.grasp, controller.grasp_term()),
                (terms.damping, controller.damping_term()),
                (terms.attitude, controller.attitude_term()),
            ] {
                assert!(on || term.amax() == 0.0);
            }
        }
    }
}

#[test]
fn grasp_potential_is_the_pair_sum_of_errata_5() {
    for seed in 0..SEEDS {
        let case = Case::random(seed);
        let tips = case.tips(&case.q);
        let a_s = grasp_gain(case.gains.desired_force, &case.gains.fingertip_radii);
        let n_f = tips.len() as f64;
        let mut pairs = 0.0;
        for i in 0..tips.len() {
            for j in 0..i {
                pairs += (tips[i].p_W - tips[j].p_W).norm_squared();
            }
        }
        let v_s = grasp_potential(a_s, &tips);
        assert!((v_s - a_s / (2.0 * n_f) * pairs).abs() < 1e-12 * (1.0 + v_s), "seed {seed}");
        let potentials = case.controller().potentials(&tips, &case.R, 0.0);
        assert!((potentials.grasp - v_s).abs() < 1e-15);
        assert!(
            (potentials.attitude
                - attitude_potential(
                    case.gains.attitude_gain,
                    tips.len(),
                    &case.R,
                    &case.gains.R_d
                ))
            .abs()
                < 1e-15
        );
    }
}

/// Rotating and translating the world (fingertips, Jacobians, R and R_d) leaves `u` unchanged.
#[test]
fn torques_are_frame_invariant() {
    for seed in 0..SEEDS {
        let case = Case::random(seed);
        let mut rng = Rng::new(777 + seed);
        let (rot, shift) = (so3::exp(&rng.vec3(2.0)), rng.vec3(1.0));
        let tips = case.tips(&case.q);
        let moved: Vec<_> = tips
            .iter()
            .map(|t| FingertipKinematics {
                p_W: rot * t.p_W + shift,
                v_W: rot * t.v_W,
                omega_W: rot * t.omega_W,
                jacobian_linear: rot * &t.jacobian_linear,
                jacobian_angular: rot * &t.jacobian_angular,
                bias_linear: rot * t.bias_linear,
                bias_angular: rot * t.bias_angular,
            })
            .collect();
        let u = case.run(&mut case.controller(), &tips, case.R);
        let mut gains = case.gains.clone();
        gains.R_d = rot * gains.R_d;
        let mut rotated = PaperController::new(gains, Terms::ALL).expect("controller");
        let u_moved = case.run(&mut rotated, &moved, rot * case.R);
        assert!(rel_err(&u, &u_moved) < 1e-12, "seed {seed}");
    }
}

#[test]
fn table_ii_and_errors() {
    let gains = PaperGains::table_ii(Matrix3::identity());
    let controller = PaperController::new(gains.clone(), Terms::default()).expect("Table II");
    assert_eq!((controller.n_joints(), controller.n_fingers()), (18, 3));
    assert!((controller.grasp_gain() - 10.0 / 0.21).abs() < 1e-12); // docs/model.md errata 1: f_d / Σ r_j
    assert_eq!(gains.joint_damping[0], 0.1673);
    assert_eq!(gains.joint_damping[17], 0.00165);

    let bad_gain = |g: PaperGains| {
        matches!(PaperController::new(g, Terms::ALL), Err(ControlError::InvalidGain { .. }))
    };
    assert!(bad_gain(PaperGains { desired_force: -1.0, ..gains.clone() }));
    assert!(bad_gain(PaperGains { attitude_gain: f64::NAN, ..gains.clone() }));
    assert!(bad_gain(PaperGains { fingertip_radii: vec![], ..gains.clone() }));
    assert!(bad_gain(PaperGains { fingertip_radii: vec![0.07, 0.0, 0.07], ..gains.clone() }));
    assert!(bad_gain(PaperGains { joint_damping: vec![-0.1; 18], ..gains.clone() }));
    assert_eq!(
        PaperController::new(
            PaperGains { R_d: Matrix3::identity() * 1.1, ..gains.clone() },
            Terms::ALL
        )
        .err(),
        Some(ControlError::NotARotation)
    );

    let mut controller = controller;
    let tips = vec![FingertipKinematics::zeros(18); 3];
    let (q, mut u) = (vec![0.0; 18], vec![0.0; 18]);
    let input =
        ControlInput { t: 0.0, q: &q, q_dot: &q, fingertips: &tips, R_WO: Matrix3::identity() };
    assert!(controller.torques(&input, &mut u).is_ok());
    let short = vec![0.0; 17];
    for bad in [
        ControlInput { q: &short, ..input },
        ControlInput { q_dot: &short, ..input },
        ControlInput { fingertips: &tips[..2], ..input },
    ] {
        assert!(matches!(
            controller.torques(&bad, &mut u),
            Err(ControlError::DimensionMismatch { .. })
        ));
    }
    assert!(matches!(
        controller.torques(&input, &mut u[..17]),
        Err(ControlError::DimensionMismatch { .. })
    ));
    let narrow = vec![FingertipKinematics::zeros(17); 3];
    assert!(matches!(
        controller.torques(&ControlInput { fingertips: &narrow, ..input }, &mut u),
        Err(ControlError::DimensionMismatch { expected: 18, found: 17, .. })
    ));
    let nan = Matrix3::from_element(f64::NAN);
    assert!(matches!(
        controller.torques(&ControlInput { R_WO: nan, ..input }, &mut u),
        Err(ControlError::NonFinite { .. })
    ));
}

/// The paper's energy terms close the controller's power: `q̇ᵀ u = -dV/dt - dissipation - other`
/// along `q(t) = q + t q̇`, `R(t) = exp(ω t) R` (V by central differences), for every
/// combination of terms; a controller that declares nothing reports `other = -q̇ᵀ u`.
#[test]
fn energy_terms_close_the_controller_power() {
    struct Plain;
    impl Controller for Plain {
        fn torques(&mut self, _: &ControlInput<'_>, u: &mut [f64]) -> Result<(), ControlError> {
            u.fill(0.5);
            Ok(())
        }
    }
    let mut worst = 0.0_f64;
    for seed in 0..SEEDS {
        let case = Case::random(seed);
        let terms_at = |controller: &PaperController, t: f64| {
            let q = &case.q + &case.qd * t;
            let tips = case.tips(&q);
            let R = so3::exp(&(case.omega * t)) * case.R;
            let input = ControlInput {
                t,
                q: q.as_slice(),
                q_dot: case.qd.as_slice(),
                fingertips: &tips,
                R_WO: R,
            };
            let mut terms = EnergyTerms::default();
            controller.energy(&input, &[], &case.omega, &mut terms);
            terms
        };
        for terms in [
            Terms::ALL,
            Terms { attitude: false, ..Terms::ALL },
            Terms { grasp: false, damping: false, attitude: true },
        ] {
            let mut controller = case.controller();
            controller.set_terms(terms);
            let u = case.run(&mut controller, &case.tips(&case.q), case.R);
            let now = terms_at(&controller, 0.0);
            let dv =
                (terms_at(&controller, H).energy - terms_at(&controller, -H).energy) / (2.0 * H);
            let power = case.qd.dot(&u);
            let err = (power + dv + now.dissipation + now.other).abs() / power.abs().max(1e-3);
            worst = worst.max(err);
            assert!(now.dissipation >= 0.0);
            assert_eq!(now.other == 0.0, !terms.attitude, "seed {seed}");
        }
        let input = ControlInput {
            t: 0.0,
            q: case.q.as_slice(),
            q_dot: case.qd.as_slice(),
            fingertips: &[],
            R_WO: case.R,
        };
        let mut u = vec![0.0; case.q.len()];
        Plain.torques(&input, &mut u).unwrap();
        let mut terms = EnergyTerms::default();
        Plain.energy(&input, &u, &case.omega, &mut terms);
        assert_eq!((terms.energy, terms.dissipation), (0.0, 0.0));
        assert!((terms.other + 0.5 * case.qd.sum()).abs() < 1e-14);
        assert!(Plain.desired_attitude(0.0).is_none() && Plain.diagnostic_columns().is_empty());
    }
    eprintln!("q̇ᵀu vs -dV/dt - dissipation - other: worst relative error {worst:.2e}");
    assert!(worst <= TOL);
}

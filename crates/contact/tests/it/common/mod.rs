//! Test support: a deterministic random generator, a synthetic analytic fingertip kinematics
//! model (no multibody dependency) and random admissible scenarios on Table I's prism.

#![allow(dead_code)]

use nalgebra::{DMatrix, DVector, Matrix3xX, Vector3};
use softgrasp_contact::{
    ContactData, ContactModel, Fingertip, FingertipKinematics, ObjectState, Polyhedron,
    RigidObject, compute_contacts,
};
use softgrasp_spatial::so3;

/// Finite-difference step.
pub const H: f64 = 1e-6;

pub use softgrasp_testkit::Rng;

/// A fingertip whose centre and link rotation rate are analytic functions of `q`:
/// `x_0(q)_a = a_a + B_a q + c_a sin(w_a·q)`, `J_Ω(q)_a = G_a + e_a cos(u_a·q) s_aᵀ`.
pub struct SyntheticFinger {
    a: Vector3<f64>,
    b: Matrix3xX<f64>,
    c: Vector3<f64>,
    w: [DVector<f64>; 3],
    g: Matrix3xX<f64>,
    e: Vector3<f64>,
    u: [DVector<f64>; 3],
    s: [DVector<f64>; 3],
}

impl SyntheticFinger {
    pub fn random(rng: &mut Rng, n: usize) -> Self {
        Self {
            a: Vector3::zeros(),
            b: rng.mat3x(n, 0.3),
            c: rng.vec3(0.1),
            w: [rng.dvec(n, 1.0), rng.dvec(n, 1.0), rng.dvec(n, 1.0)],
            g: rng.mat3x(n, 1.0),
            e: rng.vec3(0.5),
            u: [rng.dvec(n, 1.0), rng.dvec(n, 1.0), rng.dvec(n, 1.0)],
            s: [rng.dvec(n, 1.0), rng.dvec(n, 1.0), rng.dvec(n, 1.0)],
        }
    }

    pub fn position(&self, q: &DVector<f64>) -> Vector3<f64> {
        Vector3::from_fn(|k, _| {
            self.a[k] + self.b.row(k).dot(&q.transpose()) + self.c[k] * self.w[k].dot(q).sin()
        })
    }

    /// Shifts `a` so that `position(q) == target`.
    pub fn place(&mut self, q: &DVector<f64>, target: &Vector3<f64>) {
        self.a += target - self.position(q);
    }

    pub fn kinematics(&self, q: &DVector<f64>, qd: &DVector<f64>) -> FingertipKinematics {
        let n = q.len();
        let mut j0 = Matrix3xX::zeros(n);
        let mut jw = Matrix3xX::zeros(n);
        let mut b0 = Vector3::zeros();
        let mut bw = Vector3::zeros();
        for k in 0..3 {
            let (wq, wqd) = (self.w[k].dot(q), self.w[k].dot(qd));
            let (uq, uqd, sqd) = (self.u[k].dot(q), self.u[k].dot(qd), self.s[k].dot(qd));
            for col in 0..n {
                j0[(k, col)] = self.b[(k, col)] + self.c[k] * wq.cos() * self.w[k][col];
                jw[(k, col)] = self.g[(k, col)] + self.e[k] * uq.cos() * self.s[k][col];
            }
            b0[k] = -self.c[k] * wq.sin() * wqd * wqd;
            bw[k] = -self.e[k] * uq.sin() * uqd * sqd;
        }
        FingertipKinematics {
            p_W: self.position(q),
            v_W: &j0 * qd,
            omega_W: &jw * qd,
            jacobian_linear: j0,
            jacobian_angular: jw,
            bias_linear: b0,
            bias_angular: bw,
        }
    }
}

/// Table I's prism (length 0.60 m), uniform density, 0.037 kg.
pub fn paper_object() -> RigidObject {
    let shape = Polyhedron::prism(&[(0.092, 1.833), (0.048, 1.833), (0.048, 2.618)], 0.60)
        .expect("paper prism");
    RigidObject::with_uniform_density(shape, 0.037).expect("paper object")
}

/// A random admissible state: 1-4 fingers on random faces of the paper prism, each fingertip
/// centre over a random interior point of its face at `0.02 < Δr < 0.065` (r = 0.07), random
/// joint and object velocities.
pub struct Scenario {
    pub model: ContactModel,
    pub fingers: Vec<SyntheticFinger>,
    pub q: DVector<f64>,
    pub qd: DVector<f64>,
    pub object: ObjectState,
}

impl Scenario {
    pub fn random(seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let n = 3 + rng.below(5);
        let n_fingers = 1 + rng.below(4);
        let object = paper_object();
        let n_faces = object.shape().faces().len();
        let mut tips = Vec::new();
        for _ in 0..n_fingers {
            let mut tip = Fingertip::paper(rng.below(n_faces));
            tip.damping_coefficient = rng.range(0.5, 2.0);
            tip.twist_viscosity = rng.range(1e-3, 1e-2);
            tips.push(tip);
        }
        let state = ObjectState {
            p_W: rng.vec3(0.3),
            R_WO: rng.rotation(),
            v_W: rng.vec3(0.5),
            omega_W: rng.vec3(1.0),
        };
        let q = rng.dvec(n, 1.0);
        let qd = rng.dvec(n, 1.0);
        let mut fingers = Vec::new();
        for tip in &tips {
            let face = &object.shape().faces()[tip.face];
            let corners = face.polygon().corners_O();
            let weights: Vec<f64> = corners.iter().map(|_| rng.range(0.1, 1.0)).collect();
            let total: f64 = weights.iter().sum();
            let on_face: Vector3<f64> =
                corners.iter().zip(&weights).map(|(c, w)| c * (w / total)).sum();
            let dr0 = rng.range(0.02, 0.065);
            let target = state.p_W + state.R_WO * (on_face + face.normal_O() * dr0);
            let mut finger = SyntheticFinger::random(&mut rng, n);
            finger.place(&q, &target);
            fingers.push(finger);
        }
        let model = ContactModel::new(object, tips).expect("contact model");
        Self { model, fingers, q, qd, object: state }
    }

    pub fn n(&self) -> usize {
        self.q.len()
    }

    pub fn kinematics(&self, q: &DVector<f64>, qd: &DVector<f64>) -> Vec<FingertipKinematics> {
        self.fingers.iter().map(|f| f.kinematics(q, qd)).collect()
    }

    pub fn evaluate(
        &self,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        object: &ObjectState,
    ) -> ContactData {
        let mut data = ContactData::new(&self.model, self.n());
        compute_contacts(&self.model, &mut data, object, &self.kinematics(q, qd)).expect("compute");
        data
    }

    /// The generalized velocity `v = (q̇, ẋ, ω)`.
    pub fn v(&self) -> DVector<f64> {
        let n = self.n();
        let mut v = DVector::zeros(n + 6);
        v.rows_mut(0, n).copy_from(&self.qd);
        v.fixed_rows_mut::<3>(n).copy_from(&self.object.v_W);
        v.fixed_rows_mut::<3>(n + 3).copy_from(&self.object.omega_W);
        v
    }

    /// Positions moved along the current velocities for a time `t` (`R` on the group), the
    /// velocities kept.
    pub fn moved(&self, t: f64) -> (DVector<f64>, ObjectState) {
        let q = &self.q + &self.qd * t;
        let mut object = self.object;
        object.p_W += object.v_W * t;
        object.R_WO = so3::exp(&(object.omega_W * t)) * object.R_WO;
        (q, object)
    }
}

/// `|a - b|_∞ / max(|a|_∞, |b|_∞)` (0 when both vanish).
pub fn rel_err(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    let scale = a.amax().max(b.amax());
    if scale == 0.0 { 0.0 } else { (a - b).amax() / scale }
}

/// `|a - b|_∞ / max(|a|_∞, |b|_∞)` for matrices.
pub fn rel_err_mat(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let scale = a.amax().max(b.amax());
    if scale == 0.0 { 0.0 } else { (a - b).amax() / scale }
}

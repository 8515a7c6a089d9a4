//! The contact model (object + fingertips), its preallocated data, and the algorithms that fill
//! the data from a state: contact frames (eq. 2), normal forces (eq. 9), rolling constraints
//! (eq. 8) and their rate terms, twist viscosity (eq. 10), and generalized forces (eqs. 13-15).
//!
//! Generalized velocities are ordered `v = (q̇ (n), ẋ (3), ω (3))`, the object's angular
//! velocity `ω` in world coordinates.

use nalgebra::{DMatrix, DVector, Matrix3, Vector2, Vector3};

use crate::{ContactError, Fingertip, FingertipKinematics, ObjectState, RigidObject};

/// The immutable contact model: the object and the fingertips, each pressing one face.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactModel {
    object: RigidObject,
    fingertips: Vec<Fingertip>,
    /// Object-frame contact frame `R_Ci = (t_X, -n_f, t_Z)` of each finger's face (eq. 2).
    frames_O: Vec<Matrix3<f64>>,
    /// Offset `Y_f` of each finger's face.
    offsets: Vec<f64>,
}

impl ContactModel {
    /// Checks every fingertip's parameters and face index.
    pub fn new(object: RigidObject, fingertips: Vec<Fingertip>) -> Result<Self, ContactError> {
        let faces = object.shape().faces();
        let mut frames_O = Vec::with_capacity(fingertips.len());
        let mut offsets = Vec::with_capacity(fingertips.len());
        for (i, tip) in fingertips.iter().enumerate() {
            tip.validate()?;
            let face = faces.get(tip.face).ok_or(ContactError::NoSuchFace {
                finger: i,
                face: tip.face,
                faces: faces.len(),
            })?;
            frames_O.push(face.contact_frame_O());
            offsets.push(face.offset());
        }
        Ok(Self { object, fingertips, frames_O, offsets })
    }

    /// The object.
    pub fn object(&self) -> &RigidObject {
        &self.object
    }

    /// The fingertips.
    pub fn fingertips(&self) -> &[Fingertip] {
        &self.fingertips
    }

    /// Number of fingers `N`.
    pub fn n_fingers(&self) -> usize {
        self.fingertips.len()
    }
}

/// The state of one contact after [`compute_contacts`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactState {
    /// World contact frame `R R_Ci = (C_iX, C_iY, C_iZ)` (eq. 2); `C_iY = -R n_f` points from the
    /// fingertip centre into the object.
    pub frame_W: Matrix3<f64>,
    /// `Δr_i = C_iYᵀ (x - x_0i) - Y_f`: distance of the fingertip centre from the face plane.
    pub delta_r: f64,
    /// `Δṙ_i = (ω × C_iY)ᵀ (x - x_0i) + C_iYᵀ (ẋ - ẋ_0i)`.
    pub delta_r_dot: f64,
    /// Damping function `ξ_i(Δr_i)` (Table I).
    pub damping: f64,
    /// Elastic part `f̄_i = k (r - Δr)²` of the normal force (eq. 9).
    pub elastic_force: f64,
    /// Normal force `f_i = f̄_i - ξ_i Δṙ_i` (eq. 9), pushing the object along `+C_iY`.
    pub normal_force: f64,
    /// Elastic energy `P_i = k (r - Δr)³ / 3` (eq. 12).
    pub elastic_energy: f64,
    /// Centre of the contact area, `x_i = x_0i + Δr_i C_iY`, world frame.
    pub point_W: Vector3<f64>,
    /// Its tangential coordinates in the face, `(X_i, Z_i) = -(C_iXᵀ, C_iZᵀ)(x - x_0i)`
    /// (eqs. 5-6), comparable with the face polygon's `corners_F`.
    pub point_F: Vector2<f64>,
    /// Relative spin about the normal, `C_iYᵀ (ω - ω_i)`.
    pub twist_rate: f64,
    /// Twist dissipation function `T_i = (b_i/2) (C_iYᵀ (ω - ω_i))²` (eq. 10); the dissipated
    /// power is `2 T_i`.
    pub twist_dissipation: f64,
}

impl ContactState {
    fn zeros() -> Self {
        Self {
            frame_W: Matrix3::identity(),
            delta_r: 0.0,
            delta_r_dot: 0.0,
            damping: 0.0,
            elastic_force: 0.0,
            normal_force: 0.0,
            elastic_energy: 0.0,
            point_W: Vector3::zeros(),
            point_F: Vector2::zeros(),
            twist_rate: 0.0,
            twist_dissipation: 0.0,
        }
    }
}

/// Preallocated results of [`compute_contacts`] for `N` fingers and `n` joints; made once, filled
/// in place on every evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactData {
    n_joints: usize,
    /// Per-finger contact state.
    pub contacts: Vec<ContactState>,
    /// Rolling-constraint matrix `A` (2N × (n+6)), rows `X_1, Z_1, X_2, Z_2, ...` of eq. (8);
    /// `A v = 0` is the no-slip condition.
    pub constraint_rows: DMatrix<f64>,
    /// Rate term `Ȧ v` (2N): the constraint accelerations satisfy `A v̇ = -Ȧ v`.
    pub constraint_rate: DVector<f64>,
    /// Normal rows `N` (N × (n+6)): `Δṙ_i = N_i v`, `N_i = [-C_iYᵀ J_0i, C_iYᵀ, (C_iY × (x -
    /// x_0i))ᵀ]`.
    pub normal_rows: DMatrix<f64>,
    /// Twist rows `W` (N × (n+6)): `C_iYᵀ (ω - ω_i) = W_i v`, `W_i = [-C_iYᵀ J_Ωi, 0, C_iYᵀ]`.
    pub twist_rows: DMatrix<f64>,
    /// `-Σ_i f_i N_iᵀ` (n+6): the normal-force terms on the left-hand sides of eqs. (13)-(15),
    /// `(Σ J_0iᵀ C_iY f_i, -Σ f_i C_iY, -Σ (C_iY × (x - x_0i)) f_i)`. Its elastic part is `∂P/∂(q, x,
    /// θ)`.
    pub normal_generalized_force: DVector<f64>,
    /// `Σ_i ∂T_i/∂v = Σ_i b_i (W_i v) W_iᵀ` (n+6): the twist terms on the left-hand sides of
    /// eqs. (13) and (15).
    pub twist_generalized_force: DVector<f64>,
}

impl ContactData {
    /// Buffers for `model` and `n_joints` joints.
    pub fn new(model: &ContactModel, n_joints: usize) -> Self {
        let (nf, nv) = (model.n_fingers(), n_joints + 6);
        Self {
            n_joints,
            contacts: vec![ContactState::zeros(); nf],
            constraint_rows: DMatrix::zeros(2 * nf, nv),
            constraint_rate: DVector::zeros(2 * nf),
            normal_rows: DMatrix::zeros(nf, nv),
            twist_rows: DMatrix::zeros(nf, nv),
            normal_generalized_force: DVector::zeros(nv),
            twist_generalized_force: DVector::zeros(nv),
        }
    }

    /// Number of joints `n` the buffers were made for.
    pub fn n_joints(&self) -> usize {
        self.n_joints
    }

    /// Total elastic energy `P = Σ_i P_i` (eq. 12).
    pub fn elastic_energy(&self) -> f64 {
        self.contacts.iter().map(|c| c.elastic_energy).sum()
    }

    /// Power dissipated by the normal dampers, `Σ_i ξ_i Δṙ_i²`.
    pub fn normal_damping_power(&self) -> f64 {
        self.contacts.iter().map(|c| c.damping * c.delta_r_dot * c.delta_r_dot).sum()
    }

    /// Power dissipated by twist viscosity, `Σ_i 2 T_i = Σ_i b_i (C_iYᵀ (ω - ω_i))²`.
    pub fn twist_power(&self) -> f64 {
        self.contacts.iter().map(|c| 2.0 * c.twist_dissipation).sum()
    }
}

/// Checks the sizes of the data and of every fingertip input.
fn check_dimensions(
    model: &ContactModel,
    data: &ContactData,
    fingertips: &[FingertipKinematics],
) -> Result<(), ContactError> {
    let nf = model.n_fingers();
    let mismatch =
        |what, expected, found| ContactError::DimensionMismatch { what, expected, found };
    if data.contacts.len() != nf {
        return Err(mismatch("contact data fingers", nf, data.contacts.len()));
    }
    let nv = data.n_joints + 6;
    let shapes = [
        ("constraint rows", data.constraint_rows.shape(), (2 * nf, nv)),
        ("constraint rate", data.constraint_rate.shape(), (2 * nf, 1)),
        ("normal rows", data.normal_rows.shape(), (nf, nv)),
        ("twist rows", data.twist_rows.shape(), (nf, nv)),
        ("normal generalized force", data.normal_generalized_force.shape(), (nv, 1)),
        ("twist generalized force", data.twist_generalized_force.shape(), (nv, 1)),
    ];
    for (what, found, expected) in shapes {
        if found != expected {
            return Err(mismatch(what, expected.0 * expected.1, found.0 * found.1));
        }
    }
    if fingertips.len() != nf {
        return Err(mismatch("fingertip kinematics", nf, fingertips.len()));
    }
    for tip in fingertips {
        for jac in [&tip.jacobian_linear, &tip.jacobian_angular] {
            if jac.ncols() != data.n_joints {
                return Err(mismatch("fingertip Jacobian columns", data.n_joints, jac.ncols()));
            }
        }
    }
    Ok(())
}

/// Evaluates every contact at a state, in place: frames (eq. 2), gaps `Δr_i` and rates, normal
/// forces (eq. 9) and energies (eq. 12), rolling-constraint rows (eq. 8) and `Ȧ v`, twist
/// viscosity (eq. 10) and the generalized forces of eqs. (13)-(15). Allocates nothing.
///
/// It does not judge whether the state is physical (see [`check_contacts`]). Errors: only
/// inputs of the wrong size.
pub fn compute_contacts(
    model: &ContactModel,
    data: &mut ContactData,
    object: &ObjectState,
    fingertips: &[FingertipKinematics],
) -> Result<(), ContactError> {
    check_dimensions(model, data, fingertips)?;
    data.normal_generalized_force.fill(0.0);
    data.twist_generalized_force.fill(0.0);
    for (i, tip) in fingertips.iter().enumerate() {
        let state = contact_state(model, i, object, tip);
        data.contacts[i] = state;
        constraint_rows(data, i, &state, object, tip);
        constraint_rate(data, i, &state, object, tip);
        normal_and_twist_rows(data, i, &state, object, tip);
        let b = model.fingertips[i].twist_viscosity;
        for c in 0..data.n_joints + 6 {
            data.normal_generalized_force[c] -= state.normal_force * data.normal_rows[(i, c)];
            data.twist_generalized_force[c] += b * state.twist_rate * data.twist_rows[(i, c)];
        }
    }
    Ok(())
}

/// Frame (eq. 2), gap `Δr_i`, its rate, normal force (eq. 9), energy (eq. 12), contact point
/// (eqs. 5-6) and twist (eq. 10) of finger `i`.
fn contact_state(
    model: &ContactModel,
    i: usize,
    object: &ObjectState,
    tip: &FingertipKinematics,
) -> ContactState {
    let params = &model.fingertips[i];
    let frame_W = object.R_WO * model.frames_O[i];
    let (cx, cy, cz) = (frame_W.column(0), frame_W.column(1), frame_W.column(2));
    let d = object.p_W - tip.p_W;
    let d_dot = object.v_W - tip.v_W;
    let delta_r = cy.dot(&d) - model.offsets[i];
    let delta_r_dot = object.omega_W.cross(&cy).dot(&d) + cy.dot(&d_dot);
    let damping = params.damping(delta_r);
    let elastic_force = params.elastic_force(delta_r);
    let twist_rate = cy.dot(&(object.omega_W - tip.omega_W));
    ContactState {
        frame_W,
        delta_r,
        delta_r_dot,
        damping,
        elastic_force,
        normal_force: elastic_force - damping * delta_r_dot,
        elastic_energy: params.elastic_energy(delta_r),
        point_W: tip.p_W + cy * delta_r,
        point_F: Vector2::new(-cx.dot(&d), -cz.dot(&d)),
        twist_rate,
        twist_dissipation: 0.5 * params.twist_viscosity * twist_rate * twist_rate,
    }
}

/// Rolling-constraint rows `X_i*`, `Z_i*` of eq. (8) into rows `2i`, `2i+1` of `A`:
///
/// `X_iq = Δr C_Zᵀ J_Ω - C_Xᵀ J_0`, `X_ix = C_Xᵀ`, `X_iω = (C_X × (x - x_0))ᵀ - Δr C_Zᵀ`,
/// `Z_iq = -Δr C_Xᵀ J_Ω - C_Zᵀ J_0`, `Z_ix = C_Zᵀ`, `Z_iω = (C_Z × (x - x_0))ᵀ + Δr C_Xᵀ`.
fn constraint_rows(
    data: &mut ContactData,
    i: usize,
    state: &ContactState,
    object: &ObjectState,
    tip: &FingertipKinematics,
) {
    let n = data.n_joints;
    let frame = &state.frame_W;
    let (cx, cz) = (frame.column(0).into_owned(), frame.column(2).into_owned());
    let d = object.p_W - tip.p_W;
    let dr = state.delta_r;
    let a = &mut data.constraint_rows;
    for c in 0..n {
        let (j0, jw) = (tip.jacobian_linear.column(c), tip.jacobian_angular.column(c));
        a[(2 * i, c)] = dr * cz.dot(&jw) - cx.dot(&j0);
        a[(2 * i + 1, c)] = -dr * cx.dot(&jw) - cz.dot(&j0);
    }
    let x_omega = cx.cross(&d) - cz * dr;
    let z_omega = cz.cross(&d) + cx * dr;
    for k in 0..3 {
        a[(2 * i, n + k)] = cx[k];
        a[(2 * i + 1, n + k)] = cz[k];
        a[(2 * i, n + 3 + k)] = x_omega[k];
        a[(2 * i + 1, n + 3 + k)] = z_omega[k];
    }
}

/// Rate term `Ȧ v` of the rows of eq. (8), analytically from `Ċ = ω × C`, the fingertip bias
/// accelerations `J̇_0 q̇`, `J̇_Ω q̇` and `Δṙ`. With `d = x - x_0`, `ḋ = ẋ - ẋ_0`,
/// `δω = ω_i - ω`:
///
/// `Ẋ v = (ω×C_X)ᵀḋ - C_Xᵀ J̇_0q̇ + ((ω×C_X)×d + C_X×ḋ)ᵀω + Δṙ C_Zᵀδω + Δr (ω×C_Z)ᵀδω
/// + Δr C_Zᵀ J̇_Ωq̇`, and `Ż v` likewise with `(C_X, C_Z) → (C_Z, -C_X)`.
fn constraint_rate(
    data: &mut ContactData,
    i: usize,
    state: &ContactState,
    object: &ObjectState,
    tip: &FingertipKinematics,
) {
    let w = &object.omega_W;
    let frame = &state.frame_W;
    let (cx, cz) = (frame.column(0).into_owned(), frame.column(2).into_owned());
    let (wcx, wcz) = (w.cross(&cx), w.cross(&cz));
    let d = object.p_W - tip.p_W;
    let d_dot = object.v_W - tip.v_W;
    let dw = tip.omega_W - w;
    let (dr, dr_dot) = (state.delta_r, state.delta_r_dot);
    let rate = |u: &Vector3<f64>, wu: &Vector3<f64>, t: &Vector3<f64>, wt: &Vector3<f64>| {
        wu.dot(&d_dot) - u.dot(&tip.bias_linear)
            + (wu.cross(&d) + u.cross(&d_dot)).dot(w)
            + dr_dot * t.dot(&dw)
            + dr * wt.dot(&dw)
            + dr * t.dot(&tip.bias_angular)
    };
    data.constraint_rate[2 * i] = rate(&cx, &wcx, &cz, &wcz);
    data.constraint_rate[2 * i + 1] = rate(&cz, &wcz, &(-cx), &(-wcx));
}

/// Normal row `N_i` (`Δṙ_i = N_i v`) and twist row `W_i` (`C_iYᵀ (ω - ω_i) = W_i v`).
fn normal_and_twist_rows(
    data: &mut ContactData,
    i: usize,
    state: &ContactState,
    object: &ObjectState,
    tip: &FingertipKinematics,
) {
    let n = data.n_joints;
    let cy = state.frame_W.column(1).into_owned();
    let cy_x_d = cy.cross(&(object.p_W - tip.p_W));
    for c in 0..n {
        data.normal_rows[(i, c)] = -cy.dot(&tip.jacobian_linear.column(c));
        data.twist_rows[(i, c)] = -cy.dot(&tip.jacobian_angular.column(c));
    }
    for k in 0..3 {
        data.normal_rows[(i, n + k)] = cy[k];
        data.normal_rows[(i, n + 3 + k)] = cy_x_d[k];
        data.twist_rows[(i, n + k)] = 0.0;
        data.twist_rows[(i, n + 3 + k)] = cy[k];
    }
}

/// Checks that every contact after [`compute_contacts`] is inside the model's validity:
/// `0 < Δr_i < r_i` (touching, not compressed through), a finite normal force, and the
/// contact point at least `face_margin` inside its face polygon (a negative margin tolerates
/// points just outside). The simulator turns an error into a fault event.
pub fn check_contacts(
    model: &ContactModel,
    data: &ContactData,
    face_margin: f64,
) -> Result<(), ContactError> {
    let faces = model.object.shape().faces();
    for (i, (tip, c)) in model.fingertips.iter().zip(&data.contacts).enumerate() {
        if !c.normal_force.is_finite() {
            return Err(ContactError::NonFinite { what: "normal force" });
        }
        // A NaN anywhere makes the force NaN: the comparisons below see finite numbers.
        if c.delta_r >= tip.radius {
            return Err(ContactError::ContactLost {
                finger: i,
                delta_r: c.delta_r,
                radius: tip.radius,
            });
        }
        if c.delta_r <= 0.0 {
            return Err(ContactError::Overcompressed { finger: i, delta_r: c.delta_r });
        }
        let margin = faces[tip.face].polygon().edge_margin(&c.point_F);
        if margin.is_nan() || margin < face_margin {
            return Err(ContactError::OutsideFace { finger: i, face: tip.face, margin });
        }
    }
    Ok(())
}

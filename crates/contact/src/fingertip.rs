//! Soft hemispherical fingertips (eq. 9, Table I) and the kinematic input the contact model reads
//! for each of them.

use nalgebra::{Matrix3xX, Vector3};

use crate::ContactError;

/// Default twist viscosity `b_i` of eq. (10), in N·m·s/rad.
///
/// The paper gives no value. `1e-3` damps a relative spin of the object about a contact normal
/// with a time constant `Ī/(N b)` of a few tenths of a second for Table I's object (inertia
/// ~1e-3 kg·m², three fingers), which is slow against the controller and much faster than the
/// experiment's duration; it is a scenario parameter.
pub const DEFAULT_TWIST_VISCOSITY: f64 = 1.0e-3;

/// One soft hemispherical fingertip and the object face it presses.
///
/// Normal force (eq. 9 with Table I's damping law):
/// `f = k (r - Δr)² - ξ(Δr) Δṙ`, `ξ(Δr) = c_ξ π (r² - Δr²)`; elastic energy (eq. 12)
/// `P = k (r - Δr)³ / 3`; twist dissipation (eq. 10) `T = (b/2) (C_Yᵀ (ω - ω_i))²`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fingertip {
    /// Radius `r_i` of the hemisphere, m.
    pub radius: f64,
    /// Stiffness `k_i`, N/m².
    pub stiffness: f64,
    /// Coefficient `c_ξ` of the damping law `ξ = c_ξ π (r² - Δr²)`, N·s/m³ (Table I: 1.0).
    pub damping_coefficient: f64,
    /// Twist viscosity `b_i` of eq. (10), N·m·s/rad.
    pub twist_viscosity: f64,
    /// Index of the object face this finger presses.
    pub face: usize,
}

impl Fingertip {
    /// Table I's fingertip (`r = 0.07 m`, `k = 1e5 N/m²`, `c_ξ = 1`) with
    /// [`DEFAULT_TWIST_VISCOSITY`], pressing `face`.
    pub fn paper(face: usize) -> Self {
        Self {
            radius: 0.070,
            stiffness: 1.0e5,
            damping_coefficient: 1.0,
            twist_viscosity: DEFAULT_TWIST_VISCOSITY,
            face,
        }
    }

    /// Checks the parameters: radius and stiffness finite and positive, the viscosity
    /// coefficients finite and non-negative. An error names the field as spelled here.
    pub fn validate(&self) -> Result<(), ContactError> {
        let positive = [("radius", self.radius), ("stiffness", self.stiffness)];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ContactError::InvalidParameter { name, value, expected: "> 0" });
            }
        }
        let non_negative = [
            ("damping_coefficient", self.damping_coefficient),
            ("twist_viscosity", self.twist_viscosity),
        ];
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ContactError::InvalidParameter { name, value, expected: ">= 0" });
            }
        }
        Ok(())
    }

    /// Elastic part of the normal force, `f̄ = k (r - Δr)²` (eq. 9).
    pub fn elastic_force(&self, delta_r: f64) -> f64 {
        let s = self.radius - delta_r;
        self.stiffness * s * s
    }

    /// Damping function `ξ(Δr) = c_ξ π (r² - Δr²)` (Table I).
    pub fn damping(&self, delta_r: f64) -> f64 {
        self.damping_coefficient
            * std::f64::consts::PI
            * (self.radius * self.radius - delta_r * delta_r)
    }

    /// Elastic energy `P = ∫₀^{r-Δr} k ζ² dζ = k (r - Δr)³ / 3` (eq. 12).
    pub fn elastic_energy(&self, delta_r: f64) -> f64 {
        let s = self.radius - delta_r;
        self.stiffness * s * s * s / 3.0
    }
}

/// Kinematics of one fingertip link at the current joint state, in world coordinates.
///
/// `v_W` and `omega_W` must equal `J_0i q̇` and `J_Ωi q̇`; the biases are the classical
/// accelerations at `q̈ = 0`, so that `ẍ_0i = J_0i q̈ + bias_linear` and
/// `ω̇_i = J_Ωi q̈ + bias_angular`.
#[derive(Debug, Clone, PartialEq)]
pub struct FingertipKinematics {
    /// `x_0i`: centre of the fingertip hemisphere.
    pub p_W: Vector3<f64>,
    /// `ẋ_0i`: its velocity.
    pub v_W: Vector3<f64>,
    /// `ω_i`: angular velocity of the fingertip link.
    pub omega_W: Vector3<f64>,
    /// `J_0i` (3 × n): linear-velocity Jacobian of `x_0i`.
    pub jacobian_linear: Matrix3xX<f64>,
    /// `J_Ωi` (3 × n): angular-velocity Jacobian of the fingertip link.
    pub jacobian_angular: Matrix3xX<f64>,
    /// `J̇_0i q̇`: classical acceleration of `x_0i` at `q̈ = 0`.
    pub bias_linear: Vector3<f64>,
    /// `J̇_Ωi q̇`: angular acceleration of the link at `q̈ = 0`.
    pub bias_angular: Vector3<f64>,
}

impl FingertipKinematics {
    /// All zeros, with Jacobians of `n` columns.
    pub fn zeros(n: usize) -> Self {
        Self {
            p_W: Vector3::zeros(),
            v_W: Vector3::zeros(),
            omega_W: Vector3::zeros(),
            jacobian_linear: Matrix3xX::zeros(n),
            jacobian_angular: Matrix3xX::zeros(n),
            bias_linear: Vector3::zeros(),
            bias_angular: Vector3::zeros(),
        }
    }
}

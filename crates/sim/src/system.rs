//! The immutable description of the physical system: robot, fingertips, contact model and
//! solver settings.

use nalgebra::Vector3;
use softgrasp_contact::ContactModel;
use softgrasp_multibody::{ForwardError, FrameId, Model};

use crate::SimError;

/// Default Baumgarte-type drift gain `α` (1/s) of the constraint stabilization
/// `A v̇ = -Ȧ v - α A v`.
///
/// The rolling constraints (eq. 8) are on velocities, so only the velocity residual `A v`
/// drifts; with `α` it decays like `exp(-α t)` instead of growing. `α = 10/s` removes drift over
/// a tenth of a second yet keeps `α Δt ≪ 1` for any step that resolves the ~40 Hz contact
/// vibration (docs/model.md); exactly admissible states (`A v = 0`) do not feel it.
pub const DEFAULT_BAUMGARTE: f64 = 10.0;

/// Default pivot-ratio tolerance below which a Cholesky factor of the KKT system counts as
/// singular.
pub const DEFAULT_PIVOT_TOLERANCE: f64 = 1e-14;

/// Where finger `i`'s hemisphere centre `x_0i` sits: a point fixed on a robot frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Finger {
    /// The frame (URDF link) carrying the fingertip.
    pub frame: FrameId,
    /// Hemisphere centre in that frame.
    pub p_FC_F: Vector3<f64>,
}

/// An external wrench on the object's centre of mass, world frame, acting on
/// `start ≤ t < start + duration`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disturbance {
    /// s.
    pub start: f64,
    /// s, `> 0`.
    pub duration: f64,
    /// N, world.
    pub force_W: Vector3<f64>,
    /// N·m, world.
    pub torque_W: Vector3<f64>,
}

/// A camera-like attitude sensor: the controller sees `R_measured`, not `R` (docs/model.md
/// §12).
///
/// Samples are taken every `1/rate` seconds from the start, each `exp(σ n) R(t_k)` with
/// `n ~ N(0, I₃)` from a ChaCha stream seeded by `seed`, delivered `latency` seconds later and
/// held until the next delivery; before the first delivery the controller sees the start
/// attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSettings {
    /// Samples per second, Hz, `> 0`.
    pub rate: f64,
    /// Delay from a sample to its delivery, s, `≥ 0`.
    pub latency: f64,
    /// `σ`, rad, `≥ 0`: the standard deviation of each component of the rotation vector of the
    /// error.
    pub noise: f64,
    /// Seed of the noise.
    pub seed: u64,
}

/// Everything physical that does not change during a run: robot, fingertips, contact model and
/// solver settings. The controller is separate (any [`softgrasp_control::Controller`]); pair
/// the system with a [`crate::Workspace`] made from it, or let a [`crate::Simulator`] hold all
/// of them.
#[derive(Debug, Clone)]
pub struct System {
    model: Model,
    fingers: Vec<Finger>,
    contact: ContactModel,
    gravity: Vector3<f64>,
    baumgarte: f64,
    face_margin: f64,
    pivot_tolerance: f64,
    compensated_object_mass: Option<f64>,
    friction: Option<Vec<f64>>,
    sensor: Option<SensorSettings>,
    disturbances: Vec<Disturbance>,
}

impl System {
    /// A system with gravity off (as in the paper), [`DEFAULT_BAUMGARTE`], a zero face margin
    /// (the contact point may reach the face edges) and [`DEFAULT_PIVOT_TOLERANCE`].
    ///
    /// Errors: a robot with a joint that moves no mass, a finger count that differs from the
    /// contact model's, or a finger frame the robot does not have.
    pub fn new(
        model: Model,
        fingers: Vec<Finger>,
        contact: ContactModel,
    ) -> Result<Self, SimError> {
        if let Err(ForwardError::MasslessJoint { joint }) = model.check_invertible_mass_matrix() {
            return Err(SimError::MasslessJoint { joint });
        }
        if fingers.len() != contact.n_fingers() {
            return Err(SimError::DimensionMismatch {
                what: "fingers",
                expected: contact.n_fingers(),
                found: fingers.len(),
            });
        }
        for (i, f) in fingers.iter().enumerate() {
            if f.frame.0 >= model.frames.len() {
                return Err(SimError::NoSuchFrame { finger: i, name: format!("#{}", f.frame.0) });
            }
        }
        Ok(Self {
            model,
            fingers,
            contact,
            gravity: Vector3::zeros(),
            baumgarte: DEFAULT_BAUMGARTE,
            face_margin: 0.0,
            pivot_tolerance: DEFAULT_PIVOT_TOLERANCE,
            compensated_object_mass: None,
            friction: None,
            sensor: None,
            disturbances: Vec::new(),
        })
    }

    /// Fingers whose hemisphere centres are the origins of the named links.
    pub fn finger_frames(model: &Model, links: &[&str]) -> Result<Vec<Finger>, SimError> {
        links
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let frame = model
                    .frame_id(name)
                    .ok_or_else(|| SimError::NoSuchFrame { finger: i, name: (*name).to_owned() })?;
                Ok(Finger { frame, p_FC_F: Vector3::zeros() })
            })
            .collect()
    }

    /// With gravity `g` (world frame, finite) acting on robot and object.
    pub fn with_gravity(mut self, g: Vector3<f64>) -> Result<Self, SimError> {
        if let Some(&value) = g.iter().find(|x| !x.is_finite()) {
            return Err(SimError::InvalidParameter { name: "gravity", value, expected: "finite" });
        }
        self.gravity = g;
        Ok(self)
    }

    /// With drift gain `α ≥ 0` (1/s) in `A v̇ = -Ȧ v - α A v`.
    pub fn with_baumgarte(mut self, alpha: f64) -> Result<Self, SimError> {
        if !(alpha.is_finite() && alpha >= 0.0) {
            return Err(SimError::InvalidParameter {
                name: "Baumgarte gain",
                value: alpha,
                expected: "finite, >= 0",
            });
        }
        self.baumgarte = alpha;
        Ok(self)
    }

    /// With the smallest distance (m) a contact point must keep from its face's edges; a
    /// negative margin tolerates points just outside.
    pub fn with_face_margin(mut self, margin: f64) -> Result<Self, SimError> {
        if !margin.is_finite() {
            return Err(SimError::InvalidParameter {
                name: "face margin",
                value: margin,
                expected: "finite",
            });
        }
        self.face_margin = margin;
        Ok(self)
    }

    /// With the pivot-ratio tolerance `min L_ii² / max L_ii²` below which a KKT factor counts as
    /// singular (in `[0, 1]`; 0 accepts any positive definite factor).
    pub fn with_pivot_tolerance(mut self, tol: f64) -> Result<Self, SimError> {
        if !(0.0..=1.0).contains(&tol) {
            return Err(SimError::InvalidParameter {
                name: "pivot tolerance",
                value: tol,
                expected: "in [0, 1]",
            });
        }
        self.pivot_tolerance = tol;
        Ok(self)
    }

    /// With gravity compensation added to the controller's torques: the robot's own `g(q)`
    /// and the weight of an object of mass `object_mass` (kg, finite, `≥ 0`: an estimate, maybe
    /// wrong) shared equally by the fingers, `u_g = g(q) - (m̂/N) Σ_i J_0iᵀ g` (docs/model.md
    /// §12).
    pub fn with_gravity_compensation(mut self, object_mass: f64) -> Result<Self, SimError> {
        if !(object_mass.is_finite() && object_mass >= 0.0) {
            let (name, expected) = ("compensated object mass", "finite, >= 0");
            return Err(SimError::InvalidParameter { name, value: object_mass, expected });
        }
        self.compensated_object_mass = Some(object_mass);
        Ok(self)
    }

    /// With a Coulomb friction coefficient `μ_i` per finger (finite, `≥ 0`), for the slip
    /// margins `μ_i f_i - |(λ_iX, λ_iZ)|` of the diagnostics. The contacts still roll without
    /// slipping: the margin says whether friction could hold them.
    pub fn with_friction(mut self, mu: Vec<f64>) -> Result<Self, SimError> {
        if mu.len() != self.n_fingers() {
            let (expected, found) = (self.n_fingers(), mu.len());
            return Err(SimError::DimensionMismatch {
                what: "friction coefficients",
                expected,
                found,
            });
        }
        if let Some(&value) = mu.iter().find(|m| !(m.is_finite() && **m >= 0.0)) {
            let (name, expected) = ("friction coefficient", "finite, >= 0");
            return Err(SimError::InvalidParameter { name, value, expected });
        }
        self.friction = Some(mu);
        Ok(self)
    }

    /// With the controller seeing the attitude through `sensor` instead of exactly.
    pub fn with_sensor(mut self, sensor: SensorSettings) -> Result<Self, SimError> {
        let checks = [
            ("sensor rate", sensor.rate, sensor.rate > 0.0, "finite, > 0"),
            ("sensor latency", sensor.latency, sensor.latency >= 0.0, "finite, >= 0"),
            ("sensor noise", sensor.noise, sensor.noise >= 0.0, "finite, >= 0"),
        ];
        for (name, value, ok, expected) in checks {
            if !(value.is_finite() && ok) {
                return Err(SimError::InvalidParameter { name, value, expected });
            }
        }
        self.sensor = Some(sensor);
        Ok(self)
    }

    /// Without an attitude sensor: the controller sees the attitude exactly.
    pub fn without_sensor(mut self) -> Self {
        self.sensor = None;
        self
    }

    /// Without friction coefficients: no slip margins (the dynamics never read them).
    pub fn without_friction(mut self) -> Self {
        self.friction = None;
        self
    }

    /// With external wrench pulses on the object (start finite, duration finite and `> 0`,
    /// force and torque finite).
    pub fn with_disturbances(mut self, pulses: Vec<Disturbance>) -> Result<Self, SimError> {
        for d in &pulses {
            let finite = d.force_W.iter().chain(d.torque_W.iter()).chain([&d.start]);
            if let Some(&value) = finite.into_iter().find(|x| !x.is_finite()) {
                let (name, expected) = ("disturbance", "finite");
                return Err(SimError::InvalidParameter { name, value, expected });
            }
            if !(d.duration.is_finite() && d.duration > 0.0) {
                let (name, expected) = ("disturbance duration", "finite, > 0");
                return Err(SimError::InvalidParameter { name, value: d.duration, expected });
            }
        }
        self.disturbances = pulses;
        Ok(self)
    }

    /// The object mass the gravity compensation assumes, if it is on.
    pub fn compensated_object_mass(&self) -> Option<f64> {
        self.compensated_object_mass
    }

    /// The friction coefficients, if given.
    pub fn friction(&self) -> Option<&[f64]> {
        self.friction.as_deref()
    }

    /// The attitude sensor, if the controller does not see the attitude exactly.
    pub fn sensor(&self) -> Option<&SensorSettings> {
        self.sensor.as_ref()
    }

    /// The wrench pulses on the object.
    pub fn disturbances(&self) -> &[Disturbance] {
        &self.disturbances
    }

    /// The sum of the pulses acting at `t`: `(force, torque)`, world.
    pub fn disturbance_at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        self.disturbances
            .iter()
            .filter(|d| d.start <= t && t < d.start + d.duration)
            .fold((Vector3::zeros(), Vector3::zeros()), |(f, n), d| (f + d.force_W, n + d.torque_W))
    }

    /// The robot.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The fingers.
    pub fn fingers(&self) -> &[Finger] {
        &self.fingers
    }

    /// The contact model (object and fingertips).
    pub fn contact(&self) -> &ContactModel {
        &self.contact
    }

    /// Gravity, world frame.
    pub fn gravity(&self) -> &Vector3<f64> {
        &self.gravity
    }

    /// The drift gain `α`.
    pub fn baumgarte(&self) -> f64 {
        self.baumgarte
    }

    /// The face-edge margin of the contact check.
    pub fn face_margin(&self) -> f64 {
        self.face_margin
    }

    /// The pivot-ratio tolerance of the KKT factorizations.
    pub fn pivot_tolerance(&self) -> f64 {
        self.pivot_tolerance
    }

    /// Number of robot joint coordinates `n` (the robot model's `nv`).
    pub fn n_joints(&self) -> usize {
        self.model.nv()
    }

    /// Number of fingers `N`.
    pub fn n_fingers(&self) -> usize {
        self.fingers.len()
    }

    /// Number of generalized velocities of robot and object, `v = (q̇, ẋ, ω)`: `n + 6`.
    pub fn n_generalized(&self) -> usize {
        self.model.nv() + 6
    }
}

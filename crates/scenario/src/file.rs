//! The scenario file as written: TOML, every table closed to unknown fields.

use crate::exact::exact;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// A short name (default: the file stem).
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    pub robot: RobotSpec,
    pub object: ObjectSpec,
    /// One entry per finger, in the controller's finger order.
    pub fingers: Vec<FingerSpec>,
    pub control: ControlSpec,
    #[serde(default)]
    pub initial: InitialSpec,
    pub simulation: SimulationSpec,
    /// How the controller measures the attitude (default: exactly, at once).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<SensorSpec>,
    /// External wrench pulses on the object, `[[disturbance]]` tables.
    #[serde(default, rename = "disturbance", skip_serializing_if = "Vec::is_empty")]
    pub disturbances: Vec<DisturbanceSpec>,
}

/// `[sensor]`: the attitude the controller sees is sampled at `rate`, delivered `latency` later
/// and held; each sample is off by a rotation vector of `N(0, noise² I₃)` (docs/model.md §12).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Samples per second, Hz.
    pub rate: f64,
    /// s (default 0).
    #[serde(default)]
    pub latency: f64,
    /// `σ`, rad per axis (default 0).
    #[serde(default)]
    pub noise: f64,
    /// Seed of the noise (default 0).
    #[serde(default)]
    pub seed: u64,
}

/// `[[disturbance]]`: a force and torque on the object's centre of mass, world frame, for
/// `start ≤ t < start + duration` (t of attitude control).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSpec {
    /// s.
    pub start: f64,
    /// s.
    pub duration: f64,
    /// N (default zero).
    #[serde(default, deserialize_with = "exact")]
    pub force: [f64; 3],
    /// N·m (default zero).
    #[serde(default, deserialize_with = "exact")]
    pub torque: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// The robot's URDF, relative to the scenario file.
    pub urdf: PathBuf,
    /// Gravity in the world frame, m/s² (default none, as in the paper).
    #[serde(default, deserialize_with = "exact")]
    pub gravity: [f64; 3],
}

/// A rotation: `{ axis_angle = [x, y, z] }` (rad), `{ quaternion = [w, x, y, z] }` or
/// `{ matrix = [[...], [...], [...]] }` (rows).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum AttitudeSpec {
    AxisAngle(#[serde(deserialize_with = "exact")] [f64; 3]),
    Quaternion(#[serde(deserialize_with = "exact")] [f64; 4]),
    Matrix(#[serde(deserialize_with = "exact")] [[f64; 3]; 3]),
}

impl Default for AttitudeSpec {
    fn default() -> Self {
        AttitudeSpec::AxisAngle([0.0; 3])
    }
}

/// The object's convex shape, in its frame (origin at the centre of mass).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// The paper's prism: side faces `(Y_i, θ_ti)` (m, rad; Fig. 5) and the length along `y`.
    Prism {
        #[serde(deserialize_with = "exact")]
        cross_section: Vec<[f64; 2]>,
        length: f64,
    },
    /// Faces `nᵀ p = offset` with outward normals.
    Planes {
        #[serde(deserialize_with = "exact")]
        normals: Vec<[f64; 3]>,
        offsets: Vec<f64>,
    },
    /// The convex hull of these vertices.
    Vertices {
        #[serde(deserialize_with = "exact")]
        vertices: Vec<[f64; 3]>,
    },
}

/// Rotational inertia about the centre of mass: principal moments `[a, b, c]` (diagonal in the
/// object frame) or a full symmetric matrix; absent for a uniform density.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum InertiaSpec {
    Diagonal(#[serde(deserialize_with = "exact")] [f64; 3]),
    Full(#[serde(deserialize_with = "exact")] [[f64; 3]; 3]),
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// kg.
    pub mass: f64,
    #[serde(default)]
    pub inertia: Option<InertiaSpec>,
    pub shape: ShapeSpec,
    /// Initial centre of mass, world, m.
    #[serde(deserialize_with = "exact")]
    pub position: [f64; 3],
    /// Initial attitude (world from object).
    #[serde(default)]
    pub attitude: AttitudeSpec,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FingerSpec {
    /// The URDF link whose origin is the fingertip hemisphere centre `x_0i`.
    pub link: String,
    /// Index of the face this finger presses.
    pub face: usize,
    /// Where on the face: tangential coordinates `(t_Xᵀ p, t_Zᵀ p)` of the contact point in the
    /// face's own axes (m); the face's foot point `Y n` is `(0, 0)`.
    #[serde(deserialize_with = "exact")]
    pub contact_point: [f64; 2],
    /// Initial deformation `r - Δr`, m.
    pub depth: f64,
    /// Hemisphere radius `r`, m.
    pub radius: f64,
    /// `k` of `f = k (r - Δr)²`, N/m².
    pub stiffness: f64,
    /// `c_ξ` of `ξ = c_ξ π (r² - Δr²)`, N·s/m³.
    pub damping_coefficient: f64,
    /// Twist viscosity `b` of eq. (10), N·m·s/rad (default [`softgrasp_contact::DEFAULT_TWIST_VISCOSITY`]).
    #[serde(default)]
    pub twist_viscosity: Option<f64>,
    /// Coulomb friction coefficient `μ` (every finger or none): the run records the slip margin
    /// `μ f - |(λ_X, λ_Z)|` and acts on `simulation.on_slip` when it goes negative.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TermsSpec {
    pub grasp: bool,
    pub damping: bool,
    pub attitude: bool,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSpec {
    /// `f_d`, N.
    pub desired_force: f64,
    /// Diagonal of `C`, one per joint in URDF joint order.
    pub joint_damping: Vec<f64>,
    /// `K_o`.
    pub attitude_gain: f64,
    /// `R_d`.
    pub desired_attitude: AttitudeSpec,
    /// Which terms of eqs. (16)-(18) act (default all).
    #[serde(default)]
    pub terms: Option<TermsSpec>,
    /// `R_d(t)` moving from `desired_attitude` (default: constant, as in the paper).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<TrajectorySpec>,
    /// Gravity compensation added to the paper's law (default none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_compensation: Option<GravityCompensationSpec>,
}

/// `[control.trajectory]`: `{ kind = "waypoints", waypoints = [{ t, attitude }, ...] }` (geodesics
/// at constant rate from `desired_attitude` at `t = 0`, the last one held) or
/// `{ kind = "rate", angular_velocity = [x, y, z] }` (rad/s, world).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrajectorySpec {
    Waypoints {
        waypoints: Vec<WaypointSpec>,
    },
    Rate {
        #[serde(deserialize_with = "exact")]
        angular_velocity: [f64; 3],
    },
}

/// One waypoint of a trajectory.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointSpec {
    /// s, after the previous waypoint's.
    pub t: f64,
    pub attitude: AttitudeSpec,
}

/// `[control.gravity_compensation]`: `u_g = g(q) - (m̂/N) Σ_i J_0iᵀ g` added to the law.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GravityCompensationSpec {
    /// `m̂`, the object mass the compensation assumes, kg (it may differ from `object.mass`).
    pub object_mass: f64,
}

/// What a run does when a finger's slip margin goes negative.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SlipPolicy {
    /// Note the first such event in the summary and go on.
    #[default]
    Warn,
    /// End the run with a `WouldSlip` fault.
    Stop,
}

/// How the initial state is found.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// The inverse kinematics' starting joint angles (default zeros).
    #[serde(default)]
    pub q_guess: Option<Vec<f64>>,
    /// An optional settling phase before attitude control starts.
    #[serde(default)]
    pub settle: Option<SettleSpec>,
}

/// Grasp controller alone (attitude term off), damping optionally raised, until every velocity
/// is below `velocity_tolerance` or `max_duration` has passed; that state is `t = 0`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SettleSpec {
    /// s.
    pub max_duration: f64,
    /// Multiplies `C` while settling (default 1).
    #[serde(default = "one")]
    pub damping_scale: f64,
    /// The joint damping `C` while settling, one per joint (N·m·s/rad), instead of
    /// `damping_scale` × `control.joint_damping`: a settled start that does not change when a
    /// sweep varies the run's damping.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_damping: Option<Vec<f64>>,
    /// rad/s, m/s.
    pub velocity_tolerance: f64,
    /// The settling phase's step, s, for the run's method (a Dormand-Prince run settles with
    /// RK4 at this step; default: the run's integrator).
    /// Raised damping makes settling stiffer than the run, so a step that suits the run can be
    /// unstable here (docs/performance.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<f64>,
    /// The settling phase's own integrator, written as `[simulation].integrator` (instead of
    /// `step`): e.g. the linearly implicit `rosenbrock`, stable at long steps on the stiffness
    /// that the raised damping adds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integrator: Option<IntegratorSpec>,
}

fn one() -> f64 {
    1.0
}

/// The integrator: `{ method = "rk4", step = ... }`,
/// `{ method = "rosenbrock", step = ..., jacobian_steps = ... }` or
/// `{ method = "dormand_prince", rtol = ..., atol = ... }`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(tag = "method", rename_all = "snake_case", deny_unknown_fields)]
pub enum IntegratorSpec {
    Rk4 {
        /// s.
        step: f64,
    },
    Rosenbrock {
        /// s.
        step: f64,
        /// Steps between recomputations of the Jacobian (default
        /// [`softgrasp_sim::DEFAULT_JACOBIAN_STEPS`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        jacobian_steps: Option<usize>,
    },
    DormandPrince {
        rtol: f64,
        atol: f64,
        /// Largest step, s (default 1e-2).
        #[serde(default)]
        max_step: Option<f64>,
    },
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// s.
    pub duration: f64,
    /// Rows per second in `timeseries.csv`.
    pub record_rate: f64,
    pub integrator: IntegratorSpec,
    /// Drift correction `α` of `A v̇ = -Ȧv - α A v`, 1/s (default [`softgrasp_sim::DEFAULT_BAUMGARTE`]).
    #[serde(default)]
    pub baumgarte: Option<f64>,
    /// How far inside its face polygon a contact point must stay, m (default 0).
    #[serde(default)]
    pub face_margin: Option<f64>,
    /// Most integration steps of each phase (settling, attitude control); a run that needs
    /// more is refused before it starts (default [`crate::MAX_STEPS`]).
    #[serde(default)]
    pub max_steps: Option<u64>,
    /// With friction coefficients: warn (default) or stop when a contact would slip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_slip: Option<SlipPolicy>,
}

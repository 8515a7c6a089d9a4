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
    /// Free text about the scenario (copied into `scenario.resolved.json`; the run does not use
    /// it).
    #[serde(default)]
    pub description: Option<String>,
    /// `[robot]`: the URDF and gravity.
    pub robot: RobotSpec,
    /// `[object]`: the grasped body.
    pub object: ObjectSpec,
    /// One entry per finger, in the controller's finger order.
    pub fingers: Vec<FingerSpec>,
    /// `[control]`: the paper's law and its gains.
    pub control: ControlSpec,
    /// `[initial]`: how the initial state is found (default: IK from zero joint angles, no
    /// settling).
    #[serde(default)]
    pub initial: InitialSpec,
    /// `[simulation]`: duration, record rate and integrator.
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

/// `[robot]`: the hand-arm and the gravity it moves in.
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
    /// Rotation vector (unit axis times angle), rad: `R = exp([x, y, z])`.
    AxisAngle(#[serde(deserialize_with = "exact")] [f64; 3]),
    /// Unit quaternion `[w, x, y, z]` (norm 1 to 1e-6).
    Quaternion(#[serde(deserialize_with = "exact")] [f64; 4]),
    /// Rotation matrix by rows (orthonormal with determinant 1 to 1e-9).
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
        /// Per side face `[Y_i, θ_ti]`: its distance from the centre of mass, m, and the
        /// external angle at the vertex before it, rad (Table I).
        #[serde(deserialize_with = "exact")]
        cross_section: Vec<[f64; 2]>,
        /// Length along the object's `y` axis, m.
        length: f64,
    },
    /// Faces `nᵀ p = offset` with outward normals.
    Planes {
        /// Outward normal `n` of each face, object frame (need not be unit).
        #[serde(deserialize_with = "exact")]
        normals: Vec<[f64; 3]>,
        /// `offset` of each face, `> 0` (its distance from the centre of mass, m, for a unit
        /// normal); one per normal.
        offsets: Vec<f64>,
    },
    /// The convex hull of these vertices.
    Vertices {
        /// The hull's corners, object frame, m.
        #[serde(deserialize_with = "exact")]
        vertices: Vec<[f64; 3]>,
    },
}

/// Rotational inertia about the centre of mass: principal moments `[a, b, c]` (diagonal in the
/// object frame) or a full symmetric matrix; absent for a uniform density.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum InertiaSpec {
    /// Principal moments `[a, b, c]` about the object's axes, kg·m².
    Diagonal(#[serde(deserialize_with = "exact")] [f64; 3]),
    /// The matrix by rows, object frame, kg·m².
    Full(#[serde(deserialize_with = "exact")] [[f64; 3]; 3]),
}

/// `[object]`: the grasped rigid body and its initial pose.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// kg.
    pub mass: f64,
    /// Rotational inertia about the centre of mass (default: that of a uniform density).
    #[serde(default)]
    pub inertia: Option<InertiaSpec>,
    /// `[object.shape]`: the convex shape.
    pub shape: ShapeSpec,
    /// Initial centre of mass, world, m.
    #[serde(deserialize_with = "exact")]
    pub position: [f64; 3],
    /// Initial attitude (world from object).
    #[serde(default)]
    pub attitude: AttitudeSpec,
}

/// `[[fingers]]`: one finger's fingertip link, the face it presses and where, and its soft
/// contact's parameters (Table I).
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

/// `[control.terms]`: which terms of the paper's law act.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TermsSpec {
    /// Grasping `A_s Σ_j J_0jᵀ (x_d - x_0j)` (eq. 16).
    pub grasp: bool,
    /// Damping `-C q̇` (eq. 16).
    pub damping: bool,
    /// Attitude regulation `u_o` (eq. 18).
    pub attitude: bool,
}

/// `[control]`: the paper's law (eqs. 16-19) and its gains.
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
    /// Through waypoints along geodesics at constant rate, the last one held.
    Waypoints {
        /// The waypoints, in time order.
        waypoints: Vec<WaypointSpec>,
    },
    /// A constant angular velocity: `R_d(t) = exp(t ω_d) R_d`.
    Rate {
        /// `ω_d`, rad/s, world.
        #[serde(deserialize_with = "exact")]
        angular_velocity: [f64; 3],
    },
}

/// One waypoint of a trajectory.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointSpec {
    /// Its time, s, from the start of attitude control (later than the previous waypoint's).
    pub t: f64,
    /// The desired attitude `R_d` reached at `t`.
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
    /// Classical fourth-order Runge-Kutta with a fixed step.
    Rk4 {
        /// s.
        step: f64,
    },
    /// The linearly implicit ROS34PW2 with a fixed step.
    Rosenbrock {
        /// s.
        step: f64,
        /// Steps between recomputations of the Jacobian (default
        /// softgrasp-sim's `DEFAULT_JACOBIAN_STEPS`, 25).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        jacobian_steps: Option<usize>,
    },
    /// Dormand-Prince 5(4) with error control.
    DormandPrince {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance (rad, m, rad/s, m/s alike), `> 0`.
        atol: f64,
        /// Largest step, s (default 1e-2).
        #[serde(default)]
        max_step: Option<f64>,
    },
}

/// `[simulation]`: duration, record rate, integrator and solver settings of the run.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// s.
    pub duration: f64,
    /// Rows per second in `timeseries.csv`.
    pub record_rate: f64,
    /// The run's integrator (the settling phase's too, unless `initial.settle` gives its own).
    pub integrator: IntegratorSpec,
    /// Drift correction `α` of `A v̇ = -Ȧv - α A v`, 1/s (default softgrasp-sim's `DEFAULT_BAUMGARTE`, 10).
    #[serde(default)]
    pub baumgarte: Option<f64>,
    /// How far inside its face polygon a contact point must stay, m (default 0).
    #[serde(default)]
    pub face_margin: Option<f64>,
    /// Most integration steps of each phase (settling, attitude control); a run that needs
    /// more is refused before it starts (default softgrasp-scenario's `MAX_STEPS`, 10⁷).
    #[serde(default)]
    pub max_steps: Option<u64>,
    /// With friction coefficients: warn (default) or stop when a contact would slip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_slip: Option<SlipPolicy>,
}

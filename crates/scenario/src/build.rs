//! From a scenario file to a validated closed-loop system and its initial grasp, in steps:
//! robot, object, fingers, controller, integration, initial grasp. Each step checks the values
//! only it knows about and leaves the rest to the validators of the crates it builds with
//! ([`Fingertip::validate`], [`PaperGains::validate`], the object and system constructors),
//! naming the field of the file in every error.

use crate::ScenarioError;
use crate::ik::{GraspSolution, solve_grasp};
use nalgebra::{DVector, Matrix3, Quaternion, UnitQuaternion, Vector2, Vector3};
use softgrasp_contact::{ContactError, ContactModel, Fingertip, RigidObject};
use softgrasp_control::{AttitudeTrajectory, ControlError, PaperController, PaperGains, Terms};
use softgrasp_message::{Num, one_line, quoted};
use softgrasp_multibody::{FrameId, Model};
use softgrasp_sim::{
    AdaptiveSettings, DEFAULT_JACOBIAN_STEPS, Disturbance, Integration, SensorSettings, SimError,
    State, System, Workspace,
};
use softgrasp_spatial::so3;
use softgrasp_spec::{
    AttitudeSpec, InertiaSpec, IntegratorSpec, ScenarioFile, SettleSpec, SlipPolicy, TrajectorySpec,
};
use std::path::{Path, PathBuf};

/// The largest fingertip-centre error the initial grasp may have, m.
pub const IK_TOLERANCE: f64 = 1e-9;
/// Below this ratio of its extreme singular values the stacked fingertip Jacobian is singular.
pub const SINGULAR_GRASP_RATIO: f64 = 1e-6;

/// A validated scenario, ready to run.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The scenario file, as given.
    pub path: PathBuf,
    /// `name`, or the file stem when the file gives none.
    pub name: String,
    /// Every parameter as read (defaults filled in by [`Scenario::resolved_spec`]).
    pub spec: ScenarioFile,
    /// The URDF actually loaded.
    pub urdf: PathBuf,
    /// Robot, fingertips, object and solver settings.
    pub system: System,
    /// The paper's law with the scenario's gains (eq. 19).
    pub controller: PaperController,
    /// The settling phase's controller: grasp and damping terms only, damping scaled.
    settling_controller: Option<PaperController>,
    /// The settling phase's integrator (`initial.settle.integrator` or `step`, else the run's).
    pub(crate) settling_integration: Integration,
    /// At rest at the IK solution: the state before any settling phase.
    pub initial: State,
    /// The initial grasp's inverse kinematics: joint angles, residual, conditioning.
    pub grasp: GraspSolution,
    /// The attitude-control phase's integrator (`simulation.integrator`).
    pub integration: Integration,
    /// How long attitude control runs, s (`simulation.duration`).
    pub duration: f64,
    /// Time between recorded rows, s (`1 / simulation.record_rate`).
    pub record_interval: f64,
    /// Most integration steps of each phase ([`Scenario::check_steps`]).
    pub max_steps: u64,
    /// What attitude control does when a contact would slip (with friction coefficients).
    pub on_slip: SlipPolicy,
    /// What is doubtful but allowed (a desired attitude at the attitude error's saddle), one
    /// line each.
    pub warnings: Vec<String>,
}

/// A desired attitude this close to a half turn (rad) from the initial one gets a warning.
pub const SADDLE_WARNING_RAD: f64 = 1e-6;

/// Default of `simulation.max_steps`: most integration steps of one phase of a run.
pub const MAX_STEPS: u64 = 10_000_000;

impl Scenario {
    /// Read, parse and validate a scenario file; solve the initial grasp.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let text = read_input(path)
            .map_err(|reason| ScenarioError::Read { file: path.display().to_string(), reason })?;
        Self::from_toml(&text, path)
    }

    /// Parse and validate scenario text; `path` names it in errors and anchors relative paths.
    pub fn from_toml(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        let file = path.display().to_string();
        let read = |e: toml::de::Error| ScenarioError::Syntax {
            file: file.clone(),
            reason: one_line(&e.to_string()),
        };
        check_ranges(&toml::from_str(text).map_err(read)?, &file)?;
        // From the text again, for errors that show the line.
        let spec: ScenarioFile = toml::from_str(text).map_err(read)?;
        Builder { file, dir: anchor(path) }.build(spec, path)
    }

    /// Validate a scenario given as a typed value, as [`Scenario::load`] does a file's: `path`
    /// names it in errors and anchors its relative paths (the file need not exist). Every
    /// number passes the same range check as a file's (through the spec's TOML table).
    pub fn compile(spec: &ScenarioFile, path: &Path) -> Result<Scenario, ScenarioError> {
        let table = toml::Table::try_from(spec).map_err(|e| ScenarioError::Syntax {
            file: path.display().to_string(),
            reason: one_line(&e.to_string()),
        })?;
        Self::from_table(table, path)
    }

    /// Validate a scenario given as a TOML table (a file's, changed by a sweep); `path` names
    /// it in errors and anchors relative paths.
    pub fn from_table(table: toml::Table, path: &Path) -> Result<Scenario, ScenarioError> {
        let file = path.display().to_string();
        check_ranges(&table, &file)?;
        let spec: ScenarioFile =
            toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| {
                ScenarioError::Syntax { file: file.clone(), reason: one_line(&e.to_string()) }
            })?;
        Builder { file, dir: anchor(path) }.build(spec, path)
    }

    /// The parameters with every default filled in (twist viscosities, terms, drift
    /// correction, face margin, the IK seed, the integrators' settings), as JSON.
    pub fn resolved_spec(&self) -> serde_json::Value {
        let mut spec = self.spec.clone();
        for f in &mut spec.fingers {
            f.twist_viscosity.get_or_insert(softgrasp_contact::DEFAULT_TWIST_VISCOSITY);
        }
        let t = self.controller.terms();
        spec.control.terms.get_or_insert(softgrasp_spec::TermsSpec {
            grasp: t.grasp,
            damping: t.damping,
            attitude: t.attitude,
        });
        spec.simulation.baumgarte.get_or_insert(self.system.baumgarte());
        spec.simulation.face_margin.get_or_insert(self.system.face_margin());
        spec.initial.q_guess.get_or_insert_with(|| vec![0.0; self.system.n_joints()]);
        spec.simulation.max_steps.get_or_insert(self.max_steps);
        fill_integrator_defaults(&mut spec.simulation.integrator, self.integration);
        if let Some(settle) = &mut spec.initial.settle
            && let Some(integrator) = &mut settle.integrator
        {
            fill_integrator_defaults(integrator, self.settling_integration);
        }
        serde_json::to_value(&spec).unwrap_or(serde_json::Value::Null)
    }

    /// The fewest integration steps of the longer phase of a run of `duration` s: settling
    /// (up to `initial.settle.max_duration`) or attitude control. Fixed steps, or for the
    /// adaptive method the steps its largest step and the record rate force.
    pub fn steps_needed(&self, duration: f64) -> f64 {
        let per_second = |integration: &Integration| match integration {
            Integration::DormandPrince(s) => (1.0 / s.h_max).max(1.0 / self.record_interval),
            Integration::Rk4 { step } | Integration::Rosenbrock { step, .. } => 1.0 / step,
        };
        let settle = self
            .spec
            .initial
            .settle
            .as_ref()
            .map_or(0.0, |s| s.max_duration * per_second(&self.settling_integration));
        (duration * per_second(&self.integration)).max(settle).ceil()
    }

    /// Refuses a run of `duration` s whose phases need more than [`Scenario::max_steps`] steps
    /// each, naming the numbers, before anything runs (a run also stops at the limit).
    pub fn check_steps(&self, duration: f64) -> Result<(), ScenarioError> {
        let needed = self.steps_needed(duration);
        if needed <= self.max_steps as f64 {
            return Ok(());
        }
        let longest = |integration: &Integration| match *integration {
            Integration::DormandPrince(s) => s.h_max,
            Integration::Rk4 { step } | Integration::Rosenbrock { step, .. } => step,
        };
        let step_field = match self.integration {
            Integration::DormandPrince(_) => "integrator.max_step",
            _ => "integrator.step",
        };
        let settle = self.spec.initial.settle.as_ref().map_or(0.0, |s| s.max_duration);
        let reason = format!(
            "{needed:e} integration steps needed (duration {} s, settling up to {} s at steps of {} s, {step_field} {} s, record_rate {} /s), more than max_steps = {}; shorten the run, lengthen the step or raise simulation.max_steps (--max-steps)",
            Num(duration),
            Num(settle),
            Num(longest(&self.settling_integration)),
            Num(longest(&self.integration)),
            Num(self.spec.simulation.record_rate),
            self.max_steps
        );
        Err(ScenarioError::Invalid {
            file: self.path.display().to_string(),
            field: "simulation.duration".into(),
            reason: one_line(&reason),
        })
    }

    /// The settling phase, if the scenario has one: its settings and its controller.
    pub fn settling(&self) -> Option<(&SettleSpec, &PaperController)> {
        self.spec.initial.settle.as_ref().zip(self.settling_controller.as_ref())
    }
}

/// An integrator's defaults (Rosenbrock's Jacobian interval, Dormand-Prince's largest step)
/// as built into `built`.
fn fill_integrator_defaults(spec: &mut IntegratorSpec, built: Integration) {
    match (spec, built) {
        (
            IntegratorSpec::Rosenbrock { jacobian_steps, .. },
            Integration::Rosenbrock { jacobian_steps: n, .. },
        ) => {
            jacobian_steps.get_or_insert(n);
        }
        (IntegratorSpec::DormandPrince { max_step, .. }, Integration::DormandPrince(s)) => {
            max_step.get_or_insert(s.h_max);
        }
        _ => {}
    }
}

/// The directory relative paths in the file at `path` start from: the file's own, also when
/// `path` is a symbolic link to it.
pub(crate) fn anchor(path: &Path) -> PathBuf {
    let real = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    real.parent().unwrap_or(Path::new(".")).to_path_buf()
}

/// Every number finite and within its field's bound ([`crate::FIELDS`]).
fn check_ranges(table: &toml::Table, file: &str) -> Result<(), ScenarioError> {
    crate::limits::check(table).map_err(|(field, reason)| ScenarioError::Invalid {
        file: file.to_string(),
        field,
        reason,
    })
}

/// Largest input file (scenario, sweep) read, bytes.
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// The text of an input file: a regular file of at most [`MAX_INPUT_BYTES`], in UTF-8.
pub(crate) fn read_input(path: &Path) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(format!("{} bytes, more than the {MAX_INPUT_BYTES} bytes allowed", meta.len()));
    }
    std::fs::read_to_string(path).map_err(|e| e.to_string())
}

struct Builder {
    file: String,
    dir: PathBuf,
}

/// The robot step's result.
struct Robot {
    model: Model,
    urdf: PathBuf,
    gravity: Vector3<f64>,
}

/// The fingers step's result: the contact model, each finger's frame and the IK target of its
/// hemisphere centre.
struct Fingers {
    contact: ContactModel,
    targets: Vec<(FrameId, Vector3<f64>)>,
}

impl Builder {
    /// A field's value refused.
    fn err(&self, field: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.clone(),
            field: field.into(),
            reason: one_line(&reason.into()),
        }
    }

    /// The initial grasp refused, `field` the fields to change.
    fn grasp_err(&self, field: &str, reason: impl Into<String>) -> ScenarioError {
        ScenarioError::Grasp {
            file: self.file.clone(),
            field: field.into(),
            reason: one_line(&reason.into()),
        }
    }

    fn finite3(&self, field: &str, v: [f64; 3]) -> Result<Vector3<f64>, ScenarioError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(Vector3::from(v))
        } else {
            Err(self.err(field, format!("{v:?} has a non-finite entry")))
        }
    }

    fn attitude(&self, field: &str, a: &AttitudeSpec) -> Result<Matrix3<f64>, ScenarioError> {
        match a {
            AttitudeSpec::AxisAngle(v) => Ok(so3::exp(&self.finite3(field, *v)?)),
            AttitudeSpec::Quaternion([w, x, y, z]) => {
                let q = Quaternion::new(*w, *x, *y, *z);
                let n = q.norm();
                if !n.is_finite() || (n - 1.0).abs() > 1e-6 {
                    return Err(self.err(
                        field,
                        format!("quaternion [w, x, y, z] has norm {}, not 1", Num(n)),
                    ));
                }
                Ok(so3::from_quaternion(&UnitQuaternion::from_quaternion(q)))
            }
            AttitudeSpec::Matrix(rows) => {
                let m = Matrix3::from_fn(|i, j| rows[i][j]);
                if so3::is_rotation(&m, 1e-9) {
                    Ok(m)
                } else {
                    Err(self.err(
                        field,
                        "matrix is not a rotation (orthonormal, determinant 1) to 1e-9",
                    ))
                }
            }
        }
    }

    fn build(&self, spec: ScenarioFile, path: &Path) -> Result<Scenario, ScenarioError> {
        let robot = self.robot(&spec)?;
        let p_WO = self.finite3("object.position", spec.object.position)?;
        let R_WO = self.attitude("object.attitude", &spec.object.attitude)?;
        let fingers = self.fingers(&spec, self.object(&spec)?, &robot.model, (&p_WO, &R_WO))?;
        let controller = self.controller(&spec, robot.model.nv())?;
        let controller = self.trajectory(&spec, controller)?;
        let (integration, duration, record_interval) = self.integration(&spec)?;
        self.sensor_queue(&spec, &integration)?;
        let max_steps = match spec.simulation.max_steps {
            Some(0) => return Err(self.err("simulation.max_steps", "0 must be > 0")),
            Some(n) => n,
            None => MAX_STEPS,
        };
        let settling_controller = self.settling_controller(&spec, &controller)?;
        let settling_integration = self.settling_integration(&spec, integration)?;
        // The loader's warnings (one line each, naming the URDF) come first.
        let mut warnings = robot.model.warnings.clone();
        let system = self.system(&spec, robot.model, &fingers, robot.gravity)?;
        let (grasp, initial) =
            self.initial_grasp(&spec, &system, &controller, &fingers.targets, (p_WO, R_WO))?;
        warnings.extend(self.saddle_warning(&controller, &R_WO));
        let on_slip = spec.simulation.on_slip.unwrap_or_default();
        let name = spec.name.clone().unwrap_or_else(|| {
            path.file_stem().map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned())
        });
        Ok(Scenario {
            path: path.to_path_buf(),
            name,
            spec,
            urdf: robot.urdf,
            system,
            controller,
            settling_controller,
            settling_integration,
            initial,
            grasp,
            integration,
            duration,
            record_interval,
            max_steps,
            on_slip,
            warnings,
        })
    }

    /// At a half turn from `R_d` the attitude error `Σ r_k × r_kd` vanishes (a saddle of the
    /// attitude potential): the attitude term exerts no torque there.
    fn saddle_warning(&self, controller: &PaperController, R_WO: &Matrix3<f64>) -> Option<String> {
        if !controller.terms().attitude {
            return None;
        }
        let angle = so3::log(&(R_WO * controller.gains().R_d.transpose())).norm();
        (std::f64::consts::PI - angle < SADDLE_WARNING_RAD).then(|| {
            format!(
                "{}: control.desired_attitude: {} rad from the initial attitude, within {SADDLE_WARNING_RAD:e} of π, where the attitude error has a saddle (it vanishes): the attitude term may never turn the object",
                self.file,
                Num(angle)
            )
        })
    }

    /// `[robot]`: the URDF (with at least one moving joint) and gravity.
    fn robot(&self, spec: &ScenarioFile) -> Result<Robot, ScenarioError> {
        let urdf = self.dir.join(&spec.robot.urdf);
        let model =
            Model::from_urdf_file(&urdf).map_err(|e| self.err("robot.urdf", e.to_string()))?;
        if model.nv() == 0 {
            return Err(self.err("robot.urdf", format!("{} has no moving joints", urdf.display())));
        }
        let gravity = self.finite3("robot.gravity", spec.robot.gravity)?;
        Ok(Robot { model, urdf, gravity })
    }

    /// `[object]`: shape, mass and inertia.
    fn object(&self, spec: &ScenarioFile) -> Result<RigidObject, ScenarioError> {
        let o = &spec.object;
        let shape = o.shape.polyhedron().map_err(|(field, reason)| self.err(field, reason))?;
        let mass = o.mass;
        match &o.inertia {
            None => RigidObject::with_uniform_density(shape, mass),
            Some(InertiaSpec::Diagonal(d)) => {
                RigidObject::with_inertia(shape, mass, Matrix3::from_diagonal(&Vector3::from(*d)))
            }
            Some(InertiaSpec::Full(rows)) => {
                RigidObject::with_inertia(shape, mass, Matrix3::from_fn(|i, j| rows[i][j]))
            }
        }
        .map_err(|e| match e {
            ContactError::InvalidParameter { name: "object mass", .. } => {
                self.err("object.mass", format!("{} must be a finite number > 0", Num(mass)))
            }
            e => self.err("object.inertia", e.to_string()),
        })
    }

    /// `[[fingers]]`: each fingertip's law (checked by [`Fingertip::validate`]), its frame,
    /// face and contact point, and the IK target of its hemisphere centre.
    fn fingers(
        &self,
        spec: &ScenarioFile,
        object: RigidObject,
        model: &Model,
        (p_WO, R_WO): (&Vector3<f64>, &Matrix3<f64>),
    ) -> Result<Fingers, ScenarioError> {
        if spec.fingers.is_empty() {
            return Err(self.err("fingers", "no [[fingers]] given"));
        }
        let mut fingertips = Vec::new();
        let mut targets = Vec::new();
        for (i, f) in spec.fingers.iter().enumerate() {
            let field = |name: &str| format!("fingers[{i}].{name}");
            if let Some(j) = spec.fingers[..i].iter().position(|g| g.link == f.link) {
                let reason = format!("{} already carries fingers[{j}]", quoted(&f.link));
                return Err(self.err(field("link"), reason));
            }
            let frame = model.frame_id(&f.link).ok_or_else(|| {
                self.err(field("link"), format!("the robot has no link {}", quoted(&f.link)))
            })?;
            let faces = object.shape().faces();
            let face = faces.get(f.face).ok_or_else(|| {
                let reason = format!(
                    "{} is not a face index (the object has {} faces)",
                    f.face,
                    faces.len()
                );
                self.err(field("face"), reason)
            })?;
            let tip = Fingertip {
                radius: f.radius,
                stiffness: f.stiffness,
                damping_coefficient: f.damping_coefficient,
                twist_viscosity: f
                    .twist_viscosity
                    .unwrap_or(softgrasp_contact::DEFAULT_TWIST_VISCOSITY),
                face: f.face,
            };
            tip.validate().map_err(|e| match e {
                ContactError::InvalidParameter { name, value, expected } => self
                    .err(field(name), format!("{} must be a finite number {expected}", Num(value))),
                e => self.err(format!("fingers[{i}]"), e.to_string()),
            })?;
            let depth = f.depth;
            if depth >= tip.radius {
                let reason =
                    format!("{} m must be below the radius {} m", Num(depth), Num(tip.radius));
                return Err(self.err(field("depth"), reason));
            }
            let [cx, cz] = f.contact_point;
            if !(cx.is_finite()
                && cz.is_finite()
                && face.polygon().contains(&Vector2::new(cx, cz), 0.0))
            {
                let reason = format!("{:?} is not inside face {}", f.contact_point, f.face);
                return Err(self.err(field("contact_point"), reason));
            }
            // Face point Y n + X t_X + Z t_Z, then out along the normal by r - depth.
            let p_O = face.normal_O() * (face.offset() + tip.radius - depth)
                + face.tangent_x_O() * cx
                + face.tangent_z_O() * cz;
            targets.push((frame, p_WO + R_WO * p_O));
            fingertips.push(tip);
        }
        // Two fingertip spheres may touch the object, not each other.
        for j in 0..targets.len() {
            for i in 0..j {
                let gap = (targets[j].1 - targets[i].1).norm();
                let reach = fingertips[i].radius + fingertips[j].radius;
                if gap < reach {
                    let reason = format!(
                        "its fingertip sphere overlaps that of fingers[{i}] ({} and {}): centres {} m apart, radii sum to {} m; move the contact points apart or use smaller radii",
                        quoted(&spec.fingers[j].link),
                        quoted(&spec.fingers[i].link),
                        Num(gap),
                        Num(reach)
                    );
                    return Err(self.err(format!("fingers[{j}]"), reason));
                }
            }
        }
        let contact = ContactModel::new(object, fingertips)
            .map_err(|e| self.err("fingers", e.to_string()))?;
        Ok(Fingers { contact, targets })
    }

    /// `[control]`: the paper's gains (checked by [`PaperGains::validate`]) and terms.
    fn controller(&self, spec: &ScenarioFile, n: usize) -> Result<PaperController, ScenarioError> {
        let c = &spec.control;
        if c.joint_damping.len() != n {
            return Err(self.err(
                "control.joint_damping",
                format!("{} values given, the robot has {n} joints", c.joint_damping.len()),
            ));
        }
        // A grasp without force cannot hold the object (the gains alone allow f_d = 0).
        let gains = PaperGains {
            desired_force: c.desired_force,
            fingertip_radii: spec.fingers.iter().map(|f| f.radius).collect(),
            joint_damping: c.joint_damping.clone(),
            attitude_gain: c.attitude_gain,
            R_d: self.attitude("control.desired_attitude", &c.desired_attitude)?,
        };
        let terms = c.terms.map_or(Terms::ALL, |t| Terms {
            grasp: t.grasp,
            damping: t.damping,
            attitude: t.attitude,
        });
        PaperController::new(gains, terms).map_err(|e| match e {
            ControlError::InvalidGain { name, index, value, expected } => {
                let field = match (name, index) {
                    ("fingertip_radii", Some(i)) => format!("fingers[{i}].radius"),
                    (name, Some(i)) => format!("control.{name}[{i}]"),
                    (name, None) => format!("control.{name}"),
                };
                self.err(field, format!("{} must be {expected}", Num(value)))
            }
            e => self.err("control", e.to_string()),
        })
    }

    /// `[control.trajectory]`: `R_d(t)`, checked by [`AttitudeTrajectory::validate`].
    fn trajectory(
        &self,
        spec: &ScenarioFile,
        controller: PaperController,
    ) -> Result<PaperController, ScenarioError> {
        let field = "control.trajectory";
        let trajectory = match &spec.control.trajectory {
            None => return Ok(controller),
            Some(TrajectorySpec::Rate { angular_velocity }) => AttitudeTrajectory::Rate(
                self.finite3(&format!("{field}.angular_velocity"), *angular_velocity)?,
            ),
            Some(TrajectorySpec::Waypoints { waypoints }) => {
                if waypoints.is_empty() {
                    return Err(self.err(format!("{field}.waypoints"), "is empty"));
                }
                let points = waypoints.iter().enumerate().map(|(k, w)| {
                    let attitude = format!("{field}.waypoints[{k}].attitude");
                    Ok((w.t, self.attitude(&attitude, &w.attitude)?))
                });
                AttitudeTrajectory::Waypoints(points.collect::<Result<_, ScenarioError>>()?)
            }
        };
        controller.with_trajectory(trajectory).map_err(|e| match e {
            ControlError::InvalidGain { name, index, value, expected } => {
                let at = |what| format!("{field}.waypoints[{}].{what}", index.unwrap_or(0));
                let path = match name {
                    "waypoint_time" => at("t"),
                    "waypoint_turn" => at("attitude"),
                    name => format!("{field}.{name}"),
                };
                self.err(path, format!("{} must be {expected}", Num(value)))
            }
            e => self.err(field, e.to_string()),
        })
    }

    /// `[initial.settle]`'s integrator: its own, the run's method at its `step`, or the run's.
    fn settling_integration(
        &self,
        spec: &ScenarioFile,
        run: Integration,
    ) -> Result<Integration, ScenarioError> {
        let Some(settle) = &spec.initial.settle else { return Ok(run) };
        match (&settle.integrator, settle.step) {
            (Some(_), Some(_)) => Err(self.err(
                "initial.settle.step",
                "give the settling phase either a step or an integrator, not both",
            )),
            (Some(integrator), None) => {
                self.integrator("initial.settle.integrator", integrator, None)
            }
            (None, Some(step)) => Ok(run.at_step(step)),
            (None, None) => Ok(run),
        }
    }

    /// `[initial.settle]`: the settling phase's controller, the grasp and damping terms of
    /// `controller` with the damping scaled.
    fn settling_controller(
        &self,
        spec: &ScenarioFile,
        controller: &PaperController,
    ) -> Result<Option<PaperController>, ScenarioError> {
        let Some(settle) = &spec.initial.settle else { return Ok(None) };
        let scale = settle.damping_scale;
        let mut gains = controller.gains().clone();
        let field = match &settle.joint_damping {
            None => {
                gains.joint_damping.iter_mut().for_each(|c| *c *= scale);
                "initial.settle.damping_scale"
            }
            Some(_) if scale != 1.0 => {
                let reason = "give damping_scale or joint_damping, not both";
                return Err(self.err("initial.settle.joint_damping", reason));
            }
            Some(c) if c.len() != gains.joint_damping.len() => {
                let (given, n) = (c.len(), gains.joint_damping.len());
                let reason = format!("{given} values given, the robot has {n} joints");
                return Err(self.err("initial.settle.joint_damping", reason));
            }
            Some(c) => {
                gains.joint_damping.clone_from(c);
                "initial.settle.joint_damping"
            }
        };
        // Without the attitude term its gain and desired attitude act on nothing: neutral
        // values, so that runs differing only in them share one settling phase (a sweep's
        // `SettlingProblem`).
        let terms = Terms { attitude: false, ..controller.terms() };
        (gains.attitude_gain, gains.R_d) = (0.0, Matrix3::identity());
        PaperController::new(gains, terms).map(Some).map_err(|e| match e {
            ControlError::InvalidGain { index: Some(i), value, expected, .. } => {
                self.err(format!("{field}[{i}]"), format!("{} must be {expected}", Num(value)))
            }
            e => self.err(field, e.to_string()),
        })
    }

    /// `[simulation]`: integrator, duration, record rate.
    fn integration(&self, spec: &ScenarioFile) -> Result<(Integration, f64, f64), ScenarioError> {
        let s = &spec.simulation;
        let duration = s.duration;
        let record_interval = 1.0 / s.record_rate;
        if !record_interval.is_finite() {
            let reason = format!(
                "{} is too small: 1 / record_rate is not a finite number of seconds",
                Num(s.record_rate)
            );
            return Err(self.err("simulation.record_rate", reason));
        }
        let integration =
            self.integrator("simulation.integrator", &s.integrator, Some(record_interval))?;
        Ok((integration, duration, record_interval))
    }

    /// The integrator at `field`; a fixed step must divide `record_interval` if given.
    fn integrator(
        &self,
        field: &str,
        spec: &IntegratorSpec,
        record_interval: Option<f64>,
    ) -> Result<Integration, ScenarioError> {
        let fixed_step = |step: f64| -> Result<f64, ScenarioError> {
            let Some(record_interval) = record_interval else { return Ok(step) };
            let ratio = record_interval / step;
            if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 * ratio {
                return Err(self.err(
                    "simulation.record_rate",
                    format!("1 / record_rate = {record_interval:e} s must be a whole number of steps of {step:e} s"),
                ));
            }
            Ok(step)
        };
        Ok(match *spec {
            IntegratorSpec::Rk4 { step } => Integration::Rk4 { step: fixed_step(step)? },
            IntegratorSpec::Rosenbrock { step, jacobian_steps } => {
                let jacobian_steps = jacobian_steps.unwrap_or(DEFAULT_JACOBIAN_STEPS);
                if jacobian_steps == 0 {
                    let reason = "must be at least 1 (steps between Jacobians)";
                    return Err(self.err(format!("{field}.jacobian_steps"), reason));
                }
                Integration::Rosenbrock { step: fixed_step(step)?, jacobian_steps }
            }
            IntegratorSpec::DormandPrince { rtol, atol, max_step } => {
                Integration::DormandPrince(AdaptiveSettings {
                    rtol,
                    // 0 would make the error of a zero state component 0/0.
                    atol,
                    h_max: max_step.unwrap_or(1e-2),
                    ..AdaptiveSettings::default()
                })
            }
        })
    }

    /// The system from the robot and the fingers, with the solver settings.
    fn system(
        &self,
        spec: &ScenarioFile,
        model: Model,
        fingers: &Fingers,
        gravity: Vector3<f64>,
    ) -> Result<System, ScenarioError> {
        let links: Vec<&str> = spec.fingers.iter().map(|f| f.link.as_str()).collect();
        let at = |field: &'static str| move |e: SimError| self.err(field, e.to_string());
        let frames = System::finger_frames(&model, &links).map_err(at("fingers"))?;
        // A joint that moves no mass is the robot's fault, the rest the fingers'.
        let mut system = System::new(model, frames, fingers.contact.clone())
            .map_err(|e| match e {
                SimError::MasslessJoint { .. } => {
                    let urdf = self.dir.join(&spec.robot.urdf);
                    self.err("robot.urdf", format!("{}: {e}", urdf.display()))
                }
                e => at("fingers")(e),
            })?
            .with_gravity(gravity)
            .map_err(at("robot.gravity"))?;
        if let Some(alpha) = spec.simulation.baumgarte {
            system = system.with_baumgarte(alpha).map_err(at("simulation.baumgarte"))?;
        }
        if let Some(margin) = spec.simulation.face_margin {
            system = system.with_face_margin(margin).map_err(at("simulation.face_margin"))?;
        }
        if let Some(comp) = &spec.control.gravity_compensation {
            let field = "control.gravity_compensation.object_mass";
            let mass = comp.object_mass;
            system = system.with_gravity_compensation(mass).map_err(at(field))?;
        }
        if let Some(mu) = self.friction(spec)? {
            system = system.with_friction(mu).map_err(at("fingers"))?;
        } else if spec.simulation.on_slip.is_some() {
            return Err(self.err(
                "simulation.on_slip",
                "needs a friction coefficient on every finger (fingers[i].friction)",
            ));
        }
        if let Some(sensor) = &spec.sensor {
            let settings = SensorSettings {
                rate: sensor.rate,
                latency: sensor.latency,
                noise: sensor.noise,
                seed: sensor.seed,
            };
            system = system.with_sensor(settings).map_err(at("sensor"))?;
        }
        let mut pulses = Vec::with_capacity(spec.disturbances.len());
        for (k, d) in spec.disturbances.iter().enumerate() {
            let field = |name: &str| format!("disturbance[{k}].{name}");
            pulses.push(Disturbance {
                start: d.start,
                duration: d.duration,
                force_W: self.finite3(&field("force"), d.force)?,
                torque_W: self.finite3(&field("torque"), d.torque)?,
            });
        }
        system.with_disturbances(pulses).map_err(at("disturbance"))
    }

    /// `[sensor]`: its samples in flight over the longest step, `(latency + step) × rate`, are
    /// preallocated, so at most [`softgrasp_sim::MAX_SAMPLES_IN_FLIGHT`].
    fn sensor_queue(
        &self,
        spec: &ScenarioFile,
        integration: &Integration,
    ) -> Result<(), ScenarioError> {
        let Some(sensor) = &spec.sensor else { return Ok(()) };
        let in_flight = (sensor.latency + integration.longest_step()) * sensor.rate;
        if in_flight <= softgrasp_sim::MAX_SAMPLES_IN_FLIGHT {
            return Ok(());
        }
        Err(self.err(
            "sensor.rate",
            format!(
                "(latency + longest integration step) × rate = {} samples in flight, more than {:e}",
                Num(in_flight),
                softgrasp_sim::MAX_SAMPLES_IN_FLIGHT
            ),
        ))
    }

    /// `fingers[i].friction`: every finger's coefficient (finite, `≥ 0`) or none.
    fn friction(&self, spec: &ScenarioFile) -> Result<Option<Vec<f64>>, ScenarioError> {
        let given: Vec<Option<f64>> = spec.fingers.iter().map(|f| f.friction).collect();
        if given.iter().all(Option::is_none) {
            return Ok(None);
        }
        let mut mu = Vec::with_capacity(given.len());
        for (i, m) in given.iter().enumerate() {
            let field = format!("fingers[{i}].friction");
            let Some(m) = m else {
                return Err(
                    self.err(field, "missing: give every finger a friction coefficient, or none")
                );
            };
            mu.push(*m);
        }
        Ok(Some(mu))
    }

    /// `[initial]`: the grasp by IK, refused unless exact and regular, and the closed loop
    /// solvable there (contacts on their faces, KKT regular).
    fn initial_grasp(
        &self,
        spec: &ScenarioFile,
        system: &System,
        controller: &PaperController,
        targets: &[(FrameId, Vector3<f64>)],
        (p_WO, R_WO): (Vector3<f64>, Matrix3<f64>),
    ) -> Result<(GraspSolution, State), ScenarioError> {
        let n = system.n_joints();
        let q_guess = match &spec.initial.q_guess {
            Some(q) if q.len() != n => {
                return Err(self.err(
                    "initial.q_guess",
                    format!("{} values given, the robot has {n} joints", q.len()),
                ));
            }
            Some(q) if q.iter().any(|x| !x.is_finite()) => {
                return Err(self.err("initial.q_guess", "has a non-finite entry"));
            }
            Some(q) => DVector::from_column_slice(q),
            None => DVector::zeros(n),
        };
        let grasp = solve_grasp(system.model(), targets, &q_guess, 500, 1e-13)
            .map_err(|e| self.grasp_err("initial.q_guess", e.to_string()))?;
        if grasp.residual >= IK_TOLERANCE {
            return Err(self.grasp_err(
                "fingers",
                format!(
                    "the initial grasp is unreachable: after {} IK iterations a fingertip centre is {:.3e} m from its target (needs < {IK_TOLERANCE:e}); move the object or the contact points, or give initial.q_guess",
                    grasp.iterations, grasp.residual
                ),
            ));
        }
        let (s_min, s_max) = grasp.jacobian_singular_values;
        if s_min < SINGULAR_GRASP_RATIO * s_max {
            return Err(self.grasp_err(
                "fingers",
                format!("the initial grasp is singular: the fingertip Jacobian's singular values span {s_min:.3e} to {s_max:.3e}"),
            ));
        }
        let initial = State::at_rest(grasp.q.clone(), p_WO, R_WO);
        let mut ws = Workspace::new(system);
        softgrasp_sim::evaluate(system, &mut ws, &mut controller.clone(), &initial, 0.0)
            .map_err(|e| self.grasp_err("initial state", e.to_string()))?;
        Ok((grasp, initial))
    }
}

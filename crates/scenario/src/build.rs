//! From a scenario file to a validated closed-loop system and its initial grasp.

use crate::ScenarioError;
use crate::error::one_line;
use crate::file::{AttitudeSpec, InertiaSpec, IntegratorSpec, ScenarioFile, SettleSpec, ShapeSpec};
use crate::ik::{GraspSolution, solve_grasp};
use contact::{ContactModel, Fingertip, Polyhedron, RigidObject};
use control::{PaperController, PaperGains, Terms};
use multibody::Model;
use nalgebra::{DVector, Matrix3, Quaternion, UnitQuaternion, Vector3};
use sim::{AdaptiveSettings, State, System, Workspace};
use spatial::so3;
use std::path::{Path, PathBuf};

/// The largest fingertip-centre error the initial grasp may have, m.
pub const IK_TOLERANCE: f64 = 1e-9;
/// Below this ratio of its extreme singular values the stacked fingertip Jacobian is singular.
pub const SINGULAR_GRASP_RATIO: f64 = 1e-6;

/// How time advances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integration {
    /// Fixed-step RK4 with this step, s.
    Rk4 { step: f64 },
    /// Dormand-Prince 5(4) with error control.
    Adaptive(AdaptiveSettings),
}

/// A validated scenario, ready to run.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The scenario file, as given.
    pub path: PathBuf,
    pub name: String,
    /// Every parameter as read (defaults filled in by [`Scenario::resolved_spec`]).
    pub spec: ScenarioFile,
    /// The URDF actually loaded.
    pub urdf: PathBuf,
    /// The closed loop with the full controller (eq. 19).
    pub system: System,
    /// At rest at the IK solution: the state before any settling phase.
    pub initial: State,
    pub grasp: GraspSolution,
    pub integration: Integration,
    pub duration: f64,
    pub record_interval: f64,
}

impl Scenario {
    /// Read, parse and validate a scenario file; solve the initial grasp.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Read {
            file: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_toml(&text, path)
    }

    /// Parse and validate scenario text; `path` names it in errors and anchors relative paths.
    pub fn from_toml(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        let file = path.display().to_string();
        let spec: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Read {
            file: file.clone(),
            reason: one_line(&e.to_string()),
        })?;
        Builder { file, dir: path.parent().unwrap_or(Path::new(".")).to_path_buf() }
            .build(spec, path)
    }

    /// The parameters with every default filled in (twist viscosities, terms, drift
    /// correction, face margin, the IK seed), as JSON.
    pub fn resolved_spec(&self) -> serde_json::Value {
        let mut spec = self.spec.clone();
        for f in &mut spec.fingers {
            f.twist_viscosity.get_or_insert(contact::DEFAULT_TWIST_VISCOSITY);
        }
        let t = self.system.controller().terms();
        spec.control.terms.get_or_insert(crate::file::TermsSpec {
            grasp: t.grasp,
            damping: t.damping,
            attitude: t.attitude,
        });
        spec.simulation.baumgarte.get_or_insert(self.system.baumgarte());
        spec.simulation.face_margin.get_or_insert(self.system.face_margin());
        spec.initial.q_guess.get_or_insert_with(|| vec![0.0; self.system.n_joints()]);
        serde_json::to_value(&spec).unwrap_or(serde_json::Value::Null)
    }

    /// The settling phase, if the scenario has one.
    pub fn settle(&self) -> Option<&SettleSpec> {
        self.spec.initial.settle.as_ref()
    }

    /// The controller for the settling phase: grasp and damping terms only, damping scaled.
    pub fn settling_controller(
        &self,
        settle: &SettleSpec,
    ) -> Result<PaperController, ScenarioError> {
        let mut gains = self.system.controller().gains().clone();
        gains.joint_damping.iter_mut().for_each(|c| *c *= settle.damping_scale);
        let terms = Terms { attitude: false, ..self.system.controller().terms() };
        PaperController::new(gains, terms).map_err(|e| ScenarioError::Invalid {
            file: self.path.display().to_string(),
            field: "initial.settle".into(),
            reason: e.to_string(),
        })
    }
}

struct Builder {
    file: String,
    dir: PathBuf,
}

impl Builder {
    fn err(&self, field: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            file: self.file.clone(),
            field: field.into(),
            reason: reason.into(),
        }
    }

    fn positive(&self, field: &str, value: f64) -> Result<f64, ScenarioError> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(self.err(field, format!("{value} must be a finite number > 0")))
        }
    }

    fn non_negative(&self, field: &str, value: f64) -> Result<f64, ScenarioError> {
        if value.is_finite() && value >= 0.0 {
            Ok(value)
        } else {
            Err(self.err(field, format!("{value} must be a finite number ≥ 0")))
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
                    return Err(
                        self.err(field, format!("quaternion [w, x, y, z] has norm {n}, not 1"))
                    );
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

    fn object(&self, spec: &ScenarioFile) -> Result<RigidObject, ScenarioError> {
        let o = &spec.object;
        let shape = match &o.shape {
            ShapeSpec::Prism { cross_section, length } => {
                let cs: Vec<(f64, f64)> = cross_section.iter().map(|[y, t]| (*y, *t)).collect();
                Polyhedron::prism(&cs, *length)
            }
            ShapeSpec::Planes { normals, offsets } => {
                if normals.len() != offsets.len() {
                    return Err(self.err(
                        "object.shape.offsets",
                        format!("{} offsets for {} normals", offsets.len(), normals.len()),
                    ));
                }
                let planes: Vec<(Vector3<f64>, f64)> =
                    normals.iter().zip(offsets).map(|(n, y)| (Vector3::from(*n), *y)).collect();
                Polyhedron::from_planes(&planes)
            }
            ShapeSpec::Vertices { vertices } => {
                let v: Vec<Vector3<f64>> = vertices.iter().map(|p| Vector3::from(*p)).collect();
                Polyhedron::from_vertices(&v)
            }
        }
        .map_err(|e| self.err("object.shape", e.to_string()))?;
        let mass = self.positive("object.mass", o.mass)?;
        match &o.inertia {
            None => RigidObject::with_uniform_density(shape, mass),
            Some(InertiaSpec::Diagonal(d)) => {
                RigidObject::with_inertia(shape, mass, Matrix3::from_diagonal(&Vector3::from(*d)))
            }
            Some(InertiaSpec::Full(rows)) => {
                RigidObject::with_inertia(shape, mass, Matrix3::from_fn(|i, j| rows[i][j]))
            }
        }
        .map_err(|e| self.err("object.inertia", e.to_string()))
    }

    fn build(&self, spec: ScenarioFile, path: &Path) -> Result<Scenario, ScenarioError> {
        // Robot.
        let urdf = self.dir.join(&spec.robot.urdf);
        let model =
            Model::from_urdf_file(&urdf).map_err(|e| self.err("robot.urdf", e.to_string()))?;
        let n = model.nv();
        if n == 0 {
            return Err(self.err("robot.urdf", format!("{} has no moving joints", urdf.display())));
        }
        let gravity = self.finite3("robot.gravity", spec.robot.gravity)?;

        // Object and its initial pose.
        let object = self.object(&spec)?;
        let p_WO = self.finite3("object.position", spec.object.position)?;
        let R_WO = self.attitude("object.attitude", &spec.object.attitude)?;

        // Fingers: tip frames, fingertip laws, and the IK target of each tip centre.
        if spec.fingers.is_empty() {
            return Err(self.err("fingers", "no [[fingers]] given"));
        }
        let mut fingertips = Vec::new();
        let mut targets = Vec::new();
        for (i, f) in spec.fingers.iter().enumerate() {
            let field = |name: &str| format!("fingers[{i}].{name}");
            if let Some(j) = spec.fingers[..i].iter().position(|g| g.link == f.link) {
                return Err(
                    self.err(field("link"), format!("'{}' already carries fingers[{j}]", f.link))
                );
            }
            let frame = model.frame_id(&f.link).ok_or_else(|| {
                self.err(field("link"), format!("{} has no link '{}'", urdf.display(), f.link))
            })?;
            let faces = object.shape().faces();
            let face = faces.get(f.face).ok_or_else(|| {
                self.err(
                    field("face"),
                    format!(
                        "{} is not a face index (the object has {} faces)",
                        f.face,
                        faces.len()
                    ),
                )
            })?;
            let radius = self.positive(&field("radius"), f.radius)?;
            let depth = self.positive(&field("depth"), f.depth)?;
            if depth >= radius {
                return Err(self.err(
                    field("depth"),
                    format!("{depth} m must be below the radius {radius} m"),
                ));
            }
            let [cx, cz] = f.contact_point;
            let point_F = nalgebra::Vector2::new(cx, cz);
            if !(cx.is_finite() && cz.is_finite() && face.polygon().contains(&point_F, 0.0)) {
                return Err(self.err(
                    field("contact_point"),
                    format!("{:?} is not inside face {}", f.contact_point, f.face),
                ));
            }
            fingertips.push(Fingertip {
                radius,
                stiffness: self.positive(&field("stiffness"), f.stiffness)?,
                damping_coefficient: self
                    .non_negative(&field("damping_coefficient"), f.damping_coefficient)?,
                twist_viscosity: self.non_negative(
                    &field("twist_viscosity"),
                    f.twist_viscosity.unwrap_or(contact::DEFAULT_TWIST_VISCOSITY),
                )?,
                face: f.face,
            });
            // Face point Y n + X t_X + Z t_Z, then out along the normal by r - depth.
            let n_O = face.normal_O();
            let p_O = n_O * (face.offset() + radius - depth)
                + face.tangent_x_O() * cx
                + face.tangent_z_O() * cz;
            targets.push((frame, p_WO + R_WO * p_O));
        }
        let contact = ContactModel::new(object, fingertips)
            .map_err(|e| self.err("fingers", e.to_string()))?;

        // Controller (Table II's gains and the desired attitude).
        let c = &spec.control;
        if c.joint_damping.len() != n {
            return Err(self.err(
                "control.joint_damping",
                format!("{} values given, the robot has {n} joints", c.joint_damping.len()),
            ));
        }
        for (j, v) in c.joint_damping.iter().enumerate() {
            self.non_negative(&format!("control.joint_damping[{j}]"), *v)?;
        }
        let gains = PaperGains {
            desired_force: self.positive("control.desired_force", c.desired_force)?,
            fingertip_radii: spec.fingers.iter().map(|f| f.radius).collect(),
            joint_damping: c.joint_damping.clone(),
            attitude_gain: self.non_negative("control.attitude_gain", c.attitude_gain)?,
            R_d: self.attitude("control.desired_attitude", &c.desired_attitude)?,
        };
        let terms = c.terms.map_or(Terms::ALL, |t| Terms {
            grasp: t.grasp,
            damping: t.damping,
            attitude: t.attitude,
        });
        let controller =
            PaperController::new(gains, terms).map_err(|e| self.err("control", e.to_string()))?;

        // Simulation settings.
        let s = &spec.simulation;
        let duration = self.positive("simulation.duration", s.duration)?;
        let record_interval = 1.0 / self.positive("simulation.record_rate", s.record_rate)?;
        let integration = match s.integrator {
            IntegratorSpec::Rk4 { step } => {
                let step = self.positive("simulation.integrator.step", step)?;
                let ratio = record_interval / step;
                if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 * ratio {
                    return Err(self.err(
                        "simulation.record_rate",
                        format!("1 / record_rate = {record_interval:e} s must be a whole number of steps of {step:e} s"),
                    ));
                }
                Integration::Rk4 { step }
            }
            IntegratorSpec::DormandPrince { rtol, atol, max_step } => {
                Integration::Adaptive(AdaptiveSettings {
                    rtol: self.positive("simulation.integrator.rtol", rtol)?,
                    atol: self.non_negative("simulation.integrator.atol", atol)?,
                    h_max: self
                        .positive("simulation.integrator.max_step", max_step.unwrap_or(1e-2))?,
                    ..AdaptiveSettings::default()
                })
            }
        };
        if let Some(settle) = &spec.initial.settle {
            self.positive("initial.settle.max_duration", settle.max_duration)?;
            self.positive("initial.settle.damping_scale", settle.damping_scale)?;
            self.positive("initial.settle.velocity_tolerance", settle.velocity_tolerance)?;
        }

        let fingers = System::finger_frames(
            &model,
            &spec.fingers.iter().map(|f| f.link.as_str()).collect::<Vec<_>>(),
        )
        .map_err(|e| self.err("fingers", e.to_string()))?;
        let mut system = System::new(model, fingers, contact, controller)
            .map_err(|e| self.err("fingers", e.to_string()))?
            .with_gravity(gravity);
        if let Some(alpha) = s.baumgarte {
            system = system
                .with_baumgarte(alpha)
                .map_err(|e| self.err("simulation.baumgarte", e.to_string()))?;
        }
        if let Some(margin) = s.face_margin {
            system = system.with_face_margin(self.non_negative("simulation.face_margin", margin)?);
        }

        // Initial grasp by IK, then refused unless exact and regular.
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
        let grasp = solve_grasp(system.model(), &targets, &q_guess, 500, 1e-13);
        if grasp.residual >= IK_TOLERANCE {
            return Err(self.err(
                "fingers",
                format!(
                    "the initial grasp is unreachable: after {} IK iterations a fingertip centre is {:.3e} m from its target (needs < {IK_TOLERANCE:e}); move the object or the contact points, or give initial.q_guess",
                    grasp.iterations, grasp.residual
                ),
            ));
        }
        let (s_min, s_max) = grasp.jacobian_singular_values;
        if s_min < SINGULAR_GRASP_RATIO * s_max {
            return Err(self.err(
                "fingers",
                format!("the initial grasp is singular: the fingertip Jacobian's singular values span {s_min:.3e} to {s_max:.3e}"),
            ));
        }
        let initial = State::at_rest(grasp.q.clone(), p_WO, R_WO);
        // The closed loop must be solvable there (contacts on their faces, KKT regular).
        let mut ws = Workspace::new(&system);
        sim::evaluate(&system, &mut ws, &initial, 0.0)
            .map_err(|e| self.err("initial state", one_line(&e.to_string())))?;

        let name = spec.name.clone().unwrap_or_else(|| {
            path.file_stem().map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned())
        });
        Ok(Scenario {
            path: path.to_path_buf(),
            name,
            spec,
            urdf,
            system,
            initial,
            grasp,
            integration,
            duration,
            record_interval,
        })
    }
}

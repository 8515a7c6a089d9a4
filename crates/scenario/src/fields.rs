//! The scenario file's numbers, in one table ([`FIELDS`], listed in `docs/limits.md`): what
//! each field path means, its symbol, its unit and the largest magnitude it may have. The
//! loader checks every number against its field's bound before anything else (`limits.rs`);
//! figures label a sweep's axes with it ([`column_label`]): `attitude gain K_o [N·m]`, not
//! `control.attitude_gain`.

use softgrasp_message::quoted;
use softgrasp_multibody::{MAX_ANGLE, MAX_INERTIA, MAX_LENGTH, MAX_MASS, MAX_RATE};

/// Largest gravity component accepted, m/s² (a scenario's and `softgrasp dynamics --gravity`).
pub const MAX_GRAVITY: f64 = 1e3;
/// Largest attitude sensor rate, Hz.
pub const MAX_SENSOR_RATE: f64 = 1e4;
/// Largest attitude sensor latency, s. The sensor's samples in flight, `rate × latency`, are
/// preallocated: at most 1e6.
pub const MAX_LATENCY: f64 = 100.0;

/// A number (or an array of numbers) of the scenario file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Field {
    /// Its dotted path without array indices: `fingers.depth` for `fingers[0].depth`. An
    /// attitude's path names the attitude (`object.attitude`); its forms (`axis_angle`,
    /// `quaternion`, `matrix`) follow it.
    pub path: &'static str,
    /// What it is, for a reader.
    pub name: &'static str,
    /// Its symbol in the paper or docs/model.md (empty if none).
    pub symbol: &'static str,
    /// SI unit (empty for a pure number).
    pub unit: &'static str,
    /// The largest `|x|` of each of its numbers (an array's entries too); `None`: only
    /// finite (durations and steps, bounded by the step count; indices, seeds and counts,
    /// bounded by their type).
    pub max: Option<f64>,
    /// The least value of each of its numbers.
    pub min: Least,
}

/// The least value a field's numbers may take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Least {
    /// Any sign.
    Any,
    /// `≥ 0`.
    Zero,
    /// `> 0`.
    Positive,
}

impl Field {
    /// The field with numbers `> 0` only.
    const fn positive(self) -> Self {
        Self { min: Least::Positive, ..self }
    }

    /// The field with numbers `≥ 0` only.
    const fn non_negative(self) -> Self {
        Self { min: Least::Zero, ..self }
    }
}

const fn field(
    path: &'static str,
    name: &'static str,
    symbol: &'static str,
    unit: &'static str,
    max: Option<f64>,
) -> Field {
    Field { path, name, symbol, unit, max, min: Least::Any }
}

/// Every number of a scenario file, in the file's order.
pub const FIELDS: &[Field] = &[
    field("robot.gravity", "gravity", "g", "m/s²", Some(MAX_GRAVITY)),
    field("object.mass", "object mass", "m", "kg", Some(MAX_MASS)),
    field("object.inertia", "object inertia", "I", "kg·m²", Some(MAX_INERTIA)),
    field(
        "object.shape.cross_section",
        "prism side faces",
        "(Y_i, θ_ti)",
        "m, rad",
        Some(MAX_LENGTH),
    ),
    field("object.shape.length", "prism length", "", "m", Some(MAX_LENGTH)),
    field("object.shape.normals", "face normals", "n", "", Some(MAX_LENGTH)),
    field("object.shape.offsets", "face offsets", "", "m", Some(MAX_LENGTH)),
    field("object.shape.vertices", "vertices", "", "m", Some(MAX_LENGTH)),
    field("object.position", "initial object position", "x", "m", Some(MAX_LENGTH)),
    field("object.attitude", "initial object attitude", "R", "", Some(MAX_ANGLE)),
    field("fingers.face", "pressed face", "", "", None),
    field("fingers.contact_point", "contact point on the face", "", "m", Some(MAX_LENGTH)),
    field("fingers.depth", "initial deformation", "r - Δr", "m", Some(MAX_LENGTH)).positive(),
    field("fingers.radius", "fingertip radius", "r", "m", Some(MAX_LENGTH)),
    field("fingers.stiffness", "fingertip stiffness", "k", "N/m²", Some(MAX_RATE)),
    field(
        "fingers.damping_coefficient",
        "normal damping coefficient",
        "c_ξ",
        "N·s/m³",
        Some(MAX_RATE),
    ),
    field("fingers.twist_viscosity", "twist viscosity", "b", "N·m·s/rad", Some(MAX_RATE)),
    field("fingers.friction", "friction coefficient", "μ", "", Some(MAX_RATE)).non_negative(),
    field("control.desired_force", "desired grasp force", "f_d", "N", Some(MAX_RATE)).positive(),
    field("control.joint_damping", "joint damping", "C", "N·m·s/rad", Some(MAX_RATE)),
    field("control.attitude_gain", "attitude gain", "K_o", "N·m", Some(MAX_RATE)),
    field("control.desired_attitude", "desired attitude", "R_d", "", Some(MAX_ANGLE)),
    field("control.trajectory.waypoints.t", "waypoint time", "", "s", None),
    field("control.trajectory.waypoints.attitude", "waypoint attitude", "R_d", "", Some(MAX_ANGLE)),
    field(
        "control.trajectory.angular_velocity",
        "desired angular velocity",
        "ω_d",
        "rad/s",
        Some(MAX_RATE),
    ),
    field(
        "control.gravity_compensation.object_mass",
        "compensated object mass",
        "m̂",
        "kg",
        Some(MAX_MASS),
    )
    .non_negative(),
    field("initial.q_guess", "inverse kinematics start", "q", "rad or m", Some(MAX_ANGLE)),
    field("initial.settle.max_duration", "longest settling", "", "s", None).positive(),
    field("initial.settle.damping_scale", "settling damping scale", "", "×", Some(MAX_RATE))
        .positive(),
    field(
        "initial.settle.joint_damping",
        "settling joint damping",
        "C",
        "N·m·s/rad",
        Some(MAX_RATE),
    ),
    field(
        "initial.settle.velocity_tolerance",
        "settled velocity",
        "",
        "rad/s or m/s",
        Some(MAX_RATE),
    )
    .positive(),
    field("initial.settle.step", "settling step", "h", "s", None).positive(),
    field("initial.settle.integrator.step", "settling step", "h", "s", None).positive(),
    field("initial.settle.integrator.jacobian_steps", "settling steps per Jacobian", "", "", None),
    field("initial.settle.integrator.rtol", "settling relative tolerance", "", "", Some(MAX_RATE))
        .positive(),
    field("initial.settle.integrator.atol", "settling absolute tolerance", "", "", Some(MAX_RATE))
        .positive(),
    field("initial.settle.integrator.max_step", "settling largest step", "", "s", None).positive(),
    field("simulation.duration", "duration", "", "s", None).positive(),
    field("simulation.record_rate", "record rate", "", "Hz", Some(MAX_RATE)).positive(),
    field("simulation.integrator.step", "integration step", "h", "s", None).positive(),
    field("simulation.integrator.jacobian_steps", "steps per Jacobian", "", "", None),
    field("simulation.integrator.rtol", "relative tolerance", "", "", Some(MAX_RATE)).positive(),
    field("simulation.integrator.atol", "absolute tolerance", "", "", Some(MAX_RATE)).positive(),
    field("simulation.integrator.max_step", "largest step", "", "s", None).positive(),
    field("simulation.baumgarte", "drift correction", "α", "1/s", Some(MAX_RATE)),
    field("simulation.face_margin", "face margin", "", "m", Some(MAX_LENGTH)).non_negative(),
    field("simulation.max_steps", "most integration steps", "", "", None),
    field("sensor.rate", "attitude sensor rate", "", "Hz", Some(MAX_SENSOR_RATE)).positive(),
    field("sensor.latency", "attitude sensor latency", "", "s", Some(MAX_LATENCY)).non_negative(),
    field("sensor.noise", "attitude sensor noise", "σ", "rad", Some(MAX_ANGLE)).non_negative(),
    field("sensor.seed", "attitude sensor seed", "", "", None),
    field("disturbance.start", "disturbance start", "", "s", None).non_negative(),
    field("disturbance.duration", "disturbance duration", "", "s", None).positive(),
    field("disturbance.force", "disturbance force", "F_d", "N", Some(MAX_RATE)),
    field("disturbance.torque", "disturbance torque", "T_d", "N·m", Some(MAX_RATE)),
];

/// The forms of an attitude field and the unit of each.
const ATTITUDE_FORMS: [(&str, &str); 3] =
    [("axis_angle", "rad"), ("quaternion", ""), ("matrix", "")];

/// The field at `path` (`fingers[1].depth`, `object.attitude.axis_angle[2]`) and, for an
/// attitude, its form's unit.
pub(crate) fn field_of(path: &str) -> Option<(&'static Field, &'static str)> {
    // Its keys, without the indices.
    let segments = path_segments(path).ok()?;
    let keys: Vec<&str> = segments
        .iter()
        .filter_map(|s| match s {
            Segment::Key(k) => Some(*k),
            Segment::Index(_) => None,
        })
        .collect();
    let bare = keys.join(".");
    if let Some(f) = FIELDS.iter().find(|f| f.path == bare) {
        return Some((f, f.unit));
    }
    // An attitude's form: `object.attitude.axis_angle`.
    let (form, parent) = keys.split_last()?;
    let (_, unit) = ATTITUDE_FORMS.iter().find(|(name, _)| name == form)?;
    let parent = parent.join(".");
    let attitude = FIELDS.iter().find(|f| f.path == parent && f.path.ends_with("attitude"))?;
    Some((attitude, *unit))
}

/// `path` in physical terms: name, symbol, the finger or entry, unit:
/// `fingers[1].depth` → `initial deformation r - Δr, finger 2 [m]`,
/// `control.joint_damping[3]` → `joint damping C[3] [N·m·s/rad]`. A path that is not a field
/// is returned as it is.
pub fn field_label(path: &str) -> String {
    let Some((field, unit)) = field_of(path) else {
        return path.to_string();
    };
    let mut label = field.name.to_string();
    if !field.symbol.is_empty() {
        label = format!("{label} {}", field.symbol);
    }
    // `fingers[i]` names a finger (1-based, as the record's columns); other indices an entry.
    let mut key = "";
    for segment in path_segments(path).unwrap_or_default() {
        match segment {
            Segment::Key(k) => key = k,
            Segment::Index(i) if key == "fingers" => label = format!("{label}, finger {}", i + 1),
            Segment::Index(i) => label = format!("{label}[{i}]"),
        }
    }
    if unit.is_empty() { label } else { format!("{label} [{unit}]") }
}

/// A `sweep.csv` parameter column ([`crate::ParameterSpec::column`]) in physical terms: its
/// paths' labels joined by `and`, a scale factor's as `(× base)` instead of a unit:
/// `control.joint_damping (×)` → `joint damping C (× base)`.
pub fn column_label(column: &str) -> String {
    let (paths, scale) = match column.strip_suffix(" (×)") {
        Some(paths) => (paths, true),
        None => (column, false),
    };
    let labels: Vec<String> = paths
        .split('+')
        .map(|path| {
            let label = field_label(path);
            match (scale, label.rfind(" [")) {
                (true, Some(unit)) if label.ends_with(']') => label[..unit].to_string(),
                _ => label,
            }
        })
        .collect();
    let joined = labels.join(" and ");
    if scale { format!("{joined} (× base)") } else { joined }
}

/// The table of `docs/limits.md`: one line per field.
pub fn fields_markdown_table() -> String {
    let mut s = String::from(
        "| field | what | symbol | unit | least | largest \\|x\\| |\n|---|---|---|---|---|---|\n",
    );
    for f in FIELDS {
        let code = |t: &str| if t.is_empty() { String::new() } else { format!("`{t}`") };
        let max = f.max.map_or_else(|| "finite".to_string(), |m| format!("{m:e}"));
        let least = match f.min {
            Least::Any => "",
            Least::Zero => "≥ 0",
            Least::Positive => "> 0",
        };
        let (path, name, symbol, unit) = (f.path, f.name, code(f.symbol), f.unit);
        s.push_str(&format!("| `{path}` | {name} | {symbol} | {unit} | {least} | {max} |\n"));
    }
    s
}

/// One step of a field path: a table's key or an array's index.
pub(crate) enum Segment<'a> {
    Key(&'a str),
    Index(usize),
}

/// `a.b[2].c` → `a`, `b`, `2`, `c`.
pub(crate) fn path_segments(path: &str) -> Result<Vec<Segment<'_>>, String> {
    let bad = || {
        format!("{}: not a field path like control.attitude_gain or fingers[0].depth", quoted(path))
    };
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        if key.is_empty() || !key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(bad());
        }
        out.push(Segment::Key(key));
        while !rest.is_empty() {
            let (index, after) = rest.split_once(']').ok_or_else(bad)?;
            out.push(Segment::Index(index.parse().map_err(|_| bad())?));
            rest = after.strip_prefix('[').unwrap_or(after);
            if !after.is_empty() && !after.starts_with('[') {
                return Err(bad());
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_read_in_physical_terms() {
        assert_eq!(field_label("control.attitude_gain"), "attitude gain K_o [N·m]");
        assert_eq!(field_label("fingers[1].depth"), "initial deformation r - Δr, finger 2 [m]");
        assert_eq!(field_label("control.joint_damping[3]"), "joint damping C[3] [N·m·s/rad]");
        assert_eq!(field_label("fingers[0].friction"), "friction coefficient μ, finger 1");
        assert_eq!(
            field_label("control.desired_attitude.axis_angle[2]"),
            "desired attitude R_d[2] [rad]"
        );
        assert_eq!(field_label("object.attitude.quaternion"), "initial object attitude R");
        assert_eq!(field_label("no.such.field"), "no.such.field");
        // Only an attitude has forms.
        assert_eq!(field_label("robot.gravity.axis_angle"), "robot.gravity.axis_angle");
        assert_eq!(column_label("control.joint_damping (×)"), "joint damping C (× base)");
        assert_eq!(
            column_label("object.mass+object.inertia (×)"),
            "object mass m and object inertia I (× base)"
        );
        assert_eq!(column_label("sensor.latency"), "attitude sensor latency [s]");
    }

    #[test]
    fn every_path_is_listed_once() {
        for (k, f) in FIELDS.iter().enumerate() {
            assert!(!f.path.contains('['), "{}", f.path);
            assert!(FIELDS[..k].iter().all(|g| g.path != f.path), "{} twice", f.path);
        }
    }

    /// Every number a scenario file can hold has an entry: files with every optional field
    /// set and every variant of each enum. A struct literal per type, so that a new field
    /// fails to compile here until it is given a value; an exhaustive match per enum giving
    /// each variant its place in the list, so that a new variant fails to compile until it
    /// has one, and the test until it is listed; then the test fails until [`FIELDS`] has the
    /// new numbers.
    #[test]
    fn every_number_of_the_schema_is_listed() {
        use softgrasp_spec::*;
        let rotations = [
            AttitudeSpec::AxisAngle([0.1, 0.0, 0.0]),
            AttitudeSpec::Quaternion([1.0, 0.0, 0.0, 0.0]),
            AttitudeSpec::Matrix([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        ];
        let shapes = [
            ShapeSpec::Prism { cross_section: vec![[0.1, 0.0]], length: 0.1 },
            ShapeSpec::Planes { normals: vec![[1.0, 0.0, 0.0]], offsets: vec![0.1] },
            ShapeSpec::Vertices { vertices: vec![[0.1, 0.0, 0.0]] },
        ];
        let integrators = [
            IntegratorSpec::Rk4 { step: 1e-3 },
            IntegratorSpec::Rosenbrock { step: 1e-3, jacobian_steps: Some(5) },
            IntegratorSpec::DormandPrince { rtol: 1e-6, atol: 1e-9, max_step: Some(1e-2) },
        ];
        let trajectories = [
            TrajectorySpec::Waypoints {
                waypoints: vec![WaypointSpec { t: 1.0, attitude: rotations[0].clone() }],
            },
            TrajectorySpec::Rate { angular_velocity: [0.0, 0.0, 0.1] },
        ];
        let inertias = [InertiaSpec::Diagonal([1.0; 3]), InertiaSpec::Full([[1.0, 0.0, 0.0]; 3])];
        // Each list holds every variant, in this order.
        let places = |v: Vec<usize>| assert_eq!(v, (0..v.len()).collect::<Vec<_>>());
        places(
            rotations
                .iter()
                .map(|r| match r {
                    AttitudeSpec::AxisAngle(_) => 0,
                    AttitudeSpec::Quaternion(_) => 1,
                    AttitudeSpec::Matrix(_) => 2,
                })
                .collect(),
        );
        places(
            shapes
                .iter()
                .map(|s| match s {
                    ShapeSpec::Prism { .. } => 0,
                    ShapeSpec::Planes { .. } => 1,
                    ShapeSpec::Vertices { .. } => 2,
                })
                .collect(),
        );
        places(
            integrators
                .iter()
                .map(|i| match i {
                    IntegratorSpec::Rk4 { .. } => 0,
                    IntegratorSpec::Rosenbrock { .. } => 1,
                    IntegratorSpec::DormandPrince { .. } => 2,
                })
                .collect(),
        );
        places(
            trajectories
                .iter()
                .map(|t| match t {
                    TrajectorySpec::Waypoints { .. } => 0,
                    TrajectorySpec::Rate { .. } => 1,
                })
                .collect(),
        );
        places(
            inertias
                .iter()
                .map(|i| match i {
                    InertiaSpec::Diagonal(_) => 0,
                    InertiaSpec::Full(_) => 1,
                })
                .collect(),
        );
        let mut paths = Vec::new();
        for k in 0..3 {
            let file = ScenarioFile {
                name: Some("all".into()),
                description: None,
                robot: RobotSpec { urdf: "hand.urdf".into(), gravity: [0.0, 0.0, -9.81] },
                object: ObjectSpec {
                    mass: 1.0,
                    inertia: Some(inertias[k % 2].clone()),
                    shape: shapes[k].clone(),
                    position: [0.0; 3],
                    attitude: rotations[k].clone(),
                },
                fingers: vec![FingerSpec {
                    link: "tip".into(),
                    face: 0,
                    contact_point: [0.0; 2],
                    depth: 0.01,
                    radius: 0.02,
                    stiffness: 1e5,
                    damping_coefficient: 1e3,
                    twist_viscosity: Some(1e-3),
                    friction: Some(0.5),
                }],
                control: ControlSpec {
                    desired_force: 1.0,
                    joint_damping: vec![0.1],
                    attitude_gain: 0.1,
                    desired_attitude: rotations[k].clone(),
                    terms: Some(TermsSpec { grasp: true, damping: true, attitude: true }),
                    trajectory: Some(trajectories[k % 2].clone()),
                    gravity_compensation: Some(GravityCompensationSpec { object_mass: 1.0 }),
                },
                initial: InitialSpec {
                    q_guess: Some(vec![0.0]),
                    settle: Some(SettleSpec {
                        max_duration: 1.0,
                        damping_scale: 2.0,
                        joint_damping: Some(vec![0.2]),
                        velocity_tolerance: 1e-3,
                        step: Some(1e-3),
                        integrator: Some(integrators[(k + 1) % 3].clone()),
                    }),
                },
                simulation: SimulationSpec {
                    duration: 1.0,
                    record_rate: 100.0,
                    integrator: integrators[k].clone(),
                    baumgarte: Some(10.0),
                    face_margin: Some(0.0),
                    max_steps: Some(1000),
                    on_slip: Some(SlipPolicy::Stop),
                },
                sensor: Some(SensorSpec { rate: 100.0, latency: 0.01, noise: 1e-3, seed: 1 }),
                disturbances: vec![DisturbanceSpec {
                    start: 0.1,
                    duration: 0.1,
                    force: [1.0, 0.0, 0.0],
                    torque: [0.0, 0.0, 0.1],
                }],
            };
            let table = toml::Table::try_from(&file).unwrap();
            let Ok(()) = crate::limits::for_each_number(&table, &mut |path, _| {
                paths.push(path.to_string());
                Ok::<(), std::convert::Infallible>(())
            });
        }
        let missing: Vec<&String> = paths.iter().filter(|p| field_of(p).is_none()).collect();
        assert!(missing.is_empty(), "numbers without an entry in FIELDS: {missing:?}");
        // And no entry names a path the schema does not have.
        for f in FIELDS {
            let found = paths.iter().any(|p| field_of(p).is_some_and(|(g, _)| g.path == f.path));
            assert!(found, "{} is not a number of the schema", f.path);
        }
    }
}

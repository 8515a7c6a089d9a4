//! The record's columns: one table of column groups ([`COLUMNS`]) names the CSV header, the
//! column table of `docs/outputs.md`, the figures' series and the viewer's plots.
//!
//! A controller adds groups of its own (its diagnostic columns); [`record_groups`] puts them in
//! their place among the system's; a run directory lists the groups it recorded in
//! [`COLUMNS_FILE`].

use serde::{Deserialize, Serialize};

/// How a group of columns repeats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Repeat {
    /// One column named `key`.
    Once,
    /// `key<joint>` for every joint name, in model order.
    PerJoint,
    /// `key` + `x`, `y`, `z`.
    Xyz,
    /// `key` + `00`, `01`, …, `22`: a 3 × 3 matrix, row-major.
    Matrix,
    /// `key<i>` for finger `i = 1..N`.
    PerFinger,
    /// `lambda_X_<i>`, `lambda_Z_<i>` alternating per finger (the key is `lambda_`).
    PerFingerXZ,
}

/// When a group is in the record: always, or only with the part of the system or the
/// controller that provides its data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Presence {
    /// In every record.
    Always,
    /// The controller regulates a desired attitude.
    DesiredAttitude,
    /// The controller declares the group among its diagnostic columns.
    Controller,
    /// The system compensates gravity (`control.gravity_compensation`).
    Compensation,
    /// The fingers have friction coefficients (`fingers[i].friction`).
    Friction,
    /// The controller sees the attitude through a sensor (`[sensor]`).
    Sensor,
    /// The object feels wrench pulses (`[[disturbance]]`).
    Disturbance,
}

/// A group of columns: its names, symbol, unit, meaning and presence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColumnGroup {
    /// The column's name, or the prefix of a repeated group (`q_` → `q_<joint>`).
    pub key: &'static str,
    /// The quantity's name for a reader (`Δλ_q`, `attitude error`): figures label their
    /// series with [`ColumnGroup::label`].
    pub symbol: &'static str,
    /// How the group repeats (per joint, axis, matrix entry or finger).
    pub repeat: Repeat,
    /// The columns' unit (`"N"`, `"rad or m"`), empty for none.
    pub unit: &'static str,
    /// What the columns hold, as `docs/outputs.md`'s column table says it.
    pub meaning: &'static str,
    /// When the group is in the record.
    pub presence: Presence,
}

impl ColumnGroup {
    /// The column of this group for `part` (a joint name, `x`/`y`/`z`, `01`, a finger number).
    pub fn name(&self, part: &str) -> String {
        format!("{}{part}", self.key)
    }

    /// The column for `part` in physical terms: the symbol, then the joint (`Δλ_q f1_j3`), the
    /// axis (`ω (x)`), the entry (`R (0,1)`) or the finger (`f finger 2`, `λ X finger 2`).
    pub fn label(&self, part: &str) -> String {
        let s = self.symbol;
        let finger = |p: &str| p.parse::<usize>().is_ok();
        match self.repeat {
            Repeat::Once => s.to_string(),
            Repeat::PerJoint => format!("{s} {part}"),
            Repeat::Xyz => format!("{s} ({part})"),
            Repeat::Matrix => match part.as_bytes() {
                [i, j] => format!("{s} ({},{})", *i as char, *j as char),
                _ => format!("{s} ({part})"),
            },
            Repeat::PerFinger if finger(part) => format!("{s} finger {part}"),
            Repeat::PerFingerXZ => match part.split_once('_') {
                Some((axis, i)) if finger(i) => format!("{s} {axis} finger {i}"),
                _ => format!("{s} {part}"),
            },
            Repeat::PerFinger => format!("{s} {part}"),
        }
    }

    /// The group's quantity with its unit, as a plot's title or axis reads it: `f [N]`,
    /// `attitude error [rad]`, `R` (no unit).
    pub fn title(&self) -> String {
        title(self.symbol, self.unit)
    }

    /// The group's column names for these joints and `n_fingers` fingers.
    pub fn names(&self, joints: &[&str], n_fingers: usize) -> Vec<String> {
        let fingers = 1..=n_fingers;
        match self.repeat {
            Repeat::Once => vec![self.key.to_string()],
            Repeat::PerJoint => joints.iter().map(|j| self.name(j)).collect(),
            Repeat::Xyz => ["x", "y", "z"].iter().map(|a| self.name(a)).collect(),
            Repeat::Matrix => {
                (0..3).flat_map(|i| (0..3).map(move |j| self.name(&format!("{i}{j}")))).collect()
            }
            Repeat::PerFinger => fingers.map(|i| self.name(&i.to_string())).collect(),
            Repeat::PerFingerXZ => fingers
                .flat_map(|i| [self.name(&format!("X_{i}")), self.name(&format!("Z_{i}"))])
                .collect(),
        }
    }

    /// The group as recorded for these joints and `n_fingers` fingers, as a run directory's
    /// [`COLUMNS_FILE`] lists it.
    pub fn info(&self, joints: &[&str], n_fingers: usize) -> GroupInfo {
        let columns = self.names(joints, n_fingers);
        let labels = columns.iter().map(|c| self.label(&c[self.key.len()..])).collect();
        GroupInfo {
            key: self.key.to_string(),
            symbol: self.symbol.to_string(),
            unit: self.unit.to_string(),
            meaning: self.meaning.to_string(),
            columns,
            labels,
        }
    }

    /// How the group's columns read in a column table (`q_<joint>` ×n).
    pub fn doc_names(&self) -> String {
        let k = self.key;
        match self.repeat {
            Repeat::Once => format!("`{k}`"),
            Repeat::PerJoint => format!("`{k}<joint>` ×n"),
            Repeat::Xyz => format!("`{k}x, {k}y, {k}z`"),
            Repeat::Matrix => format!("`{k}00, {k}01, …, {k}22`"),
            Repeat::PerFinger => format!("`{k}<i>` ×N"),
            Repeat::PerFingerXZ => format!("`{k}X_<i>, {k}Z_<i>` ×N"),
        }
    }
}

/// The file of a run directory that lists its recorded groups, `{"groups": [GroupInfo, …]}`
/// in record order: a reader titles and labels every column, a controller's own included,
/// without the column table.
pub const COLUMNS_FILE: &str = "columns.json";

/// A recorded group of columns, as [`COLUMNS_FILE`] lists it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupInfo {
    /// [`ColumnGroup::key`].
    pub key: String,
    /// [`ColumnGroup::symbol`].
    pub symbol: String,
    /// [`ColumnGroup::unit`], empty for none.
    pub unit: String,
    /// [`ColumnGroup::meaning`].
    pub meaning: String,
    /// The group's column names in the CSV, in order.
    pub columns: Vec<String>,
    /// Each column in physical terms ([`ColumnGroup::label`]).
    pub labels: Vec<String>,
}

impl GroupInfo {
    /// The quantity with its unit, as [`ColumnGroup::title`] writes it.
    pub fn title(&self) -> String {
        title(&self.symbol, &self.unit)
    }
}

/// `symbol [unit]`, or the symbol alone.
fn title(symbol: &str, unit: &str) -> String {
    if unit.is_empty() { symbol.to_string() } else { format!("{symbol} [{unit}]") }
}

/// The system's column groups, in record order; a controller's come before
/// [`POWER_RESIDUAL`] ([`record_groups`]). `docs/outputs.md` holds [`markdown_table`] of them
/// with the paper's law's (a test compares).
pub const COLUMNS: &[ColumnGroup] = &[
    TIME,
    JOINT_POSITION,
    JOINT_VELOCITY,
    OBJECT_POSITION,
    OBJECT_VELOCITY,
    ATTITUDE,
    DESIRED_ATTITUDE,
    ANGULAR_VELOCITY,
    ATTITUDE_ERROR,
    FORCE,
    MULTIPLIERS,
    PENETRATION,
    ENERGY,
    JOINT_DISSIPATION,
    TWIST_DISSIPATION,
    NORMAL_DISSIPATION,
    OTHER_POWER,
    POWER_RESIDUAL,
    CONSTRAINT_RESIDUAL,
    FRICTION_NEEDED,
    SLIP_MARGIN,
    COMPENSATION,
    MEASURED_ATTITUDE,
    SENSOR_ERROR,
    DISTURBANCE_FORCE,
    DISTURBANCE_TORQUE,
    DISTURBANCE_POWER,
];

/// Where a controller's groups go among [`COLUMNS`]: after the powers, before the residuals.
const CONTROLLER_SLOT: usize = 17;

/// The record's groups for a controller that declares `controller`'s: [`COLUMNS`] with those
/// in their place.
pub fn record_groups(controller: &[ColumnGroup]) -> impl Iterator<Item = &ColumnGroup> {
    let (state, checks) = COLUMNS.split_at(CONTROLLER_SLOT);
    state.iter().chain(controller).chain(checks)
}

/// `t`.
pub const TIME: ColumnGroup = ColumnGroup {
    key: "t",
    symbol: "t",
    repeat: Repeat::Once,
    unit: "s",
    meaning: "time since the start of attitude control",
    presence: Presence::Always,
};
/// `q_<joint>`.
pub const JOINT_POSITION: ColumnGroup = ColumnGroup {
    key: "q_",
    symbol: "q",
    repeat: Repeat::PerJoint,
    unit: "rad or m",
    meaning: "joint positions",
    presence: Presence::Always,
};
/// `qd_<joint>`.
pub const JOINT_VELOCITY: ColumnGroup = ColumnGroup {
    key: "qd_",
    symbol: "dq/dt",
    repeat: Repeat::PerJoint,
    unit: "rad/s or m/s",
    meaning: "joint velocities",
    presence: Presence::Always,
};
/// `x_x`, `x_y`, `x_z`.
pub const OBJECT_POSITION: ColumnGroup = ColumnGroup {
    key: "x_",
    symbol: "x",
    repeat: Repeat::Xyz,
    unit: "m",
    meaning: "object centre of mass, world",
    presence: Presence::Always,
};
/// `xd_x`, `xd_y`, `xd_z`.
pub const OBJECT_VELOCITY: ColumnGroup = ColumnGroup {
    key: "xd_",
    symbol: "dx/dt",
    repeat: Repeat::Xyz,
    unit: "m/s",
    meaning: "its velocity",
    presence: Presence::Always,
};
/// `R_00` … `R_22`.
pub const ATTITUDE: ColumnGroup = ColumnGroup {
    key: "R_",
    symbol: "R",
    repeat: Repeat::Matrix,
    unit: "",
    meaning: "object attitude (world from object), row-major; column k is `r_k`",
    presence: Presence::Always,
};
/// `Rd_00` … `Rd_22`.
pub const DESIRED_ATTITUDE: ColumnGroup = ColumnGroup {
    key: "Rd_",
    symbol: "R_d",
    repeat: Repeat::Matrix,
    unit: "",
    meaning: "desired attitude, row-major",
    presence: Presence::DesiredAttitude,
};
/// `w_x`, `w_y`, `w_z`.
pub const ANGULAR_VELOCITY: ColumnGroup = ColumnGroup {
    key: "w_",
    symbol: "ω",
    repeat: Repeat::Xyz,
    unit: "rad/s",
    meaning: "object angular velocity, world",
    presence: Presence::Always,
};
/// `attitude_error`.
pub const ATTITUDE_ERROR: ColumnGroup = ColumnGroup {
    key: "attitude_error",
    symbol: "attitude error",
    repeat: Repeat::Once,
    unit: "rad",
    meaning: "angle of `R R_dᵀ`",
    presence: Presence::DesiredAttitude,
};
/// `f_<i>`.
pub const FORCE: ColumnGroup = ColumnGroup {
    key: "f_",
    symbol: "f",
    repeat: Repeat::PerFinger,
    unit: "N",
    meaning: "normal force of finger i (eq. 9)",
    presence: Presence::Always,
};
/// `lambda_X_<i>`, `lambda_Z_<i>`.
pub const MULTIPLIERS: ColumnGroup = ColumnGroup {
    key: "lambda_",
    symbol: "λ",
    repeat: Repeat::PerFingerXZ,
    unit: "N",
    meaning: "rolling-constraint multipliers (eq. 13), alternating per finger",
    presence: Presence::Always,
};
/// `dr_<i>`.
pub const PENETRATION: ColumnGroup = ColumnGroup {
    key: "dr_",
    symbol: "Δr",
    repeat: Repeat::PerFinger,
    unit: "m",
    meaning: "`Δr_i`, fingertip centre to face",
    presence: Presence::Always,
};
/// `E`.
pub const ENERGY: ColumnGroup = ColumnGroup {
    key: "E",
    symbol: "E",
    repeat: Repeat::Once,
    unit: "J",
    meaning: "total energy `½vᵀMv + V_c + P` (`V_c` the controller's potentials, `V_s + V_o` for the paper's law; + the gravity potential when gravity is on)",
    presence: Presence::Always,
};
/// `diss_joint`.
pub const JOINT_DISSIPATION: ColumnGroup = ColumnGroup {
    key: "diss_joint",
    symbol: "joint dissipation",
    repeat: Repeat::Once,
    unit: "W",
    meaning: "power the controller dissipates: `q̇ᵀ C q̇` for the paper's law",
    presence: Presence::Always,
};
/// `diss_twist`.
pub const TWIST_DISSIPATION: ColumnGroup = ColumnGroup {
    key: "diss_twist",
    symbol: "twist dissipation",
    repeat: Repeat::Once,
    unit: "W",
    meaning: "`Σ b_i (C_iYᵀ(ω − ω_i))²` (eq. 10)",
    presence: Presence::Always,
};
/// `diss_normal`.
pub const NORMAL_DISSIPATION: ColumnGroup = ColumnGroup {
    key: "diss_normal",
    symbol: "normal dissipation",
    repeat: Repeat::Once,
    unit: "W",
    meaning: "`Σ ξ_i Δṙ_i²` (eq. 9)",
    presence: Presence::Always,
};
/// `D`.
pub const OTHER_POWER: ColumnGroup = ColumnGroup {
    key: "D",
    symbol: "D",
    repeat: Repeat::Once,
    unit: "W",
    meaning: "the rest of the controller's power, of either sign: `K_o Σ (ω_i − ω)ᵀ B` for the paper's law, `−q̇ᵀu` for a controller that declares no potential",
    presence: Presence::Always,
};
/// `power_residual`.
pub const POWER_RESIDUAL: ColumnGroup = ColumnGroup {
    key: "power_residual",
    symbol: "power residual",
    repeat: Repeat::Once,
    unit: "W",
    meaning: "the energy balance along the computed motion: the largest, over the integration steps since the previous row, of `(E_k − E_{k−1})/h − ½(Ė_k + Ė_{k−1})` with `Ė = −(diss_joint + diss_twist + diss_normal + D) + P_dist` (docs/model.md); O(h²) for RK4 steps, about `|P_dist|/2` at a disturbance's edges, and not a balance at all with a `[sensor]` (docs/model.md §12 c)",
    presence: Presence::Always,
};
/// `constraint_residual`.
pub const CONSTRAINT_RESIDUAL: ColumnGroup = ColumnGroup {
    key: "constraint_residual",
    symbol: "constraint residual",
    repeat: Repeat::Once,
    unit: "m/s",
    meaning: "`‖A v‖₂`",
    presence: Presence::Always,
};
/// `mu_needed_<i>`.
pub const FRICTION_NEEDED: ColumnGroup = ColumnGroup {
    key: "mu_needed_",
    symbol: "μ needed",
    repeat: Repeat::PerFinger,
    unit: "",
    meaning: "`|(λ_iX, λ_iZ)| / f_i`: the smallest friction coefficient that holds finger i without slipping",
    presence: Presence::Always,
};
/// `slip_margin_<i>`.
pub const SLIP_MARGIN: ColumnGroup = ColumnGroup {
    key: "slip_margin_",
    symbol: "slip margin",
    repeat: Repeat::PerFinger,
    unit: "N",
    meaning: "`μ_i f_i − |(λ_iX, λ_iZ)|`; negative: the contact would slip",
    presence: Presence::Friction,
};
/// `ug_<joint>`.
pub const COMPENSATION: ColumnGroup = ColumnGroup {
    key: "ug_",
    symbol: "u_g",
    repeat: Repeat::PerJoint,
    unit: "N·m or N",
    meaning: "gravity compensation `g(q) − (m̂/N) Σ J_0iᵀ g` added to the law's torques",
    presence: Presence::Compensation,
};
/// `Rm_00` … `Rm_22`.
pub const MEASURED_ATTITUDE: ColumnGroup = ColumnGroup {
    key: "Rm_",
    symbol: "R_m",
    repeat: Repeat::Matrix,
    unit: "",
    meaning: "the attitude the controller sees (sampled, delayed, noisy), row-major",
    presence: Presence::Sensor,
};
/// `sensor_error`.
pub const SENSOR_ERROR: ColumnGroup = ColumnGroup {
    key: "sensor_error",
    symbol: "sensor error",
    repeat: Repeat::Once,
    unit: "rad",
    meaning: "angle of `R_measured Rᵀ`",
    presence: Presence::Sensor,
};
/// `Fd_x`, `Fd_y`, `Fd_z`.
pub const DISTURBANCE_FORCE: ColumnGroup = ColumnGroup {
    key: "Fd_",
    symbol: "F_d",
    repeat: Repeat::Xyz,
    unit: "N",
    meaning: "disturbance force on the object's centre of mass, world",
    presence: Presence::Disturbance,
};
/// `Td_x`, `Td_y`, `Td_z`.
pub const DISTURBANCE_TORQUE: ColumnGroup = ColumnGroup {
    key: "Td_",
    symbol: "T_d",
    repeat: Repeat::Xyz,
    unit: "N·m",
    meaning: "disturbance torque on the object, world",
    presence: Presence::Disturbance,
};
/// `P_dist`.
pub const DISTURBANCE_POWER: ColumnGroup = ColumnGroup {
    key: "P_dist",
    symbol: "P_d",
    repeat: Repeat::Once,
    unit: "W",
    meaning: "the disturbance's power `F_dᵀẋ + τ_dᵀω` (enters the energy balance)",
    presence: Presence::Disturbance,
};

/// The column table of `docs/outputs.md`, one line per group: the system's, with `controller`'s
/// in their place, each of those present for `controller_name` (`"the paper's law"`).
pub fn markdown_table(controller_name: &str, controller: &[ColumnGroup]) -> String {
    let mut s = String::from(
        "| columns | in figures | meaning | unit | present |\n|---|---|---|---|---|\n",
    );
    for g in record_groups(controller) {
        let presence = match g.presence {
            Presence::Always => "always",
            Presence::DesiredAttitude => "controllers with a desired attitude",
            Presence::Controller => controller_name,
            Presence::Compensation => "with `control.gravity_compensation`",
            Presence::Friction => "with `fingers[i].friction`",
            Presence::Sensor => "with `[sensor]`",
            Presence::Disturbance => "with `[[disturbance]]`",
        };
        let (names, symbol) = (g.doc_names(), g.symbol);
        s.push_str(&format!("| {names} | {symbol} | {} | {} | {presence} |\n", g.meaning, g.unit));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_column_has_a_label_in_physical_terms() {
        assert_eq!(JOINT_POSITION.label("f1_j3"), "q f1_j3");
        assert_eq!(ANGULAR_VELOCITY.label("x"), "ω (x)");
        assert_eq!(ATTITUDE.label("01"), "R (0,1)");
        assert_eq!(FORCE.label("2"), "f finger 2");
        assert_eq!(ATTITUDE_ERROR.label(""), "attitude error");
        assert_eq!(MULTIPLIERS.label("Z_3"), "λ Z finger 3");
        // No symbol is a column name, and no two groups share one.
        let mut symbols: Vec<&str> = COLUMNS.iter().map(|g| g.symbol).collect();
        assert!(COLUMNS.iter().all(|g| g.symbol != g.key || g.symbol.len() == 1), "{symbols:?}");
        symbols.sort_unstable();
        let n = symbols.len();
        symbols.dedup();
        assert_eq!(symbols.len(), n, "a symbol used twice");
    }

    /// A controller's groups go after the powers and before the residuals.
    #[test]
    fn a_controllers_groups_go_between_the_powers_and_the_residuals() {
        const OWN: ColumnGroup = ColumnGroup {
            key: "mine",
            symbol: "mine",
            repeat: Repeat::Once,
            unit: "",
            meaning: "a controller's own",
            presence: Presence::Controller,
        };
        let keys: Vec<&str> = record_groups(&[OWN]).map(|g| g.key).collect();
        let at = keys.iter().position(|k| *k == "mine").unwrap();
        assert_eq!((keys[at - 1], keys[at + 1]), (OTHER_POWER.key, POWER_RESIDUAL.key));
        assert_eq!(keys.len(), COLUMNS.len() + 1);
        assert!(
            markdown_table("my law", &[OWN])
                .contains("| `mine` | mine | a controller's own |  | my law |")
        );
    }
}

//! The time series of a run: one table of columns ([`COLUMNS`]) drives the CSV header, every
//! row, the column table of `docs/outputs.md` and the figure code's lookups.

use std::io::Write;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use nalgebra::Matrix3;
use softgrasp_control::Controller;
use softgrasp_sim::{Diagnostics, State, System, Workspace};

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

/// When a group is in the record: always, or only for controllers that provide its data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Presence {
    /// In every record.
    Always,
    /// The controller regulates a desired attitude ([`Controller::desired_attitude`]).
    DesiredAttitude,
    /// The controller is the paper's law ([`Controller::paper`]): the nominal external forces
    /// of eqs. (35)-(38).
    NominalForces,
    /// The system compensates gravity ([`System::with_gravity_compensation`]).
    Compensation,
    /// The fingers have friction coefficients ([`System::with_friction`]).
    Friction,
    /// The controller sees the attitude through a sensor ([`System::with_sensor`]).
    Sensor,
    /// The object feels wrench pulses ([`System::with_disturbances`]).
    Disturbance,
}

/// What one row is computed from.
pub struct RowInput<'a> {
    /// Time of the row, s.
    pub t: f64,
    /// The state at `t`.
    pub state: &'a State,
    /// The workspace evaluated at `state` (contact forces, multipliers, accelerations).
    pub ws: &'a Workspace,
    /// The diagnostics at `state` (energies, dissipation, residuals, Δλ).
    pub diag: &'a Diagnostics,
    /// Number of joints `n`.
    pub n_joints: usize,
    /// `R_d(t)`, `None` for a controller without a desired attitude.
    pub desired_attitude: Option<Matrix3<f64>>,
    /// The largest power-balance residual since the previous row.
    pub power_residual: f64,
}

/// A group of columns: its names, unit, meaning, and how to get its values.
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
    /// Appends the group's values for one row.
    values: fn(&RowInput<'_>, &mut Vec<f64>),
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
        if self.unit.is_empty() {
            self.symbol.to_string()
        } else {
            format!("{} [{}]", self.symbol, self.unit)
        }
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

    /// How the group's columns read in `docs/outputs.md`.
    fn doc_names(&self) -> String {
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

fn rows3(m: &Matrix3<f64>, out: &mut Vec<f64>) {
    out.extend((0..3).flat_map(|i| (0..3).map(move |j| m[(i, j)])));
}

/// The record's columns, in order. `docs/outputs.md` holds [`markdown_table`] of them (a test
/// compares).
pub const COLUMNS: &[ColumnGroup] = &[
    TIME,
    JOINT_POSITION,
    JOINT_VELOCITY,
    ColumnGroup {
        key: "x_",
        symbol: "x",
        repeat: Repeat::Xyz,
        unit: "m",
        meaning: "object centre of mass, world",
        presence: Presence::Always,
        values: |r, v| v.extend(r.state.p_WO.iter()),
    },
    OBJECT_VELOCITY,
    ATTITUDE,
    DESIRED_ATTITUDE,
    ANGULAR_VELOCITY,
    ATTITUDE_ERROR,
    FORCE,
    ColumnGroup {
        key: "lambda_",
        symbol: "λ",
        repeat: Repeat::PerFingerXZ,
        unit: "N",
        meaning: "rolling-constraint multipliers (eq. 13), alternating per finger",
        presence: Presence::Always,
        values: |r, v| v.extend(r.ws.lambda.iter()),
    },
    PENETRATION,
    ENERGY,
    JOINT_DISSIPATION,
    TWIST_DISSIPATION,
    NORMAL_DISSIPATION,
    OTHER_POWER,
    DELTA_LAMBDA_Q,
    DELTA_LAMBDA_X,
    DELTA_LAMBDA_W,
    DL_MISMATCH,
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

/// `mu_needed_<i>`.
pub const FRICTION_NEEDED: ColumnGroup = ColumnGroup {
    key: "mu_needed_",
    symbol: "μ needed",
    repeat: Repeat::PerFinger,
    unit: "",
    meaning: "`|(λ_iX, λ_iZ)| / f_i`: the smallest friction coefficient that holds finger i without slipping",
    presence: Presence::Always,
    values: |r, v| v.extend(r.diag.friction_ratio.iter()),
};
/// `slip_margin_<i>`.
pub const SLIP_MARGIN: ColumnGroup = ColumnGroup {
    key: "slip_margin_",
    symbol: "slip margin",
    repeat: Repeat::PerFinger,
    unit: "N",
    meaning: "`μ_i f_i − |(λ_iX, λ_iZ)|`; negative: the contact would slip",
    presence: Presence::Friction,
    values: |r, v| v.extend(r.diag.slip_margin.iter()),
};
/// `ug_<joint>`.
pub const COMPENSATION: ColumnGroup = ColumnGroup {
    key: "ug_",
    symbol: "u_g",
    repeat: Repeat::PerJoint,
    unit: "N·m or N",
    meaning: "gravity compensation `g(q) − (m̂/N) Σ J_0iᵀ g` added to the law's torques",
    presence: Presence::Compensation,
    values: |r, v| v.extend(r.ws.compensation.iter()),
};
/// `Rm_00` … `Rm_22`.
pub const MEASURED_ATTITUDE: ColumnGroup = ColumnGroup {
    key: "Rm_",
    symbol: "R_m",
    repeat: Repeat::Matrix,
    unit: "",
    meaning: "the attitude the controller sees (sampled, delayed, noisy), row-major",
    presence: Presence::Sensor,
    values: |r, v| rows3(&r.ws.measured_attitude, v),
};
/// `sensor_error`.
pub const SENSOR_ERROR: ColumnGroup = ColumnGroup {
    key: "sensor_error",
    symbol: "sensor error",
    repeat: Repeat::Once,
    unit: "rad",
    meaning: "angle of `R_measured Rᵀ`",
    presence: Presence::Sensor,
    values: |r, v| {
        let error = r.ws.measured_attitude * r.state.R_WO.transpose();
        v.push(softgrasp_spatial::so3::log(&error).norm());
    },
};
/// `Fd_x`, `Fd_y`, `Fd_z`.
pub const DISTURBANCE_FORCE: ColumnGroup = ColumnGroup {
    key: "Fd_",
    symbol: "F_d",
    repeat: Repeat::Xyz,
    unit: "N",
    meaning: "disturbance force on the object's centre of mass, world",
    presence: Presence::Disturbance,
    values: |r, v| v.extend(r.ws.disturbance_force_W.iter()),
};
/// `Td_x`, `Td_y`, `Td_z`.
pub const DISTURBANCE_TORQUE: ColumnGroup = ColumnGroup {
    key: "Td_",
    symbol: "T_d",
    repeat: Repeat::Xyz,
    unit: "N·m",
    meaning: "disturbance torque on the object, world",
    presence: Presence::Disturbance,
    values: |r, v| v.extend(r.ws.disturbance_torque_W.iter()),
};
/// `P_dist`.
pub const DISTURBANCE_POWER: ColumnGroup = ColumnGroup {
    key: "P_dist",
    symbol: "P_d",
    repeat: Repeat::Once,
    unit: "W",
    meaning: "the disturbance's power `F_dᵀẋ + τ_dᵀω` (enters the energy balance)",
    presence: Presence::Disturbance,
    values: |r, v| v.push(r.diag.disturbance_power),
};

/// `t`.
pub const TIME: ColumnGroup = ColumnGroup {
    key: "t",
    symbol: "t",
    repeat: Repeat::Once,
    unit: "s",
    meaning: "time since the start of attitude control",
    presence: Presence::Always,
    values: |r, v| v.push(r.t),
};
/// `q_<joint>`.
pub const JOINT_POSITION: ColumnGroup = ColumnGroup {
    key: "q_",
    symbol: "q",
    repeat: Repeat::PerJoint,
    unit: "rad or m",
    meaning: "joint positions",
    presence: Presence::Always,
    values: |r, v| v.extend(r.state.q.iter()),
};
/// `qd_<joint>`.
pub const JOINT_VELOCITY: ColumnGroup = ColumnGroup {
    key: "qd_",
    symbol: "dq/dt",
    repeat: Repeat::PerJoint,
    unit: "rad/s or m/s",
    meaning: "joint velocities",
    presence: Presence::Always,
    values: |r, v| v.extend(r.state.v.rows(0, r.n_joints).iter()),
};
/// `xd_x`, `xd_y`, `xd_z`.
pub const OBJECT_VELOCITY: ColumnGroup = ColumnGroup {
    key: "xd_",
    symbol: "dx/dt",
    repeat: Repeat::Xyz,
    unit: "m/s",
    meaning: "its velocity",
    presence: Presence::Always,
    values: |r, v| v.extend(r.state.v.rows(r.n_joints, 3).iter()),
};
/// `R_00` … `R_22`.
pub const ATTITUDE: ColumnGroup = ColumnGroup {
    key: "R_",
    symbol: "R",
    repeat: Repeat::Matrix,
    unit: "",
    meaning: "object attitude (world from object), row-major; column k is `r_k`",
    presence: Presence::Always,
    values: |r, v| rows3(&r.state.R_WO, v),
};
/// `Rd_00` … `Rd_22`.
pub const DESIRED_ATTITUDE: ColumnGroup = ColumnGroup {
    key: "Rd_",
    symbol: "R_d",
    repeat: Repeat::Matrix,
    unit: "",
    meaning: "desired attitude, row-major",
    presence: Presence::DesiredAttitude,
    values: |r, v| rows3(&r.desired_attitude.unwrap_or_else(Matrix3::zeros), v),
};
/// `w_x`, `w_y`, `w_z`.
pub const ANGULAR_VELOCITY: ColumnGroup = ColumnGroup {
    key: "w_",
    symbol: "ω",
    repeat: Repeat::Xyz,
    unit: "rad/s",
    meaning: "object angular velocity, world",
    presence: Presence::Always,
    values: |r, v| v.extend(r.state.v.rows(r.n_joints + 3, 3).iter()),
};
/// `attitude_error`.
pub const ATTITUDE_ERROR: ColumnGroup = ColumnGroup {
    key: "attitude_error",
    symbol: "attitude error",
    repeat: Repeat::Once,
    unit: "rad",
    meaning: "angle of `R R_dᵀ`",
    presence: Presence::DesiredAttitude,
    values: |r, v| v.push(r.diag.attitude_error.unwrap_or(f64::NAN)),
};
/// `f_<i>`.
pub const FORCE: ColumnGroup = ColumnGroup {
    key: "f_",
    symbol: "f",
    repeat: Repeat::PerFinger,
    unit: "N",
    meaning: "normal force of finger i (eq. 9)",
    presence: Presence::Always,
    values: |r, v| v.extend(r.ws.contact.contacts.iter().map(|c| c.normal_force)),
};
/// `dr_<i>`.
pub const PENETRATION: ColumnGroup = ColumnGroup {
    key: "dr_",
    symbol: "Δr",
    repeat: Repeat::PerFinger,
    unit: "m",
    meaning: "`Δr_i`, fingertip centre to face",
    presence: Presence::Always,
    values: |r, v| v.extend(r.ws.contact.contacts.iter().map(|c| c.delta_r)),
};
/// `E`.
pub const ENERGY: ColumnGroup = ColumnGroup {
    key: "E",
    symbol: "E",
    repeat: Repeat::Once,
    unit: "J",
    meaning: "total energy `½vᵀMv + V_c + P` (`V_c` the controller's potentials, `V_s + V_o` for the paper's law; + the gravity potential when gravity is on)",
    presence: Presence::Always,
    values: |r, v| v.push(r.diag.energy),
};
/// `diss_joint`.
pub const JOINT_DISSIPATION: ColumnGroup = ColumnGroup {
    key: "diss_joint",
    symbol: "joint dissipation",
    repeat: Repeat::Once,
    unit: "W",
    meaning: "power the controller dissipates: `q̇ᵀ C q̇` for the paper's law",
    presence: Presence::Always,
    values: |r, v| v.push(r.diag.control_dissipation),
};
/// `diss_twist`.
pub const TWIST_DISSIPATION: ColumnGroup = ColumnGroup {
    key: "diss_twist",
    symbol: "twist dissipation",
    repeat: Repeat::Once,
    unit: "W",
    meaning: "`Σ b_i (C_iYᵀ(ω − ω_i))²` (eq. 10)",
    presence: Presence::Always,
    values: |r, v| v.push(r.diag.twist_power),
};
/// `diss_normal`.
pub const NORMAL_DISSIPATION: ColumnGroup = ColumnGroup {
    key: "diss_normal",
    symbol: "normal dissipation",
    repeat: Repeat::Once,
    unit: "W",
    meaning: "`Σ ξ_i Δṙ_i²` (eq. 9)",
    presence: Presence::Always,
    values: |r, v| v.push(r.diag.normal_damping_power),
};
/// `D`.
pub const OTHER_POWER: ColumnGroup = ColumnGroup {
    key: "D",
    symbol: "D",
    repeat: Repeat::Once,
    unit: "W",
    meaning: "the rest of the controller's power, of either sign: `K_o Σ (ω_i − ω)ᵀ B` for the paper's law, `−q̇ᵀu` for a controller that declares no potential",
    presence: Presence::Always,
    values: |r, v| v.push(r.diag.control_other_power),
};
/// `dlq_<joint>`.
pub const DELTA_LAMBDA_Q: ColumnGroup = ColumnGroup {
    key: "dlq_",
    symbol: "Δλ_q",
    repeat: Repeat::PerJoint,
    unit: "N·m or N",
    meaning: "`Δλ_q` from eq. (36)",
    presence: Presence::NominalForces,
    values: |r, v| {
        if let Some(f) = &r.diag.nominal_forces {
            v.extend(f.printed.rows(0, r.n_joints).iter());
        }
    },
};
/// `dlx_x`, `dlx_y`, `dlx_z`.
pub const DELTA_LAMBDA_X: ColumnGroup = ColumnGroup {
    key: "dlx_",
    symbol: "Δλ_x",
    repeat: Repeat::Xyz,
    unit: "N",
    meaning: "`Δλ_x` from eq. (37)",
    presence: Presence::NominalForces,
    values: |r, v| {
        if let Some(f) = &r.diag.nominal_forces {
            v.extend(f.printed.rows(r.n_joints, 3).iter());
        }
    },
};
/// `dlw_x`, `dlw_y`, `dlw_z`.
pub const DELTA_LAMBDA_W: ColumnGroup = ColumnGroup {
    key: "dlw_",
    symbol: "Δλ_ω",
    repeat: Repeat::Xyz,
    unit: "N·m",
    meaning: "`Δλ_ω` from eq. (38)",
    presence: Presence::NominalForces,
    values: |r, v| {
        if let Some(f) = &r.diag.nominal_forces {
            v.extend(f.printed.rows(r.n_joints + 3, 3).iter());
        }
    },
};
/// `dl_mismatch`.
pub const DL_MISMATCH: ColumnGroup = ColumnGroup {
    key: "dl_mismatch",
    symbol: "Δλ mismatch",
    repeat: Repeat::Once,
    unit: "",
    meaning: "max abs difference between Δλ from eqs. (36)-(38) and from the accelerations",
    presence: Presence::NominalForces,
    values: |r, v| v.push(r.diag.nominal_forces.as_ref().map_or(f64::NAN, |f| f.mismatch())),
};
/// `power_residual`.
pub const POWER_RESIDUAL: ColumnGroup = ColumnGroup {
    key: "power_residual",
    symbol: "power residual",
    repeat: Repeat::Once,
    unit: "W",
    meaning: "the energy balance along the computed motion: the largest, over the integration steps since the previous row, of `(E_k − E_{k−1})/h − ½(Ė_k + Ė_{k−1})` with `Ė = −(diss_joint + diss_twist + diss_normal + D) + P_dist` (docs/model.md); O(h²) for RK4 steps, about `|P_dist|/2` at a disturbance's edges, and not a balance at all with a `[sensor]` (docs/model.md §12 c)",
    presence: Presence::Always,
    values: |r, v| v.push(r.power_residual),
};
/// `constraint_residual`.
pub const CONSTRAINT_RESIDUAL: ColumnGroup = ColumnGroup {
    key: "constraint_residual",
    symbol: "constraint residual",
    repeat: Repeat::Once,
    unit: "m/s",
    meaning: "`‖A v‖₂`",
    presence: Presence::Always,
    values: |r, v| v.push(r.diag.constraint_residual),
};

/// The column table of `docs/outputs.md`: one line per group.
pub fn markdown_table() -> String {
    let mut s = String::from(
        "| columns | in figures | meaning | unit | present |\n|---|---|---|---|---|\n",
    );
    for g in COLUMNS {
        let presence = match g.presence {
            Presence::Always => "always",
            Presence::DesiredAttitude => "controllers with a desired attitude",
            Presence::NominalForces => "the paper's law",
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

/// A number as the CSV writes it: shortest round-trip digits (ryu's), scientific
/// notation outside `[1e-4, 1e15)`.
pub fn format_number(x: f64) -> String {
    let mut text = String::new();
    push_number(x, &mut text);
    text
}

/// Writes `row` as one CSV record, each number by [`push_number`], through the text buffer
/// `buf` (reused: no allocation per number).
pub(crate) fn write_number_row<W: Write>(
    writer: &mut csv::Writer<W>,
    row: &[f64],
    buf: &mut String,
) -> csv::Result<()> {
    for &x in row {
        buf.clear();
        push_number(x, buf);
        writer.write_field(buf.as_bytes())?;
    }
    writer.write_record(None::<&[u8]>)
}

/// Appends the text of `x` to `out`: the shortest digits that read back as `x` (ryu's),
/// laid out as [`softgrasp_message::Num`] lays them out, positional for `|x|` in
/// [`Num::POSITIONAL`](softgrasp_message::Num::POSITIONAL), else `d.ddde-k` or `d.dddek`.
/// That is `Num`'s text (std's formatting), but where `x` lies exactly halfway between two
/// shortest digit strings (ryu takes the even one, std the upper; the tests check that these
/// ties are the only difference). Faster than std's formatting, the largest cost of a
/// streamed record.
pub(crate) fn push_number(x: f64, out: &mut String) {
    use std::fmt::Write as _;
    let a = x.abs();
    // std's text for zero and non-finite numbers.
    if a == 0.0 {
        out.push_str(if x.is_sign_negative() { "-0" } else { "0" });
        return;
    }
    if !a.is_finite() {
        out.push_str(if a.is_nan() {
            "NaN"
        } else if x < 0.0 {
            "-inf"
        } else {
            "inf"
        });
        return;
    }
    let mut ryu = ryu::Buffer::new();
    // Where ryu's layout is Num's already: positional but for ryu's ".0" on whole numbers,
    // and scientific outside ryu's positional range [1e-5, 1e16).
    if softgrasp_message::Num::POSITIONAL.contains(&a) {
        let text = ryu.format_finite(x);
        out.push_str(text.strip_suffix(".0").unwrap_or(text));
        return;
    }
    if !(1e-5..1e16).contains(&a) {
        out.push_str(ryu.format_finite(x));
        return;
    }
    // In between, |x| in [1e-5, 1e-4) or [1e15, 1e16), ryu writes "0.0000123" or
    // "1234567890123456.0" where Num writes "1.23e-5" or "1.234567890123456e15": its digits,
    // x = digits × 10^k, rewritten.
    let text = ryu.format_finite(a);
    let (int_part, frac_part) = text.split_once('.').unwrap_or((text, ""));
    let digits = int_part.bytes().chain(frac_part.bytes());
    // At most 17 significant digits (ryu's whole text is at most 24 bytes).
    let mut sig = [0u8; 24];
    let mut len = 0;
    for d in digits.skip_while(|&d| d == b'0') {
        sig[len] = d;
        len += 1;
    }
    let mut k = -(frac_part.len() as i32);
    while len > 1 && sig[len - 1] == b'0' {
        len -= 1;
        k += 1;
    }
    // ASCII digits only.
    let sig = std::str::from_utf8(&sig[..len]).unwrap_or("0");
    if x < 0.0 {
        out.push('-');
    }
    let (first, rest) = sig.split_at(1);
    out.push_str(first);
    if !rest.is_empty() {
        out.push('.');
        out.push_str(rest);
    }
    // Formatting into a String cannot fail.
    let _ = write!(out, "e{}", k + len as i32 - 1);
}

/// Where rows go.
enum Rows {
    /// Kept in memory, row-major.
    Memory(Vec<f64>),
    /// Streamed as CSV text by a writer thread.
    Csv(CsvPipe),
}

/// Rows per batch handed to a streamed record's writer thread.
const BATCH_ROWS: usize = 32;
/// Batches in flight between the run and the writer thread (the run waits for an empty one
/// when the writer falls this far behind).
const BATCHES: usize = 4;

/// A streamed record's writer thread and the two queues between it and the run: batches of
/// rows go to it, emptied batches come back (no allocation per row), the text goes out. The
/// CSV text, the largest cost of recording, is thus written beside the simulation, not in
/// its way.
struct CsvPipe {
    /// The batch being filled, row-major.
    batch: Vec<f64>,
    /// Full batches to the writer; `None` once finished.
    full: Option<SyncSender<Vec<f64>>>,
    /// Emptied batches back from it.
    empty: Receiver<Vec<f64>>,
    /// Set by the writer at its first error (or if it panics).
    failed: Arc<AtomicBool>,
    /// The writer thread, until finished.
    writer: Option<JoinHandle<Result<(), String>>>,
    /// What finishing gave: the first error, or `Ok` once everything was flushed.
    outcome: Option<Result<(), String>>,
}

/// Sets the writer's failure flag if its thread unwinds.
struct FailOnPanic(Arc<AtomicBool>);

impl Drop for FailOnPanic {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.store(true, Ordering::Relaxed);
        }
    }
}

impl CsvPipe {
    /// Starts the writer thread on `out`, which writes `header` first. A thread that cannot
    /// start is the record's write error.
    fn start(out: Box<dyn Write + Send>, header: Vec<String>, width: usize) -> Self {
        let (full_tx, full_rx) = sync_channel::<Vec<f64>>(BATCHES);
        let (empty_tx, empty_rx) = sync_channel::<Vec<f64>>(BATCHES);
        for _ in 0..BATCHES - 1 {
            // Cannot fail: the receiver is alive and the queue has room.
            let _ = empty_tx.send(Vec::with_capacity(BATCH_ROWS * width));
        }
        let failed = Arc::new(AtomicBool::new(false));
        let guard = FailOnPanic(Arc::clone(&failed));
        let spawned = std::thread::Builder::new().name("csv writer".into()).spawn(move || {
            let result = write_batches(out, &header, width, &full_rx, &empty_tx);
            if result.is_err() {
                guard.0.store(true, Ordering::Relaxed);
            }
            result
        });
        let (writer, outcome) = match spawned {
            Ok(writer) => (Some(writer), None),
            Err(e) => {
                failed.store(true, Ordering::Relaxed);
                (None, Some(Err(format!("cannot start the CSV writer thread: {e}"))))
            }
        };
        Self {
            batch: Vec::with_capacity(BATCH_ROWS * width),
            full: Some(full_tx),
            empty: empty_rx,
            failed,
            writer,
            outcome,
        }
    }

    /// Appends `row`; hands the batch over when it is full.
    fn push(&mut self, row: &[f64]) {
        self.batch.extend_from_slice(row);
        if self.batch.len() >= BATCH_ROWS * row.len() {
            self.hand_over();
        }
    }

    /// Sends the batch being filled and takes an emptied one (waiting for the writer if all
    /// are in flight). A writer that has stopped (its error is set) or finished takes nothing
    /// more: the rows are dropped.
    fn hand_over(&mut self) {
        let next = match (&self.full, self.writer.is_some()) {
            (Some(_), true) => self.empty.recv().ok(),
            _ => None,
        };
        let Some(mut next) = next else {
            self.batch.clear();
            return;
        };
        next.clear();
        let batch = std::mem::replace(&mut self.batch, next);
        if self.full.as_ref().is_none_or(|full| full.send(batch).is_err()) {
            self.batch.clear();
        }
    }

    /// Hands over the last rows and waits for the writer to write and flush them; the same
    /// outcome when called again.
    fn finish(&mut self) -> Result<(), String> {
        if let Some(full) = self.full.take()
            && !self.batch.is_empty()
        {
            // The writer has room for it: it holds at most the other batches.
            let _ = full.send(std::mem::take(&mut self.batch));
        }
        if let Some(writer) = self.writer.take() {
            let result = writer.join().unwrap_or_else(|_| Err("the CSV writer panicked".into()));
            self.outcome = Some(result);
        }
        self.outcome.clone().unwrap_or(Ok(()))
    }
}

impl Drop for CsvPipe {
    /// A record dropped without [`Record::finish`] still writes every row it took.
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// The writer thread: the header, then every batch's rows, each batch sent back emptied;
/// flushes when the run's side hangs up. Stops at the first error.
fn write_batches(
    out: Box<dyn Write + Send>,
    header: &[String],
    width: usize,
    full: &Receiver<Vec<f64>>,
    empty: &SyncSender<Vec<f64>>,
) -> Result<(), String> {
    let mut writer = csv::WriterBuilder::new().has_headers(false).from_writer(out);
    writer.write_record(header).map_err(|e| e.to_string())?;
    let mut text = String::new();
    for batch in full {
        for row in batch.chunks_exact(width.max(1)) {
            write_number_row(&mut writer, row, &mut text).map_err(|e| e.to_string())?;
        }
        // The run's side may have finished already.
        let _ = empty.send(batch);
    }
    writer.flush().map_err(|e| e.to_string())
}

/// What the summary needs from the rows, kept as they pass.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RowStats {
    /// Rows recorded.
    pub rows: usize,
    /// Time of the first row, s.
    pub first_t: Option<f64>,
    /// Time of the last row, s.
    pub last_t: Option<f64>,
    /// Attitude error at the first row, rad (`None` without a desired attitude).
    pub first_attitude_error: Option<f64>,
    /// Attitude error at the last row, rad (`None` without a desired attitude).
    pub last_attitude_error: Option<f64>,
    /// `E` at the first row, J.
    pub first_energy: Option<f64>,
    /// `E` at the last row, J.
    pub last_energy: Option<f64>,
    /// Largest rise of `E` between consecutive rows (0 if it never rises).
    pub max_energy_increase: f64,
    /// Largest `|E|` of any row.
    pub max_abs_energy: f64,
    /// The largest `constraint_residual` (`‖A v‖₂`) of any row, m/s.
    pub max_constraint_residual: f64,
    /// The largest `power_residual` of any row, W.
    pub max_power_residual: f64,
    /// The largest `dl_mismatch` of any row (the paper's law only).
    pub max_delta_lambda_mismatch: Option<f64>,
    /// The largest attitude error of any row, rad.
    pub max_attitude_error: Option<f64>,
    /// The largest `mu_needed_<i>` over every step and finger: the friction the run needs.
    pub max_friction_needed: f64,
    /// The smallest slip margin over every step, with its finger and time (with friction).
    pub min_slip_margin: Option<SlipEvent>,
    /// The first step at which a slip margin was negative.
    pub first_slip: Option<SlipEvent>,
}

/// A slip margin at one step: `μ_i f_i - |(λ_iX, λ_iZ)|` (N) of finger `finger` (from 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipEvent {
    /// Time of the step, s.
    pub t: f64,
    /// The finger (index from 0).
    pub finger: usize,
    /// The slip margin, N.
    pub margin: f64,
}

/// The recorded rows of a run, in memory or streamed to CSV, with their header and running
/// statistics.
pub struct Record {
    header: Vec<String>,
    groups: Vec<&'static ColumnGroup>,
    n_joints: usize,
    rows: Rows,
    row: Vec<f64>,
    stats: RowStats,
    /// The energy balance between observed states: `(t, E, dE/dt)` of the last one, and the
    /// largest residual since the last row.
    last: Option<(f64, f64, f64)>,
    power_residual: f64,
}

impl Record {
    /// An empty in-memory record for `system` under `controller`.
    pub fn new<C: Controller + ?Sized>(system: &System, controller: &C) -> Self {
        Self::with_rows(system, controller, Rows::Memory(Vec::new()))
    }

    /// A record that streams its header and its rows to `out` as CSV (`docs/outputs.md`),
    /// keeping nothing but the statistics in memory. A writer thread writes the text, in
    /// batches of rows; call [`Record::finish`] to wait for it and learn of a write error
    /// (dropping the record also waits, and drops the error).
    pub fn streaming<C: Controller + ?Sized>(
        system: &System,
        controller: &C,
        out: Box<dyn Write + Send>,
    ) -> Self {
        let mut record = Self::with_rows(system, controller, Rows::Memory(Vec::new()));
        let pipe = CsvPipe::start(out, record.header.clone(), record.width());
        record.rows = Rows::Csv(pipe);
        record
    }

    fn with_rows<C: Controller + ?Sized>(system: &System, controller: &C, rows: Rows) -> Self {
        let joints: Vec<&str> = system.model().joint_names().collect();
        let present = |p: Presence| match p {
            Presence::Always => true,
            Presence::DesiredAttitude => controller.desired_attitude(0.0).is_some(),
            Presence::NominalForces => controller.paper().is_some(),
            Presence::Compensation => system.compensated_object_mass().is_some(),
            Presence::Friction => system.friction().is_some(),
            Presence::Sensor => system.sensor().is_some(),
            Presence::Disturbance => !system.disturbances().is_empty(),
        };
        let groups: Vec<&'static ColumnGroup> =
            COLUMNS.iter().filter(|g| present(g.presence)).collect();
        let header: Vec<String> =
            groups.iter().flat_map(|g| g.names(&joints, system.n_fingers())).collect();
        Self {
            row: Vec::with_capacity(header.len()),
            header,
            groups,
            n_joints: system.n_joints(),
            rows,
            stats: RowStats::default(),
            last: None,
            power_residual: 0.0,
        }
    }

    /// The column names.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Number of columns.
    pub fn width(&self) -> usize {
        self.header.len()
    }

    /// Rows recorded so far.
    pub fn len(&self) -> usize {
        self.stats.rows
    }

    /// Whether no row has been recorded.
    pub fn is_empty(&self) -> bool {
        self.stats.rows == 0
    }

    /// The running statistics.
    pub fn stats(&self) -> &RowStats {
        &self.stats
    }

    /// The rows, row-major, for an in-memory record (`None` when streamed).
    pub fn values(&self) -> Option<&[f64]> {
        match &self.rows {
            Rows::Memory(v) => Some(v),
            Rows::Csv(_) => None,
        }
    }

    /// The rows of an in-memory record, moved out (the record keeps none); empty for a
    /// streamed one.
    pub fn take_values(&mut self) -> Vec<f64> {
        match &mut self.rows {
            Rows::Memory(v) => std::mem::take(v),
            Rows::Csv(_) => Vec::new(),
        }
    }

    /// Row `k` of an in-memory record.
    pub fn row(&self, k: usize) -> Option<&[f64]> {
        self.values()?.get(k * self.width()..(k + 1) * self.width())
    }

    /// The values of the column called `name` of an in-memory record.
    pub fn column(&self, name: &str) -> Option<impl Iterator<Item = f64> + '_> {
        let c = self.header.iter().position(|h| h == name)?;
        Some(self.values()?.iter().skip(c).step_by(self.width()).copied())
    }

    /// Take part in the energy balance (call at every integration step, rows or not): the
    /// power residual compares the change of `E` between consecutive observed states with
    /// the trapezoid of the predicted rates, `(E_k - E_{k-1}) / Δt - ½ (Ė_k + Ė_{k-1})`, the
    /// exact power balance along the computed motion (to O(Δt²)). It also tracks the
    /// friction the run needs and the slip margins, from `diag`'s friction fields
    /// ([`softgrasp_sim::compute_friction`]).
    pub fn observe(&mut self, diag: &Diagnostics) {
        if let Some((t0, e0, rate0)) = self.last
            && diag.t > t0
        {
            let r = (diag.energy - e0) / (diag.t - t0) - 0.5 * (diag.energy_rate + rate0);
            self.power_residual = self.power_residual.max(r.abs());
        }
        self.last = Some((diag.t, diag.energy, diag.energy_rate));
        let s = &mut self.stats;
        let needed = diag.friction_ratio.iter().copied().fold(s.max_friction_needed, f64::max);
        s.max_friction_needed = needed;
        let worst = diag.slip_margin.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1));
        if let Some((finger, &margin)) = worst {
            let event = SlipEvent { t: diag.t, finger, margin };
            if s.min_slip_margin.is_none_or(|m| margin < m.margin) {
                s.min_slip_margin = Some(event);
            }
            if margin < 0.0 && s.first_slip.is_none() {
                s.first_slip = Some(event);
            }
        }
    }

    /// Append the state at `diag.t`; `ws` and `diag` must hold this state's evaluation. The
    /// row's power residual is the largest one observed since the previous row.
    pub fn push<C: Controller + ?Sized>(
        &mut self,
        controller: &C,
        state: &State,
        ws: &Workspace,
        diag: &Diagnostics,
    ) {
        let input = RowInput {
            t: diag.t,
            state,
            ws,
            diag,
            n_joints: self.n_joints,
            desired_attitude: controller.desired_attitude(diag.t),
            power_residual: std::mem::take(&mut self.power_residual),
        };
        self.row.clear();
        for g in &self.groups {
            (g.values)(&input, &mut self.row);
        }
        debug_assert_eq!(self.row.len(), self.header.len(), "a row must fill every column");
        self.update_stats(&input);
        match &mut self.rows {
            Rows::Memory(v) => v.extend_from_slice(&self.row),
            Rows::Csv(pipe) => pipe.push(&self.row),
        }
    }

    fn update_stats(&mut self, r: &RowInput<'_>) {
        let s = &mut self.stats;
        let (e, error) = (r.diag.energy, r.diag.attitude_error);
        if let Some(e0) = s.last_energy {
            s.max_energy_increase = s.max_energy_increase.max(e - e0);
        }
        s.rows += 1;
        s.first_t.get_or_insert(r.t);
        s.last_t = Some(r.t);
        if s.first_attitude_error.is_none() {
            s.first_attitude_error = error;
        }
        s.last_attitude_error = error;
        if let Some(e) = error {
            s.max_attitude_error = Some(s.max_attitude_error.map_or(e, |m| m.max(e)));
        }
        s.first_energy.get_or_insert(e);
        s.last_energy = Some(e);
        s.max_abs_energy = s.max_abs_energy.max(e.abs());
        s.max_constraint_residual = s.max_constraint_residual.max(r.diag.constraint_residual);
        s.max_power_residual = s.max_power_residual.max(r.power_residual);
        if let Some(f) = &r.diag.nominal_forces {
            let m = s.max_delta_lambda_mismatch.unwrap_or(0.0);
            s.max_delta_lambda_mismatch = Some(m.max(f.mismatch()));
        }
    }

    /// Waits for a streamed record's writer to write and flush every row; its first write
    /// error, if any.
    pub fn finish(&mut self) -> Result<(), String> {
        match &mut self.rows {
            Rows::Memory(_) => Ok(()),
            Rows::Csv(pipe) => pipe.finish(),
        }
    }

    /// Whether a streamed record has failed to write (the run should stop).
    pub fn failed(&self) -> bool {
        matches!(&self.rows, Rows::Csv(pipe) if pipe.failed.load(Ordering::Relaxed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_column_has_a_label_in_physical_terms() {
        assert_eq!(DELTA_LAMBDA_Q.label("f1_j3"), "Δλ_q f1_j3");
        assert_eq!(ANGULAR_VELOCITY.label("x"), "ω (x)");
        assert_eq!(ATTITUDE.label("01"), "R (0,1)");
        assert_eq!(FORCE.label("2"), "f finger 2");
        assert_eq!(ATTITUDE_ERROR.label(""), "attitude error");
        let lambda = COLUMNS.iter().find(|g| g.key == "lambda_").unwrap();
        assert_eq!(lambda.label("Z_3"), "λ Z finger 3");
        // No symbol is a column name, and no two groups share one.
        let mut symbols: Vec<&str> = COLUMNS.iter().map(|g| g.symbol).collect();
        assert!(COLUMNS.iter().all(|g| g.symbol != g.key || g.symbol.len() == 1), "{symbols:?}");
        symbols.sort_unstable();
        let n = symbols.len();
        symbols.dedup();
        assert_eq!(symbols.len(), n, "a symbol used twice");
    }

    /// `push_number` reads back to the same number, and writes what `Num` (std's formatting)
    /// writes, the same shortest digits in the same layout, except where two digit
    /// strings of that length are equally close (then ryu rounds to even, std up: `1e15 +
    /// 0.25` is `1.0000000000000002e15` here, `…03e15` there). Checked on special values, on
    /// both sides of the layout's thresholds, on powers and short decimals, and on random bit
    /// patterns and random numbers of everyday magnitudes.
    #[test]
    fn number_text_is_std_text_but_at_ties() {
        let mut values = vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1.0,
            0.1,
            1.0 / 3.0,
            0.1 + 0.2,
            100.0,
            12345.678,
            123456789012345.6,
            999999999999999.9,
            1.5e-5,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::EPSILON,
        ];
        // Num's layout thresholds and ryu's.
        for threshold in [1e-5, 1e-4, 1e15, 1e16] {
            let (mut below, mut above) = (threshold, threshold);
            for _ in 0..50 {
                values.extend([below, above]);
                below = f64::from_bits(below.to_bits() - 1);
                above = f64::from_bits(above.to_bits() + 1);
            }
        }
        for i in -30..30 {
            values.extend([10f64.powi(i), 1.5 * 10f64.powi(i), 2f64.powi(3 * i)]);
        }
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        for _ in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
            values.extend([f64::from_bits(state), unit * 10f64.powi((state % 40) as i32 - 20)]);
        }
        let (mut out, mut ties) = (String::new(), 0);
        for x in values.iter().flat_map(|&x| [x, -x]) {
            out.clear();
            push_number(x, &mut out);
            let expected = softgrasp_message::Num(x).to_string();
            let back = out.parse::<f64>().map(f64::to_bits);
            assert!(x.is_nan() || back == Ok(x.to_bits()), "{out} does not read back as {x:e}");
            if out != expected {
                // A tie: as short, and x exactly halfway between the two (its exact decimal
                // expansion is the lower digit string, then 5).
                let (a, b) = (significant(&out), significant(&expected));
                let exact = significant(&format!("{:.60e}", x.abs()));
                let halfway = format!("{}5", a.min(b));
                let is_tie = out.len() == expected.len()
                    && exact.trim_end_matches('0') == halfway.trim_end_matches('0');
                assert!(is_tie, "{out} against {expected} for {x:e}");
                ties += 1;
            }
        }
        // The checks above met ties (around 1e15, where ulps are short binary fractions).
        assert!(ties > 0);
    }

    /// The significant digits of a number's text, without sign, point, exponent or leading
    /// zeros.
    fn significant(text: &str) -> String {
        let mantissa = text.split('e').next().unwrap_or(text);
        let digits = mantissa.chars().filter(char::is_ascii_digit);
        digits.skip_while(|&d| d == '0').collect()
    }
}

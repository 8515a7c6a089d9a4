//! The time series of a run: the record's column groups (softgrasp-record's [`COLUMNS`] with
//! the controller's own in their place) drive the CSV header and every row; each system group
//! takes its values from the simulation here ([`VALUES`]), the controller's from
//! [`Controller::diagnostics`].

use std::io::Write;

use nalgebra::{DVector, Matrix3};
use softgrasp_control::Controller;
use softgrasp_record::{
    ANGULAR_VELOCITY, ATTITUDE, ATTITUDE_ERROR, COMPENSATION, CONSTRAINT_RESIDUAL, CsvStream,
    DESIRED_ATTITUDE, DISTURBANCE_FORCE, DISTURBANCE_POWER, DISTURBANCE_TORQUE, ENERGY, FORCE,
    FRICTION_NEEDED, GroupInfo, JOINT_DISSIPATION, JOINT_POSITION, JOINT_VELOCITY,
    MEASURED_ATTITUDE, MULTIPLIERS, NORMAL_DISSIPATION, OBJECT_POSITION, OBJECT_VELOCITY,
    OTHER_POWER, PENETRATION, POWER_RESIDUAL, Presence, SENSOR_ERROR, SLIP_MARGIN, TIME,
    TWIST_DISSIPATION, WriteError, record_groups,
};
use softgrasp_sim::{Diagnostics, State, System, Workspace};

/// What one row is computed from.
pub struct RowInput<'a> {
    /// Time of the row, s.
    pub t: f64,
    /// The state at `t`.
    pub state: &'a State,
    /// The workspace evaluated at `state` (contact forces, multipliers, accelerations).
    pub ws: &'a Workspace,
    /// The diagnostics at `state` (energies, dissipation, friction, residuals).
    pub diag: &'a Diagnostics,
    /// Number of joints `n`.
    pub n_joints: usize,
    /// `R_d(t)`, `None` for a controller without a desired attitude.
    pub desired_attitude: Option<Matrix3<f64>>,
    /// The largest power-balance residual since the previous row.
    pub power_residual: f64,
}

/// How a system group appends its values for one row.
type Values = fn(&RowInput<'_>, &mut Vec<f64>);

/// Each system group's values, in the order of [`COLUMNS`] (a test compares the keys).
const VALUES: &[(&str, Values)] = &[
    (TIME.key, |r, v| v.push(r.t)),
    (JOINT_POSITION.key, |r, v| v.extend(r.state.q.iter())),
    (JOINT_VELOCITY.key, |r, v| v.extend(r.state.v.rows(0, r.n_joints).iter())),
    (OBJECT_POSITION.key, |r, v| v.extend(r.state.p_WO.iter())),
    (OBJECT_VELOCITY.key, |r, v| v.extend(r.state.v.rows(r.n_joints, 3).iter())),
    (ATTITUDE.key, |r, v| rows3(&r.state.R_WO, v)),
    (DESIRED_ATTITUDE.key, |r, v| rows3(&r.desired_attitude.unwrap_or_else(Matrix3::zeros), v)),
    (ANGULAR_VELOCITY.key, |r, v| v.extend(r.state.v.rows(r.n_joints + 3, 3).iter())),
    (ATTITUDE_ERROR.key, |r, v| v.push(r.diag.attitude_error.unwrap_or(f64::NAN))),
    (FORCE.key, |r, v| v.extend(r.ws.contact.contacts.iter().map(|c| c.normal_force))),
    (MULTIPLIERS.key, |r, v| v.extend(r.ws.lambda.iter())),
    (PENETRATION.key, |r, v| v.extend(r.ws.contact.contacts.iter().map(|c| c.delta_r))),
    (ENERGY.key, |r, v| v.push(r.diag.energy)),
    (JOINT_DISSIPATION.key, |r, v| v.push(r.diag.control_dissipation)),
    (TWIST_DISSIPATION.key, |r, v| v.push(r.diag.twist_power)),
    (NORMAL_DISSIPATION.key, |r, v| v.push(r.diag.normal_damping_power)),
    (OTHER_POWER.key, |r, v| v.push(r.diag.control_other_power)),
    (POWER_RESIDUAL.key, |r, v| v.push(r.power_residual)),
    (CONSTRAINT_RESIDUAL.key, |r, v| v.push(r.diag.constraint_residual)),
    (FRICTION_NEEDED.key, |r, v| v.extend(r.diag.friction_ratio.iter())),
    (SLIP_MARGIN.key, |r, v| v.extend(r.diag.slip_margin.iter())),
    (COMPENSATION.key, |r, v| v.extend(r.ws.compensation.iter())),
    (MEASURED_ATTITUDE.key, |r, v| rows3(&r.ws.measured_attitude, v)),
    (SENSOR_ERROR.key, |r, v| {
        let error = r.ws.measured_attitude * r.state.R_WO.transpose();
        v.push(softgrasp_spatial::so3::log(&error).norm());
    }),
    (DISTURBANCE_FORCE.key, |r, v| v.extend(r.ws.disturbance_force_W.iter())),
    (DISTURBANCE_TORQUE.key, |r, v| v.extend(r.ws.disturbance_torque_W.iter())),
    (DISTURBANCE_POWER.key, |r, v| v.push(r.diag.disturbance_power)),
];

fn rows3(m: &Matrix3<f64>, out: &mut Vec<f64>) {
    out.extend((0..3).flat_map(|i| (0..3).map(move |j| m[(i, j)])));
}

/// Where a group's values come from.
enum Source {
    /// A system group's function.
    System(Values),
    /// The controller's block of diagnostic columns ([`Controller::diagnostics`]).
    Controller,
}

/// Where rows go.
enum Rows {
    /// Kept in memory, row-major.
    Memory(Vec<f64>),
    /// Streamed as CSV text by a writer thread.
    Csv(CsvStream),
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
    /// The present groups, in record order.
    groups: Vec<GroupInfo>,
    /// Where each present group's values come from, in record order.
    sources: Vec<Source>,
    /// Number of the controller's diagnostic columns.
    controller_width: usize,
    /// The column of the paper's `dl_mismatch`, if the controller records it.
    mismatch_column: Option<usize>,
    /// Scratch `M v̇` for the controller's diagnostics.
    inertial_force: DVector<f64>,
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
        let pipe = CsvStream::start(out, record.header.clone(), record.width());
        record.rows = Rows::Csv(pipe);
        record
    }

    fn with_rows<C: Controller + ?Sized>(system: &System, controller: &C, rows: Rows) -> Self {
        let joints: Vec<&str> = system.model().joint_names().collect();
        let present = |p: Presence| match p {
            Presence::Always => true,
            Presence::DesiredAttitude => controller.desired_attitude(0.0).is_some(),
            Presence::Controller => true,
            Presence::Compensation => system.compensated_object_mass().is_some(),
            Presence::Friction => system.friction().is_some(),
            Presence::Sensor => system.sensor().is_some(),
            Presence::Disturbance => !system.disturbances().is_empty(),
        };
        let own = controller.diagnostic_columns();
        let (mut header, mut sources, mut groups) = (Vec::new(), Vec::new(), Vec::new());
        let (mut controller_width, mut mismatch_column) = (0, None);
        for g in record_groups(own) {
            let info = g.info(&joints, system.n_fingers());
            // The controller's groups, wherever their presence says, are its to fill, in one
            // block; each system group has its values in VALUES (a test checks).
            if own.iter().any(|c| std::ptr::eq(c, g)) {
                if !sources.iter().any(|s| matches!(s, Source::Controller)) {
                    sources.push(Source::Controller);
                }
                if g.key == softgrasp_control::DL_MISMATCH.key {
                    mismatch_column = Some(header.len());
                }
                controller_width += info.columns.len();
            } else if present(g.presence)
                && let Some((_, values)) = VALUES.iter().find(|(key, _)| *key == g.key)
            {
                sources.push(Source::System(*values));
            } else {
                continue;
            }
            header.extend(info.columns.iter().cloned());
            groups.push(info);
        }
        Self {
            row: Vec::with_capacity(header.len()),
            header,
            groups,
            sources,
            controller_width,
            mismatch_column,
            inertial_force: DVector::zeros(system.n_generalized()),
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

    /// The recorded groups, in record order, with their column names and labels (a run
    /// directory's [`softgrasp_record::COLUMNS_FILE`]).
    pub fn groups(&self) -> &[GroupInfo] {
        &self.groups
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
        system: &System,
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
        for source in &self.sources {
            match source {
                Source::System(values) => values(&input, &mut self.row),
                Source::Controller => {
                    let start = self.row.len();
                    self.row.resize(start + self.controller_width, f64::NAN);
                    let force = &mut self.inertial_force;
                    let plant = softgrasp_sim::plant_state(system, ws, state, diag.t, force);
                    controller.diagnostics(&plant, &mut self.row[start..]);
                }
            }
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
        if let Some(&mismatch) = self.mismatch_column.and_then(|c| self.row.get(c)) {
            let m = s.max_delta_lambda_mismatch.unwrap_or(0.0);
            s.max_delta_lambda_mismatch = Some(m.max(mismatch));
        }
    }

    /// Waits for a streamed record's writer to write and flush every row; its first write
    /// error, if any.
    pub fn finish(&mut self) -> Result<(), WriteError> {
        match &mut self.rows {
            Rows::Memory(_) => Ok(()),
            Rows::Csv(pipe) => pipe.finish(),
        }
    }

    /// Whether a streamed record has failed to write (the run should stop).
    pub fn failed(&self) -> bool {
        matches!(&self.rows, Rows::Csv(pipe) if pipe.failed())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use softgrasp_record::COLUMNS;

    /// Every system group has its values, in the order of the column table.
    #[test]
    fn every_system_group_has_its_values_in_order() {
        let keys: Vec<&str> = VALUES.iter().map(|(key, _)| *key).collect();
        let columns: Vec<&str> = COLUMNS.iter().map(|g| g.key).collect();
        assert_eq!(keys, columns);
    }
}

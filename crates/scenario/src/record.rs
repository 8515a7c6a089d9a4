//! The time series of a run: one row per recorded state, columns as in `docs/outputs.md`.

use sim::{Diagnostics, State, System, Workspace};

/// Recorded rows, all numbers, row-major; `header` names each column.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub header: Vec<String>,
    pub values: Vec<f64>,
    /// The energy balance between observed states: `(t, E, dE/dt)` of the last one, and the
    /// largest residual since the last row.
    last: Option<(f64, f64, f64)>,
    power_residual: f64,
}

impl Record {
    /// An empty record for `system`, with room for `rows` rows.
    pub fn new(system: &System, rows: usize) -> Self {
        let joints: Vec<&str> = system.model().joint_names().collect();
        let fingers = 1..=system.fingers().len();
        let mut h: Vec<String> = vec!["t".into()];
        let per = |h: &mut Vec<String>, prefix: &str, names: &[&str]| {
            h.extend(names.iter().map(|n| format!("{prefix}{n}")));
        };
        per(&mut h, "q_", &joints);
        per(&mut h, "qd_", &joints);
        per(&mut h, "x_", &["x", "y", "z"]);
        per(&mut h, "xd_", &["x", "y", "z"]);
        for m in ["R_", "Rd_"] {
            h.extend((0..3).flat_map(|i| (0..3).map(move |j| format!("{m}{i}{j}"))));
        }
        per(&mut h, "w_", &["x", "y", "z"]);
        h.push("attitude_error".into());
        h.extend(fingers.clone().map(|i| format!("f_{i}")));
        h.extend(fingers.clone().flat_map(|i| [format!("lambda_X_{i}"), format!("lambda_Z_{i}")]));
        h.extend(fingers.map(|i| format!("dr_{i}")));
        h.extend(["E", "diss_joint", "diss_twist", "diss_normal", "D"].map(String::from));
        per(&mut h, "dlq_", &joints);
        per(&mut h, "dlx_", &["x", "y", "z"]);
        per(&mut h, "dlw_", &["x", "y", "z"]);
        h.extend(["dl_mismatch", "power_residual", "constraint_residual"].map(String::from));
        let width = h.len();
        Self {
            header: h,
            values: Vec::with_capacity(width * rows),
            last: None,
            power_residual: 0.0,
        }
    }

    pub fn width(&self) -> usize {
        self.header.len()
    }

    pub fn len(&self) -> usize {
        self.values.len() / self.width()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    pub fn row(&self, k: usize) -> &[f64] {
        &self.values[k * self.width()..(k + 1) * self.width()]
    }

    /// The values of the column called `name`, or `None`.
    pub fn column(&self, name: &str) -> Option<impl Iterator<Item = f64> + '_> {
        let c = self.header.iter().position(|h| h == name)?;
        Some(self.values.iter().skip(c).step_by(self.width()).copied())
    }

    /// Take part in the energy balance (call at every integration step, rows or not): the
    /// power residual compares the change of `E` between consecutive observed states with
    /// the trapezoid of the predicted rates, `(E_k - E_{k-1}) / Δt - ½ (Ė_k + Ė_{k-1})`, the
    /// exact power balance of the model notes along the computed motion (to O(Δt²)).
    pub fn observe(&mut self, diag: &Diagnostics) {
        if let Some((t0, e0, rate0)) = self.last
            && diag.t > t0
        {
            let r = (diag.energy - e0) / (diag.t - t0) - 0.5 * (diag.energy_rate + rate0);
            self.power_residual = self.power_residual.max(r.abs());
        }
        self.last = Some((diag.t, diag.energy, diag.energy_rate));
    }

    /// Append the state at `t`; `ws` and `diag` must hold this state's evaluation. The row's
    /// power residual is the largest one observed since the previous row.
    pub fn push(&mut self, system: &System, state: &State, ws: &Workspace, diag: &Diagnostics) {
        let n = system.n_joints();
        let power_residual = std::mem::take(&mut self.power_residual);
        let v = &mut self.values;
        v.push(diag.t);
        v.extend(state.q.iter());
        v.extend(state.v.rows(0, n).iter());
        v.extend(state.p_WO.iter());
        v.extend(state.v.rows(n, 3).iter());
        let r_d = &system.controller().gains().R_d;
        for m in [&state.R_WO, r_d] {
            v.extend((0..3).flat_map(|i| (0..3).map(move |j| m[(i, j)])));
        }
        v.extend(state.v.rows(n + 3, 3).iter());
        v.push(diag.attitude_error);
        v.extend(ws.contact.contacts.iter().map(|c| c.normal_force));
        v.extend(ws.lambda.iter());
        v.extend(ws.contact.contacts.iter().map(|c| c.delta_r));
        v.extend([
            diag.energy,
            diag.joint_damping_power,
            diag.twist_power,
            diag.normal_damping_power,
            diag.attitude_cross_power,
        ]);
        v.extend(diag.delta_lambda_printed.iter());
        v.extend([diag.delta_lambda_mismatch(), power_residual, diag.constraint_residual]);
        debug_assert_eq!(v.len() % self.header.len(), 0, "a row must fill every column");
    }
}

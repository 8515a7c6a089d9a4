//! One reproduced case: its run (by the release `softgrasp`), its figures, and the numbers the
//! report quotes, read back from its files.

use std::path::{Path, PathBuf};
use std::process::Command;

use softgrasp_control::{DELTA_LAMBDA_Q, DELTA_LAMBDA_W, DELTA_LAMBDA_X};
use softgrasp_multibody::Model;
use softgrasp_record::{
    ANGULAR_VELOCITY, ATTITUDE_ERROR, CONSTRAINT_RESIDUAL, JOINT_DISSIPATION, JOINT_VELOCITY,
    NORMAL_DISSIPATION, OBJECT_VELOCITY, OTHER_POWER, TIME, TWIST_DISSIPATION,
};
use softgrasp_record::{SUMMARY, Summary, TIMESERIES};
use softgrasp_scenario::Scenario;

use crate::figures::{self, Table};

/// A case of the report: a scenario file and what the paper or the docs expect of it.
pub struct Case {
    pub stem: &'static str,
    pub scenario: &'static str,
    /// One sentence: what this case is.
    pub about: &'static str,
}

/// The cases, in report order.
pub const CASES: &[Case] = &[
    Case {
        stem: "paper",
        scenario: "scenarios/paper.toml",
        about: "Tables I-II as printed (equal initial forces, no settling, K_o = 0.24, Table II damping)",
    },
    Case {
        stem: "paper_converging",
        scenario: "scenarios/paper_converging.toml",
        about: "balanced initial forces, a 5 s settled start, K_o = 0.024 and 10x Table II damping",
    },
    Case {
        stem: "four_finger_box",
        scenario: "scenarios/four_finger_box.toml",
        about: "a 19-DOF four-fingered hand-arm turning a box (not three fingers, not a prism)",
    },
    Case {
        stem: "allegro_box",
        scenario: "scenarios/allegro_box.toml",
        about: "the vendored Allegro right hand (16 DOF, fixed palm) turning a box held by three fingers and the thumb",
    },
    Case {
        stem: "allegro_gravity",
        scenario: "scenarios/allegro_gravity.toml",
        about: "allegro_box in gravity, the paper's law plus gravity compensation (beyond the paper)",
    },
];

/// What the report says about a run.
pub struct CaseResult {
    pub summary: Summary,
    pub figures: Vec<PathBuf>,
    /// Time after which the attitude error stays below 1e-3 rad (`None` if it does not).
    pub settled_below_1e3: Option<f64>,
    /// `∫ -D dt` and `∫ (all dissipation) dt` over the run, J.
    pub injected: f64,
    pub dissipated: f64,
    /// Largest `-D` and largest total dissipation, W.
    pub peak_injection: f64,
    pub peak_dissipation: f64,
    /// `max |Δλ|` over the first and the last tenth of the rows (`None` without Δλ).
    pub delta_lambda: Option<(f64, f64)>,
    /// `max |q̇|` and `max |(ẋ, ω)|` over the first and the last tenth of the rows.
    pub joint_speed: (f64, f64),
    pub object_speed: (f64, f64),
    pub max_constraint_residual: f64,
}

/// The limbs of a robot for Figs. 7 and 9: the chain from the root to the first branching is
/// the arm (if there is one), each branch after it a finger.
pub fn limbs(model: &Model) -> Vec<(String, Vec<String>)> {
    let n = model.nbodies();
    let mut children = vec![Vec::new(); n + 1];
    for (b, p) in model.parents.iter().enumerate() {
        children[p.map_or(n, |p| p.0)].push(b);
    }
    // The arm: from the world down while there is exactly one child.
    let mut arm = Vec::new();
    let mut at = n;
    while let [only] = children[at].as_slice() {
        arm.push(*only);
        at = *only;
    }
    let mut limb_of = vec![usize::MAX; n];
    for &b in &arm {
        limb_of[b] = 0;
    }
    for (k, &first) in children[at].iter().enumerate() {
        let mut stack = vec![first];
        while let Some(b) = stack.pop() {
            limb_of[b] = k + 1;
            stack.extend(&children[b]);
        }
    }
    let fingers = children[at].len();
    let mut out: Vec<(String, Vec<String>)> = std::iter::once("arm".to_string())
        .chain((1..=fingers).map(|k| format!("finger {k}")))
        .map(|name| (name, Vec::new()))
        .collect();
    for joint in &model.joints {
        out[limb_of[joint.body.0]].1.push(joint.name.clone());
    }
    out.retain(|(_, joints)| !joints.is_empty());
    out
}

/// Runs `case` with `bin` into `runs/<stem>` and draws its figures and its 3D replay
/// (`replay.html`) into `figures/<stem>`.
pub fn reproduce(case: &Case, root: &Path, bin: &Path, out: &Path) -> Result<CaseResult, String> {
    let run_dir = out.join("runs").join(case.stem);
    let mut cmd = Command::new(bin);
    cmd.arg("run").arg(root.join(case.scenario)).arg("--out").arg(&run_dir);
    crate::run_reporting(&mut cmd, root).map_err(|e| format!("{}: {e}", case.scenario))?;
    let summary_path = run_dir.join(SUMMARY);
    let summary: Summary = std::fs::read_to_string(&summary_path)
        .map_err(|e| e.to_string())
        .and_then(|s| serde_json::from_str(&s).map_err(|e| e.to_string()))
        .map_err(|e| format!("{}: {e}", summary_path.display()))?;
    let scenario = Scenario::load(root.join(case.scenario)).map_err(|e| e.to_string())?;
    let csv = run_dir.join(TIMESERIES);
    let limbs = limbs(scenario.system.model());
    let figures_dir = out.join("figures").join(case.stem);
    let mut figures = figures::plot_run(&csv, &figures_dir, case.stem, &limbs)?;
    // The 3D replay beside the figures, as `softgrasp view` writes it.
    let replay = figures_dir.join(softgrasp_view::DEFAULT_FILE_NAME);
    softgrasp_view::write_replay(&run_dir, &replay).map_err(|e| e.to_string())?;
    figures.push(replay);
    let table = Table::read(&csv, &[])?;
    let joints: Vec<&str> = scenario.system.model().joint_names().collect();
    measure(&table, &joints, summary, figures)
}

/// `max |x|` over `rows` of the columns `names`.
fn peak(table: &Table, names: &[String], rows: std::ops::Range<usize>) -> Result<f64, String> {
    let mut m: f64 = 0.0;
    for name in names {
        let col = table.col(name)?;
        m = col[rows.clone()].iter().fold(m, |m, x| m.max(x.abs()));
    }
    Ok(m)
}

fn measure(
    table: &Table,
    joints: &[&str],
    summary: Summary,
    figures: Vec<PathBuf>,
) -> Result<CaseResult, String> {
    let t = table.col(TIME.key)?;
    let rows = t.len();
    let (first, last) = (0..rows.div_ceil(10), rows - rows.div_ceil(10)..rows);
    let settled_below_1e3 = if table.has(ATTITUDE_ERROR.key) {
        let error = table.col(ATTITUDE_ERROR.key)?;
        let mut since = None;
        for (t, e) in t.iter().zip(error) {
            if *e < 1e-3 {
                since.get_or_insert(*t);
            } else {
                since = None;
            }
        }
        since
    } else {
        None
    };
    // Trapezoids over the rows of -D and of every dissipation term.
    let d = table.col(OTHER_POWER.key)?;
    let (joint, twist, normal) = (
        table.col(JOINT_DISSIPATION.key)?,
        table.col(TWIST_DISSIPATION.key)?,
        table.col(NORMAL_DISSIPATION.key)?,
    );
    let loss: Vec<f64> = (0..rows).map(|k| joint[k] + twist[k] + normal[k]).collect();
    let integral = |y: &dyn Fn(usize) -> f64| -> f64 {
        (1..rows).map(|k| 0.5 * (y(k) + y(k - 1)) * (t[k] - t[k - 1])).sum()
    };
    let injected = integral(&|k| -d[k]);
    let dissipated = integral(&|k| loss[k]);
    let peak_injection = d.iter().fold(0.0_f64, |m, x| m.max(-x));
    let peak_dissipation = loss.iter().fold(0.0_f64, |m, x| m.max(*x));
    let delta_lambda = if table.has(&DELTA_LAMBDA_X.name("x")) {
        let mut names: Vec<String> = joints.iter().map(|j| DELTA_LAMBDA_Q.name(j)).collect();
        for a in ["x", "y", "z"] {
            names.push(DELTA_LAMBDA_X.name(a));
            names.push(DELTA_LAMBDA_W.name(a));
        }
        Some((peak(table, &names, first.clone())?, peak(table, &names, last.clone())?))
    } else {
        None
    };
    let qd: Vec<String> = joints.iter().map(|j| JOINT_VELOCITY.name(j)).collect();
    let object: Vec<String> = ["x", "y", "z"]
        .iter()
        .flat_map(|a| [OBJECT_VELOCITY.name(a), ANGULAR_VELOCITY.name(a)])
        .collect();
    Ok(CaseResult {
        joint_speed: (peak(table, &qd, first.clone())?, peak(table, &qd, last.clone())?),
        object_speed: (peak(table, &object, first)?, peak(table, &object, last)?),
        max_constraint_residual: peak(table, &[CONSTRAINT_RESIDUAL.key.to_string()], 0..rows)?,
        summary,
        figures,
        settled_below_1e3,
        injected,
        dissipated,
        peak_injection,
        peak_dissipation,
        delta_lambda,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(name: &str) -> Model {
        let path = format!("{}/../robots/{name}", env!("CARGO_MANIFEST_DIR"));
        Model::from_urdf_file(path).unwrap()
    }

    #[test]
    fn limbs_are_the_arm_and_each_branch() {
        let sizes =
            |m: &Model| limbs(m).iter().map(|(n, j)| (n.clone(), j.len())).collect::<Vec<_>>();
        let paper = sizes(&model("paper_hand_arm.urdf"));
        let names = ["arm", "finger 1", "finger 2", "finger 3"].map(String::from);
        assert_eq!(paper, names.iter().cloned().zip([5, 5, 4, 4]).collect::<Vec<_>>());
        // A serial arm is one limb.
        assert_eq!(sizes(&model("arm7.urdf")), vec![("arm".to_string(), 7)]);
        // Every joint is in exactly one limb.
        let m = model("mixed_tree.urdf");
        let total: usize = limbs(&m).iter().map(|(_, j)| j.len()).sum();
        assert_eq!(total, m.nv());
    }
}

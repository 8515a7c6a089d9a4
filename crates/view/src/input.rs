//! A run directory read back: its resolved scenario, the robot model, its summary and the
//! record's rows the replay needs, decimated as they are read.

use crate::files::{Bounded, open_regular, read_text};
use crate::{
    MAX_FRAMES, MAX_FRAMES_PER_SECOND, MAX_JSON_BYTES, MAX_RECORD_BYTES, MAX_RECORD_COLUMNS,
    MAX_RECORD_LINE_BYTES, ViewError,
};
use nalgebra::{Matrix3, Vector3};
use serde_json::Value;
use softgrasp_multibody::{MAX_URDF_BYTES, Model};
use softgrasp_record::Summary;
use softgrasp_record::{
    ATTITUDE, ATTITUDE_ERROR, COLUMNS, COLUMNS_FILE, ColumnGroup, DESIRED_ATTITUDE, ENERGY, FORCE,
    GroupInfo, JOINT_POSITION, OBJECT_POSITION, PENETRATION, TIME,
};
use softgrasp_spec::ScenarioFile;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

pub use softgrasp_record::{RESOLVED, SUMMARY, TIMESERIES};

/// One recorded row, as far as the replay shows it.
#[derive(Debug, Clone)]
pub struct Sample {
    pub t: f64,
    pub q: Vec<f64>,
    pub p_WO: Vector3<f64>,
    pub R_WO: Matrix3<f64>,
    pub R_d: Option<Matrix3<f64>>,
    pub attitude_error: Option<f64>,
    pub force: Vec<f64>,
    /// `Δr_i`, fingertip centre to its face.
    pub delta_r: Vec<f64>,
    pub energy: f64,
    /// Every column of the row, in the CSV's order (NaN where the text is not a number).
    pub row: Vec<f64>,
}

/// A recorded group the page can plot: its names and labels, and its columns in the CSV.
#[derive(Debug, Clone)]
pub struct Plotted {
    pub info: GroupInfo,
    /// The group's columns' positions in a [`Sample::row`].
    pub indices: Vec<usize>,
}

pub struct Run {
    pub name: String,
    pub spec: ScenarioFile,
    pub urdf: PathBuf,
    /// The URDF's text, read once: the model and the visual geometry come from it.
    pub urdf_text: String,
    pub model: Model,
    pub summary: Summary,
    pub samples: Vec<Sample>,
    /// Every recorded group but time, in record order.
    pub groups: Vec<Plotted>,
}

fn read_json(path: &Path) -> Result<Value, ViewError> {
    let text = read_text(path, MAX_JSON_BYTES).map_err(|reason| ViewError::new(path, reason))?;
    serde_json::from_str(&text).map_err(|e| ViewError::new(path, format!("not JSON: {e}")))
}

impl Run {
    pub fn read(dir: &Path) -> Result<Run, ViewError> {
        if !dir.is_dir() {
            return Err(ViewError::new(dir, "not a run directory (softgrasp run writes one)"));
        }
        let resolved_path = dir.join(RESOLVED);
        let resolved = read_json(&resolved_path)?;
        let field_err = |field: &str, reason: &str| {
            ViewError::new(&resolved_path, format!("field '{field}': {reason}"))
        };
        let spec: ScenarioFile = serde_json::from_value(resolved["parameters"].clone())
            .map_err(|e| field_err("parameters", &e.to_string()))?;
        // Relative to the run directory (an absolute path stays as it is).
        let urdf = resolved["urdf"]
            .as_str()
            .map(|path| dir.join(path))
            .ok_or_else(|| field_err("urdf", "missing or not a string"))?;
        let urdf_text = read_text(&urdf, MAX_URDF_BYTES)
            .map_err(|e| field_err("urdf", &format!("{}: {e}", urdf.display())))?;
        let model = Model::from_urdf_str(&urdf_text, &urdf.display().to_string())
            .map_err(|e| field_err("urdf", &format!("cannot load the robot: {e}")))?;
        let names: Vec<&str> = model.joint_names().collect();
        let recorded: Option<Vec<&str>> =
            resolved["joint_names"].as_array().and_then(|a| a.iter().map(Value::as_str).collect());
        if recorded.as_deref() != Some(names.as_slice()) {
            return Err(field_err(
                "joint_names",
                &format!("do not match the joints of {} ({})", urdf.display(), names.join(", ")),
            ));
        }
        let name = spec.name.clone().unwrap_or_else(|| {
            let file = resolved["scenario_file"].as_str().map(Path::new);
            file.and_then(Path::file_stem)
                .map_or_else(|| "run".to_string(), |s| s.to_string_lossy().into_owned())
        });

        let summary_path = dir.join(SUMMARY);
        let summary: Summary = serde_json::from_value(read_json(&summary_path)?)
            .map_err(|e| ViewError::new(&summary_path, format!("not a run summary: {e}")))?;

        let timeseries = dir.join(TIMESERIES);
        let fingers = spec.fingers.len();
        let (header, samples) = read_samples(&timeseries, &names, fingers, summary.simulated_time)?;
        let groups = read_groups(dir, &header, &names, fingers)?;
        Ok(Run { name, spec, urdf, urdf_text, model, summary, samples, groups })
    }

    /// The URDF as the page names it: its file name, no directory.
    pub fn urdf_name(&self) -> String {
        self.urdf.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned())
    }
}

/// The column indices of a group, or why they are not all there.
struct Columns<'h> {
    index: HashMap<&'h str, usize>,
}

impl Columns<'_> {
    fn group(
        &self,
        group: &ColumnGroup,
        joints: &[&str],
        fingers: usize,
    ) -> Result<Vec<usize>, String> {
        group
            .names(joints, fingers)
            .iter()
            .map(|n| self.index.get(n.as_str()).copied().ok_or_else(|| format!("no column '{n}'")))
            .collect()
    }

    fn optional(&self, group: &ColumnGroup, joints: &[&str], fingers: usize) -> Option<Vec<usize>> {
        self.group(group, joints, fingers).ok()
    }
}

fn matrix(v: &[f64]) -> Matrix3<f64> {
    Matrix3::from_row_slice(v)
}

/// The rows of `timeseries.csv` at most [`MAX_FRAMES_PER_SECOND`] per simulated second and
/// at most [`MAX_FRAMES`] in all, evenly spaced over the run's `duration` (from its summary),
/// its first and last rows always among them.
fn read_samples(
    path: &Path,
    joints: &[&str],
    fingers: usize,
    duration: f64,
) -> Result<(Vec<String>, Vec<Sample>), ViewError> {
    let err = |reason: String| ViewError::new(path, reason);
    let (file, _) = open_regular(path, MAX_RECORD_BYTES).map_err(err)?;
    let mut reader = csv::ReaderBuilder::new().has_headers(true).from_reader(Bounded::new(
        file,
        MAX_RECORD_BYTES,
        MAX_RECORD_LINE_BYTES,
    ));
    let header = reader.headers().map_err(|e| err(e.to_string()))?.clone();
    // Every row is kept whole for the chosen plot: a bounded width bounds its memory.
    if header.len() > MAX_RECORD_COLUMNS {
        let n = header.len();
        return Err(err(format!("{n} columns, more than the {MAX_RECORD_COLUMNS} a replay reads")));
    }
    let columns = Columns { index: header.iter().enumerate().map(|(i, n)| (n, i)).collect() };
    let need = |g: &ColumnGroup| columns.group(g, joints, fingers).map_err(&err);
    let (t_col, q_cols, x_cols, r_cols) =
        (need(&TIME)?, need(&JOINT_POSITION)?, need(&OBJECT_POSITION)?, need(&ATTITUDE)?);
    let (f_cols, dr_cols, e_cols) = (need(&FORCE)?, need(&PENETRATION)?, need(&ENERGY)?);
    let rd_cols = columns.optional(&DESIRED_ATTITUDE, joints, fingers);
    let err_cols = columns.optional(&ATTITUDE_ERROR, joints, fingers);

    let mut spacing = 1.0 / MAX_FRAMES_PER_SECOND;
    let mut samples: Vec<Sample> = Vec::new();
    let mut last: Option<Sample> = None;
    let mut record = csv::StringRecord::new();
    let mut line = 1;
    let mut previous_t = f64::NEG_INFINITY;
    loop {
        match reader.read_record(&mut record) {
            Ok(true) => line += 1,
            Ok(false) => break,
            Err(e) => return Err(err(e.to_string())),
        }
        let value = |c: usize| -> Result<f64, ViewError> {
            let text = record.get(c).unwrap_or("");
            match text.trim().parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => Err(err(format!(
                    "line {line}, column '{}': '{text}' is not a finite number",
                    header.get(c).unwrap_or("?")
                ))),
            }
        };
        let values = |cols: &[usize]| cols.iter().map(|&c| value(c)).collect::<Result<Vec<_>, _>>();
        let t = value(t_col[0])?;
        if t < previous_t {
            return Err(err(format!("line {line}, column 't': time {t} runs backwards")));
        }
        previous_t = t;
        let sample = Sample {
            t,
            q: values(&q_cols)?,
            p_WO: Vector3::from_column_slice(&values(&x_cols)?),
            R_WO: matrix(&values(&r_cols)?),
            R_d: rd_cols.as_deref().map(values).transpose()?.map(|v| matrix(&v)),
            attitude_error: err_cols.as_deref().map(values).transpose()?.map(|v| v[0]),
            force: values(&f_cols)?,
            delta_r: values(&dr_cols)?,
            energy: value(e_cols[0])?,
            row: record.iter().map(|text| text.trim().parse().unwrap_or(f64::NAN)).collect(),
        };
        let due = match samples.last() {
            Some(kept) => t >= kept.t + spacing * (1.0 - 1e-9),
            None => {
                // MAX_FRAMES - 1 gaps from the first row to the last.
                spacing = spacing.max((duration - t) / (MAX_FRAMES - 1) as f64);
                true
            }
        };
        if !due {
            last = Some(sample);
            continue;
        }
        // A record longer than its summary says: every other frame dropped, the spacing doubled.
        if samples.len() == MAX_FRAMES {
            let mut i = 0;
            samples.retain(|_| {
                i += 1;
                i % 2 == 1
            });
            spacing *= 2.0;
        }
        samples.push(sample);
        last = None;
    }
    // The last row always: in place of the last kept one when that is closer than the spacing.
    if let Some(final_row) = last {
        if samples.len() > 1 {
            samples.pop();
        }
        samples.push(final_row);
    }
    if samples.is_empty() {
        return Err(err("no rows: nothing to replay".into()));
    }
    Ok((header.iter().map(str::to_string).collect(), samples))
}

/// The groups of the run directory's [`COLUMNS_FILE`] (a controller's own among them), or
/// for a run written without one the column table's groups found in `header`; time left out.
fn read_groups(
    dir: &Path,
    header: &[String],
    joints: &[&str],
    fingers: usize,
) -> Result<Vec<Plotted>, ViewError> {
    let path = dir.join(COLUMNS_FILE);
    let listed = match path.try_exists() {
        Ok(true) => {
            let value = read_json(&path)?;
            let groups = serde_json::from_value::<Vec<GroupInfo>>(value["groups"].clone())
                .map_err(|e| ViewError::new(&path, format!("field 'groups': {e}")))?;
            Some(groups)
        }
        _ => None,
    };
    let from_file = listed.is_some();
    let groups =
        listed.unwrap_or_else(|| COLUMNS.iter().map(|g| g.info(joints, fingers)).collect());
    let index: HashMap<&str, usize> =
        header.iter().enumerate().map(|(i, n)| (n.as_str(), i)).collect();
    // Each column in one group at most: the plot's series are bounded by the record's width.
    let mut listed_once = std::collections::HashSet::new();
    let mut plotted = Vec::new();
    for info in groups.into_iter().filter(|g| g.key != TIME.key) {
        if info.labels.len() != info.columns.len() {
            let reason = format!(
                "group '{}': {} labels for {} columns",
                info.key,
                info.labels.len(),
                info.columns.len()
            );
            return Err(ViewError::new(&path, reason));
        }
        if let Some(c) = info.columns.iter().find(|c| !listed_once.insert(c.to_string())) {
            let reason = format!("group '{}': column '{c}' listed twice", info.key);
            return Err(ViewError::new(&path, reason));
        }
        let indices: Option<Vec<usize>> =
            info.columns.iter().map(|c| index.get(c.as_str()).copied()).collect();
        match indices {
            Some(indices) => plotted.push(Plotted { info, indices }),
            // The column table lists groups a run may not have recorded.
            None if !from_file => {}
            None => {
                let missing = info.columns.iter().find(|c| !index.contains_key(c.as_str()));
                let reason = format!(
                    "group '{}': no column '{}' in {TIMESERIES}",
                    info.key,
                    missing.map_or("", String::as_str)
                );
                return Err(ViewError::new(&path, reason));
            }
        }
    }
    Ok(plotted)
}

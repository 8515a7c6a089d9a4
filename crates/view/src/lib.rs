//! A softgrasp run directory as one self-contained HTML replay (`softgrasp view`).
//!
//! [`build_replay`] reads `scenario.resolved.json` (the URDF, object and fingers),
//! `timeseries.csv` (joint angles, object pose, forces, attitude error, `E`) and
//! `summary.json` (the fault event), rebuilds the robot with the project's URDF loader, places
//! every body by [`softgrasp_multibody::forward_kinematics`] at the recorded joint angles,
//! keeps at most [`MAX_FRAMES_PER_SECOND`] frames per simulated second and [`MAX_FRAMES`] in
//! all and embeds them, rounded, with three.js into one page. [`write_replay`] also writes
//! it, atomically.
//!
//! The page is meant to be shared: meshes are read only from inside the URDF's directory and
//! nothing in the page names a path of the machine it was made on.

mod files;
mod frames;
mod input;
mod mesh;
mod out;
mod page;
mod round;
mod scene;

use softgrasp_record::RunLock;
use std::fmt;
use std::path::Path;

pub use out::GENERATOR;

/// At most this many replay frames per simulated second.
pub const MAX_FRAMES_PER_SECOND: f64 = 60.0;
/// At most this many replay frames in all (about 1.3 kB of page each for the paper's hand, so
/// about 8 MB): a run longer than 100 s is shown at `duration / (MAX_FRAMES - 1)` apart.
pub const MAX_FRAMES: usize = 6000;
/// Largest `timeseries.csv` read (2 GiB). The rows are read streaming, so this bounds time,
/// not memory.
pub const MAX_RECORD_BYTES: u64 = 2 << 30;
/// Largest `scenario.resolved.json`, `summary.json` or `columns.json` read, bytes (16 MiB).
pub const MAX_JSON_BYTES: u64 = 16 << 20;
/// Most columns of `timeseries.csv` read: every kept row is held whole for the plot of any
/// group, so at most `MAX_FRAMES × MAX_RECORD_COLUMNS` numbers (200 MB).
pub const MAX_RECORD_COLUMNS: usize = 4096;
/// Longest record (row) of `timeseries.csv` read, bytes (1 MiB).
pub const MAX_RECORD_LINE_BYTES: u64 = 1 << 20;
/// Largest mesh file read, bytes (32 MiB).
pub const MAX_MESH_BYTES: u64 = 32 << 20;
/// Mesh files read per replay, all together, bytes (64 MiB, about 1.3 million triangles of
/// binary STL); a mesh past it is drawn as axes. A file drawn by several parts counts once.
pub const MAX_MESH_TOTAL_BYTES: u64 = 64 << 20;
/// The replay's file name in its run directory when no other is given.
pub const DEFAULT_FILE_NAME: &str = softgrasp_record::REPLAY;

/// Why a replay could not be made: the file and the reason (the field or column named in it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ViewError {
    /// The path of the file (or the run directory) at fault.
    pub file: String,
    /// Why it was refused, on one line.
    pub reason: String,
}

impl ViewError {
    pub(crate) fn new(file: &Path, reason: impl Into<String>) -> Self {
        let reason = softgrasp_message::one_line(&reason.into());
        Self { file: file.display().to_string(), reason }
    }
}

impl fmt::Display for ViewError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file, self.reason)
    }
}

impl std::error::Error for ViewError {}

/// A replay page and what went into it.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The self-contained HTML page.
    pub html: String,
    /// Frames embedded (the record's rows, decimated).
    pub frames: usize,
    /// What is drawn as a stand-in (a mesh missing, refused or unsupported: the link's frame
    /// axes), one line each, naming the URDF by its file name, the link and the mesh.
    pub warnings: Vec<String>,
}

/// The replay page of the run in `run_dir`.
pub fn build_replay(run_dir: &Path) -> Result<Replay, ViewError> {
    let run = input::Run::read(run_dir)?;
    let scene = scene::Scene::new(&run)?;
    let frames = frames::Frames::new(&run, &scene)?;
    let count = frames.len();
    let html = page::render(&run, &scene, &frames)
        .map_err(|reason| ViewError::new(run_dir, format!("cannot encode the replay: {reason}")))?;
    Ok(Replay { html, frames: count, warnings: scene.warnings.clone() })
}

/// [`build_replay`], written to `out` through a temporary file beside it (renamed into place
/// only when complete; on an error nothing is written), holding the run directory's lock (it
/// is refused while a run writes there, and a run into it meanwhile is refused). `out` may
/// not be one of the run's
/// own files, a directory, or an existing file other than a replay (one with
/// [`GENERATOR`] in its head).
pub fn write_replay(run_dir: &Path, out: &Path) -> Result<Replay, ViewError> {
    // No run replaces the directory while its files are read and the replay written (none
    // is taken, nor its file made, for what is no directory: build_replay refuses it).
    let take = || RunLock::take(run_dir).map_err(|e| ViewError::new(run_dir, e.message));
    let _lock = if run_dir.is_dir() { Some(take()?) } else { None };
    let (dir, name) = out::check(run_dir, out)?;
    let replay = build_replay(run_dir)?;
    out::write(&dir, &name, out, &replay.html)?;
    Ok(replay)
}

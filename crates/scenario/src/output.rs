//! A run's output directory, written as one set (the command line's and the Python
//! package's): the files go into a fresh temporary directory
//! beside the target, which replaces the target only when every file is complete. Until then
//! the previous set stays as it was; a run that fails or is killed leaves at most a hidden
//! temporary directory behind, never a mixed or half-written set. A lock beside the target
//! refuses a second run into the same directory while one is writing.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use crate::{Record, RunOutcome, Scenario, Summary};

/// The temporary directory of one run and the target it will replace.
pub struct RunDir {
    target: PathBuf,
    tmp: PathBuf,
    /// Held (locked) while the run writes; the OS releases the lock if the process dies.
    _lock: File,
    committed: bool,
}

impl RunDir {
    /// Takes the lock of `target` and makes the temporary directory beside it.
    pub fn create(target: &Path) -> Result<Self, String> {
        let shown = target.display();
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| n != "." && n != "..")
            .ok_or_else(|| format!("{shown}: not a directory name a run can write to"))?;
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent)
            .map_err(|e| format!("{}: cannot create: {e}", parent.display()))?;
        if target.exists() && !target.is_dir() {
            return Err(format!("{shown}: exists and is not a directory"));
        }
        let lock_path = parent.join(format!(".{name}.lock"));
        let lock = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .map_err(|e| format!("{}: cannot create: {e}", lock_path.display()))?;
        lock.try_lock().map_err(|_| {
            format!(
                "{shown}: another softgrasp run is writing this directory (it holds {})",
                lock_path.display()
            )
        })?;
        let tmp = parent.join(format!(".{name}.tmp-{}", unique()));
        std::fs::create_dir(&tmp).map_err(|e| format!("{}: cannot create: {e}", tmp.display()))?;
        Ok(Self { target: target.to_path_buf(), tmp, _lock: lock, committed: false })
    }

    /// A new file `name` in the temporary directory, created exclusively (never through an
    /// existing file or link).
    pub fn create_file(&self, name: &str) -> Result<File, String> {
        let path = self.tmp.join(name);
        File::create_new(&path).map_err(|e| format!("{}: cannot create: {e}", self.shown(name)))
    }

    /// Writes the file `name` in the temporary directory and syncs it.
    pub fn write(&self, name: &str, contents: &str) -> Result<(), String> {
        let mut file = self.create_file(name)?;
        file.write_all(contents.as_bytes())
            .and_then(|()| file.sync_all())
            .map_err(|e| format!("{}: cannot write: {e}", self.shown(name)))
    }

    /// Replaces the target with the temporary directory: the previous set is moved aside,
    /// the new one renamed into place, the previous one removed.
    pub fn commit(mut self) -> Result<(), String> {
        let fail = |e: std::io::Error| format!("{}: cannot replace: {e}", self.target.display());
        // Every file of the set reaches the disk before it becomes visible.
        for entry in std::fs::read_dir(&self.tmp).map_err(fail)? {
            File::open(entry.map_err(fail)?.path()).and_then(|f| f.sync_all()).map_err(fail)?;
        }
        let old = self.tmp.with_file_name(format!(
            ".{}.old-{}",
            self.target.file_name().map(|n| n.to_string_lossy()).unwrap_or_default(),
            unique()
        ));
        let had_old = match std::fs::rename(&self.target, &old) {
            Ok(()) => true,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => false,
            Err(e) => return Err(fail(e)),
        };
        if let Err(e) = std::fs::rename(&self.tmp, &self.target) {
            // Put the previous set back.
            if had_old {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(fail(e));
        }
        self.committed = true;
        if had_old {
            let _ = std::fs::remove_dir_all(&old);
        }
        Ok(())
    }

    /// How a file of the set is named in messages: by its final path.
    fn shown(&self, name: &str) -> String {
        self.target.join(name).display().to_string()
    }
}

impl Drop for RunDir {
    /// A set that was not committed is removed.
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

/// A value as pretty JSON with a closing newline (through a JSON value: object keys sorted,
/// as the output files always have them).
pub fn pretty_json(v: &impl serde::Serialize) -> Result<String, String> {
    let value = serde_json::to_value(v).map_err(|e| format!("cannot write JSON: {e}"))?;
    serde_json::to_string_pretty(&value)
        .map(|s| s + "\n")
        .map_err(|e| format!("cannot write JSON: {e}"))
}

/// Writes an in-memory record as `timeseries.csv` writes a streamed one
/// ([`Record::streaming`]): the header, then every row.
pub fn write_timeseries(record: &Record, out: impl Write) -> Result<(), String> {
    let mut writer = csv::WriterBuilder::new().has_headers(false).from_writer(out);
    let fail = |e: &dyn std::fmt::Display| format!("cannot write: {e}");
    writer.write_record(record.header()).map_err(|e| fail(&e))?;
    let values = record.values().ok_or("a streamed record has no rows in memory")?;
    let mut text = String::new();
    for row in values.chunks(record.width().max(1)) {
        crate::record::write_number_row(&mut writer, row, &mut text).map_err(|e| fail(&e))?;
    }
    writer.flush().map_err(|e| fail(&e))
}

/// Writes `summary.json` and `scenario.resolved.json` of a run of `scenario` for `duration`
/// seconds into `dir` (`docs/outputs.md`).
pub fn write_run_files(
    dir: &RunDir,
    scenario: &Scenario,
    outcome: &RunOutcome,
    summary: &Summary,
    duration: f64,
) -> Result<(), String> {
    dir.write("summary.json", &pretty_json(summary)?)?;
    let resolved = crate::resolved(scenario, &outcome.settled, duration);
    dir.write("scenario.resolved.json", &pretty_json(&resolved)?)
}

/// A name no other run uses: the process id and the time in nanoseconds.
fn unique() -> String {
    let nanos = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    format!("{}-{nanos}", std::process::id())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ops::ControlFlow;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("softgrasp-out-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_set_replaces_the_previous_one_only_when_committed() {
        let dir = scratch("commit");
        let target = dir.join("run");
        std::fs::create_dir_all(&target).unwrap();
        std::fs::write(target.join("summary.json"), "old").unwrap();
        // An uncommitted set leaves the old one and no temporary directory.
        let run = RunDir::create(&target).unwrap();
        run.write("summary.json", "new").unwrap();
        drop(run);
        assert_eq!(std::fs::read_to_string(target.join("summary.json")).unwrap(), "old");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2, "run/ and the lock file only");
        // A committed one replaces it whole.
        let run = RunDir::create(&target).unwrap();
        run.write("summary.json", "new").unwrap();
        run.commit().unwrap();
        assert_eq!(std::fs::read_to_string(target.join("summary.json")).unwrap(), "new");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_second_run_into_the_same_directory_is_refused_while_one_writes() {
        let dir = scratch("lock");
        let target = dir.join("run");
        let first = RunDir::create(&target).unwrap();
        let err = RunDir::create(&target).err().expect("second run refused");
        assert!(err.contains("another softgrasp run is writing"), "{err}");
        drop(first);
        assert!(RunDir::create(&target).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A writer that takes `left` bytes, then fails.
    struct FailingWriter {
        left: usize,
    }

    impl Write for FailingWriter {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.left == 0 {
                return Err(std::io::Error::other("no space left on device"));
            }
            let n = buf.len().min(self.left);
            self.left -= n;
            Ok(n)
        }

        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// A streamed record whose output fails stops the run early and reports the error.
    #[test]
    fn a_failing_stream_stops_the_run_with_its_error() {
        let scenario = crate::Scenario::load("../../scenarios/paper_converging.toml").unwrap();
        let out = Box::new(FailingWriter { left: 200_000 });
        let record = Record::streaming(&scenario.system, &scenario.controller, out);
        let mut outcome = crate::run(&scenario, 10.0, record, |_| ControlFlow::Continue(()));
        let error = outcome.record.finish().unwrap_err();
        assert!(error.contains("no space left on device"), "{error}");
        assert_eq!(outcome.record.finish(), Err(error), "the same outcome when asked again");
        assert!(outcome.record.failed());
        // 1001 rows if it had gone on to the end.
        assert!(outcome.fault.is_none() && outcome.record.len() < 1001, "{}", outcome.record.len());
    }

    /// paper_converging.toml, a scratch directory `name` and a record streamed to its
    /// `timeseries.csv`.
    fn streamed_to_file(name: &str) -> (crate::Scenario, PathBuf, PathBuf, Record) {
        let scenario = crate::Scenario::load("../../scenarios/paper_converging.toml").unwrap();
        let dir = scratch(name);
        let path = dir.join("timeseries.csv");
        let file = Box::new(File::create(&path).unwrap());
        let streamed = Record::streaming(&scenario.system, &scenario.controller, file);
        (scenario, dir, path, streamed)
    }

    /// A streamed record dropped without `finish` still writes its last, partial batch.
    #[test]
    fn a_dropped_stream_writes_every_row() {
        let (scenario, dir, path, streamed) = streamed_to_file("drop");
        let outcome = crate::run(&scenario, 0.05, streamed, |_| ControlFlow::Continue(()));
        assert_eq!(outcome.record.len(), 6);
        drop(outcome);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 7, "the header and six rows");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_in_memory_record_writes_what_a_streamed_one_does() {
        let (scenario, dir, path, streamed) = streamed_to_file("csv");
        // 151 rows: more than the writer thread's batches in flight, and a partial last one.
        let duration = 1.5;
        let mut outcome = crate::run(&scenario, duration, streamed, |_| ControlFlow::Continue(()));
        outcome.record.finish().unwrap();
        drop(outcome);
        let memory = Record::new(&scenario.system, &scenario.controller);
        let outcome = crate::run(&scenario, duration, memory, |_| ControlFlow::Continue(()));
        let mut written = Vec::new();
        write_timeseries(&outcome.record, &mut written).unwrap();
        assert_eq!(outcome.record.len(), 151);
        assert_eq!(String::from_utf8(written).unwrap(), std::fs::read_to_string(&path).unwrap());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn files_are_created_exclusively() {
        let dir = scratch("excl");
        let run = RunDir::create(&dir.join("run")).unwrap();
        run.write("a.json", "{}").unwrap();
        let err = run.write("a.json", "{}").unwrap_err();
        assert!(err.contains("run/a.json: cannot create"), "{err}");
        assert!(RunDir::create(&dir.join("..")).is_err());
        drop(run);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

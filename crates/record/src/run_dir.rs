//! A run's output directory, written as one set (the command line's and the Python
//! package's): the files go into a fresh temporary directory beside the target, which
//! replaces the target only when every file is complete. Until then the previous set stays as
//! it was; a run that fails or is killed leaves at most a hidden temporary directory behind,
//! which the next run into the same place removes, never a mixed or half-written set. An
//! interrupted run's set goes beside the target (`DIR.interrupted`), never over it.
//!
//! Nothing of a user's is deleted: a target is replaced only when it is empty or holds a
//! previous softgrasp output (the marker file [`MARKER`] and nothing but files softgrasp
//! writes there). A lock beside the target refuses a second writer (a run, a sweep or
//! `softgrasp view`) while one is writing; locks are opened without following symbolic links.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use crate::{COLUMNS_FILE, WriteError};
use softgrasp_message::quoted;

/// The marker file of a softgrasp output directory: written into every set, it lets a later
/// run replace the directory.
pub const MARKER: &str = ".softgrasp-output";
/// The record of a run (`docs/outputs.md`).
pub const TIMESERIES: &str = "timeseries.csv";
/// A run's summary.
pub const SUMMARY: &str = "summary.json";
/// A run's scenario with every default filled in.
pub const RESOLVED: &str = "scenario.resolved.json";
/// A sweep's rows (`docs/sweeps.md`).
pub const SWEEP_CSV: &str = "sweep.csv";
/// A sweep's summary.
pub const SWEEP_JSON: &str = "sweep.json";
/// The replay `softgrasp view` writes into a run directory by default.
pub const REPLAY: &str = "replay.html";
/// The files softgrasp writes into an output directory: all a replaced one may hold.
const WRITTEN: [&str; 8] =
    [MARKER, TIMESERIES, SUMMARY, RESOLVED, COLUMNS_FILE, SWEEP_CSV, SWEEP_JSON, REPLAY];
/// The suffix of an interrupted run's directory, beside the target.
pub const INTERRUPTED_SUFFIX: &str = ".interrupted";

/// Why a run directory cannot be written or put in place: one line naming the path, and what
/// kind of refusal it is.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct OutputError {
    /// What kind of refusal.
    pub kind: OutputErrorKind,
    /// The one-line message, the path first.
    pub message: String,
}

/// The kinds of [`OutputError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputErrorKind {
    /// Another softgrasp process is writing the directory (it holds the lock).
    Busy,
    /// The target is not softgrasp's to replace: it holds a file softgrasp did not write, is
    /// not marked as a softgrasp output, is a symbolic link or a file, or is no directory name.
    Refused,
    /// The file system refused a read, a write, a rename or a sync.
    Io,
}

impl OutputError {
    /// The same error with `path` before its message.
    fn at(self, path: &Path) -> Self {
        Self { message: format!("{}: {}", path.display(), self.message), ..self }
    }
}

/// An [`OutputErrorKind::Io`] error.
fn io(message: String) -> OutputError {
    OutputError { kind: OutputErrorKind::Io, message }
}

/// An [`OutputErrorKind::Refused`] error.
fn refused(message: String) -> OutputError {
    OutputError { kind: OutputErrorKind::Refused, message }
}

/// The lock of an output directory, a file `.NAME.lock` beside it, held while one writer
/// writes it (the OS releases it when the process dies). A writer that finishes removes the
/// file while it still holds it; a writer that opened the file before and gets the lock after
/// sees that its file is gone and opens the path again.
pub struct RunLock {
    file: File,
    path: PathBuf,
}

impl RunLock {
    /// Takes the lock of `target`, or says why not (the reason, without `target`): another
    /// writer holds it, or the lock file cannot be opened. The lock file is opened without
    /// following a symbolic link.
    pub fn take(target: &Path) -> Result<Self, OutputError> {
        let (parent, name) = split(target)?;
        let path = parent.join(format!(".{name}.lock"));
        let busy = || OutputError {
            kind: OutputErrorKind::Busy,
            message: format!(
                "another softgrasp process is writing this directory (it holds {})",
                path.display()
            ),
        };
        // Each try: a file removed by its holder between our open and our lock locks nothing.
        for _ in 0..3 {
            let mut options = OpenOptions::new();
            options.create(true).truncate(false).write(true);
            #[cfg(unix)]
            std::os::unix::fs::OpenOptionsExt::custom_flags(&mut options, libc::O_NOFOLLOW);
            let file = options
                .open(&path)
                .map_err(|e| io(format!("cannot open its lock {}: {e}", path.display())))?;
            file.try_lock().map_err(|_| busy())?;
            if same_file(&path, &file) {
                return Ok(Self { file, path });
            }
        }
        Err(busy())
    }
}

impl Drop for RunLock {
    /// Removes the lock file (still held: the lock is released when the file closes after).
    fn drop(&mut self) {
        if same_file(&self.path, &self.file) {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Whether `path` (not followed if a link) is the open `file`.
#[cfg(unix)]
fn same_file(path: &Path, file: &File) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::symlink_metadata(path), file.metadata()) {
        (Ok(a), Ok(b)) => (a.dev(), a.ino()) == (b.dev(), b.ino()),
        _ => false,
    }
}

/// Whether `path` is the open `file`: without inode numbers, taken to be (an open file cannot
/// be removed there).
#[cfg(not(unix))]
fn same_file(_path: &Path, _file: &File) -> bool {
    true
}

/// The temporary directory of one run and the target it will replace.
pub struct RunDir {
    target: PathBuf,
    tmp: PathBuf,
    /// Held while the run writes.
    _lock: RunLock,
    committed: bool,
}

impl RunDir {
    /// Takes the lock of `target`, refuses a target that is not a softgrasp output, removes
    /// the temporaries dead runs left beside it and makes the temporary directory.
    pub fn create(target: &Path) -> Result<Self, OutputError> {
        let (parent, name) = split(target)?;
        std::fs::create_dir_all(&parent)
            .map_err(|e| io(format!("{}: cannot create: {e}", parent.display())))?;
        replaceable(target)?;
        let lock = RunLock::take(target).map_err(|e| e.at(target))?;
        // Under the lock no other process writes here: what is left was a dead one's.
        remove_stale(&parent, &name);
        let tmp = parent.join(format!(".{name}.tmp-{}", unique()));
        std::fs::create_dir(&tmp)
            .map_err(|e| io(format!("{}: cannot create: {e}", tmp.display())))?;
        Ok(Self { target: target.to_path_buf(), tmp, _lock: lock, committed: false })
    }

    /// The directory the set replaces when committed.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// A new file `name` in the temporary directory, created exclusively (never through an
    /// existing file or link).
    pub fn create_file(&self, name: &str) -> Result<File, OutputError> {
        let path = self.tmp.join(name);
        File::create_new(&path).map_err(|e| io(format!("{}: cannot create: {e}", self.shown(name))))
    }

    /// Writes the file `name` in the temporary directory and syncs it.
    pub fn write(&self, name: &str, contents: &str) -> Result<(), OutputError> {
        let mut file = self.create_file(name)?;
        file.write_all(contents.as_bytes())
            .and_then(|()| file.sync_all())
            .map_err(|e| io(format!("{}: cannot write: {e}", self.shown(name))))
    }

    /// Puts the set in place and returns where: over the target when `complete`, else beside
    /// it at `TARGET.interrupted` (the previous complete set stays). The previous set is moved
    /// aside, the new one renamed into place, the previous one removed.
    pub fn commit(mut self, complete: bool) -> Result<PathBuf, OutputError> {
        let target = if complete {
            self.target.clone()
        } else {
            let mut name = self.target.clone().into_os_string();
            name.push(INTERRUPTED_SUFFIX);
            PathBuf::from(name)
        };
        // The interrupted set's place has a lock and a check of its own.
        let _lock = if complete {
            None
        } else {
            replaceable(&target)?;
            Some(RunLock::take(&target).map_err(|e| e.at(&target))?)
        };
        let fail = |e: std::io::Error| io(format!("{}: cannot replace: {e}", target.display()));
        self.write(
            MARKER,
            "This directory was written by softgrasp; a later run may replace it.\n",
        )?;
        // Every file of the set reaches the disk before it becomes visible.
        for entry in std::fs::read_dir(&self.tmp).map_err(fail)? {
            File::open(entry.map_err(fail)?.path()).and_then(|f| f.sync_all()).map_err(fail)?;
        }
        let (_, name) = split(&target)?;
        let old = self.tmp.with_file_name(format!(".{name}.old-{}", unique()));
        let had_old = match std::fs::rename(&target, &old) {
            Ok(()) => true,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => false,
            Err(e) => return Err(fail(e)),
        };
        if let Err(e) = std::fs::rename(&self.tmp, &target) {
            // Put the previous set back.
            if had_old {
                let _ = std::fs::rename(&old, &target);
            }
            return Err(fail(e));
        }
        self.committed = true;
        if had_old {
            remove_set(&old);
        }
        Ok(target)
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
            remove_set(&self.tmp);
        }
    }
}

/// The directory `target` is in and its name, or why a run cannot write there.
fn split(target: &Path) -> Result<(PathBuf, String), OutputError> {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .filter(|n| n != "." && n != "..")
        .ok_or_else(|| {
            refused(format!("{}: not a directory name a run can write to", target.display()))
        })?;
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((parent, name))
}

/// Whether softgrasp wrote a file named `name` into an output directory (a replay's
/// temporary too).
fn written_name(name: &str) -> bool {
    WRITTEN.contains(&name) || name.starts_with(&format!(".{REPLAY}.tmp-"))
}

/// `Ok` when `target` is missing, an empty directory or a softgrasp output: the marker and
/// only regular files softgrasp writes there. Otherwise the one-line reason it is kept.
fn replaceable(target: &Path) -> Result<(), OutputError> {
    let shown = target.display();
    let meta = match std::fs::symlink_metadata(target) {
        Ok(meta) => meta,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io(format!("{shown}: cannot read: {e}"))),
    };
    if meta.is_symlink() {
        return Err(refused(format!(
            "{shown}: is a symbolic link; name the directory it points to"
        )));
    }
    if !meta.is_dir() {
        return Err(refused(format!("{shown}: exists and is not a directory")));
    }
    let keep = |why: String| {
        Err(refused(format!(
            "{shown}: {why}; softgrasp replaces only an empty directory or its own output, so choose another output directory"
        )))
    };
    let mut marked = false;
    let mut entries = 0usize;
    let unreadable = |e: std::io::Error| io(format!("{shown}: cannot read: {e}"));
    for entry in std::fs::read_dir(target).map_err(unreadable)? {
        let entry = entry.map_err(unreadable)?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let regular = entry.file_type().is_ok_and(|t| t.is_file());
        if !(regular && written_name(&name)) {
            return keep(format!("holds {}, which softgrasp did not write", quoted(&name)));
        }
        marked |= name == MARKER;
        entries += 1;
    }
    if entries > 0 && !marked {
        return keep(format!("is not marked as a softgrasp output (no {MARKER})"));
    }
    Ok(())
}

/// Removes the temporary and moved-aside sets (`.NAME.tmp-*`, `.NAME.old-*`) that runs into
/// `NAME` left when they died.
fn remove_stale(parent: &Path, name: &str) {
    let prefixes = [format!(".{name}.tmp-"), format!(".{name}.old-")];
    let Ok(entries) = std::fs::read_dir(parent) else { return };
    for entry in entries.flatten() {
        let file_name = entry.file_name().to_string_lossy().into_owned();
        let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
        if is_dir && prefixes.iter().any(|p| file_name.starts_with(p.as_str())) {
            remove_set(&entry.path());
        }
    }
}

/// Removes a set's directory: the files softgrasp writes, then the directory if that left it
/// empty (anything else in it stays, with the directory).
fn remove_set(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if entry.file_type().is_ok_and(|t| t.is_file()) && written_name(&name) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
    let _ = std::fs::remove_dir(dir);
}

/// A value as pretty JSON with a closing newline (through a JSON value: object keys sorted,
/// as the output files always have them).
pub fn pretty_json(v: &impl serde::Serialize) -> Result<String, WriteError> {
    let fail = |e: serde_json::Error| WriteError(format!("cannot write JSON: {e}"));
    let value = serde_json::to_value(v).map_err(fail)?;
    serde_json::to_string_pretty(&value).map(|s| s + "\n").map_err(fail)
}

/// A name no other run uses: the process id and the time in nanoseconds.
fn unique() -> String {
    let nanos = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    format!("{}-{nanos}", std::process::id())
}

#[cfg(test)]
mod tests {
    use super::*;
    use softgrasp_testkit::sorted_names as names;

    fn scratch(name: &str) -> PathBuf {
        softgrasp_testkit::scratch_dir(&format!("out-{name}"))
    }

    /// A previous set in `dir/run`: the marker and a summary.
    fn previous_set(dir: &Path) -> PathBuf {
        let target = dir.join("run");
        std::fs::create_dir_all(&target).unwrap();
        std::fs::write(target.join(MARKER), "").unwrap();
        std::fs::write(target.join(SUMMARY), "old").unwrap();
        target
    }

    #[test]
    fn a_set_replaces_the_previous_one_only_when_committed() {
        let dir = scratch("commit");
        let target = previous_set(&dir);
        // An uncommitted set leaves the old one and no temporary directory.
        let run = RunDir::create(&target).unwrap();
        run.write(SUMMARY, "new").unwrap();
        drop(run);
        assert_eq!(std::fs::read_to_string(target.join(SUMMARY)).unwrap(), "old");
        assert_eq!(names(&dir), ["run"]);
        // A committed one replaces it whole, marked.
        let run = RunDir::create(&target).unwrap();
        run.write(SUMMARY, "new").unwrap();
        assert_eq!(run.commit(true).unwrap(), target);
        assert_eq!(std::fs::read_to_string(target.join(SUMMARY)).unwrap(), "new");
        assert_eq!(names(&target), [MARKER, SUMMARY]);
        assert_eq!(names(&dir), ["run"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A lock refuses a second writer while held and leaves no file once released; a lock
    /// file its holder removed (a contender opened it before) is no longer the lock.
    #[test]
    fn a_lock_is_exclusive_and_leaves_no_file() {
        let dir = scratch("lock");
        let target = dir.join("run");
        let held = RunLock::take(&target).unwrap();
        let err = RunLock::take(&target).err().unwrap();
        assert_eq!(err.kind, OutputErrorKind::Busy);
        let err = err.message;
        assert!(err.starts_with("another softgrasp process is writing this directory"), "{err}");
        let lock_file = dir.join(".run.lock");
        let opened_before = File::open(&lock_file).unwrap();
        assert!(same_file(&lock_file, &opened_before));
        drop(held);
        assert_eq!(names(&dir), Vec::<String>::new());
        assert!(!same_file(&lock_file, &opened_before), "removed: it locks nothing now");
        let again = RunLock::take(&target).unwrap();
        assert_eq!(names(&dir), [".run.lock"]);
        drop(again);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_interrupted_set_goes_beside_the_complete_one() {
        let dir = scratch("interrupted");
        let target = previous_set(&dir);
        for partial in ["partial", "partial again"] {
            let run = RunDir::create(&target).unwrap();
            run.write(SUMMARY, partial).unwrap();
            assert_eq!(run.commit(false).unwrap(), dir.join("run.interrupted"));
            assert_eq!(std::fs::read_to_string(target.join(SUMMARY)).unwrap(), "old");
            let beside = std::fs::read_to_string(dir.join("run.interrupted").join(SUMMARY));
            assert_eq!(beside.unwrap(), partial);
        }
        // A directory of the user's in that place is kept, and the partial set not written.
        let own = dir.join("mine");
        std::fs::create_dir_all(dir.join("mine.interrupted")).unwrap();
        std::fs::write(dir.join("mine.interrupted/notes.txt"), "mine").unwrap();
        let run = RunDir::create(&own).unwrap();
        let err = run.commit(false).unwrap_err().message;
        assert!(err.contains("holds 'notes.txt', which softgrasp did not write"), "{err}");
        assert_eq!(names(&dir.join("mine.interrupted")), ["notes.txt"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A directory softgrasp did not write is never replaced: not one with other files, not
    /// one with a subdirectory, not an unmarked one, not a link; each is refused untouched.
    #[test]
    fn a_directory_of_the_users_is_refused_and_kept() {
        let dir = scratch("users");
        let thesis = dir.join("thesis");
        std::fs::create_dir_all(&thesis).unwrap();
        std::fs::write(thesis.join("chapter1.tex"), "text").unwrap();
        let err = RunDir::create(&thesis).err().unwrap();
        assert_eq!(err.kind, OutputErrorKind::Refused);
        let err = err.message;
        assert!(err.contains("holds 'chapter1.tex', which softgrasp did not write"), "{err}");
        assert!(err.contains("choose another output directory"), "{err}");
        // Marked, but with a file of the user's added.
        let marked = previous_set(&dir);
        std::fs::write(marked.join("notes.txt"), "mine").unwrap();
        let err = RunDir::create(&marked).err().unwrap().message;
        assert!(err.contains("'notes.txt'"), "{err}");
        // Only softgrasp's names, but no marker: written by someone else.
        let unmarked = dir.join("unmarked");
        std::fs::create_dir_all(unmarked.join(SUMMARY)).unwrap();
        let err = RunDir::create(&unmarked).err().unwrap().message;
        assert!(err.contains("holds 'summary.json', which softgrasp did not write"), "{err}");
        std::fs::remove_dir_all(unmarked.join(SUMMARY)).unwrap();
        std::fs::write(unmarked.join(SUMMARY), "theirs").unwrap();
        let err = RunDir::create(&unmarked).err().unwrap().message;
        assert!(
            err.contains("is not marked as a softgrasp output (no .softgrasp-output)"),
            "{err}"
        );
        #[cfg(unix)]
        {
            let link = dir.join("link");
            std::os::unix::fs::symlink(&thesis, &link).unwrap();
            let err = RunDir::create(&link).err().unwrap().message;
            assert!(err.contains("is a symbolic link"), "{err}");
        }
        assert_eq!(names(&thesis), ["chapter1.tex"]);
        assert_eq!(names(&marked), [MARKER, "notes.txt", SUMMARY]);
        assert_eq!(names(&unmarked), [SUMMARY]);
        // An empty directory is taken.
        let empty = dir.join("empty");
        std::fs::create_dir_all(&empty).unwrap();
        RunDir::create(&empty).unwrap().commit(true).unwrap();
        assert_eq!(names(&empty), [MARKER]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// What a killed run left beside the target goes with the next run into it; a directory
    /// that only looks like one keeps what softgrasp did not write.
    #[test]
    fn a_dead_runs_temporaries_are_removed_by_the_next_run() {
        let dir = scratch("stale");
        let stale = dir.join(".run.tmp-1-2");
        std::fs::create_dir_all(&stale).unwrap();
        std::fs::write(stale.join(TIMESERIES), "t\n0\n").unwrap();
        let old = dir.join(".run.old-3-4");
        std::fs::create_dir_all(&old).unwrap();
        std::fs::write(old.join(SUMMARY), "{}").unwrap();
        std::fs::write(old.join("notes.txt"), "mine").unwrap();
        let other = dir.join(".other.tmp-5-6");
        std::fs::create_dir_all(&other).unwrap();
        let run = RunDir::create(&dir.join("run")).unwrap();
        run.commit(true).unwrap();
        assert_eq!(names(&dir), [".other.tmp-5-6", ".run.old-3-4", "run"]);
        assert_eq!(names(&old), ["notes.txt"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn the_lock_is_not_taken_through_a_planted_link() {
        let dir = scratch("planted");
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, "keep").unwrap();
        std::os::unix::fs::symlink(&victim, dir.join(".run.lock")).unwrap();
        let err = RunDir::create(&dir.join("run")).err().unwrap();
        assert_eq!(err.kind, OutputErrorKind::Io);
        let err = err.message;
        assert!(err.contains("cannot open its lock") && err.contains(".run.lock"), "{err}");
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
        assert_eq!(names(&dir), [".run.lock", "victim.txt"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_second_run_into_the_same_directory_is_refused_while_one_writes() {
        let dir = scratch("lock");
        let target = dir.join("run");
        let first = RunDir::create(&target).unwrap();
        let err = RunDir::create(&target).err().expect("second run refused");
        assert_eq!(err.kind, OutputErrorKind::Busy);
        let err = err.message;
        assert!(err.contains("another softgrasp process is writing"), "{err}");
        assert!(RunLock::take(&target).is_err(), "nor a viewer");
        drop(first);
        assert!(RunDir::create(&target).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn files_are_created_exclusively() {
        let dir = scratch("excl");
        let run = RunDir::create(&dir.join("run")).unwrap();
        run.write("a.json", "{}").unwrap();
        let err = run.write("a.json", "{}").unwrap_err().message;
        assert!(err.contains("run/a.json: cannot create"), "{err}");
        assert!(RunDir::create(&dir.join("..")).is_err());
        drop(run);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

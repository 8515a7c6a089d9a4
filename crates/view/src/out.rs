//! Where a replay is written: never over the run's own files, a directory or a file that is
//! not a replay; through a temporary file beside it, renamed into place when complete.

use crate::ViewError;
use crate::input::{RESOLVED, SUMMARY, TIMESERIES};
use softgrasp_record::COLUMNS_FILE;
use std::ffi::{OsStr, OsString};
use std::fs::File;
use std::io::{ErrorKind, Read, Write};
use std::path::{Path, PathBuf};

/// In the `<head>` of every replay: the mark of a file [`crate::write_replay`] may overwrite.
pub const GENERATOR: &str = r#"<meta name="generator" content="softgrasp view">"#;
/// The first bytes of an existing file looked at for [`GENERATOR`].
const HEAD_BYTES: u64 = 1024;

/// `out`'s directory and file name, once it is a place the replay of `run_dir` may go.
pub fn check(run_dir: &Path, out: &Path) -> Result<(PathBuf, OsString), ViewError> {
    let err = |reason: &str| ViewError::new(out, reason);
    let name = out.file_name().ok_or_else(|| err("not a file name"))?;
    let dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let same_dir = match (std::fs::canonicalize(dir), std::fs::canonicalize(run_dir)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same_dir && [TIMESERIES, SUMMARY, RESOLVED, COLUMNS_FILE].iter().any(|f| name == *f) {
        return Err(err("is one of the run's own files: not overwritten"));
    }
    match std::fs::symlink_metadata(out) {
        Err(e) if e.kind() == ErrorKind::NotFound => {}
        Err(e) => return Err(err(&format!("cannot write: {e}"))),
        Ok(m) if m.is_dir() => return Err(err("is a directory")),
        Ok(m) if m.is_file() && is_replay(out) => {}
        Ok(_) => {
            return Err(err("exists and is not a replay softgrasp view wrote: not overwritten"));
        }
    }
    Ok((dir.to_path_buf(), name.to_os_string()))
}

/// Whether the regular file at `path` starts like a replay.
fn is_replay(path: &Path) -> bool {
    let mut head = Vec::new();
    let read = File::open(path).and_then(|f| f.take(HEAD_BYTES).read_to_end(&mut head));
    read.is_ok() && head.windows(GENERATOR.len()).any(|w| w == GENERATOR.as_bytes())
}

/// `html` written to `out` (`dir/name`) through a new temporary file in `dir`, removed on
/// failure.
pub fn write(dir: &Path, name: &OsStr, out: &Path, html: &str) -> Result<(), ViewError> {
    let err = |e: std::io::Error| ViewError::new(out, format!("cannot write: {e}"));
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let mut tmp = OsString::from(".");
    tmp.push(name);
    tmp.push(format!(".tmp-{}-{nanos}", std::process::id()));
    let tmp = dir.join(tmp);
    // A new file: never an existing one, nor one a symbolic link names.
    let mut file = File::create_new(&tmp).map_err(err)?;
    let written = file
        .write_all(html.as_bytes())
        .and_then(|()| file.sync_all())
        .and_then(|()| std::fs::rename(&tmp, out));
    if let Err(e) = written {
        drop(file);
        // Best effort: it was created above.
        let _ = std::fs::remove_file(&tmp);
        return Err(err(e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fresh_dir(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("softgrasp-view-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn the_template_carries_the_generator_mark_in_its_head() {
        let template = include_str!("../assets/replay.html");
        let at = template.find(GENERATOR).unwrap();
        assert!(
            at + GENERATOR.len() < HEAD_BYTES as usize && at < template.find("<title>").unwrap()
        );
    }

    #[test]
    fn a_failed_write_leaves_no_temporary_file() {
        let dir = fresh_dir("write");
        // `out` a non-empty directory: the rename fails after the temporary file is written.
        std::fs::create_dir_all(dir.join("out.html/inside")).unwrap();
        let out = dir.join("out.html");
        let e = write(&dir, OsStr::new("out.html"), &out, "page").unwrap_err();
        assert!(e.reason.starts_with("cannot write: "), "{e}");
        assert_eq!(names(&dir), ["out.html"]);
        assert_eq!(names(&out), ["inside"]);
        write(&dir, OsStr::new("new.html"), &dir.join("new.html"), "page").unwrap();
        assert_eq!(names(&dir), ["new.html", "out.html"]);
        assert_eq!(std::fs::read_to_string(dir.join("new.html")).unwrap(), "page");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

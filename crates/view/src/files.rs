//! Reading the files a run names without blocking or reading without end: only regular files
//! are opened (a FIFO blocks on open, `/dev/zero` never ends), their size checked first and
//! bounded while reading.

use std::fs::File;
use std::io::{ErrorKind, Read};
use std::path::Path;

/// `path` opened for reading once its metadata (through symbolic links) says it is a regular
/// file of at most `max` bytes, with its length; why not, otherwise.
pub fn open_regular(path: &Path, max: u64) -> Result<(File, u64), String> {
    let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
        ErrorKind::NotFound => "is missing".to_string(),
        _ => format!("cannot be read: {e}"),
    })?;
    if !meta.is_file() {
        return Err("is not a regular file".into());
    }
    if meta.len() > max {
        return Err(format!("is larger than {max} bytes"));
    }
    let file = File::open(path).map_err(|e| format!("cannot be read: {e}"))?;
    Ok((file, meta.len()))
}

/// The rest of `file`, at most `max` bytes (it may have grown since it was opened).
pub fn read_bounded(file: File, max: u64) -> Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    file.take(max.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot be read: {e}"))?;
    if bytes.len() as u64 > max {
        return Err(format!("is larger than {max} bytes"));
    }
    Ok(bytes)
}

/// The text of the regular file `path`, at most `max` bytes, in UTF-8; why not, otherwise.
pub fn read_text(path: &Path, max: u64) -> Result<String, String> {
    let (file, _) = open_regular(path, max)?;
    String::from_utf8(read_bounded(file, max)?).map_err(|_| "is not UTF-8".to_string())
}

/// A reader that fails past `max_total` bytes in all or at a record (a line, or more inside
/// quotes) longer than `max_record` bytes, so that a record that grows or has no line ends
/// is not read into memory whole.
pub struct Bounded<R> {
    inner: R,
    max_total: u64,
    total: u64,
    max_record: u64,
    record: u64,
    quoted: bool,
    line: u64,
}

impl<R> Bounded<R> {
    pub fn new(inner: R, max_total: u64, max_record: u64) -> Self {
        Bounded { inner, max_total, total: 0, max_record, record: 0, quoted: false, line: 1 }
    }
}

impl<R: Read> Read for Bounded<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.total += n as u64;
        if self.total > self.max_total {
            return Err(std::io::Error::other(format!("more than {} bytes", self.max_total)));
        }
        for &b in &buf[..n] {
            match b {
                b'"' => self.quoted = !self.quoted,
                b'\n' => {
                    self.line += 1;
                    if !self.quoted {
                        self.record = 0;
                        continue;
                    }
                }
                _ => {}
            }
            self.record += 1;
            if self.record > self.max_record {
                let (line, max) = (self.line, self.max_record);
                return Err(std::io::Error::other(format!(
                    "line {line}: a record longer than {max} bytes"
                )));
            }
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_all(text: &[u8], max_total: u64, max_line: u64) -> Result<Vec<u8>, String> {
        let mut out = Vec::new();
        Bounded::new(text, max_total, max_line)
            .read_to_end(&mut out)
            .map(|_| out)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn the_bounded_reader_stops_at_a_long_record_or_too_many_bytes() {
        assert_eq!(read_all(b"abc\ndef\n", 8, 3).unwrap(), b"abc\ndef\n");
        let long = |text: &[u8]| read_all(text, 100, 3).unwrap_err();
        assert_eq!(long(b"abc\ndefg\n"), "line 2: a record longer than 3 bytes");
        assert_eq!(long(b"abcdefgh"), "line 1: a record longer than 3 bytes");
        // A quoted line end does not end the record.
        assert_eq!(long(b"\"a\nb\"\n"), "line 2: a record longer than 3 bytes");
        assert_eq!(read_all(b"\"\"\nab\n", 100, 3).unwrap(), b"\"\"\nab\n");
        assert_eq!(read_all(b"abc\ndef\n", 7, 3).unwrap_err(), "more than 7 bytes");
    }

    #[test]
    fn only_regular_files_are_opened() {
        assert_eq!(open_regular(Path::new("/dev/zero"), 10).unwrap_err(), "is not a regular file");
        assert_eq!(open_regular(Path::new("/"), 10).unwrap_err(), "is not a regular file");
        let missing = Path::new("/nonexistent/softgrasp-view-test");
        assert_eq!(open_regular(missing, 10).unwrap_err(), "is missing");
    }
}

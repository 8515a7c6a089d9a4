//! Output files written atomically: to a temporary name beside the target, then renamed, so
//! a file that exists is complete.

use std::io::Write;
use std::path::Path;

/// Write `contents` to `path` atomically.
pub fn write_atomically(path: &Path, contents: &[u8]) -> Result<(), String> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.partial"));
    let result = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(contents).and_then(|()| f.sync_all()))
        .and_then(|()| std::fs::rename(&tmp, path));
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("{}: cannot write: {e}", path.display())
    })
}

/// A CSV document: the header line, then one line per row, numbers in their shortest
/// round-trip form.
pub fn csv(header: &[String], values: &[f64]) -> String {
    use std::fmt::Write as _;
    let width = header.len().max(1);
    let mut s = header.join(",");
    s.push('\n');
    for row in values.chunks(width) {
        for (i, x) in row.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            // Shortest round-trip digits; scientific notation outside [1e-4, 1e15).
            let a = x.abs();
            let _ = if a == 0.0 || (1e-4..1e15).contains(&a) || !a.is_finite() {
                write!(s, "{x}")
            } else {
                write!(s, "{x:e}")
            };
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_numbers() {
        let text = csv(&["a".into(), "b".into()], &[0.1, -2.5e-17, 3.0, f64::MAX]);
        assert_eq!(text, "a,b\n0.1,-2.5e-17\n3,1.7976931348623157e308\n");
        let back: Vec<f64> =
            text.lines().skip(1).flat_map(|l| l.split(',')).map(|x| x.parse().unwrap()).collect();
        assert_eq!(back, [0.1, -2.5e-17, 3.0, f64::MAX]);
    }

    #[test]
    fn atomic_write_leaves_no_partial_file() {
        let dir = std::env::temp_dir().join(format!("softgrasp-out-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.json");
        write_atomically(&path, b"{}").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"{}");
        assert!(!dir.join(".x.json.partial").exists());
        // A target in a missing directory fails with the path in the message.
        let err = write_atomically(&dir.join("missing/y.json"), b"{}").unwrap_err();
        assert!(err.contains("missing/y.json: cannot write"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

//! The key numbers of a reproduction against the committed expected values
//! (`docs/reproduction.expected.json`), with their tolerances.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

/// One expected number and how far the reproduction may be from it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Expected {
    pub value: f64,
    /// Allowed `|found - value|`.
    pub tolerance: f64,
}

/// The committed file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ExpectedFile {
    /// What the file is and how to update it.
    pub note: String,
    pub numbers: BTreeMap<String, Expected>,
    pub texts: BTreeMap<String, String>,
}

/// What a reproduction measured, by key.
#[derive(Debug, Default)]
pub struct Measured {
    pub numbers: BTreeMap<String, f64>,
    pub texts: BTreeMap<String, String>,
}

impl Measured {
    pub fn number(&mut self, key: impl Into<String>, value: f64) {
        self.numbers.insert(key.into(), value);
    }

    pub fn text(&mut self, key: impl Into<String>, value: impl Into<String>) {
        self.texts.insert(key.into(), value.into());
    }
}

/// The tolerance a new key gets: what stays put when the physics does and the round-off does
/// not (counts of sweep cells may move by a borderline cell or two).
fn default_tolerance(key: &str, value: f64) -> f64 {
    let rel = |r: f64| r * value.abs().max(f64::MIN_POSITIVE);
    match key.rsplit('.').next().unwrap_or(key) {
        "fault_time" | "time_below_1e-3" => 2e-3,
        k if k.starts_with("cells_") => 3.0,
        k if k.contains("energy") => rel(1e-6).max(1e-9),
        k if k.contains("abscissa") => 1e-2,
        _ => rel(1e-2),
    }
}

pub fn read(path: &Path) -> Result<ExpectedFile, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The expected file for `measured`, keeping the tolerances (and note) of `old` where it has
/// the key.
pub fn bless(measured: &Measured, old: &ExpectedFile) -> ExpectedFile {
    let numbers = measured
        .numbers
        .iter()
        .map(|(k, v)| {
            let tolerance =
                old.numbers.get(k).map_or_else(|| default_tolerance(k, *v), |e| e.tolerance);
            (k.clone(), Expected { value: *v, tolerance })
        })
        .collect();
    let note = if old.note.is_empty() {
        "Key numbers of `cargo xtask reproduce`, checked by `cargo xtask reproduce --check` (CI). \
         After a change that moves them for a reason, rerun `cargo xtask reproduce --bless` and \
         say why in the commit."
            .to_string()
    } else {
        old.note.clone()
    };
    ExpectedFile { note, numbers, texts: measured.texts.clone() }
}

fn within(v: f64, e: &Expected) -> bool {
    (v - e.value).abs() <= e.tolerance
}

/// Every difference between `measured` and `expected`, one line each (empty: all match).
pub fn compare(measured: &Measured, expected: &ExpectedFile) -> Vec<String> {
    let mut out = Vec::new();
    for (k, e) in &expected.numbers {
        match measured.numbers.get(k) {
            None => out.push(format!("{k}: not measured (expected {})", e.value)),
            // NaN is never within the tolerance.
            Some(v) if !within(*v, e) => out.push(format!(
                "{k}: {v} differs from the expected {} by more than {}",
                e.value, e.tolerance
            )),
            Some(_) => {}
        }
    }
    for (k, e) in &expected.texts {
        match measured.texts.get(k) {
            Some(v) if v == e => {}
            Some(v) => out.push(format!("{k}: '{v}', expected '{e}'")),
            None => out.push(format!("{k}: not measured (expected '{e}')")),
        }
    }
    for k in measured.numbers.keys().filter(|k| !expected.numbers.contains_key(*k)) {
        out.push(format!("{k}: measured but not in the expected file (rerun with --bless)"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_are_reported_and_bless_keeps_tolerances() {
        let mut m = Measured::default();
        m.number("paper.fault_time", 0.563);
        m.number("sweep.cells_converged", 40.0);
        m.text("paper.fault", "ContactLost finger 2");
        let blessed = bless(&m, &ExpectedFile::default());
        assert!(compare(&m, &blessed).is_empty());
        assert_eq!(blessed.numbers["paper.fault_time"].tolerance, 2e-3);
        assert_eq!(blessed.numbers["sweep.cells_converged"].tolerance, 3.0);
        let mut moved = Measured::default();
        moved.number("paper.fault_time", 0.57);
        moved.number("sweep.cells_converged", 42.0);
        moved.number("new.key", 1.0);
        moved.text("paper.fault", "OutsideFace finger 1");
        let diff = compare(&moved, &blessed);
        assert_eq!(diff.len(), 3, "{diff:?}");
        assert!(diff[0].starts_with("paper.fault_time: 0.57 differs"), "{diff:?}");
        assert!(diff[1].starts_with("paper.fault: 'OutsideFace finger 1'"), "{diff:?}");
        assert!(diff[2].starts_with("new.key: measured but not"), "{diff:?}");
        let mut tight = blessed.clone();
        tight.numbers.get_mut("paper.fault_time").unwrap().tolerance = 1e-9;
        let reblessed = bless(&moved, &tight);
        assert_eq!(reblessed.numbers["paper.fault_time"].tolerance, 1e-9);
        // NaN never matches.
        let mut nan = Measured::default();
        nan.number("paper.fault_time", f64::NAN);
        assert!(!compare(&nan, &blessed).is_empty());
    }
}

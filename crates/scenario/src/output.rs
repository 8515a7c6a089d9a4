//! A run's files written into its output directory ([`RunDir`], softgrasp-record's): the
//! record in memory as `timeseries.csv`, and the summary, the recorded groups and the
//! resolved scenario.

use std::io::Write;

use softgrasp_record::{
    COLUMNS_FILE, OutputError, RESOLVED, RunDir, SUMMARY, Summary, WriteError, pretty_json,
};

use crate::{Record, RunOutcome, Scenario};

/// Writes an in-memory record as `timeseries.csv` writes a streamed one
/// ([`Record::streaming`]): the header, then every row.
pub fn write_timeseries(record: &Record, out: impl Write) -> Result<(), WriteError> {
    let mut writer = csv::WriterBuilder::new().has_headers(false).from_writer(out);
    let fail = |e: &dyn std::fmt::Display| WriteError(format!("cannot write: {e}"));
    writer.write_record(record.header()).map_err(|e| fail(&e))?;
    let values = record
        .values()
        .ok_or_else(|| WriteError("a streamed record has no rows in memory".into()))?;
    let mut text = String::new();
    for row in values.chunks(record.width().max(1)) {
        softgrasp_record::write_number_row(&mut writer, row, &mut text).map_err(|e| fail(&e))?;
    }
    writer.flush().map_err(|e| fail(&e))
}

/// Writes `summary.json`, `columns.json` and `scenario.resolved.json` of a run of `scenario` for `duration`
/// seconds into `dir` (`docs/outputs.md`).
pub fn write_run_files(
    dir: &RunDir,
    scenario: &Scenario,
    outcome: &RunOutcome,
    summary: &Summary,
    duration: f64,
) -> Result<(), RunFilesError> {
    dir.write(SUMMARY, &pretty_json(summary)?)?;
    let groups = serde_json::json!({ "groups": outcome.record.groups() });
    dir.write(COLUMNS_FILE, &pretty_json(&groups)?)?;
    let resolved = crate::resolved(scenario, &outcome.settled, duration, dir.target());
    dir.write(RESOLVED, &pretty_json(&resolved)?)?;
    Ok(())
}

/// Why [`write_run_files`] did not write a run's files.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RunFilesError {
    /// The run directory refused a file.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A file's text could not be made.
    #[error(transparent)]
    Write(#[from] WriteError),
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ops::ControlFlow;
    use std::path::PathBuf;

    fn scratch(name: &str) -> PathBuf {
        softgrasp_testkit::scratch_dir(&format!("out-{name}"))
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
        let mut outcome =
            crate::run(&scenario, 10.0, record, &|| false, |_| ControlFlow::Continue(()));
        let error = outcome.record.finish().unwrap_err();
        assert!(error.0.contains("no space left on device"), "{error}");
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
        let file = Box::new(std::fs::File::create(&path).unwrap());
        let streamed = Record::streaming(&scenario.system, &scenario.controller, file);
        (scenario, dir, path, streamed)
    }

    /// A streamed record dropped without `finish` still writes its last, partial batch.
    #[test]
    fn a_dropped_stream_writes_every_row() {
        let (scenario, dir, path, streamed) = streamed_to_file("drop");
        let outcome =
            crate::run(&scenario, 0.05, streamed, &|| false, |_| ControlFlow::Continue(()));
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
        let mut outcome =
            crate::run(&scenario, duration, streamed, &|| false, |_| ControlFlow::Continue(()));
        outcome.record.finish().unwrap();
        drop(outcome);
        let memory = Record::new(&scenario.system, &scenario.controller);
        let outcome =
            crate::run(&scenario, duration, memory, &|| false, |_| ControlFlow::Continue(()));
        let mut written = Vec::new();
        write_timeseries(&outcome.record, &mut written).unwrap();
        assert_eq!(outcome.record.len(), 151);
        assert_eq!(String::from_utf8(written).unwrap(), std::fs::read_to_string(&path).unwrap());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

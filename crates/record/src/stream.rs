//! A CSV file of number rows written by a thread of its own, beside the run that makes them.

use std::io::Write;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use crate::number::write_number_row;

/// Rows per batch handed to a streamed record's writer thread.
const BATCH_ROWS: usize = 32;
/// Batches in flight between the run and the writer thread (the run waits for an empty one
/// when the writer falls this far behind).
const BATCHES: usize = 4;

/// Why a [`CsvStream`] did not write every row: the I/O or CSV error, or a writer thread that
/// could not start or panicked.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct WriteError(pub String);

/// A CSV file of number rows: its writer thread and the two queues between it and the run: batches of
/// rows go to it, emptied batches come back (no allocation per row), the text goes out. The
/// CSV text, the largest cost of recording, is thus written beside the simulation, not in
/// its way.
pub struct CsvStream {
    /// The batch being filled, row-major.
    batch: Vec<f64>,
    /// Full batches to the writer; `None` once finished.
    full: Option<SyncSender<Vec<f64>>>,
    /// Emptied batches back from it.
    empty: Receiver<Vec<f64>>,
    /// Set by the writer at its first error (or if it panics).
    failed: Arc<AtomicBool>,
    /// The writer thread, until finished.
    writer: Option<JoinHandle<Result<(), String>>>,
    /// What finishing gave: the first error, or `Ok` once everything was flushed.
    outcome: Option<Result<(), String>>,
}

/// Sets the writer's failure flag if its thread unwinds.
struct FailOnPanic(Arc<AtomicBool>);

impl Drop for FailOnPanic {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.store(true, Ordering::Relaxed);
        }
    }
}

impl CsvStream {
    /// Starts the writer thread on `out`, which writes `header` first. A thread that cannot
    /// start is the record's write error.
    pub fn start(out: Box<dyn Write + Send>, header: Vec<String>, width: usize) -> Self {
        let (full_tx, full_rx) = sync_channel::<Vec<f64>>(BATCHES);
        let (empty_tx, empty_rx) = sync_channel::<Vec<f64>>(BATCHES);
        for _ in 0..BATCHES - 1 {
            // Cannot fail: the receiver is alive and the queue has room.
            let _ = empty_tx.send(Vec::with_capacity(BATCH_ROWS * width));
        }
        let failed = Arc::new(AtomicBool::new(false));
        let guard = FailOnPanic(Arc::clone(&failed));
        let spawned = std::thread::Builder::new().name("csv writer".into()).spawn(move || {
            let result = write_batches(out, &header, width, &full_rx, &empty_tx);
            if result.is_err() {
                guard.0.store(true, Ordering::Relaxed);
            }
            result
        });
        let (writer, outcome) = match spawned {
            Ok(writer) => (Some(writer), None),
            Err(e) => {
                failed.store(true, Ordering::Relaxed);
                (None, Some(Err(format!("cannot start the CSV writer thread: {e}"))))
            }
        };
        Self {
            batch: Vec::with_capacity(BATCH_ROWS * width),
            full: Some(full_tx),
            empty: empty_rx,
            failed,
            writer,
            outcome,
        }
    }

    /// Appends `row`; hands the batch over when it is full.
    pub fn push(&mut self, row: &[f64]) {
        self.batch.extend_from_slice(row);
        if self.batch.len() >= BATCH_ROWS * row.len() {
            self.hand_over();
        }
    }

    /// Sends the batch being filled and takes an emptied one (waiting for the writer if all
    /// are in flight). A writer that has stopped (its error is set) or finished takes nothing
    /// more: the rows are dropped.
    fn hand_over(&mut self) {
        let next = match (&self.full, self.writer.is_some()) {
            (Some(_), true) => self.empty.recv().ok(),
            _ => None,
        };
        let Some(mut next) = next else {
            self.batch.clear();
            return;
        };
        next.clear();
        let batch = std::mem::replace(&mut self.batch, next);
        if self.full.as_ref().is_none_or(|full| full.send(batch).is_err()) {
            self.batch.clear();
        }
    }

    /// Whether the writer has failed (its error comes with [`CsvStream::finish`]).
    pub fn failed(&self) -> bool {
        self.failed.load(Ordering::Relaxed)
    }

    /// Hands over the last rows and waits for the writer to write and flush them; the same
    /// outcome when called again.
    pub fn finish(&mut self) -> Result<(), WriteError> {
        if let Some(full) = self.full.take()
            && !self.batch.is_empty()
        {
            // The writer has room for it: it holds at most the other batches.
            let _ = full.send(std::mem::take(&mut self.batch));
        }
        if let Some(writer) = self.writer.take() {
            let result = writer.join().unwrap_or_else(|_| Err("the CSV writer panicked".into()));
            self.outcome = Some(result);
        }
        self.outcome.clone().unwrap_or(Ok(())).map_err(WriteError)
    }
}

impl Drop for CsvStream {
    /// A stream dropped without [`CsvStream::finish`] still writes every row it took.
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// The writer thread: the header, then every batch's rows, each batch sent back emptied;
/// flushes when the run's side hangs up. Stops at the first error.
fn write_batches(
    out: Box<dyn Write + Send>,
    header: &[String],
    width: usize,
    full: &Receiver<Vec<f64>>,
    empty: &SyncSender<Vec<f64>>,
) -> Result<(), String> {
    let mut writer = csv::WriterBuilder::new().has_headers(false).from_writer(out);
    writer.write_record(header).map_err(|e| e.to_string())?;
    let mut text = String::new();
    for batch in full {
        for row in batch.chunks_exact(width.max(1)) {
            write_number_row(&mut writer, row, &mut text).map_err(|e| e.to_string())?;
        }
        // The run's side may have finished already.
        let _ = empty.send(batch);
    }
    writer.flush().map_err(|e| e.to_string())
}

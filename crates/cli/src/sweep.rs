//! `softgrasp sweep`: a sweep file in; `sweep.csv` (one row per run) and `sweep.json` out
//! (`docs/sweeps.md`), as one set.

use softgrasp_message::quoted;
use softgrasp_record::{RunDir, SWEEP_CSV, SWEEP_JSON};
use softgrasp_scenario::{Outcome, Sweep, csv_fields, shard};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// The sweep file (TOML).
    spec: PathBuf,
    /// Output directory (default `out/<sweep file stem>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Runs at a time (default: the machine's cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Only shard K of N (from 1): a contiguous block of the runs. Shard 1's sweep.csv has the
    /// header, the others none, so the shards' files concatenate to the unsharded one.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// No closing line when every run is done (an interrupted sweep still gets one).
    #[arg(long, short)]
    quiet: bool,
}

/// `K/N` with `1 ≤ K ≤ N`.
fn parse_shard(text: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard: {} is not K/N with 1 <= K <= N (e.g. 2/8)", quoted(text));
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) =
        (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// Returns whether every run of the shard was done (false when a signal stopped it).
pub fn run(args: &Args) -> Result<bool, String> {
    let sweep = Sweep::load(&args.spec).map_err(|e| e.to_string())?;
    let (k, n) = args.shard.as_deref().map_or(Ok((1, 1)), parse_shard)?;
    let jobs = softgrasp_scenario::jobs(args.jobs).map_err(|e| format!("--{e}"))?;
    let out = args.out.clone().unwrap_or_else(|| {
        let stem =
            args.spec.file_stem().map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
        Path::new("out").join(if stem.chars().all(|c| c == '.') { "sweep".into() } else { stem })
    });
    let range = shard(k, n, sweep.runs.len());
    // SIGINT and SIGTERM stop the sweep: runs under way finish, no new one starts.
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&stop))
            .map_err(|e| format!("cannot handle signal {signal}: {e}"))?;
    }
    let dir = RunDir::create(&out).map_err(|e| e.to_string())?;

    let bar = crate::progress_bar(
        range.len() as u64,
        "{spinner} run {pos} / {len} [{bar:40}] {elapsed} (eta {eta})",
    );
    let started = Instant::now();
    let rows = sweep
        .run_range(range.clone(), jobs, &stop, |done| {
            if let Some(bar) = &bar {
                bar.set_position(done as u64);
            }
        })
        .map_err(|e| e.to_string())?;
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let wall = started.elapsed().as_secs_f64();

    let mut writer = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(dir.create_file(SWEEP_CSV).map_err(|e| e.to_string())?);
    let csv_error = |e: csv::Error| format!("{}: cannot write: {e}", out.join(SWEEP_CSV).display());
    if k == 1 {
        writer.write_record(sweep.header()).map_err(csv_error)?;
    }
    for row in &rows {
        writer.write_record(csv_fields(row)).map_err(csv_error)?;
    }
    writer.flush().map_err(|e| format!("{}: cannot write: {e}", out.join(SWEEP_CSV).display()))?;
    let mut outcomes: BTreeMap<String, usize> = BTreeMap::new();
    for row in &rows {
        *outcomes.entry(row.outcome.label()).or_default() += 1;
    }
    let complete = rows.len() == range.len();
    let invalid: Vec<String> = rows
        .iter()
        .filter_map(|r| match &r.outcome {
            Outcome::Invalid(why) => Some(format!("run {}: {why}", r.index)),
            _ => None,
        })
        .take(10)
        .collect();
    let summary = serde_json::json!({
        "sweep_file": sweep.path.display().to_string(),
        "base_scenario": sweep.base.display().to_string(),
        "parameters": sweep.spec.parameters,
        "columns": sweep.columns(),
        "runs_total": sweep.runs.len(),
        "shard": [k, n],
        "runs": [range.start, range.end],
        "rows": rows.len(),
        "complete": complete,
        "outcomes": outcomes,
        "invalid_examples": invalid,
        "duration": sweep.duration,
        "jobs": jobs,
        "wall_time_s": wall,
    });
    let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())? + "\n";
    dir.write(SWEEP_JSON, &text).map_err(|e| e.to_string())?;
    // An interrupted sweep's rows go beside a previous complete set, not over it.
    let written = dir.commit(complete).map_err(|e| e.to_string())?;
    if !args.quiet || !complete {
        let counts: Vec<String> = outcomes.iter().map(|(k, v)| format!("{v} {k}")).collect();
        let line = format!(
            "{}: {} of {} runs in {wall:.1} s on {jobs} threads ({}){}; wrote {}",
            args.spec.display(),
            rows.len(),
            range.len(),
            counts.join(", "),
            if complete { "" } else { ", interrupted" },
            written.display()
        );
        eprintln!("{}", softgrasp_message::one_line(&line));
    }
    Ok(complete)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_are_k_of_n() {
        assert_eq!(parse_shard("2/8"), Ok((2, 8)));
        assert_eq!(parse_shard(" 1 / 1 "), Ok((1, 1)));
        for bad in ["0/3", "4/3", "x/3", "3", "1/0", "-1/2"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }
}

//! `softgrasp view RUN_DIR [--out FILE.html]`: a run's 3D replay as one HTML file.

use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// A directory written by `softgrasp run`.
    run_dir: PathBuf,
    /// The HTML file to write (default `RUN_DIR/replay.html`); an existing file is replaced
    /// only if it is a replay.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(args: &Args) -> Result<(), String> {
    let out =
        args.out.clone().unwrap_or_else(|| args.run_dir.join(softgrasp_view::DEFAULT_FILE_NAME));
    let replay = softgrasp_view::write_replay(&args.run_dir, &out).map_err(|e| e.to_string())?;
    for warning in &replay.warnings {
        crate::report(&format!("warning: {warning}"));
    }
    crate::print_line(&format!(
        "wrote {} ({} frames, {:.1} MB)",
        out.display(),
        replay.frames,
        replay.html.len() as f64 / 1e6
    ))
}

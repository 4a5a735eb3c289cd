//! `saffron replay RECORDING.json --out OUT.html`, and the replay outputs of `run` and
//! `robustness`: a recording as JSON, its 3D replay as one self-contained HTML file.

use crate::output::{check_outputs, write_atomically, Output};
use clap::Args;
use saffron_replay::{replay_html, Recording};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct ReplayArgs {
    /// A recording written by `saffron run SCENARIO --record RECORDING.json`.
    recording: PathBuf,
    /// Write the replay (one self-contained HTML file) here.
    #[arg(long)]
    out: PathBuf,
}

/// Writes `recording`'s replay page to `path` (through a temporary file and a rename).
pub fn write_replay(path: &Path, recording: &Recording) -> Result<(), String> {
    let html = replay_html(recording);
    write_atomically(path, |tmp| {
        std::fs::write(tmp, html).map_err(|e| e.to_string())
    })
}

/// Writes `recording` as JSON to `path` (through a temporary file and a rename).
pub fn write_recording(path: &Path, recording: &Recording) -> Result<(), String> {
    let json = recording.to_json();
    write_atomically(path, |tmp| {
        std::fs::write(tmp, json).map_err(|e| e.to_string())
    })
}

/// One line saying what was written and how large it is.
pub fn wrote(path: &Path) -> String {
    let size = std::fs::metadata(path).map_or(0, |m| m.len());
    format!("wrote {} ({:.0} kB)", path.display(), size as f64 / 1e3)
}

pub fn run(args: &ReplayArgs) -> Result<String, String> {
    let name = args.recording.display();
    let text = std::fs::read_to_string(&args.recording)
        .map_err(|e| format!("{name}: cannot read: {e}"))?;
    let recording = Recording::from_json(&text).map_err(|e| format!("{name}: {e}"))?;
    check_outputs(&[Output::file("--out", &args.out)], &[&args.recording])?;
    write_replay(&args.out, &recording)?;
    Ok(format!(
        "{}: {} frames, {:.3} s",
        wrote(&args.out),
        recording.times.len(),
        recording.times.last().copied().unwrap_or(0.0)
    ))
}

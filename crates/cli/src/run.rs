//! `saffron run`: a scenario file through its simulator, to CSV and an SVG plot.
//!
//! Output files are written next to their target and renamed into place, so a failed run never
//! leaves a half-written file. A simulation that stops early keeps what it computed up to then.

use crate::plot::{plot_saff, plot_whole_body};
use crate::CliError;
use clap::Args;
use saffron_replay::{record_saff, record_whole_body, Recording, DEFAULT_FPS};
use saffron_sim::saff_run::{run_saff, SaffRun};
use saffron_sim::scenario::SaffScenario;
use saffron_sim::whole_body_run::{run_whole_body, WholeBodyRow, WholeBodyRun};
use saffron_sim::whole_body_scenario::{is_whole_body, WholeBodyScenario};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct RunArgs {
    /// The scenario file (TOML), e.g. scenarios/saff_fall.toml.
    scenario: PathBuf,
    /// Write one CSV row per step here.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write an SVG plot of the main signals here.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write the run's 3D replay here: one self-contained HTML file.
    #[arg(long)]
    replay: Option<PathBuf>,
    /// Write the run's recording here (JSON: frames at 60 per second with the configuration,
    /// body poses, CoM and contact forces; `saffron replay` turns it into a replay).
    #[arg(long)]
    record: Option<PathBuf>,
}

impl RunArgs {
    /// Whether the run is recorded (for `--replay` or `--record`).
    fn records(&self) -> bool {
        self.replay.is_some() || self.record.is_some()
    }

    /// Refuses outputs (CSV, plot, replay, recording) that name the scenario file.
    fn check_outputs(&self) -> Result<(), CliError> {
        let outputs = [&self.csv, &self.plot, &self.replay, &self.record];
        for out in outputs.into_iter().flatten() {
            crate::replay::not_an_input(out, &[&self.scenario]).map_err(CliError::Input)?;
        }
        Ok(())
    }
}

/// Writes a file through a temporary sibling and a rename (creating missing directories).
pub(crate) fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    let result = write(&tmp).and_then(|()| std::fs::rename(&tmp, path).map_err(|e| e.to_string()));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(|e| format!("{}: {e}", path.display()))
}

fn write_csv(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), String> {
    write_atomically(path, |tmp| {
        let file = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
        let mut out = std::io::BufWriter::new(file);
        write(&mut out).map_err(|e| e.to_string())?;
        std::io::Write::flush(&mut out).map_err(|e| e.to_string())
    })
}

/// A few lines a person reads first: the tracking error at the end, the events, the extremes.
fn summary(scenario: &SaffScenario, run: &SaffRun) -> String {
    let mut text = String::new();
    let last = run.rows.last();
    let _ = writeln!(
        text,
        "controller {}, {} steps of {} s",
        scenario.controller.name(),
        run.rows.len().saturating_sub(1),
        scenario.dt
    );
    if let Some(t) = run.break_time {
        let _ = writeln!(text, "ground breaks at {t} s");
    }
    for t in &run.landings {
        let _ = writeln!(text, "landing at {t:.6} s");
    }
    let worst = run
        .rows
        .iter()
        .map(|r| (r.z_r - r.z_r_ref).abs())
        .fold(0.0, f64::max);
    let _ = writeln!(text, "max |z_R − z_R,ref| = {worst:.6} m");
    if let Some(r) = last {
        let _ = write!(
            text,
            "final z_R − z_R,ref = {:+.3e} m at t = {} s",
            r.z_r - r.z_r_ref,
            r.t
        );
    }
    text
}

pub fn run(args: &RunArgs) -> Result<String, CliError> {
    let text = std::fs::read_to_string(&args.scenario).unwrap_or_default();
    if is_whole_body(&text) {
        return run_whole_body_scenario(args);
    }
    let scenario =
        SaffScenario::load(&args.scenario).map_err(|e| CliError::Input(e.to_string()))?;
    args.check_outputs()?;
    let name = args.scenario.display().to_string();
    let run = run_saff(&scenario).map_err(|e| CliError::Input(format!("{name}: {e}")))?;
    let last_t = run.rows.last().map_or(0.0, |r| r.t);
    let mut outputs = Outputs::new(args, &name, scenario.controller.name(), &run.error, last_t);
    if args.records() {
        let title = outputs.title();
        let recording = record_saff(&scenario, &run, &title, DEFAULT_FPS)
            .map_err(|e| CliError::Input(format!("{name}: {e}")))?;
        outputs.recording = Some(recording);
    }
    outputs.write(
        |out| run.write_csv(out),
        |title, tmp| plot_saff(&run, title, tmp),
        || summary(&scenario, &run),
    )
}

/// What every run writes: the CSV and plot asked for, then its summary, or its error if it
/// stopped early (the outputs are kept up to there).
struct Outputs<'a> {
    args: &'a RunArgs,
    name: &'a str,
    controller: &'a str,
    /// The error and the last time reached, for a run that stopped early.
    stopped: Option<(&'a str, f64)>,
    /// The run's recording, for `--replay` and `--record`.
    recording: Option<Recording>,
}

impl<'a> Outputs<'a> {
    /// The outputs of the run of `args`: `error` if it stopped early, after `last_t`.
    fn new(
        args: &'a RunArgs,
        name: &'a str,
        controller: &'a str,
        error: &'a Option<String>,
        last_t: f64,
    ) -> Self {
        Outputs {
            args,
            name,
            controller,
            stopped: error.as_deref().map(|e| (e, last_t)),
            recording: None,
        }
    }

    /// The run's title in plots and replays: the scenario and the controller.
    fn title(&self) -> String {
        format!("{} — {}", self.name, self.controller)
    }

    fn write(
        &self,
        csv: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
        plot: impl FnOnce(&str, &Path) -> Result<(), String>,
        summary: impl FnOnce() -> String,
    ) -> Result<String, CliError> {
        if let Some(path) = &self.args.csv {
            write_csv(path, csv).map_err(CliError::Failed)?;
        }
        if let Some(path) = &self.args.plot {
            let title = self.title();
            write_atomically(path, |tmp| plot(&title, tmp)).map_err(CliError::Failed)?;
        }
        let mut wrote = Vec::new();
        if let Some(recording) = &self.recording {
            if let Some(path) = &self.args.record {
                crate::replay::write_recording(path, recording).map_err(CliError::Failed)?;
                wrote.push(crate::replay::wrote(path));
            }
            if let Some(path) = &self.args.replay {
                crate::replay::write_replay(path, recording).map_err(CliError::Failed)?;
                wrote.push(crate::replay::wrote(path));
            }
        }
        match self.stopped {
            Some((e, t)) => Err(CliError::Failed(format!(
                "{}: simulation stopped at t = {t} s: {e}",
                self.name
            ))),
            None => Ok(wrote
                .into_iter()
                .fold(summary(), |text, line| text + "\n" + &line)),
        }
    }
}

/// A whole-body scenario (one with a `[robot]` table) through rapier.
fn run_whole_body_scenario(args: &RunArgs) -> Result<String, CliError> {
    let scenario =
        WholeBodyScenario::load(&args.scenario).map_err(|e| CliError::Input(e.to_string()))?;
    args.check_outputs()?;
    let name = args.scenario.display().to_string();
    let input = |e: saffron_sim::saff_run::RunError| CliError::Input(format!("{name}: {e}"));
    let title = format!("{name} — {}", scenario.controller.name());
    let (run, recording) = if args.records() {
        let (run, recording) = record_whole_body(&scenario, &title, DEFAULT_FPS).map_err(input)?;
        (run, Some(recording))
    } else {
        (run_whole_body(&scenario).map_err(input)?, None)
    };
    let last_t = run.rows.last().map_or(0.0, |r| r.t);
    let mut outputs = Outputs::new(args, &name, scenario.controller.name(), &run.error, last_t);
    outputs.recording = recording;
    outputs.write(
        |out| run.write_csv(out),
        |title, tmp| plot_whole_body(&run, title, tmp),
        || whole_body_summary(&scenario, &run),
    )
}

fn whole_body_summary(scenario: &WholeBodyScenario, run: &WholeBodyRun) -> String {
    let mut text = String::new();
    let _ = writeln!(
        text,
        "controller {}, {} steps of {} s",
        scenario.controller.name(),
        run.rows.len().saturating_sub(1),
        scenario.dt
    );
    if let Some(d) = run.loop_design {
        let _ = writeln!(
            text,
            "sampled loop (stiffness cap {:.3}, damping cap {:.3}): fast modes' spectral radius {:.4} in flight, {:.4} in stance; slow modes' growth rate {:+.2}/s in flight, {:+.2}/s in stance",
            d.stiffness_cap, d.damping_cap, d.flight.fast_radius, d.stance.fast_radius, d.flight.slow_growth, d.stance.slow_growth
        );
    }
    if let Some(t) = run.break_time {
        let _ = writeln!(text, "ground breaks at {t} s");
    }
    if let Some(t) = run.landing {
        let _ = writeln!(text, "landing at {t:.3} s");
    }
    let max = |f: fn(&WholeBodyRow) -> f64| run.rows.iter().map(f).fold(0.0, f64::max);
    let _ = writeln!(
        text,
        "max relative CoM-to-foot error {:.4} m",
        max(|r| r.rel_error)
    );
    let _ = writeln!(
        text,
        "max trunk tilt {:.2}°",
        max(|r| r.base_roll.hypot(r.base_pitch).to_degrees())
    );
    let _ = writeln!(text, "max |τ|/limit {:.3}", max(|r| r.max_tau_ratio));
    let (closed, clarabel, failed) = run.path_counts();
    let _ = writeln!(
        text,
        "allocation: closed form {closed}, clarabel {clarabel}, failed {failed} cycles"
    );
    let median = |of: fn(&WholeBodyRow) -> f64| {
        let mut samples: Vec<f64> = run.rows.iter().map(of).collect();
        samples.sort_by(f64::total_cmp);
        samples.get(samples.len() / 2).copied()
    };
    if let (Some(cycle), Some(step)) = (median(|r| r.cycle_us), median(|r| r.sim_us)) {
        let _ = writeln!(
            text,
            "controller cycle median {cycle:.1} µs, rapier step median {step:.1} µs ({} substeps): closed loop {:.2}× real time",
            scenario.substeps,
            run.real_time_factor(scenario.dt)
        );
    }
    if let Some(r) = run.rows.last() {
        let _ = write!(
            text,
            "final: relative error {:.4} m, tilt {:.2}°, feet in contact {}",
            r.rel_error,
            r.base_roll.hypot(r.base_pitch).to_degrees(),
            r.feet_in_contact
        );
    }
    text
}

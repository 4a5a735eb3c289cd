//! `saffron run`: a scenario file through its simulator, to CSV and an SVG plot.
//!
//! Outputs are checked before the run starts ([`check_outputs`]) and written next to their
//! target, then renamed into place, so a failed run never leaves a half-written file. A run
//! streams its CSV rows as it computes them. A simulation that stops early — a
//! failure, or SIGINT/SIGTERM ([`Interrupt`]) — keeps what it computed up to then.

use crate::interrupt::Interrupt;
use crate::output::{check_outputs, write_atomically, CsvStream, Output};
use crate::plot::{plot_saff, plot_whole_body};
use crate::CliError;
use clap::Args;
use saffron_replay::{record_saff, record_whole_body_observed, Recording, DEFAULT_FPS};
use saffron_scenario::saff_run::{
    run_saff_observed, SaffRow, SaffRun, CSV_HEADER as SAFF_CSV_HEADER,
};
use saffron_scenario::saff_scenario::{ModelSource, SaffScenario};
use saffron_scenario::whole_body_run::{
    run_whole_body_observed, setup, RunObserver, WholeBodyRow, WholeBodyRun, CSV_HEADER,
};
use saffron_scenario::whole_body_scenario::WholeBodyScenario;
use saffron_scenario::Scenario;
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

    /// Refuses, before anything runs, outputs (CSV, plot, replay, recording) that name the
    /// scenario or its model or each other, or that cannot be written.
    fn check_outputs(&self, model: Option<&Path>) -> Result<(), CliError> {
        let flags = [
            ("--csv", &self.csv),
            ("--plot", &self.plot),
            ("--replay", &self.replay),
            ("--record", &self.record),
        ];
        let outputs: Vec<Output> = flags
            .iter()
            .filter_map(|(flag, path)| path.as_deref().map(|p| Output::file(flag, p)))
            .collect();
        let inputs: Vec<&Path> = std::iter::once(self.scenario.as_path())
            .chain(model)
            .collect();
        check_outputs(&outputs, &inputs).map_err(CliError::Input)
    }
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

pub fn run(args: &RunArgs, interrupt: &Interrupt) -> Result<String, CliError> {
    match Scenario::load(&args.scenario).map_err(|e| CliError::Input(e.to_string()))? {
        Scenario::Saff(scenario) => run_saff_scenario(args, &scenario, interrupt),
        Scenario::WholeBody(scenario) => run_whole_body_scenario(args, &scenario, interrupt),
    }
}

/// A SAFF scenario through its simulator, its CSV rows streamed as they are computed.
fn run_saff_scenario(
    args: &RunArgs,
    scenario: &SaffScenario,
    interrupt: &Interrupt,
) -> Result<String, CliError> {
    let model = match &scenario.model {
        ModelSource::Urdf(path) => Some(path.as_path()),
        ModelSource::BuiltinSaff => None,
    };
    args.check_outputs(model)?;
    let name = args.scenario.display().to_string();
    let stop = || interrupt.raised();
    let mut csv = CsvStream::new(args.csv.as_deref(), SAFF_CSV_HEADER).map_err(CliError::Failed)?;
    let mut on_row = |row: &SaffRow| csv.row(|out| row.write_csv(out));
    let run = run_saff_observed(scenario, &stop, &mut on_row)
        .map_err(|e| CliError::scenario(&name, e))?;
    csv.finish().map_err(CliError::Failed)?;
    let last_t = run.rows.last().map_or(0.0, |r| r.t);
    let ended = Ended::of(&run.error, run.interrupted, last_t);
    let mut outputs = Outputs::new(args, &name, scenario.controller.name(), ended);
    if args.records() {
        let title = outputs.title();
        let recording = record_saff(scenario, &run, &title, DEFAULT_FPS)
            .map_err(|e| CliError::scenario(&name, e))?;
        outputs.recording = Some(recording);
    }
    outputs.write(
        |title, tmp| plot_saff(&run, title, tmp),
        || summary(scenario, &run),
    )
}

/// How a run ended before its last step, and the last time it reached.
#[derive(Clone, Copy)]
enum Ended<'a> {
    Completed,
    Failed(&'a str, f64),
    Interrupted(f64),
}

impl<'a> Ended<'a> {
    fn of(error: &'a Option<String>, interrupted: bool, last_t: f64) -> Self {
        match (error, interrupted) {
            (Some(e), _) => Ended::Failed(e, last_t),
            (None, true) => Ended::Interrupted(last_t),
            (None, false) => Ended::Completed,
        }
    }
}

/// What every run writes: the CSV and plot asked for, then its summary, or its error if it
/// stopped early (the outputs are kept up to there).
struct Outputs<'a> {
    args: &'a RunArgs,
    name: &'a str,
    controller: &'a str,
    /// How the run ended.
    ended: Ended<'a>,
    /// The run's recording, for `--replay` and `--record`.
    recording: Option<Recording>,
}

impl<'a> Outputs<'a> {
    /// The outputs of the run of `args`, which ended as `ended`.
    fn new(args: &'a RunArgs, name: &'a str, controller: &'a str, ended: Ended<'a>) -> Self {
        Outputs {
            args,
            name,
            controller,
            ended,
            recording: None,
        }
    }

    /// The run's title in plots and replays: the scenario and the controller.
    fn title(&self) -> String {
        format!("{} — {}", self.name, self.controller)
    }

    /// Writes the plot and the replay outputs (the CSV is written before), then says how the
    /// run ended: its summary, or why it stopped early.
    fn write(
        &self,
        plot: impl FnOnce(&str, &Path) -> Result<(), String>,
        summary: impl FnOnce() -> String,
    ) -> Result<String, CliError> {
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
        match self.ended {
            Ended::Failed(e, t) => Err(CliError::Failed(format!(
                "{}: simulation stopped at t = {t} s: {e}",
                self.name
            ))),
            Ended::Interrupted(t) => Err(CliError::Interrupted(format!(
                "{}: interrupted at t = {t} s; the outputs hold the run up to there",
                self.name
            ))),
            Ended::Completed => Ok(wrote
                .into_iter()
                .fold(summary(), |text, line| text + "\n" + &line)),
        }
    }
}

/// A whole-body scenario through rapier, its CSV rows streamed as they are computed.
fn run_whole_body_scenario(
    args: &RunArgs,
    scenario: &WholeBodyScenario,
    interrupt: &Interrupt,
) -> Result<String, CliError> {
    args.check_outputs(Some(&scenario.model))?;
    let name = args.scenario.display().to_string();
    let input = |e| CliError::scenario(&name, e);
    let title = format!("{name} — {}", scenario.controller.name());
    let mut stream = RowStream {
        csv: CsvStream::new(args.csv.as_deref(), CSV_HEADER).map_err(CliError::Failed)?,
        interrupt,
    };
    let (run, recording) = if args.records() {
        let (run, recording) =
            record_whole_body_observed(scenario, &title, DEFAULT_FPS, &mut stream)
                .map_err(input)?;
        (run, Some(recording))
    } else {
        let setup = setup(scenario).map_err(input)?;
        (
            run_whole_body_observed(scenario, &setup, &mut stream).map_err(input)?,
            None,
        )
    };
    stream.csv.finish().map_err(CliError::Failed)?;
    let last_t = run.rows.last().map_or(0.0, |r| r.t);
    let ended = Ended::of(&run.error, run.interrupted, last_t);
    let mut outputs = Outputs::new(args, &name, scenario.controller.name(), ended);
    outputs.recording = recording;
    outputs.write(
        |title, tmp| plot_whole_body(&run, title, tmp),
        || whole_body_summary(scenario, &run),
    )
}

/// The whole-body run's observer: each row to the CSV as it is computed, and a stop when a
/// signal arrives.
struct RowStream<'a> {
    csv: CsvStream,
    interrupt: &'a Interrupt,
}

impl RunObserver for RowStream<'_> {
    fn row(&mut self, row: &WholeBodyRow) -> Result<(), String> {
        self.csv.row(|out| row.write_csv(out))
    }

    fn stop(&self) -> bool {
        self.interrupt.raised()
    }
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
            "controller cycle median {cycle:.1} µs, rapier step median {step:.1} µs ({} substeps, {} factorization): closed loop {:.2}× real time",
            scenario.substeps,
            scenario.factorization.name(),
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

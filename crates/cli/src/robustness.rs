//! `saffron robustness SCENARIO.toml`: the contact-robustness benchmark. For each drop height,
//! each controller and each of N random initial perturbations ([`perturbation`]; trial `i`
//! gets the same perturbation under every controller and drop), the scenario's fall is run in
//! rapier and judged by a task-agnostic criterion ([`outcome`]). Shares come with Wilson 95 %
//! intervals; trials run on every core and the table is the same for the same seed.

use crate::interrupt::Interrupt;
use crate::output::{check_outputs, write_atomically, CsvStream, Output};
use crate::CliError;
use clap::Args;
use plotters::prelude::*;
use saffron_replay::{record_whole_body_observed, DEFAULT_FPS};
use saffron_scenario::loop_controller::ControllerKind;
use saffron_scenario::robustness::{Outcome, Trials, CRITERION};
use saffron_scenario::whole_body_run::StopWhen;
use saffron_scenario::whole_body_scenario::WholeBodyScenario;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Most trials per cell, and most cells × trials in one run (bounded work).
const MAX_TRIALS: usize = 100_000;
const MAX_RUNS: usize = 10_000_000;

#[derive(Args)]
pub struct RobustnessArgs {
    /// A whole-body scenario whose ground breaks away (e.g. scenarios/biped_fall.toml).
    scenario: PathBuf,
    /// Drop heights, m.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0,0.2,0.4,0.6,0.8,1.0,1.2"
    )]
    drops: Vec<f64>,
    /// Controllers to compare: rcf, rcf-consistent, rcf-switching, inverse-dynamics,
    /// joint-impedance, absolute-com.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "rcf,rcf-switching,inverse-dynamics,joint-impedance"
    )]
    controllers: Vec<String>,
    /// Random initial perturbations per drop height and controller.
    #[arg(long, default_value_t = 20)]
    trials: usize,
    /// Run only the trials from this index on (`--trials 100 --first-trial 20` adds trials
    /// 20–99 to a 20-trial run: trial i is the same in every run of a seed).
    #[arg(long, default_value_t = 0)]
    first_trial: usize,
    /// Seed of the perturbations.
    #[arg(long, default_value_t = 2026)]
    seed: u64,
    /// Length of each run, s (default: the scenario's). The criterion reads its last second.
    #[arg(long)]
    duration: Option<f64>,
    /// Largest horizontal push, m/s (each axis uniform in ±push).
    #[arg(long, default_value_t = 0.1)]
    push: f64,
    /// Write one CSV row per trial here.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write the share of trials that stand again over the drop height as SVG here.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print the table as JSON.
    #[arg(long)]
    json: bool,
    /// Write the 3D replay of every trial that does not stand again into this directory
    /// (`CONTROLLER_drop-D_trial-I.html`).
    #[arg(long)]
    replay_dir: Option<PathBuf>,
}

impl RobustnessArgs {
    /// The trials each cell runs: `first_trial .. trials`.
    fn cell_trials(&self) -> std::ops::Range<usize> {
        self.first_trial..self.trials
    }

    /// How many trials each cell runs.
    fn per_cell(&self) -> usize {
        self.cell_trials().len()
    }
}

/// Wilson score interval (95 %) of `k` successes in `n` trials.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n, z) = (k as f64, n as f64, 1.959_963_984_540_054);
    let p = k / n;
    let centre = p + z * z / (2.0 * n);
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    let denominator = 1.0 + z * z / n;
    // The bounds are exact at the ends: 0 successes cannot exclude 0, n cannot exclude 1.
    let lo = if k == 0.0 {
        0.0
    } else {
        (centre - half) / denominator
    };
    let hi = if k == n {
        1.0
    } else {
        (centre + half) / denominator
    };
    (lo.max(0.0), hi.min(1.0))
}

/// One cell's trial: drop index, controller index, trial index.
#[derive(Clone, Copy, Debug)]
struct Trial {
    drop: usize,
    controller: usize,
    index: usize,
}

/// The benchmark's inputs, checked: the trials of the scenario.
type Plan = Trials;

fn plan(args: &RobustnessArgs) -> Result<Plan, String> {
    let base = WholeBodyScenario::load(&args.scenario).map_err(|e| e.to_string())?;
    let name = args.scenario.display().to_string();
    let Some((breaks_at, _)) = base.ground else {
        return Err(format!(
            "{name}: robustness needs a [ground] that breaks away"
        ));
    };
    if args.trials == 0 || args.trials > MAX_TRIALS {
        return Err(format!(
            "--trials {}: between 1 and {MAX_TRIALS}",
            args.trials
        ));
    }
    if args.first_trial >= args.trials {
        return Err(format!(
            "--first-trial {}: must be below --trials {}",
            args.first_trial, args.trials
        ));
    }
    if args.drops.is_empty() {
        return Err("--drops must not be empty".into());
    }
    if let Some(d) = args.drops.iter().find(|d| !d.is_finite() || **d < 0.0) {
        return Err(format!("--drops: {d} is not a height ≥ 0"));
    }
    if !args.push.is_finite() || args.push < 0.0 {
        return Err(format!("--push: {} is not a speed ≥ 0", args.push));
    }
    let controllers = args
        .controllers
        .iter()
        .map(|c| {
            ControllerKind::parse(c).ok_or_else(|| {
                let all: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
                format!("--controllers: \"{c}\" is not one of {}", all.join(", "))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let runs = args
        .drops
        .len()
        .checked_mul(controllers.len())
        .and_then(|n| n.checked_mul(args.per_cell()));
    if runs.is_none_or(|n| n > MAX_RUNS || n == 0) {
        return Err(format!(
            "--drops × --controllers × --trials: at most {MAX_RUNS} runs, at least one"
        ));
    }
    let mut base = base;
    if let Some(duration) = args.duration {
        if !duration.is_finite()
            || duration <= breaks_at + 1.0
            || duration > 3600.0
            || duration / base.dt > saffron_scenario::scenario::MAX_STEPS
        {
            return Err(format!(
                "--duration {duration}: longer than the break ({breaks_at} s) plus the judged second, at most 3600 s and {:e} steps of dt = {} s", saffron_scenario::scenario::MAX_STEPS, base.dt
            ));
        }
        base.duration = duration;
    }
    Trials::design(&base, &name, &controllers).map_err(|e| e.to_string())
}

/// Per-cell counts of the trials that stood again.
type Table = BTreeMap<(usize, usize), usize>;

/// The header of the per-trial CSV.
const CSV_HEADER: &str = "drop,trial,controller,stands_again,tilt_deg_last_s,com_speed_last_s,peak_force_over_weight,saturated_s,lowest_com_m,settling_s";

/// Refuses, before any trial runs, outputs that name the scenario or its model or each other,
/// or that cannot be written.
fn check_args_outputs(args: &RobustnessArgs, plan: &Plan) -> Result<(), String> {
    let mut outputs = Vec::new();
    outputs.extend(args.csv.as_deref().map(|p| Output::file("--csv", p)));
    outputs.extend(args.plot.as_deref().map(|p| Output::file("--plot", p)));
    outputs.extend(
        args.replay_dir
            .as_deref()
            .map(|p| Output::directory("--replay-dir", p)),
    );
    let model = plan.templates.first().map(|s| s.model.as_path());
    let inputs: Vec<&Path> = std::iter::once(args.scenario.as_path())
        .chain(model)
        .collect();
    check_outputs(&outputs, &inputs)
}

pub fn run(args: &RobustnessArgs, interrupt: &Interrupt) -> Result<String, CliError> {
    let plan = plan(args)?;
    check_args_outputs(args, &plan)?;
    let trials: Vec<Trial> = (0..args.drops.len())
        .flat_map(|drop| {
            (0..plan.controllers.len()).flat_map(move |controller| {
                args.cell_trials().map(move |index| Trial {
                    drop,
                    controller,
                    index,
                })
            })
        })
        .collect();
    let csv = CsvStream::new(args.csv.as_deref(), CSV_HEADER).map_err(CliError::Failed)?;
    let finished = run_trials(&plan, args, &trials, interrupt, csv)?;
    let mut table = Table::new();
    for (trial, o) in trials
        .iter()
        .zip(&finished)
        .filter_map(|(t, o)| Some((t, o.as_ref()?)))
    {
        *table.entry((trial.drop, trial.controller)).or_insert(0) += usize::from(o.stands_again);
    }
    let done = finished.iter().flatten().count();
    if done < trials.len() {
        return Err(CliError::Interrupted(format!(
            "{}: interrupted after {done} of {} trials{}",
            plan.name,
            trials.len(),
            if args.csv.is_some() {
                "; the CSV holds the finished ones"
            } else {
                ""
            }
        )));
    }
    if let Some(path) = &args.plot {
        write_atomically(path, |tmp| plot(tmp, &plan, args, &table)).map_err(CliError::Failed)?;
    }
    if args.json {
        return Ok(json(&plan, args, &table));
    }
    Ok(markdown(&plan, args, &table))
}

/// One trial's CSV row.
fn csv_row(
    out: &mut impl std::io::Write,
    plan: &Plan,
    args: &RobustnessArgs,
    trial: &Trial,
    o: &Outcome,
) -> std::io::Result<()> {
    writeln!(
        out,
        "{},{},{},{},{:.2},{:.4},{:.2},{:.3},{:.4},{:.3}",
        args.drops[trial.drop],
        trial.index,
        plan.controllers[trial.controller].name(),
        o.stands_again,
        o.tilt_deg,
        o.com_speed,
        o.peak_force_ratio,
        o.saturated_s,
        o.lowest_com,
        o.settling_s
    )
}

/// The shortest decimal string of a drop height ("0.8", "1", "0.05").
fn drop_key(d: f64) -> String {
    format!("{d}")
}

fn json(plan: &Plan, args: &RobustnessArgs, table: &Table) -> String {
    let mut controllers = serde_json::Map::new();
    for (c, kind) in plan.controllers.iter().enumerate() {
        let mut cells = serde_json::Map::new();
        for (d, &drop) in args.drops.iter().enumerate() {
            let stood = table.get(&(d, c)).copied().unwrap_or(0);
            let (lo, hi) = wilson(stood, args.per_cell());
            let round = |x: f64| (x * 1e4).round() / 1e4;
            cells.insert(
                drop_key(drop),
                serde_json::json!({"stood": stood, "trials": args.per_cell(), "ci95": [round(lo), round(hi)]}),
            );
        }
        controllers.insert(kind.name().into(), cells.into());
    }
    serde_json::json!({
        "scenario": plan.name,
        "criterion": CRITERION,
        "seed": args.seed,
        "push": args.push,
        "first_trial": args.first_trial,
        "controllers": controllers,
    })
    .to_string()
}

fn markdown(plan: &Plan, args: &RobustnessArgs, table: &Table) -> String {
    let mut text = format!(
        "{}: stands again after the ground breaks at {} s, of {} perturbed trials per cell{} (Wilson 95 % interval)\ncriterion: {CRITERION}\n\n| drop [m] |",
        plan.name,
        plan.breaks_at,
        args.per_cell(),
        if args.first_trial > 0 {
            format!(" (trials {}–{})", args.first_trial, args.trials - 1)
        } else {
            String::new()
        }
    );
    for kind in &plan.controllers {
        let _ = write!(text, " {} |", kind.name());
    }
    text += "\n|---|";
    text += &"---|".repeat(plan.controllers.len());
    text += "\n";
    for (d, drop) in args.drops.iter().enumerate() {
        let _ = write!(text, "| {drop} |");
        for c in 0..plan.controllers.len() {
            let stood = table.get(&(d, c)).copied().unwrap_or(0);
            let (lo, hi) = wilson(stood, args.per_cell());
            let _ = write!(
                text,
                " {stood}/{} ({:.0}–{:.0} %) |",
                args.per_cell(),
                100.0 * lo,
                100.0 * hi
            );
        }
        text += "\n";
    }
    text.trim_end().to_string()
}

/// Draws `done / total` and the time left on one terminal line.
fn progress(done: usize, total: usize, started: Instant) {
    let width = 40;
    let filled = done * width / total.max(1);
    let elapsed = started.elapsed().as_secs_f64();
    let left = elapsed / done.max(1) as f64 * (total - done) as f64;
    eprint!(
        "\rrobustness [{}{}] {done}/{total}, {:.0} s left   ",
        "#".repeat(filled),
        ".".repeat(width - filled),
        left
    );
    if done == total {
        eprintln!();
    }
}

/// The trials' results as they come in, and the CSV they stream to in trial order.
struct Results {
    /// Per trial: not run yet (`None`), or its outcome (`Ok(None)`: stopped by a signal).
    outcomes: Vec<Option<Result<Option<Outcome>, String>>>,
    /// Trials `0..written` are settled: their rows are in the CSV (if finished).
    written: usize,
    csv: CsvStream,
    /// The first error writing the CSV.
    csv_error: Option<String>,
}

impl Results {
    /// Writes the rows of the settled trials after the last written one. With `all`, also the
    /// finished trials after a gap (at the end of a stopped run).
    fn stream(&mut self, plan: &Plan, args: &RobustnessArgs, trials: &[Trial], all: bool) {
        while self.written < self.outcomes.len() {
            let outcome = match &self.outcomes[self.written] {
                Some(Ok(outcome)) => outcome.as_ref(),
                None | Some(Err(_)) if all => None,
                _ => break,
            };
            if let Some(o) = outcome {
                let trial = &trials[self.written];
                let written = self.csv.row(|out| csv_row(out, plan, args, trial, o));
                if let Err(e) = written.and_then(|()| self.csv.flush()) {
                    self.csv_error.get_or_insert(e);
                }
            }
            self.written += 1;
        }
    }
}

/// Runs every trial on all cores, each built when a worker takes it, streaming each finished
/// trial's row to `csv` in trial order. A signal stops the trials at their current step; the
/// outcome of each trial that finished is returned, `None` for the others.
fn run_trials(
    plan: &Plan,
    args: &RobustnessArgs,
    trials: &[Trial],
    interrupt: &Interrupt,
    csv: CsvStream,
) -> Result<Vec<Option<Outcome>>, CliError> {
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results = Mutex::new(Results {
        outcomes: vec![None; trials.len()],
        written: 0,
        csv,
        csv_error: None,
    });
    let show = std::io::stderr().is_terminal();
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
    let started = Instant::now();
    let stop = || interrupt.raised();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                if stop() {
                    break;
                }
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(&trial) = trials.get(i) else { break };
                let drop = args.drops[trial.drop];
                let outcome = match &args.replay_dir {
                    None => plan
                        .run_until(
                            trial.controller,
                            drop,
                            args.seed,
                            trial.index,
                            args.push,
                            &stop,
                        )
                        .map_err(|e| e.to_string()),
                    Some(dir) => replay_failed(dir, plan, trial, drop, args, &stop),
                }
                .map_err(|e| format!("{}: {e}", plan.name));
                if let Ok(mut r) = results.lock() {
                    r.outcomes[i] = Some(outcome);
                    r.stream(plan, args, trials, false);
                }
                let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
                if show {
                    progress(finished, trials.len(), started);
                }
            });
        }
    });
    let mut results = results
        .into_inner()
        .map_err(|_| CliError::Failed("a trial panicked".into()))?;
    results.stream(plan, args, trials, true);
    if let Some(e) = results.csv_error.take() {
        return Err(CliError::Failed(e));
    }
    let Results { outcomes, csv, .. } = results;
    csv.finish().map_err(CliError::Failed)?;
    outcomes
        .into_iter()
        .map(|o| match o {
            Some(Ok(outcome)) => Ok(outcome),
            Some(Err(e)) => Err(CliError::Input(e)),
            None => Ok(None),
        })
        .collect()
}

/// Runs a trial recorded, judges it, and writes its replay into `dir` when it does not stand
/// again.
fn replay_failed(
    dir: &Path,
    plan: &Plan,
    trial: Trial,
    drop: f64,
    args: &RobustnessArgs,
    stop: &dyn Fn() -> bool,
) -> Result<Option<Outcome>, String> {
    let scenario = &plan.scenario(trial.controller, drop, args.seed, trial.index, args.push);
    let controller = plan.controllers[trial.controller].name();
    let title = format!(
        "{} — {controller}, drop {drop} m, trial {}",
        plan.name, trial.index
    );
    let (run, recording) =
        record_whole_body_observed(scenario, &title, DEFAULT_FPS, &mut StopWhen(stop))
            .map_err(|e| e.to_string())?;
    if run.interrupted {
        return Ok(None);
    }
    let judged = plan.judge(&run, scenario);
    if !judged.stands_again {
        let file = format!("{controller}_drop-{drop}_trial-{}.html", trial.index);
        crate::replay::write_replay(&dir.join(file), &recording)?;
    }
    Ok(Some(judged))
}

fn plot(path: &Path, plan: &Plan, args: &RobustnessArgs, table: &Table) -> Result<(), String> {
    let text = |e: &dyn std::fmt::Display| e.to_string();
    let root = SVGBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| text(&e))?;
    let max_drop = args.drops.iter().copied().fold(0.0, f64::max).max(0.1) * 1.05;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Stands again after losing the ground — {}", plan.name),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.02..max_drop, 0.0..105.0)
        .map_err(|e| text(&e))?;
    chart
        .configure_mesh()
        .x_desc("drop height [m]")
        .y_desc("trials standing again [%] (bars: Wilson 95 %)")
        .draw()
        .map_err(|e| text(&e))?;
    let colors = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(200, 35, 40),
    ];
    for (c, kind) in plan.controllers.iter().enumerate() {
        let color = colors[c % colors.len()];
        let cells: Vec<(f64, f64, f64, f64)> = args
            .drops
            .iter()
            .enumerate()
            .map(|(d, &drop)| {
                let stood = table.get(&(d, c)).copied().unwrap_or(0);
                let (lo, hi) = wilson(stood, args.per_cell());
                let share = stood as f64 / args.per_cell() as f64;
                (drop, 100.0 * share, 100.0 * lo, 100.0 * hi)
            })
            .collect();
        chart
            .draw_series(LineSeries::new(
                cells.iter().map(|&(x, y, _, _)| (x, y)),
                color.stroke_width(3),
            ))
            .map_err(|e| text(&e))?
            .label(kind.name())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(3)));
        chart
            .draw_series(
                cells.iter().map(|&(x, _, lo, hi)| {
                    PathElement::new([(x, lo), (x, hi)], color.stroke_width(1))
                }),
            )
            .map_err(|e| text(&e))?;
        chart
            .draw_series(
                cells
                    .iter()
                    .map(|&(x, y, _, _)| Circle::new((x, y), 4, color.filled())),
            )
            .map_err(|e| text(&e))?;
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE)
        .draw()
        .map_err(|e| text(&e))?;
    root.present().map_err(|e| text(&e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use saffron_scenario::robustness::perturbation;

    #[test]
    fn wilson_intervals_match_published_values() {
        // Wilson (1927) / Newcombe (1998) table: 81/263 → 0.2553–0.3662; 0/10 → 0–0.2775.
        let (lo, hi) = wilson(81, 263);
        assert!(
            (lo - 0.2553).abs() < 1e-4 && (hi - 0.3662).abs() < 1e-4,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson(0, 10);
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 1e-4, "{hi}");
        let (lo, hi) = wilson(10, 10);
        assert!((lo - 0.7225).abs() < 1e-4 && hi == 1.0, "{lo}");
    }

    #[test]
    fn drop_keys_are_the_shortest_decimals() {
        assert_eq!(drop_key(0.8), "0.8");
        assert_eq!(drop_key(1.0), "1");
        assert_eq!(drop_key(0.0), "0");
        assert_eq!(drop_key(1.2), "1.2");
    }

    #[test]
    fn a_trial_has_one_perturbation_whatever_the_order() {
        let joints = vec!["a".to_string(), "b".to_string()];
        assert_eq!(
            perturbation(7, 3, &joints, 0.1),
            perturbation(7, 3, &joints, 0.1)
        );
        assert_ne!(
            perturbation(7, 3, &joints, 0.1),
            perturbation(7, 4, &joints, 0.1)
        );
        let p = perturbation(7, 5, &joints, 0.3);
        assert!(p.base_velocity[0].abs() <= 0.3 && p.base_velocity[2] == 0.0);
    }
}

//! `saffron robustness SCENARIO.toml`: the contact-robustness benchmark. For each drop height
//! and each of N random initial perturbations (base offset, joint offsets, a push; see
//! [`perturbation`]), the
//! scenario's fall is run under whole-body RCF and under the absolute-CoM baseline with the
//! *same* perturbation; a trial counts if the robot stands again: in the last second of the run
//! both feet are down, the relative CoM-to-stance-foot error is below 1 cm and the trunk tilt
//! below 10°.

use crate::run::write_atomically;
use clap::Args;
use plotters::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use saffron_control::task_force::actuated_dofs;
use saffron_control::whole_body::WholeBodyKind;
use saffron_sim::whole_body_run::{run_whole_body, setup, WholeBodyRun};
use saffron_sim::whole_body_scenario::{Perturbation, WholeBodyScenario};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

#[derive(Args)]
pub struct RobustnessArgs {
    /// A whole-body scenario whose ground breaks away (e.g. scenarios/biped_fall.toml).
    scenario: PathBuf,
    /// Drop heights, m.
    #[arg(long, value_delimiter = ',', default_value = "0,0.05,0.1,0.2,0.4,0.8")]
    drops: Vec<f64>,
    /// Random initial perturbations per drop height (each drop also runs once unperturbed).
    #[arg(long, default_value_t = 10)]
    trials: usize,
    /// Seed of the perturbations.
    #[arg(long, default_value_t = 2026)]
    seed: u64,
    /// Write one CSV row per trial here.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write the share of trials that stand again over the drop height as SVG here.
    #[arg(long)]
    plot: Option<PathBuf>,
}

const CONTROLLERS: [WholeBodyKind; 2] = [WholeBodyKind::Rcf, WholeBodyKind::AbsoluteCom];

/// How a trial ended, over its last second.
#[derive(Clone, Copy, Debug, Default)]
pub struct Outcome {
    pub stands_again: bool,
    /// Largest relative CoM-to-stance-foot error, m.
    pub rel_error: f64,
    /// Largest trunk tilt, degrees.
    pub tilt_deg: f64,
    /// Fewest feet on the ground.
    pub feet: usize,
}

/// Whether the run ends standing: the last second on all feet, error < 1 cm, tilt < 10°.
pub fn outcome(run: &WholeBodyRun, feet: usize) -> Outcome {
    let Some(last) = run.rows.last() else {
        return Outcome::default();
    };
    let tail: Vec<_> = run.rows.iter().filter(|r| r.t > last.t - 1.0).collect();
    let rel_error = tail.iter().map(|r| r.rel_error).fold(0.0, f64::max);
    let tilt_deg = tail
        .iter()
        .map(|r| r.base_roll.hypot(r.base_pitch).to_degrees())
        .fold(0.0, f64::max);
    let min_feet = tail.iter().map(|r| r.feet_in_contact).min().unwrap_or(0);
    Outcome {
        stands_again: run.error.is_none()
            && min_feet == feet
            && rel_error < 0.01
            && tilt_deg < 10.0,
        rel_error,
        tilt_deg,
        feet: min_feet,
    }
}

/// A random perturbation: base offset ±1 cm horizontally and up to 1 cm up, ±0.03 rad on every
/// actuated joint, a push of the whole robot up to ±0.1 m/s along each horizontal axis. (A
/// standing robot cannot absorb much more without a step: with the linear inverted pendulum's
/// `ω₀ = √(g/z_com)` ≈ 3.3 s⁻¹, 0.3 m/s forward moves the capture point 9 cm, past the toes.)
fn perturbation(rng: &mut StdRng, joints: &[String]) -> Perturbation {
    let mut joint_offsets = BTreeMap::new();
    for name in joints {
        joint_offsets.insert(name.clone(), rng.random_range(-0.03..0.03));
    }
    Perturbation {
        base_offset: [
            rng.random_range(-0.01..0.01),
            rng.random_range(-0.01..0.01),
            rng.random_range(0.0..0.01),
        ],
        base_velocity: [
            rng.random_range(-0.1..0.1),
            rng.random_range(-0.1..0.1),
            0.0,
        ],
        joint_offsets,
    }
}

/// One trial: a drop height, a perturbation, a controller.
struct Trial {
    drop: usize,
    index: usize,
    controller: usize,
    scenario: WholeBodyScenario,
}

/// Draws `done / total` on one terminal line.
fn progress(done: usize, total: usize) {
    let width = 40;
    let filled = done * width / total.max(1);
    eprint!(
        "\rrobustness [{}{}] {done}/{total}",
        "#".repeat(filled),
        ".".repeat(width - filled)
    );
    if done == total {
        eprintln!();
    }
}

pub fn run(args: &RobustnessArgs) -> Result<String, String> {
    let base = WholeBodyScenario::load(&args.scenario).map_err(|e| e.to_string())?;
    let name = args.scenario.display().to_string();
    let Some((breaks_at, _)) = base.ground else {
        return Err(format!(
            "{name}: robustness needs a [ground] that breaks away"
        ));
    };
    if args.trials == 0 || args.drops.is_empty() {
        return Err("--trials and --drops must not be empty".into());
    }
    if let Some(d) = args.drops.iter().find(|d| !d.is_finite() || **d < 0.0) {
        return Err(format!("--drops: {d} is not a height ≥ 0"));
    }
    let model = setup(&base).map_err(|e| format!("{name}: {e}"))?.model;
    let joints: Vec<String> = model
        .joints
        .iter()
        .filter(|j| actuated_dofs(&model).contains(&j.idx_v))
        .map(|j| j.name.clone())
        .collect();
    let mut rng = StdRng::seed_from_u64(args.seed);
    let mut trials = Vec::new();
    for (drop, &height) in args.drops.iter().enumerate() {
        // Trial 0 is the unperturbed run; trials 1..=N are perturbed.
        for index in 0..=args.trials {
            let p = if index == 0 {
                Perturbation::default()
            } else {
                perturbation(&mut rng, &joints)
            };
            for (controller, &kind) in CONTROLLERS.iter().enumerate() {
                let mut scenario = base.clone();
                scenario.ground = Some((breaks_at, height));
                scenario.controller = kind;
                scenario.perturbation = p.clone();
                trials.push(Trial {
                    drop,
                    index,
                    controller,
                    scenario,
                });
            }
        }
    }
    let outcomes = run_trials(&trials, base.feet.len())?;
    let mut csv = String::from(
        "drop,trial,controller,stands_again,rel_error_last_s,tilt_deg_last_s,min_feet_last_s\n",
    );
    let mut table = BTreeMap::new();
    let mut nominal = BTreeMap::new();
    for (trial, o) in trials.iter().zip(&outcomes) {
        let kind = CONTROLLERS[trial.controller];
        let _ = writeln!(
            csv,
            "{},{},{},{},{:.5},{:.2},{}",
            args.drops[trial.drop],
            trial.index,
            kind.name(),
            o.stands_again,
            o.rel_error,
            o.tilt_deg,
            o.feet
        );
        if trial.index == 0 {
            nominal.insert((trial.drop, trial.controller), o.stands_again);
        } else {
            *table
                .entry((trial.drop, trial.controller))
                .or_insert(0usize) += usize::from(o.stands_again);
        }
    }
    if let Some(path) = &args.csv {
        write_atomically(path, |tmp| {
            std::fs::write(tmp, &csv).map_err(|e| e.to_string())
        })?;
    }
    let share = |drop: usize, controller: usize| {
        table.get(&(drop, controller)).copied().unwrap_or(0) as f64 / args.trials as f64
    };
    if let Some(path) = &args.plot {
        write_atomically(path, |tmp| plot(tmp, &args.drops, &share, &name))?;
    }
    let mut text = format!(
        "{name}: stands again after the ground breaks at {breaks_at} s — unperturbed run, and share of {} perturbed trials\n\n",
        args.trials
    );
    text += "| drop [m] | rcf unperturbed | rcf perturbed | absolute-com unperturbed | absolute-com perturbed |\n|---|---|---|---|---|\n";
    for (i, d) in args.drops.iter().enumerate() {
        let cell = |c: usize| {
            let n = table.get(&(i, c)).copied().unwrap_or(0);
            let yes = nominal.get(&(i, c)).copied().unwrap_or(false);
            format!(
                "{} | {n}/{} ({:.0} %)",
                if yes { "yes" } else { "no" },
                args.trials,
                100.0 * share(i, c)
            )
        };
        let _ = writeln!(text, "| {d} | {} | {} |", cell(0), cell(1));
    }
    Ok(text.trim_end().to_string())
}

/// Runs every trial on all cores.
fn run_trials(trials: &[Trial], feet: usize) -> Result<Vec<Outcome>, String> {
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results = Mutex::new(vec![Ok(Outcome::default()); trials.len()]);
    let show = std::io::stderr().is_terminal();
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(trial) = trials.get(i) else { break };
                let outcome = run_whole_body(&trial.scenario)
                    .map(|run| outcome(&run, feet))
                    .map_err(|e| e.to_string());
                if let Ok(mut r) = results.lock() {
                    r[i] = outcome;
                }
                let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
                if show {
                    progress(finished, trials.len());
                }
            });
        }
    });
    results
        .into_inner()
        .map_err(|_| "a trial panicked".to_string())?
        .into_iter()
        .collect()
}

fn plot(
    path: &Path,
    drops: &[f64],
    share: &dyn Fn(usize, usize) -> f64,
    title: &str,
) -> Result<(), String> {
    let text = |e: &dyn std::fmt::Display| e.to_string();
    let root = SVGBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| text(&e))?;
    let max_drop = drops.iter().copied().fold(0.0, f64::max).max(0.1) * 1.05;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Stands again after losing the ground — {title}"),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..max_drop, 0.0..105.0)
        .map_err(|e| text(&e))?;
    chart
        .configure_mesh()
        .x_desc("drop height [m]")
        .y_desc("trials standing again [%]")
        .draw()
        .map_err(|e| text(&e))?;
    let colors = [RGBColor(31, 119, 180), RGBColor(200, 35, 40)];
    for (c, kind) in CONTROLLERS.iter().enumerate() {
        let points: Vec<(f64, f64)> = drops
            .iter()
            .enumerate()
            .map(|(i, &d)| (d, 100.0 * share(i, c)))
            .collect();
        let color = colors[c];
        chart
            .draw_series(LineSeries::new(points.clone(), color.stroke_width(3)))
            .map_err(|e| text(&e))?
            .label(kind.name())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(3)));
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 5, color.filled())))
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

//! `saffron bench SCENARIO.toml`: the whole-body controller's cycle over the states of its own
//! scenario (the scenario is simulated once in rapier and every step's state replayed), with the
//! time split into the multibody pass, the tasks and the allocation QP, the spread of each
//! state's fastest round (what the states cost, the machine's interruptions left out), how
//! often each allocation path ran, and the rapier step of that one simulation with the closed loop's
//! real-time factor (controller + simulator). With `--pinocchio BIN` the Pinocchio reference benchmark
//! (`tools/pinocchio-bench`) times `computeAllTerms` on the same URDF in the same run.

use nalgebra::DVector;
use saffron_multibody::Data;
use saffron_qp::QpStatus;
use saffron_scenario::whole_body_run::{com_offset, run_whole_body_with, setup};
use saffron_scenario::whole_body_scenario::WholeBodyScenario;
use serde_json::json;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// The value at quantile `p` of sorted samples.
fn quantile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// How long after the first touchdown that follows the flight the cycles count as the impact, s.
const IMPACT_WINDOW: f64 = 0.05;

/// The phase of each replayed state: `0` double support before the ground breaks, `1` flight
/// (no foot touches after the break), `2` impact (the first [`IMPACT_WINDOW`] after the first
/// touchdown that follows the flight), `3` anything else (standing again, one foot down).
fn phases(
    rows: &[saffron_scenario::whole_body_run::WholeBodyRow],
    breaks_at: Option<f64>,
) -> Vec<usize> {
    let mut touchdown: Option<f64> = None;
    let mut airborne = false;
    rows.iter()
        .map(|row| match breaks_at {
            Some(b) if row.t >= b => {
                if row.feet_in_contact == 0 {
                    airborne = true;
                    return 1;
                }
                if airborne && touchdown.is_none() {
                    touchdown = Some(row.t);
                }
                match touchdown {
                    Some(t0) if row.t < t0 + IMPACT_WINDOW => 2,
                    _ => 3,
                }
            }
            _ if row.feet_in_contact >= 2 => 0,
            _ => 3,
        })
        .collect()
}

/// Median, p99 and count of the cycles of each phase (see [`phases`]; the last, "other", is
/// left out), and the median and p99 of its states' fastest cycles (`fastest`: each state's
/// quickest of the rounds, sorted, by phase), `null` for a phase the run never entered.
fn phase_summary(
    by_phase: &[Vec<f64>; 4],
    fastest: &[Vec<f64>; 4],
    round2: impl Fn(f64) -> f64,
) -> serde_json::Value {
    let names = ["double_support", "flight", "impact"];
    let mut out = serde_json::Map::new();
    for ((name, cycles), states) in names.iter().zip(by_phase).zip(fastest) {
        let value = if cycles.is_empty() {
            serde_json::Value::Null
        } else {
            json!({
                "median_us": round2(quantile(cycles, 0.5)),
                "p99_us": round2(quantile(cycles, 0.99)),
                "cycles": cycles.len(),
                "fastest_round_median_us": round2(quantile(states, 0.5)),
                "fastest_round_p99_us": round2(quantile(states, 0.99)),
            })
        };
        out.insert(name.to_string(), value);
    }
    serde_json::Value::Object(out)
}

/// Fails, before any simulation, when `--pinocchio` does not name a file.
fn check_runnable(binary: &Path) -> Result<(), String> {
    match std::fs::metadata(binary) {
        Ok(meta) if meta.is_file() => Ok(()),
        Ok(_) => Err(format!("--pinocchio {}: not a file", binary.display())),
        Err(e) => Err(format!("--pinocchio {}: {e}", binary.display())),
    }
}

/// `computeAllTerms` median (µs) from the Pinocchio benchmark binary, on a free-flyer URDF.
fn pinocchio_all_terms_us(binary: &Path, urdf: &Path) -> Result<f64, String> {
    let out = Command::new(binary)
        .arg(urdf)
        .args(["--states", "1000", "--rounds", "21"])
        .output()
        .map_err(|e| format!("--pinocchio {}: {e}", binary.display()))?;
    if !out.status.success() {
        return Err(format!(
            "--pinocchio {}: exit {:?}: {}",
            binary.display(),
            out.status.code(),
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .next()
                .unwrap_or("")
        ));
    }
    let value: serde_json::Value = serde_json::from_slice(&out.stdout)
        .map_err(|e| format!("--pinocchio {}: not JSON: {e}", binary.display()))?;
    value["median_ns"]["all_terms"]
        .as_f64()
        .map(|ns| ns / 1000.0)
        .ok_or_else(|| format!("--pinocchio {}: no median_ns.all_terms", binary.display()))
}

pub fn run(
    path: &Path,
    rounds: usize,
    pinocchio: Option<&Path>,
    as_json: bool,
) -> Result<String, String> {
    if let Some(binary) = pinocchio {
        check_runnable(binary)?;
    }
    let scenario = WholeBodyScenario::load(path).map_err(|e| e.to_string())?;
    let name = path.display();
    let initial = setup(&scenario).map_err(|e| format!("{name}: {e}"))?;
    let mut states: Vec<(f64, DVector<f64>, DVector<f64>)> = Vec::new();
    let run = run_whole_body_with(&scenario, &initial, |t, q, v| {
        states.push((t, q.clone(), v.clone()))
    })
    .map_err(|e| format!("{name}: {e}"))?;
    if states.len() < 1000 {
        return Err(format!(
            "{name}: {} states; the benchmark needs at least 1000 (duration / dt)",
            states.len()
        ));
    }
    let model = &initial.model;
    let mut data = Data::new(model);
    let kind = scenario.controller.whole_body().ok_or_else(|| {
        format!(
            "{name}: [controller] kind = \"{}\": the benchmark times the task-force controllers (rcf, joint-impedance, absolute-com)",
            scenario.controller.name()
        )
    })?;
    let mut controller = initial
        .controller(&scenario, kind, &mut data)
        .map_err(|e| format!("{name}: {e}"))?;
    let mut cycles = Vec::with_capacity(states.len() * rounds);
    // Each state's quickest cycle over the timed rounds: what the state itself costs, with the
    // machine's interruptions (timer ticks, other processes) that hit single cycles left out.
    let mut fastest = vec![f64::INFINITY; states.len()];
    let phase_of = phases(&run.rows, scenario.ground.map(|(breaks_at, _)| breaks_at));
    let mut by_phase = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    let mut phases = [Vec::new(), Vec::new(), Vec::new()];
    let mut paths = [0usize; 3];
    for round in 0..=rounds {
        for (index, (t, q, v)) in states.iter().enumerate() {
            let offset = com_offset(&scenario, *t);
            let start = Instant::now();
            let result = controller.compute(model, &mut data, q.as_slice(), v.as_slice(), offset);
            let ns = start.elapsed().as_secs_f64() * 1e9;
            result.map_err(|e| format!("{name}: controller at t = {t} s: {e}"))?;
            if round == 0 {
                // Warm-up round; it counts the allocation paths.
                let path = match controller.status() {
                    QpStatus::Unconstrained => 0,
                    QpStatus::Solved { .. } => 1,
                    QpStatus::Failed { .. } => 2,
                };
                paths[path] += 1;
                continue;
            }
            let timings = controller.task_force().timings();
            cycles.push(ns / 1000.0);
            fastest[index] = fastest[index].min(ns / 1000.0);
            if let Some(&phase) = phase_of.get(index) {
                by_phase[phase].push(ns / 1000.0);
            }
            phases[0].push(timings.dynamics_ns / 1000.0);
            phases[1].push(timings.tasks_ns / 1000.0);
            phases[2].push(timings.qp_ns / 1000.0);
        }
    }
    let mut fastest_by_phase = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    for (index, &cycle) in fastest.iter().enumerate() {
        if let Some(&phase) = phase_of.get(index) {
            fastest_by_phase[phase].push(cycle);
        }
    }
    cycles.sort_by(f64::total_cmp);
    fastest.sort_by(f64::total_cmp);
    for p in phases
        .iter_mut()
        .chain(by_phase.iter_mut())
        .chain(fastest_by_phase.iter_mut())
    {
        p.sort_by(f64::total_cmp);
    }
    let round2 = |x: f64| (x * 100.0).round() / 100.0;
    let median = round2(quantile(&cycles, 0.5));
    let p99 = round2(quantile(&cycles, 0.99));
    let (fastest_median, fastest_p99) = (
        round2(quantile(&fastest, 0.5)),
        round2(quantile(&fastest, 0.99)),
    );
    let mut sim_steps: Vec<f64> = run.rows.iter().map(|r| r.sim_us).collect();
    sim_steps.sort_by(f64::total_cmp);
    let sim_median = round2(quantile(&sim_steps, 0.5));
    let pinocchio_us = pinocchio
        .map(|bin| pinocchio_all_terms_us(bin, &scenario.model))
        .transpose()?;
    let out = json!({
        "scenario": name.to_string(),
        "controller": scenario.controller.name(),
        "robot": model.name,
        "nv": model.nv(),
        "states": states.len(),
        "rounds": rounds,
        "run_error": run.error,
        "cycle_median_us": median,
        "cycle_p99_us": p99,
        "cycle_fastest_round": { "median_us": fastest_median, "p99_us": fastest_p99 },
        "breakdown_median_us": {
            "dynamics": round2(quantile(&phases[0], 0.5)),
            "tasks": round2(quantile(&phases[1], 0.5)),
            "qp": round2(quantile(&phases[2], 0.5)),
        },
        "breakdown_p99_us": {
            "dynamics": round2(quantile(&phases[0], 0.99)),
            "tasks": round2(quantile(&phases[1], 0.99)),
            "qp": round2(quantile(&phases[2], 0.99)),
        },
        "qp_paths": { "closed_form": paths[0], "clarabel": paths[1], "failed": paths[2] },
        "cycle_by_phase": phase_summary(&by_phase, &fastest_by_phase, round2),
        "simulation": {
            "substeps": scenario.substeps,
            "factorization": scenario.factorization.name(),
            "rapier_step_median_us": sim_median,
            "rapier_step_p99_us": round2(quantile(&sim_steps, 0.99)),
            "closed_loop_real_time_factor": round2(run.real_time_factor(scenario.dt)),
        },
        "pinocchio_compute_all_terms_us": pinocchio_us.map(round2),
        "cycle_median_over_compute_all_terms": pinocchio_us.map(|p| round2(median / p)),
    });
    if as_json {
        return serde_json::to_string_pretty(&out).map_err(|e| e.to_string());
    }
    let mut text = format!(
        "{name}: {} controller on {} (nv = {}), {} states × {rounds} rounds\n",
        scenario.controller.name(),
        model.name,
        model.nv(),
        states.len()
    );
    text += &format!("cycle median {median} µs, p99 {p99} µs\n");
    text += &format!(
        "each state's fastest of the {rounds} rounds: median {fastest_median} µs, p99 {fastest_p99} µs\n"
    );
    for (name, phase) in out["cycle_by_phase"].as_object().into_iter().flatten() {
        if let Some(phase) = phase.as_object() {
            text += &format!(
                "  {}: median {} µs, p99 {} µs over {} cycles (fastest rounds: p99 {} µs)\n",
                name.replace('_', " "),
                phase["median_us"],
                phase["p99_us"],
                phase["cycles"],
                phase["fastest_round_p99_us"]
            );
        }
    }
    text += &format!(
        "median dynamics {} µs, tasks {} µs, qp {} µs\n",
        out["breakdown_median_us"]["dynamics"],
        out["breakdown_median_us"]["tasks"],
        out["breakdown_median_us"]["qp"]
    );
    text += &format!(
        "allocation paths: closed form {}, clarabel {}, failed {}\n",
        paths[0], paths[1], paths[2]
    );
    text += &format!(
        "simulation (the scenario's run): rapier step median {sim_median} µs with {} substeps ({} factorization), closed loop {:.2}× real time",
        scenario.substeps,
        scenario.factorization.name(),
        run.real_time_factor(scenario.dt)
    );
    if let Some(p) = pinocchio_us {
        text += &format!(
            "\nPinocchio computeAllTerms {p:.2} µs: ratio {:.2}",
            median / p
        );
    }
    Ok(text)
}

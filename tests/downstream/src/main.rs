//! Runs a shipped whole-body scenario through `saffron-scenario` from outside the workspace and
//! prints the simulator's median step time, to compare with `saffron run` on the same file.

use saffron_scenario::whole_body_run::run_whole_body;
use saffron_scenario::whole_body_scenario::WholeBodyScenario;
use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "scenarios/biped_fall.toml".into());
    let scenario = match WholeBodyScenario::load(Path::new(&path)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    match run_whole_body(&scenario) {
        Ok(run) => {
            let mut steps: Vec<f64> = run.rows.iter().map(|r| r.sim_us).collect();
            steps.sort_by(f64::total_cmp);
            println!(
                "{path}: {} steps, rapier step median {:.1} µs, closed loop {:.2}× real time",
                run.rows.len(),
                steps[steps.len() / 2],
                run.real_time_factor(scenario.dt)
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{path}: {e}");
            ExitCode::FAILURE
        }
    }
}

//! One trial of the contact-robustness benchmark: a whole-body scenario's fall with a random
//! initial perturbation ([`perturbation`]), run in rapier and judged by a task-agnostic
//! criterion ([`outcome`]). The `saffron robustness` command runs many of them; library users
//! and the Python package run one at a time with the same code.

use crate::loop_controller::ControllerKind;
use crate::run_error::RunError;
use crate::whole_body_run::{
    run_whole_body, run_whole_body_observed, setup, StopWhen, WholeBodyRow, WholeBodyRun,
};
use crate::whole_body_scenario::{Perturbation, WholeBodyScenario};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use saffron_control::task_force::actuated_dofs;
use saffron_control::whole_body::SamplingDesign;
use saffron_multibody::Data;
use std::collections::BTreeMap;
use thiserror::Error;

/// What "stands again" means, as printed with the table.
pub const CRITERION: &str = "over the last second: trunk tilt < 10°, only the feet touch the ground, the CoM's ground projection inside the support polygon, |v_com| < 5 cm/s";

/// Largest horizontal push of [`perturbation`] by default, m/s.
pub const DEFAULT_PUSH: f64 = 0.1;

/// How a trial ended, and how it landed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outcome {
    pub stands_again: bool,
    /// Largest trunk tilt over the last second, degrees.
    pub tilt_deg: f64,
    /// Largest |v_com| over the last second, m/s.
    pub com_speed: f64,
    /// Peak vertical ground force after the break over the robot's weight.
    pub peak_force_ratio: f64,
    /// Time with some torque at its limit, s.
    pub saturated_s: f64,
    /// Lowest CoM height above the ground it ends on, m.
    pub lowest_com: f64,
    /// Time from the landing until the criterion's conditions last held without a break, s
    /// (NaN when they never settle).
    pub settling_s: f64,
}

/// The conditions of the criterion at one step.
fn upright(row: &WholeBodyRow) -> bool {
    row.base_roll.hypot(row.base_pitch).to_degrees() < 10.0
        && row.other_contacts == 0
        && row.feet_in_contact > 0
        && row.com_over_support
        && row.com_velocity.norm() < 0.05
}

/// Judges a run: it stands again when the criterion's conditions ([`CRITERION`]: base tilt
/// under 10°, only the feet on the ground and at least one of them, the CoM over the support
/// polygon and slower than 5 cm/s) hold over its whole last second.
pub fn outcome(run: &WholeBodyRun, weight: f64, drop: f64, dt: f64) -> Outcome {
    let Some(last) = run.rows.last() else {
        return Outcome::default();
    };
    let tail = run.rows.iter().filter(|r| r.t > last.t - 1.0);
    let after_break = |r: &&WholeBodyRow| run.break_time.is_none_or(|tb| r.t > tb);
    let ground = run.break_time.map_or(0.0, |_| -drop);
    let settled_from = run
        .rows
        .iter()
        .rposition(|r| !upright(r))
        .map_or(0.0, |i| run.rows.get(i + 1).map_or(f64::NAN, |r| r.t));
    let landing = run.landing.or(run.break_time).unwrap_or(0.0);
    Outcome {
        stands_again: run.error.is_none() && tail.clone().all(upright),
        tilt_deg: tail
            .clone()
            .map(|r| r.base_roll.hypot(r.base_pitch).to_degrees())
            .fold(0.0, f64::max),
        com_speed: tail.map(|r| r.com_velocity.norm()).fold(0.0, f64::max),
        peak_force_ratio: run
            .rows
            .iter()
            .filter(after_break)
            .map(|r| r.ground_force / weight)
            .fold(0.0, f64::max),
        saturated_s: run.rows.iter().filter(|r| r.max_tau_ratio >= 0.999).count() as f64 * dt,
        lowest_com: run
            .rows
            .iter()
            .map(|r| r.com.z - ground)
            .fold(f64::INFINITY, f64::min),
        settling_s: (settled_from - landing).max(0.0),
    }
}

/// A random perturbation, the same for trial `index` whatever the controller and the drop:
/// base offset ±1 cm horizontally and up to 1 cm up, ±0.03 rad on every actuated joint, a push
/// of the whole robot up to ±`push` m/s along each horizontal axis. (A standing robot cannot
/// absorb much more than 0.1 m/s without a step: with the linear inverted pendulum's
/// `ω₀ = √(g/z_com)` ≈ 3.3 s⁻¹, 0.3 m/s moves the capture point 9 cm, past the toes.)
pub fn perturbation(seed: u64, index: usize, joints: &[String], push: f64) -> Perturbation {
    let mut rng = StdRng::seed_from_u64(seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let mut joint_offsets = BTreeMap::new();
    for name in joints {
        joint_offsets.insert(name.clone(), rng.random_range(-0.03..0.03));
    }
    let mut horizontal = || {
        if push > 0.0 {
            rng.random_range(-push..push)
        } else {
            0.0
        }
    };
    let base_velocity = [horizontal(), horizontal(), 0.0];
    Perturbation {
        base_offset: [
            rng.random_range(-0.01..0.01),
            rng.random_range(-0.01..0.01),
            rng.random_range(0.0..0.01),
        ],
        base_velocity,
        joint_offsets,
    }
}

/// Why the trials of a scenario cannot be set up. `name` names the scenario file.
#[derive(Debug, Error, PartialEq)]
pub enum TrialError {
    #[error("{name}: robustness needs a [ground] that breaks away")]
    NoBreakingGround { name: String },
    #[error("{name}: {message}")]
    Setup { name: String, message: String },
    #[error("{name}: {controller}: {message}")]
    Controller {
        name: String,
        controller: &'static str,
        message: String,
    },
}

/// The trials of one scenario: each controller's scenario with its sampling caps designed
/// once, at the nominal state, so that every trial runs the same gains.
#[derive(Clone)]
pub struct Trials {
    /// The scenario file's name, for messages.
    pub name: String,
    /// When the ground breaks away, s.
    pub breaks_at: f64,
    pub controllers: Vec<ControllerKind>,
    /// One scenario per controller, caps fixed.
    pub templates: Vec<WholeBodyScenario>,
    /// The actuated joints a perturbation moves.
    pub joints: Vec<String>,
    /// The robot's weight, N.
    pub weight: f64,
}

impl Trials {
    /// Designs the trials of `base` (a scenario whose ground breaks away, named `name` in
    /// messages) for each of `controllers`.
    pub fn design(
        base: &WholeBodyScenario,
        name: &str,
        controllers: &[ControllerKind],
    ) -> Result<Trials, TrialError> {
        let Some((breaks_at, _)) = base.ground else {
            return Err(TrialError::NoBreakingGround { name: name.into() });
        };
        let nominal = setup(base).map_err(|e| TrialError::Setup {
            name: name.into(),
            message: e.to_string(),
        })?;
        let model = &nominal.model;
        let actuated = actuated_dofs(model);
        let joints = model
            .joints()
            .iter()
            .filter(|j| actuated.contains(&j.idx_v))
            .map(|j| j.name.clone())
            .collect();
        let mut templates = Vec::new();
        for &kind in controllers {
            let mut scenario = base.clone();
            scenario.controller = kind;
            let mut data = Data::new(model);
            let built = nominal
                .loop_controller(&scenario, kind, &mut data)
                .map_err(|e| TrialError::Controller {
                    name: name.into(),
                    controller: kind.name(),
                    message: e.to_string(),
                })?;
            if let Some(design) = built.loop_design() {
                scenario.gains.stiffness_cap = design.stiffness_cap;
                scenario.gains.damping_cap = design.damping_cap;
                scenario.gains.sampling = SamplingDesign::Fixed;
            }
            templates.push(scenario);
        }
        Ok(Trials {
            name: name.into(),
            breaks_at,
            weight: model.total_mass() * -model.gravity.z,
            controllers: controllers.to_vec(),
            templates,
            joints,
        })
    }

    /// Runs trial `index` of controller `controller` (an index into [`Self::controllers`])
    /// with the ground dropping `drop` m: the perturbation is [`perturbation`]`(seed, index,
    /// joints, push)`, the same under every controller and drop.
    pub fn run(
        &self,
        controller: usize,
        drop: f64,
        seed: u64,
        index: usize,
        push: f64,
    ) -> Result<Outcome, RunError> {
        let scenario = self.scenario(controller, drop, seed, index, push);
        run_whole_body(&scenario).map(|run| self.judge(&run, &scenario))
    }

    /// [`Self::run`], asking `stop` before every step; `None` when it stopped the trial (an
    /// unfinished trial is not judged).
    pub fn run_until(
        &self,
        controller: usize,
        drop: f64,
        seed: u64,
        index: usize,
        push: f64,
        stop: &dyn Fn() -> bool,
    ) -> Result<Option<Outcome>, RunError> {
        let scenario = self.scenario(controller, drop, seed, index, push);
        let run = run_whole_body_observed(&scenario, &setup(&scenario)?, &mut StopWhen(stop))?;
        Ok((!run.interrupted).then(|| self.judge(&run, &scenario)))
    }

    /// The scenario that [`Self::run`] runs for these arguments.
    pub fn scenario(
        &self,
        controller: usize,
        drop: f64,
        seed: u64,
        index: usize,
        push: f64,
    ) -> WholeBodyScenario {
        let mut scenario = self.templates[controller].clone();
        scenario.ground = Some((self.breaks_at, drop));
        scenario.perturbation = perturbation(seed, index, &self.joints, push);
        scenario
    }

    /// The [`outcome`] of a run of one of [`Self::scenario`]'s scenarios.
    pub fn judge(&self, run: &WholeBodyRun, scenario: &WholeBodyScenario) -> Outcome {
        let drop = scenario.ground.map_or(0.0, |(_, drop)| drop);
        outcome(run, self.weight, drop, scenario.dt)
    }
}

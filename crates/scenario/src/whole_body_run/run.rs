//! The closed loop of a whole-body run: the scenario's controller on rapier's state, step by
//! step, shown to an observer.

use super::record::{QpPath, WholeBodyRow, WholeBodyRun};
use super::setup::{base_rotation, setup, Setup};
use crate::run_error::RunError;
use crate::support::SupportPolygon;
use crate::whole_body_scenario::WholeBodyScenario;
use nalgebra::{DVector, Vector3};
use saffron_control::effort_limits;
use saffron_control::task_force::actuated_dofs;
use saffron_multibody::{self as mb, Data, Model};
use saffron_sim::rapier::BodyContact;
use std::f64::consts::TAU;
use std::time::Instant;

/// `(offset, rate, acceleration)` of the CoM reference at `t`.
pub fn com_offset(scenario: &WholeBodyScenario, t: f64) -> [Vector3<f64>; 3] {
    let mut out = [Vector3::zeros(); 3];
    if let Some(s) = scenario.com_sine {
        let w = TAU * s.frequency;
        out[0][s.axis] = s.amplitude * (w * t).sin();
        out[1][s.axis] = s.amplitude * w * (w * t).cos();
        out[2][s.axis] = -s.amplitude * w * w * (w * t).sin();
    }
    out
}

/// Runs a whole-body scenario in rapier. Errors before the first step (model, setup) are
/// returned; a failure during the run stops it and is kept in [`WholeBodyRun::error`].
pub fn run_whole_body(scenario: &WholeBodyScenario) -> Result<WholeBodyRun, RunError> {
    run_whole_body_with(scenario, &setup(scenario)?, |_, _, _| {})
}

/// [`run_whole_body`] from the scenario's `setup`, handing every step's `(t, q, v)` to `visit`
/// (e.g. to collect the states a controller benchmark replays with the same setup).
pub fn run_whole_body_with(
    scenario: &WholeBodyScenario,
    setup: &Setup,
    mut visit: impl FnMut(f64, &DVector<f64>, &DVector<f64>),
) -> Result<WholeBodyRun, RunError> {
    run_whole_body_observed(scenario, setup, &mut |step: &StepView| {
        visit(step.t, step.q, step.v)
    })
}

/// What [`run_whole_body_observed`] shows of one step, before the controller acts on it.
pub struct StepView<'a> {
    pub t: f64,
    pub q: &'a DVector<f64>,
    pub v: &'a DVector<f64>,
    /// The ground's forces on the contact bodies over the step that led to this state.
    pub contacts: &'a [BodyContact],
}

/// What a caller sees of a run while it goes, and how it ends it early. Every method has a
/// default that does nothing; a closure `FnMut(&StepView)` is an observer of the states.
pub trait RunObserver {
    /// Each step's state and ground contacts, before the controller acts on it.
    fn state(&mut self, _step: &StepView) {}
    /// Each row, once its step is taken (e.g. to stream it to a file). An error stops the run
    /// and is kept in [`WholeBodyRun::error`].
    fn row(&mut self, _row: &WholeBodyRow) -> Result<(), String> {
        Ok(())
    }
    /// Asked before every step: `true` ends the run there, marked
    /// [`WholeBodyRun::interrupted`].
    fn stop(&self) -> bool {
        false
    }
}

impl<F: FnMut(&StepView)> RunObserver for F {
    fn state(&mut self, step: &StepView) {
        self(step)
    }
}

/// An observer that sees nothing and never stops the run.
pub struct Unobserved;

impl RunObserver for Unobserved {}

/// An observer that sees nothing and stops the run once its function returns `true` (e.g. on a
/// signal).
pub struct StopWhen<F: Fn() -> bool>(pub F);

impl<F: Fn() -> bool> RunObserver for StopWhen<F> {
    fn stop(&self) -> bool {
        (self.0)()
    }
}

/// A foot whose lowest sole corner is this close to the ground at the start stands on it, m.
const ON_GROUND_AT_START: f64 = 1e-3;

/// Which feet (contact frames) stand on the ground (z = 0) at configuration `q`: their lowest
/// sole corner within [`ON_GROUND_AT_START`] of it.
fn feet_on_ground(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    feet: &[usize],
    support: &SupportPolygon,
) -> Vec<bool> {
    mb::forward_kinematics_positions(model, data, q.as_slice());
    mb::update_frame_placements(model, data);
    feet.iter()
        .map(|&f| support.lowest_corner(data, f) <= ON_GROUND_AT_START)
        .collect()
}

/// [`run_whole_body_with`], showing the run to `observer` step by step (e.g. to record the
/// motion for a replay, to stream the rows, to stop on a signal).
pub fn run_whole_body_observed(
    scenario: &WholeBodyScenario,
    setup: &Setup,
    observer: &mut impl RunObserver,
) -> Result<WholeBodyRun, RunError> {
    let (model, feet) = (&setup.model, &setup.feet);
    let mut sim = setup.simulator(scenario)?;
    let mut data = Data::new(model);
    let mut controller = setup.loop_controller(scenario, scenario.controller, &mut data)?;
    mb::forward_kinematics_positions(model, &mut data, setup.q_nominal.as_slice());
    mb::update_frame_placements(model, &mut data);
    let initial_relative = mb::center_of_mass(model, &mut data, setup.q_nominal.as_slice())
        - data.o_m_f[feet[0]].translation;
    let foot_bodies: Vec<usize> = feet
        .iter()
        .filter_map(|&f| model.frames()[f].body)
        .collect();
    let actuated = actuated_dofs(model);
    let limits = effort_limits(model);
    let mut tau_full = vec![0.0; model.nv()];
    let mut torques = DVector::zeros(actuated.len());
    let mut run = WholeBodyRun {
        break_time: scenario.ground.map(|g| g.0),
        loop_design: controller.loop_design(),
        ..WholeBodyRun::default()
    };
    let steps = (scenario.duration / scenario.dt).round() as usize;
    let mut airborne = false;
    let mut foot_forces = vec![0.0; feet.len()];
    let mut support = SupportPolygon::new(&scenario.sole, feet.len());
    let standing_at_start = feet_on_ground(model, &mut data, sim.state().0, feet, &support);
    for step in 0..=steps {
        if observer.stop() {
            run.interrupted = true;
            break;
        }
        let t = sim.time();
        let (q, v) = sim.state();
        let contacts = sim.contacts();
        observer.state(&StepView { t, q, v, contacts });
        let offset = com_offset(scenario, t);
        for (force, &body) in foot_forces.iter_mut().zip(&foot_bodies) {
            *force = sim
                .contacts()
                .iter()
                .filter(|c| c.body == body)
                .map(|c| c.normal_force.z)
                .sum();
        }
        let start = Instant::now();
        let state = (q.as_slice(), v.as_slice());
        let result = controller.compute(model, &mut data, t, state, &foot_forces, offset);
        let cycle_us = start.elapsed().as_secs_f64() * 1e6;
        match result {
            Ok(tau) => torques.copy_from(tau),
            Err(e) => {
                run.error = Some(format!("controller at t = {t:.3} s: {e}"));
                break;
            }
        }
        let tau = &torques;
        let (roll, pitch, _) = base_rotation(q).euler_angles();
        let com_velocity = mb::com_jacobian(model, &mut data, q.as_slice()) * v;
        mb::update_frame_placements(model, &mut data);
        let relative = data.com - data.o_m_f[feet[0]].translation;
        let touching = |foot: bool| {
            sim.contacts()
                .iter()
                .filter(|c| c.in_contact && foot_bodies.contains(&c.body) == foot)
                .count()
        };
        // Before the first step the simulator has no contacts yet: the feet that start on the
        // ground stand.
        let feet_in_contact = if step == 0 {
            standing_at_start.iter().filter(|&&s| s).count()
        } else {
            touching(true)
        };
        let loaded = |i: usize| foot_forces[i] > 0.0 || (step == 0 && standing_at_start[i]);
        let other_contacts = touching(false);
        let ground_force = sim.contacts().iter().map(|c| c.normal_force.z).sum();
        support.set(&data, feet, loaded);
        let after_break = run.break_time.is_some_and(|tb| t > tb);
        airborne |= after_break && feet_in_contact == 0;
        if airborne && run.landing.is_none() && feet_in_contact > 0 {
            run.landing = Some(t);
        }
        run.rows.push(WholeBodyRow {
            t,
            com: data.com,
            com_velocity,
            base_roll: roll,
            base_pitch: pitch,
            rel_error: (relative - initial_relative - offset[0]).norm(),
            max_tau_ratio: tau
                .iter()
                .zip(limits.iter())
                .map(|(t, l)| t.abs() / l)
                .fold(0.0, f64::max),
            feet_in_contact,
            other_contacts,
            ground_force,
            com_over_support: support.contains(data.com.x, data.com.y),
            qp_path: QpPath::of(controller.status()),
            cycle_us,
            sim_us: 0.0,
        });
        for (i, &dof) in actuated.iter().enumerate() {
            tau_full[dof] = tau[i];
        }
        let start = Instant::now();
        let stepped = sim.apply_joint_torques(&tau_full).and_then(|()| sim.step());
        if let Some(row) = run.rows.last_mut() {
            row.sim_us = start.elapsed().as_secs_f64() * 1e6;
            if let Err(e) = observer.row(row) {
                run.error = Some(e);
                break;
            }
        }
        if let Err(e) = stepped {
            run.error = Some(e.to_string());
            break;
        }
    }
    Ok(run)
}

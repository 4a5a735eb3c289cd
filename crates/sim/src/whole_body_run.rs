//! Running a whole-body scenario: the robot placed with its soles level on the ground, the
//! whole-body controller in the loop of rapier, one row per step from t = 0.

use crate::loop_controller::{ControllerKind, LoopController};
use crate::rapier::{
    link_shapes_from_urdf, BodyContact, ContactShape, GroundSpec, LinkShapeOptions, RapierError,
    RapierOptions, RapierSim,
};
use crate::run_error::{ControllerError, RunError, ScenarioModelError};
use crate::support::SupportPolygon;
use crate::whole_body_scenario::WholeBodyScenario;
use nalgebra::{DVector, Matrix3, UnitQuaternion, Vector3};
use saffron_control::effort_limits;
use saffron_control::task_force::actuated_dofs;
use saffron_control::task_force::ControlError;
use saffron_control::whole_body::{
    LoopDesign, WholeBodyConfig, WholeBodyController, WholeBodyKind,
};
use saffron_multibody::{
    self as mb, load_urdf_with, print_warnings, Data, LoadOptions, Model, Root,
};
use saffron_qp::QpStatus;
use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::io::Write;
use std::time::Instant;

/// The CSV header of a whole-body run.
pub const CSV_HEADER: &str = "t,com_x,com_y,com_z,base_roll,base_pitch,rel_error,max_tau_ratio,feet_in_contact,qp_status,qp_path,cycle_us,com_vx,com_vy,com_vz,ground_force,com_over_support,other_contacts";

/// Which path the allocation took in one cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpPath {
    /// The closed-form optimum satisfied every constraint (exact).
    ClosedForm,
    /// Clarabel solved the constrained QP.
    Clarabel,
    /// No solution; the documented fallback was applied.
    Failed,
}

impl QpPath {
    fn of(status: &QpStatus) -> QpPath {
        match status {
            QpStatus::Unconstrained => QpPath::ClosedForm,
            QpStatus::Solved { .. } => QpPath::Clarabel,
            QpStatus::Failed { .. } => QpPath::Failed,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            QpPath::ClosedForm => "closed-form",
            QpPath::Clarabel => "clarabel",
            QpPath::Failed => "failed",
        }
    }
}

/// One row of the CSV.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WholeBodyRow {
    pub t: f64,
    pub com: Vector3<f64>,
    /// `J_com v`, m/s.
    pub com_velocity: Vector3<f64>,
    pub base_roll: f64,
    pub base_pitch: f64,
    /// `‖(p_com − p_stance) − (its initial value + the CoM reference offset)‖`, m.
    pub rel_error: f64,
    /// `max_i |τ_i| / limit_i`.
    pub max_tau_ratio: f64,
    pub feet_in_contact: usize,
    /// Bodies other than the feet touching the ground.
    pub other_contacts: usize,
    /// Vertical ground force on the whole robot, N.
    pub ground_force: f64,
    /// The CoM's ground projection lies inside the convex hull of the soles that carry load.
    pub com_over_support: bool,
    pub qp_path: QpPath,
    /// Controller compute time of this step, µs.
    pub cycle_us: f64,
    /// Wall time of the simulator's step from this state (torques in, rapier's step, state
    /// out), µs; not in the CSV.
    pub sim_us: f64,
}

impl WholeBodyRow {
    /// The row as one CSV line under [`CSV_HEADER`].
    pub fn write_csv(&self, out: &mut impl Write) -> std::io::Result<()> {
        let r = self;
        let status = if r.qp_path == QpPath::Failed {
            "failed"
        } else {
            "ok"
        };
        writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{status},{},{:.2},{},{},{},{},{},{}",
            r.t,
            r.com.x,
            r.com.y,
            r.com.z,
            r.base_roll,
            r.base_pitch,
            r.rel_error,
            r.max_tau_ratio,
            r.feet_in_contact,
            r.qp_path.name(),
            r.cycle_us,
            r.com_velocity.x,
            r.com_velocity.y,
            r.com_velocity.z,
            r.ground_force,
            u8::from(r.com_over_support),
            r.other_contacts
        )
    }
}

/// The rows of a run and its events.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WholeBodyRun {
    pub rows: Vec<WholeBodyRow>,
    pub break_time: Option<f64>,
    /// First step with a foot on the ground after the robot was airborne after the break.
    pub landing: Option<f64>,
    /// Set when the run stopped early; `rows` hold everything up to then.
    pub error: Option<String>,
    /// The observer stopped the run ([`RunObserver::stop`]); `rows` hold everything up to then.
    pub interrupted: bool,
    /// The controller's sampling caps and its sampled loop's spectral radii.
    pub loop_design: Option<LoopDesign>,
}

impl WholeBodyRun {
    /// Simulated time over the wall time of its controller cycles and simulator steps: the
    /// closed loop's real-time factor.
    pub fn real_time_factor(&self, dt: f64) -> f64 {
        let wall_us: f64 = self.rows.iter().map(|r| r.cycle_us + r.sim_us).sum();
        self.rows.len() as f64 * dt * 1e6 / wall_us
    }

    pub fn write_csv(&self, out: &mut impl Write) -> std::io::Result<()> {
        writeln!(out, "{CSV_HEADER}")?;
        self.rows.iter().try_for_each(|r| r.write_csv(out))
    }

    /// How many cycles took each allocation path: (closed form, clarabel, failed).
    pub fn path_counts(&self) -> (usize, usize, usize) {
        let count = |p| self.rows.iter().filter(|r| r.qp_path == p).count();
        (
            count(QpPath::ClosedForm),
            count(QpPath::Clarabel),
            count(QpPath::Failed),
        )
    }
}

/// Thickness of the sole boxes given to rapier (their bottom face is the foot frame).
const SOLE_THICKNESS: f64 = 0.02;

/// The model, its initial state (soles level on z = 0, perturbations applied) and the rapier
/// contact shapes of a scenario.
pub struct Setup {
    pub model: Model,
    /// The contact frames' names (the feet, or their sole centres with `sole_offset`).
    pub contact_frames: Vec<String>,
    /// The unperturbed initial configuration: the controller's references come from it.
    pub q_nominal: DVector<f64>,
    /// The perturbed initial state the simulation starts from.
    pub q: DVector<f64>,
    pub v: DVector<f64>,
    pub shapes: Vec<ContactShape>,
    pub feet: Vec<usize>,
}

/// Adds the angles of a `[table]` (joint name → rad) to `q`.
fn add_joint_angles(
    model: &Model,
    q: &mut DVector<f64>,
    (table, angles): (&str, &BTreeMap<String, f64>),
) -> Result<(), RunError> {
    for (joint, angle) in angles {
        let j = joint_index(model, joint)
            .filter(|&j| model.joints[j].nq() == 1)
            .ok_or_else(|| ScenarioModelError::NoSuchJoint {
                model: model.name.clone(),
                table: table.to_string(),
                joint: joint.clone(),
            })?;
        q[model.joints[j].idx_q] += angle;
    }
    Ok(())
}

/// Height of the lowest frame of a body at `q`.
fn lowest_frame_height(model: &Model, q: &DVector<f64>) -> f64 {
    let mut data = Data::new(model);
    mb::forward_kinematics_positions(model, &mut data, q.as_slice());
    mb::update_frame_placements(model, &mut data);
    model
        .frames
        .iter()
        .enumerate()
        .filter(|(_, f)| f.body.is_some())
        .map(|(i, _)| data.o_m_f[i].translation.z)
        .fold(f64::INFINITY, f64::min)
}

impl Setup {
    /// The scenario's rapier simulation (step, substeps, ground, friction, contact shapes),
    /// at the initial state.
    pub fn simulator(&self, scenario: &WholeBodyScenario) -> Result<RapierSim, RapierError> {
        let options = RapierOptions {
            dt: scenario.dt,
            friction: scenario.friction,
            ground: Some(GroundSpec {
                breaks_at: scenario.ground.map(|g| g.0),
                drop: scenario.ground.map_or(0.0, |g| g.1),
            }),
            contact_shapes: self.shapes.clone(),
            substeps: scenario.substeps,
            ..RapierOptions::default()
        };
        let mut sim = RapierSim::new(&self.model, &options)?;
        sim.set_state(self.q.as_slice(), self.v.as_slice())?;
        Ok(sim)
    }

    /// The whole-body controller's configuration: the scenario's, on these contact frames.
    pub fn controller_config(&self, scenario: &WholeBodyScenario) -> WholeBodyConfig {
        WholeBodyConfig {
            feet: self.contact_frames.clone(),
            ..scenario.controller_config()
        }
    }

    /// The scenario's task-force controller of kind `kind`, built at the unperturbed state at
    /// rest (its references and gain caps come from there). Absolute references then follow
    /// the stance foot's horizontal displacement in the perturbed initial state (not its lift:
    /// the ground is where it was). Leaves `data` at the nominal state.
    pub fn controller(
        &self,
        scenario: &WholeBodyScenario,
        kind: WholeBodyKind,
        data: &mut Data,
    ) -> Result<WholeBodyController, RunError> {
        let config = self.controller_config(scenario);
        let rest = DVector::zeros(self.model.nv);
        let q = self.q_nominal.as_slice();
        let mut controller =
            WholeBodyController::new(&self.model, data, &config, kind, q, rest.as_slice())
                .map_err(|e| controller_error(scenario, e))?;
        controller.shift_absolute_references(self.stance_displacement(data));
        Ok(controller)
    }

    /// The scenario's loop controller of kind `kind`, built as [`Self::controller`] builds
    /// its task-force controllers.
    pub fn loop_controller(
        &self,
        scenario: &WholeBodyScenario,
        kind: ControllerKind,
        data: &mut Data,
    ) -> Result<LoopController, RunError> {
        let config = self.controller_config(scenario);
        let q = self.q_nominal.as_slice();
        let mut controller = LoopController::new(&self.model, data, &config, kind, q)
            .map_err(|e| controller_error(scenario, e))?;
        let delta = self.stance_displacement(data);
        controller.shift_absolute_references(&self.model, data, self.q.as_slice(), delta);
        Ok(controller)
    }

    /// Horizontal displacement of the stance foot from the nominal to the perturbed initial
    /// state; `data` is left at the nominal state's frame placements.
    fn stance_displacement(&self, data: &mut Data) -> Vector3<f64> {
        let (model, stance) = (&self.model, self.feet[0]);
        mb::forward_kinematics_positions(model, data, self.q_nominal.as_slice());
        mb::update_frame_placements(model, data);
        let nominal_stance = data.o_m_f[stance].translation;
        let mut perturbed = Data::new(model);
        mb::forward_kinematics_positions(model, &mut perturbed, self.q.as_slice());
        mb::update_frame_placements(model, &mut perturbed);
        let mut displacement = perturbed.o_m_f[stance].translation - nominal_stance;
        displacement.z = 0.0;
        displacement
    }
}

/// A controller that cannot be built; a sampled loop unstable at every gain cap names the
/// period, the scenario key to change.
fn controller_error(scenario: &WholeBodyScenario, e: ControlError) -> RunError {
    match e {
        ControlError::UnstableSampledLoop { .. } => ControllerError::PeriodTooLong {
            dt: scenario.dt,
            source: e,
        }
        .into(),
        e => ControllerError::from(e).into(),
    }
}

fn joint_index(model: &Model, name: &str) -> Option<usize> {
    model
        .joint_id(name)
        .or_else(|| model.joint_id(&format!("{name}_joint")))
}

pub fn setup(scenario: &WholeBodyScenario) -> Result<Setup, RunError> {
    let path = &scenario.model;
    let options = LoadOptions {
        locked_joints: scenario.locked_joints.clone(),
        locked_angles: scenario.locked_angles.clone(),
        ..LoadOptions::new(Root::FreeFlyer)
    };
    let (mut model, warnings) = load_urdf_with(path, &options).map_err(ScenarioModelError::from)?;
    print_warnings(&warnings);
    let named_feet: Vec<usize> = scenario
        .feet
        .iter()
        .map(|f| {
            model
                .frame_id(f)
                .ok_or_else(|| ScenarioModelError::NoSuchFoot {
                    urdf: path.clone(),
                    foot: f.clone(),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    check_feet(&model, scenario, &named_feet).map_err(|why| ScenarioModelError::BadFeet {
        urdf: path.clone(),
        why,
    })?;
    // The contact frames: the feet themselves, or sole centres at the offset below them.
    let offset = Vector3::from(scenario.sole_offset);
    let (feet, contact_frames): (Vec<usize>, Vec<String>) = if offset == Vector3::zeros() {
        (named_feet, scenario.feet.clone())
    } else {
        let placement = saffron_multibody::spatial::Se3::new(Matrix3::identity(), offset);
        named_feet
            .iter()
            .zip(&scenario.feet)
            .map(|(&f, name)| {
                let sole = format!("{name}_sole_centre");
                (model.add_frame(&sole, f, &placement), sole)
            })
            .unzip()
    };
    let mut nominal = model.neutral();
    let posture = ("robot.initial_posture", &scenario.initial_posture);
    add_joint_angles(&model, &mut nominal, posture)?;
    place_soles_on_ground(&model, &mut nominal, feet[0]);
    let mut q = nominal.clone();
    let offsets = (
        "perturbation.joint_offsets",
        &scenario.perturbation.joint_offsets,
    );
    add_joint_angles(&model, &mut q, offsets)?;
    // Perturbed joints must not start inside the ground.
    q[2] -= lowest_frame_height(&model, &q).min(0.0);
    for axis in 0..3 {
        q[axis] += scenario.perturbation.base_offset[axis];
    }
    let mut v = DVector::zeros(model.nv);
    // The free-flyer's linear velocity is in the base frame.
    let rotation = base_rotation(&q);
    let push = rotation.inverse() * Vector3::from(scenario.perturbation.base_velocity);
    v.fixed_rows_mut::<3>(0).copy_from(&push);
    let shape_options = LinkShapeOptions {
        package_path: scenario.package_path.clone(),
        ..LinkShapeOptions::default()
    };
    let link_shapes = link_shapes_from_urdf(path, &model, &shape_options)?;
    if let Some(summary) = link_shapes.skipped_meshes_summary() {
        eprintln!("warning: {}: {summary}", path.display());
    }
    let urdf_shapes = link_shapes.shapes;
    let foot_bodies: Vec<Option<usize>> = feet.iter().map(|&f| model.frames[f].body).collect();
    let mut shapes: Vec<ContactShape> = urdf_shapes
        .into_iter()
        .filter(|s| !foot_bodies.contains(&s.body))
        .collect();
    for &f in &feet {
        let frame = &model.frames[f];
        let Some(body) = frame.body else { continue };
        let centre = frame.placement.rotation * Vector3::new(0.0, 0.0, SOLE_THICKNESS / 2.0)
            + frame.placement.translation;
        let half = Vector3::new(
            scenario.sole.length / 2.0,
            scenario.sole.width / 2.0,
            SOLE_THICKNESS / 2.0,
        );
        let mut shape = ContactShape::aligned_box(body, centre, half);
        shape.placement.rotation = frame.placement.rotation;
        shapes.push(shape);
    }
    Ok(Setup {
        model,
        contact_frames,
        q_nominal: nominal,
        q,
        v,
        shapes,
        feet,
    })
}

/// Refuses feet that cannot be distinct contacts: a frame named twice, two feet on one body, a
/// foot on the trunk's body or on no moving body at all.
fn check_feet(model: &Model, scenario: &WholeBodyScenario, feet: &[usize]) -> Result<(), String> {
    let names = &scenario.feet;
    let body_name = |body: usize| model.joints[body].name.clone();
    let trunk = match &scenario.trunk {
        Some(name) => model.frame_id(name).and_then(|f| model.frames[f].body),
        None => Some(0),
    };
    for (i, &frame) in feet.iter().enumerate() {
        if names[..i].contains(&names[i]) {
            return Err(format!("[robot] feet: '{}' is named twice", names[i]));
        }
        let Some(body) = model.frames[frame].body else {
            return Err(format!(
                "[robot] feet: '{}' is fixed to the world, not on a moving body",
                names[i]
            ));
        };
        if let Some(j) = (0..i).find(|&j| model.frames[feet[j]].body == Some(body)) {
            return Err(format!(
                "[robot] feet: '{}' and '{}' are on the same body (after joint '{}'): one contact",
                names[j],
                names[i],
                body_name(body)
            ));
        }
        if trunk == Some(body) {
            let trunk_name = scenario.trunk.as_deref().unwrap_or("the root link");
            return Err(format!(
                "[robot] feet: '{}' is on the trunk's body ({trunk_name}); a foot must move relative to the trunk",
                names[i]
            ));
        }
    }
    Ok(())
}

/// The free-flyer base's orientation in `q = [x, y, z, qx, qy, qz, qw, …]`.
pub fn base_rotation(q: &DVector<f64>) -> UnitQuaternion<f64> {
    saffron_multibody::configuration::free_flyer_rotation(q.as_slice())
}

/// Rotates the base so that the stance foot is level (its frame world-aligned) and lowers it
/// so that the lowest foot frame is at z = 0.
pub(crate) fn place_soles_on_ground(model: &Model, q: &mut DVector<f64>, stance: usize) {
    let mut data = Data::new(model);
    mb::forward_kinematics_positions(model, &mut data, q.as_slice());
    mb::update_frame_placements(model, &mut data);
    let foot: Matrix3<f64> = data.o_m_f[stance].rotation;
    let correction = UnitQuaternion::from_matrix(&foot.transpose());
    let base = correction * base_rotation(q);
    let p = correction * Vector3::new(q[0], q[1], q[2]);
    q[0] = p.x;
    q[1] = p.y;
    q[2] = p.z;
    q[3] = base.i;
    q[4] = base.j;
    q[5] = base.k;
    q[6] = base.w;
    let lowest = lowest_frame_height(model, q);
    mb::forward_kinematics_positions(model, &mut data, q.as_slice());
    mb::update_frame_placements(model, &mut data);
    let stance_z = data.o_m_f[stance].translation.z;
    q[2] -= stance_z.min(lowest);
}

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
    let foot_bodies: Vec<usize> = feet.iter().filter_map(|&f| model.frames[f].body).collect();
    let actuated = actuated_dofs(model);
    let limits = effort_limits(model);
    let mut tau_full = vec![0.0; model.nv];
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

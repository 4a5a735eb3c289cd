//! Whole-body controllers for floating-base robots standing on their feet (the paper's
//! Sec. VI outlook, made concrete): relative CoM-to-foot (RCF) in 3D, and the absolute-CoM
//! baseline of today's whole-body controllers, through the same torque-allocation QP.
//!
//! Tasks (first foot = the *stance foot* the relative tasks refer to):
//!
//! | controller | CoM | other feet | trunk | posture |
//! |---|---|---|---|---|
//! | [`WholeBodyKind::Rcf`] | CoM relative to the stance foot | position and orientation relative to the stance foot | orientation relative to the stance foot | joint angles, low weight |
//! | [`WholeBodyKind::AbsoluteCom`] | absolute CoM | absolute positions of *every* foot | orientation relative to the stance foot | joint angles, low weight |
//!
//! Both keep the contact estimate of all feet (never switched) and use
//! [`Feedback::Passive`]: the estimated allocation carries gravity, friction cones, CoP and
//! torque limits; the impedance enters as `S Jᵀ (D x̃̇ + K x̃)`. RCF's coordinates do not
//! depend on where the floating base is, so it holds its shape whether or not the feet touch
//! the ground; the absolute CoM of a falling robot runs away from its reference and drags the
//! posture with it (the paper's eqs. 53–55, in 3D). The relative positions are in world
//! axes, though: turning the whole robot turns them, `S` drops the moment `d × f` they leave
//! on the base, and their stiffness has a circulatory part (≈ `K |d|²`) in stance — see
//! [`Feedback::Passive`] and below.
//!
//! Gains are capped per task row by the free-floating task inertia at the initial state: in
//! flight a relative task moves only the light limb at its end, and a stiffness or damping that
//! is fine for the whole robot in stance would make the sampled loop unstable there. The caps'
//! level comes from the sampled closed loop itself, in flight and in stance
//! ([`SamplingDesign`], [`crate::sampled_loop`]); [`WholeBodyController::loop_design`] reports
//! the caps and the loop's spectral radii. Measurements behind this design are in
//! `docs/flight-stability.md`.

mod gains;
mod planning;
mod sampling_design;

pub use gains::{WholeBodyGains, WholeBodyKind};
pub(crate) use planning::{actuated_joint_names, trunk_frame};
pub use sampling_design::{LoopDesign, SamplingDesign};

use crate::checks::check_period;
use crate::task_force::{
    actuated_dofs, effort_limits, Allocation, AllocationSettings, ContactConstraints, ControlError,
    Feedback, TaskForceController,
};
use nalgebra::{DVector, Vector3};
use planning::{consistent_tasks, joint_impedance_gains, plan};
use saffron_multibody::{Data, Model};
use saffron_tasks::{Task, TaskError, TaskGains, TaskKind, TaskReference};
use sampling_design::row_inertias;

/// The robot's feet and contacts.
#[derive(Clone, Debug, PartialEq)]
pub struct WholeBodyConfig {
    /// Contact frames of the feet (soles); the first is the stance foot of relative tasks.
    pub feet: Vec<String>,
    /// The trunk frame (default: the root body's frame).
    pub trunk: Option<String>,
    /// Coulomb friction and the sole rectangle centred on each foot frame.
    pub contact: ContactConstraints,
    /// Control period, s (caps the gains, see the module documentation).
    pub dt: f64,
    pub gains: WholeBodyGains,
}

/// A whole-body controller with its references (the initial task values, plus a CoM offset).
pub struct WholeBodyController {
    pub kind: WholeBodyKind,
    pub(crate) controller: TaskForceController,
    pub(crate) initial: Vec<DVector<f64>>,
    pub(crate) references: Vec<TaskReference>,
    /// Desired `(stiffness, damping)` per task row, before the sampling caps.
    desired: Vec<(Vec<f64>, Vec<f64>)>,
    /// Free-floating task inertia `λ_i = 1/(J M⁻¹ Jᵀ)_ii` per task row at the initial state.
    row_inertia: Vec<Vec<f64>>,
    dt: f64,
    design: LoopDesign,
}

/// A singular task inertia on a robot with joints that move no mass (massless finger links):
/// the error names those joints. Other errors pass through.
fn name_massless_joints(model: &Model, data: &Data, error: ControlError) -> ControlError {
    let (ControlError::Task {
        source: TaskError::SingularTaskInertia,
        ..
    }
    | ControlError::Contact {
        source: TaskError::SingularTaskInertia,
        ..
    }) = error
    else {
        return error;
    };
    let m = &data.mass_matrix;
    let largest = (0..model.nv()).map(|k| m[(k, k)]).fold(0.0, f64::max);
    let joints: Vec<String> = actuated_dofs(model)
        .into_iter()
        .filter(|&k| m[(k, k)] <= 1e-9 * largest)
        .map(|k| model.joints()[model.dof_joint(k)].name.clone())
        .collect();
    if joints.is_empty() {
        error
    } else {
        ControlError::MasslessJoints { joints }
    }
}

impl WholeBodyController {
    /// Builds the controller at the initial state `(q, v)`: the references are the task
    /// values there; the gains are the desired ones under the sampling caps that
    /// [`WholeBodyGains::sampling`] chooses (see [`SamplingDesign`]).
    ///
    /// # Errors
    /// [`ControlError::BadPeriod`] unless `config.dt` is finite and positive;
    /// [`ControlError::NonFiniteGain`] for a non-finite gain ([`WholeBodyGains::check`]); the
    /// state errors of [`TaskForceController::compute`] for `data`, `q` and `v`; task errors
    /// for feet or a trunk the model does not have; [`ControlError::UnstableSampledLoop`].
    pub fn new(
        model: &Model,
        data: &mut Data,
        config: &WholeBodyConfig,
        kind: WholeBodyKind,
        q: &[f64],
        v: &[f64],
    ) -> Result<WholeBodyController, ControlError> {
        let every_foot = vec![true; config.feet.len()];
        Self::with_planned_contacts(model, data, config, kind, q, v, &every_foot)
    }

    /// [`Self::new`] with the contact estimate over the feet flagged in `planned` only (one
    /// flag per foot; none: the allocation of a free-floating robot, `w = 0`). The tasks stay
    /// those of all feet. Errors as [`Self::new`].
    pub fn with_planned_contacts(
        model: &Model,
        data: &mut Data,
        config: &WholeBodyConfig,
        kind: WholeBodyKind,
        q: &[f64],
        v: &[f64],
        planned: &[bool],
    ) -> Result<WholeBodyController, ControlError> {
        check_period(config.dt)?;
        config.gains.check()?;
        if config.feet.is_empty() {
            return Err(ControlError::NoFeet);
        }
        let plans = plan(model, config, kind).map_err(ControlError::UnknownName)?;
        let feet: Vec<&str> = config
            .feet
            .iter()
            .zip(planned.iter().chain(std::iter::repeat(&false)))
            .filter(|(_, &on)| on)
            .map(|(name, _)| name.as_str())
            .collect();
        let contacts = if feet.is_empty() {
            Vec::new()
        } else {
            vec![Task::contact_frames(model, &feet).map_err(ControlError::UnknownName)?]
        };
        let weights = plans.iter().map(|p| p.weight).collect();
        let tasks = plans
            .iter()
            .map(|p| (p.task.clone(), TaskGains::uniform(p.task.dim(), 0.0, 0.0)))
            .collect();
        let settings = AllocationSettings {
            weights,
            regularization: 1e-6,
            torque_limits: Some(effort_limits(model)),
            contact: Some(config.contact),
            feedback: config.gains.feedback,
            consistent_tasks: consistent_tasks(plans.len()).to_vec(),
            max_flight_gain: config.gains.max_flight_gain,
            saturation: config.gains.saturation,
        };
        let mut controller = TaskForceController::with_settings(
            model,
            tasks,
            contacts,
            Allocation::ContactEstimate,
            settings,
        );
        let zero: Vec<TaskReference> = plans
            .iter()
            .map(|p| TaskReference::constant(DVector::zeros(p.task.dim())))
            .collect();
        controller
            .compute(model, data, q, v, &zero)
            .map_err(|e| name_massless_joints(model, data, e))?;
        let states = controller.task_states().to_vec();
        let mut row_inertia = states
            .iter()
            .zip(&plans)
            .map(|(state, plan)| row_inertias(&state.inertia, || plan.task.describe(model)))
            .collect::<Result<Vec<_>, _>>()?;
        if config.gains.feedback == Feedback::Consistent {
            // In flight the consistent law's rows act as if up to G_max times lighter.
            for k in consistent_tasks(row_inertia.len()) {
                for lambda in &mut row_inertia[k] {
                    *lambda /= config.gains.max_flight_gain.max(1.0);
                }
            }
        }
        let initial: Vec<DVector<f64>> = states.iter().map(|s| s.x.clone()).collect();
        let references = initial
            .iter()
            .map(|x| TaskReference::constant(x.clone()))
            .collect();
        let mut plans = plans;
        if kind == WholeBodyKind::JointImpedance {
            joint_impedance_gains(&mut plans, &states, &actuated_dofs(model));
        }
        let mut controller = WholeBodyController {
            kind,
            controller,
            initial,
            references,
            desired: plans
                .into_iter()
                .map(|p| (p.stiffness, p.damping))
                .collect(),
            row_inertia,
            dt: config.dt,
            design: LoopDesign::default(),
        };
        let contact_frames = feet
            .iter()
            .filter_map(|name| model.frame_id(name))
            .collect();
        controller.design = controller.design_sampling(model, config, contact_frames, q)?;
        controller.compute(model, data, q, v, [Vector3::zeros(); 3])?;
        Ok(controller)
    }

    /// The sampling caps in force and the sampled loop's spectral radii with them.
    pub fn loop_design(&self) -> &LoopDesign {
        &self.design
    }

    /// Moves the world-frame references of the absolute tasks (CoM, feet) by `delta`: where a
    /// robot starts displaced as a whole, an absolute controller is told where its feet are, as
    /// one would set a TSID controller's contact references. Relative tasks are unaffected.
    pub fn shift_absolute_references(&mut self, delta: Vector3<f64>) {
        for (k, (task, _)) in self.controller.tasks.iter().enumerate() {
            if matches!(
                task.kind,
                TaskKind::CenterOfMass | TaskKind::FramePosition { .. }
            ) {
                for (row, &axis) in task.axes.iter().enumerate() {
                    self.initial[k][row] += delta[axis];
                    self.references[k].x[row] += delta[axis];
                }
            }
        }
    }

    /// One control cycle; `com_offset` (with its first two derivatives) shifts the CoM
    /// reference from its initial value. Returns the actuated joint torques.
    ///
    /// # Errors
    /// Those of [`TaskForceController::compute`]: wrong sizes of `q`, `v` or `data`, a
    /// non-finite state or offset, non-finite gains, and the cycle's own.
    pub fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
        com_offset: [Vector3<f64>; 3],
    ) -> Result<&DVector<f64>, ControlError> {
        let com = &mut self.references[0];
        let [offset, rate, acceleration] = com_offset;
        com.x.copy_from(&self.initial[0]);
        com.x += offset;
        com.xdot.copy_from(&rate);
        com.xddot.copy_from(&acceleration);
        self.controller.compute(model, data, q, v, &self.references)
    }
}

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
//! Gains are capped per task row by the free-floating task inertia `λ_i = 1/(J M⁻¹ Jᵀ)_ii` at
//! the initial state, `K_i ≤ λ_i (stiffness_cap/dt)²` and `D_i ≤ damping_cap · λ_i/dt`: in
//! flight a relative task moves only the light limb at its end, and a stiffness or damping
//! that is fine for the whole robot in stance would make the sampled loop unstable there.
//! One row `λ ẍ = −K x − D ẋ` under a force held over the step and a semi-implicit step is
//! stable for `a + 2b < 4`, `b < 2`, with `a = K dt²/λ` and `b = D dt/λ`; the defaults
//! (`stiffness_cap` 0.6, `damping_cap` 1) give `a + 2b ≤ 2.36`.
//!
//! The caps bind hardest on the orientations relative to the stance sole, whose free-floating
//! inertia is the foot's: on the biped the trunk's pitch stiffness is capped to 553 N·m/rad at
//! `stiffness_cap` 0.3 (2000 asked). The trunk is then held mostly by the posture task, and
//! with a stiff CoM (`com_stiffness` 20000) the CoM's circulatory stiffness and the joint
//! damping made a ≈ 1 Hz trunk pitch flutter that grew until the robot fell — measured the
//! same on ideal rigid sole contacts and at control periods of 1, 0.5 and 0.25 ms, so neither
//! rapier nor sampling: the damping destabilization of a circulatory system (Ziegler's
//! follower-force pendulum); more posture damping made it grow faster. At 0.6 the trunk keeps
//! its 2000 N·m/rad in pitch and the flutter is gone up to `com_stiffness` 20000 with the
//! default posture damping (40000 needs `posture_damping` 10).

use crate::task_force::{
    actuated_dofs, effort_limits, Allocation, AllocationSettings, ContactConstraints, ControlError,
    Feedback, TaskForceController,
};
use nalgebra::{DVector, Vector3};
use saffron_multibody::{Data, Model};
use saffron_tasks::{Task, TaskError, TaskGains, TaskKind, TaskReference};

/// Which whole-body controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WholeBodyKind {
    /// Relative CoM-to-foot: every task relative to the stance foot.
    Rcf,
    /// Absolute CoM and absolute feet (TSID-style), same contact estimate and QP.
    AbsoluteCom,
}

impl WholeBodyKind {
    pub fn parse(name: &str) -> Option<WholeBodyKind> {
        match name {
            "rcf" => Some(WholeBodyKind::Rcf),
            "absolute-com" => Some(WholeBodyKind::AbsoluteCom),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            WholeBodyKind::Rcf => "rcf",
            WholeBodyKind::AbsoluteCom => "absolute-com",
        }
    }
}

/// Desired impedances (before the sampling caps) and task weights.
#[derive(Clone, Debug, PartialEq)]
pub struct WholeBodyGains {
    /// CoM stiffness, N/m (relative or absolute).
    pub com_stiffness: f64,
    /// CoM damping, N·s/m, horizontal and vertical.
    pub com_damping: [f64; 2],
    /// Foot position stiffness (N/m) and damping (N·s/m).
    pub foot_stiffness: f64,
    pub foot_damping: f64,
    /// Orientation stiffness (N·m/rad) and damping (N·m·s/rad), trunk and feet.
    pub orientation_stiffness: f64,
    pub orientation_damping: f64,
    /// Joint posture stiffness (N·m/rad) and damping (N·m·s/rad), the same on every joint
    /// before the caps.
    pub posture_stiffness: f64,
    pub posture_damping: f64,
    /// Weight of the posture task in the allocation (the others weigh 1).
    pub posture_weight: f64,
    /// Damping cap `D_i ≤ damping_cap · λ_i / dt` per task row (1: the limit of one row is
    /// `2 λ/dt`). Robots with chains of very light links, whose rows couple strongly (the G1's
    /// fingers on its wrists), need less: at 1 the G1's hand chatters, at 0.3 it does not.
    pub damping_cap: f64,
    /// Stiffness cap `K_i ≤ λ_i (stiffness_cap / dt)²` per task row: the row's natural
    /// frequency times `dt` (see the module documentation for the stability bound).
    pub stiffness_cap: f64,
}

impl Default for WholeBodyGains {
    fn default() -> Self {
        WholeBodyGains {
            com_stiffness: 5000.0,
            com_damping: [800.0, 2000.0],
            foot_stiffness: 20000.0,
            foot_damping: 400.0,
            orientation_stiffness: 2000.0,
            orientation_damping: 100.0,
            posture_stiffness: 200.0,
            posture_damping: 20.0,
            posture_weight: 1e-2,
            damping_cap: 1.0,
            stiffness_cap: 0.6,
        }
    }
}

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
    pub controller: TaskForceController,
    initial: Vec<DVector<f64>>,
    references: Vec<TaskReference>,
}

/// One task with its desired gains per row.
struct Planned {
    task: Task,
    stiffness: Vec<f64>,
    damping: Vec<f64>,
    weight: f64,
}

fn planned(task: Task, stiffness: f64, damping: &[f64], weight: f64) -> Planned {
    let n = task.dim();
    let damping = (0..n).map(|i| damping[i.min(damping.len() - 1)]).collect();
    Planned {
        task,
        stiffness: vec![stiffness; n],
        damping,
        weight,
    }
}

/// `[horizontal, horizontal, vertical]` damping of a 3D CoM task.
fn com_damping(gains: &WholeBodyGains) -> [f64; 3] {
    [
        gains.com_damping[0],
        gains.com_damping[0],
        gains.com_damping[1],
    ]
}

/// The trunk frame of `config`: the named one, or the root body's frame.
pub(crate) fn trunk_frame(model: &Model, config: &WholeBodyConfig) -> Result<String, TaskError> {
    match &config.trunk {
        Some(name) => Ok(name.clone()),
        None => model
            .frames
            .iter()
            .find(|f| f.body == Some(0))
            .map(|f| f.name.clone())
            .ok_or_else(|| TaskError::UnknownFrame("root body".into())),
    }
}

/// Names of the actuated joints, in DoF order: the joints of a posture task over the robot.
pub(crate) fn actuated_joint_names(model: &Model) -> Vec<&str> {
    let actuated = actuated_dofs(model);
    model
        .joints
        .iter()
        .filter(|j| actuated.contains(&j.idx_v))
        .map(|j| j.name.as_str())
        .collect()
}

fn plan(
    model: &Model,
    config: &WholeBodyConfig,
    kind: WholeBodyKind,
) -> Result<Vec<Planned>, TaskError> {
    let g = &config.gains;
    let stance = config.feet[0].as_str();
    let trunk = trunk_frame(model, config)?;
    let xyz = [0, 1, 2];
    let mut tasks = Vec::new();
    match kind {
        WholeBodyKind::Rcf => {
            let com = Task::relative_com_to_frame(model, stance, &xyz)?;
            tasks.push(planned(com, g.com_stiffness, &com_damping(g), 1.0));
            for foot in &config.feet[1..] {
                let position = Task::relative_frame_position(model, foot, stance, &xyz)?;
                tasks.push(planned(position, g.foot_stiffness, &[g.foot_damping], 1.0));
            }
        }
        WholeBodyKind::AbsoluteCom => {
            let com = Task::center_of_mass(&xyz)?;
            tasks.push(planned(com, g.com_stiffness, &com_damping(g), 1.0));
            for foot in &config.feet {
                let position = Task::frame_position(model, foot, &xyz)?;
                tasks.push(planned(position, g.foot_stiffness, &[g.foot_damping], 1.0));
            }
        }
    }
    for foot in &config.feet[1..] {
        let orientation = Task::relative_orientation(model, foot, stance)?;
        tasks.push(planned(
            orientation,
            g.orientation_stiffness,
            &[g.orientation_damping],
            1.0,
        ));
    }
    let trunk = Task::relative_orientation(model, &trunk, stance)?;
    tasks.push(planned(
        trunk,
        g.orientation_stiffness,
        &[g.orientation_damping],
        1.0,
    ));
    let posture = Task::joint_posture(model, &actuated_joint_names(model))?;
    tasks.push(planned(
        posture,
        g.posture_stiffness,
        &[g.posture_damping],
        g.posture_weight,
    ));
    Ok(tasks)
}

impl WholeBodyController {
    /// Builds the controller at the initial state `(q, v)`: the references are the task
    /// values there, the gains are capped by the task inertias there.
    pub fn new(
        model: &Model,
        data: &mut Data,
        config: &WholeBodyConfig,
        kind: WholeBodyKind,
        q: &[f64],
        v: &[f64],
    ) -> Result<WholeBodyController, ControlError> {
        if config.feet.is_empty() {
            return Err(ControlError::Task {
                index: 0,
                source: TaskError::UnknownFrame("(no feet given)".into()),
            });
        }
        let plans =
            plan(model, config, kind).map_err(|source| ControlError::Task { index: 0, source })?;
        let feet: Vec<&str> = config.feet.iter().map(String::as_str).collect();
        let contacts = vec![Task::contact_frames(model, &feet)
            .map_err(|source| ControlError::Contact { index: 0, source })?];
        let weights = plans.iter().map(|p| p.weight).collect();
        let tasks = plans
            .iter()
            .map(|p| {
                let n = p.task.dim();
                let gains = TaskGains::uniform(n, 0.0, 0.0);
                (p.task.clone(), gains)
            })
            .collect();
        let settings = AllocationSettings {
            weights,
            regularization: 1e-6,
            torque_limits: Some(effort_limits(model)),
            contact: Some(config.contact),
            feedback: Feedback::Passive,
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
        controller.compute(model, data, q, v, &zero)?;
        let dt = config.dt;
        let frequency = config.gains.stiffness_cap / dt;
        let states = controller.task_states().to_vec();
        for ((plan, (_, gains)), state) in plans.iter().zip(&mut controller.tasks).zip(&states) {
            let mut inverse_inertia = state.inertia.clone();
            if !saffron_tasks::mptc::invert_spd_in_place(&mut inverse_inertia) {
                return Err(ControlError::Task {
                    index: 0,
                    source: TaskError::SingularTaskInertia,
                });
            }
            for i in 0..plan.task.dim() {
                let lambda = 1.0 / inverse_inertia[(i, i)];
                let stiffness = plan.stiffness[i].min(lambda * frequency * frequency);
                gains.stiffness[i] = stiffness;
                gains.damping[i] = plan.damping[i].min(config.gains.damping_cap * lambda / dt);
            }
        }
        let initial: Vec<DVector<f64>> = states.iter().map(|s| s.x.clone()).collect();
        let references = initial
            .iter()
            .map(|x| TaskReference::constant(x.clone()))
            .collect();
        Ok(WholeBodyController {
            kind,
            controller,
            initial,
            references,
        })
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

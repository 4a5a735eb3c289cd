//! The tasks of each whole-body controller, with their desired gains and weights, before the
//! sampling caps.

use super::{WholeBodyConfig, WholeBodyGains, WholeBodyKind};
use crate::task_force::{actuated_dofs, Feedback};
use saffron_multibody::Model;
use saffron_tasks::{Task, TaskError, TaskState};

/// One task with its desired gains per row.
pub(super) struct Planned {
    pub(super) task: Task,
    pub(super) stiffness: Vec<f64>,
    pub(super) damping: Vec<f64>,
    pub(super) weight: f64,
}

pub(super) fn planned(task: Task, stiffness: f64, damping: &[f64], weight: f64) -> Planned {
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
pub(super) fn com_damping(gains: &WholeBodyGains) -> [f64; 3] {
    [
        gains.com_damping[0],
        gains.com_damping[0],
        gains.com_damping[1],
    ]
}

/// The tasks [`Feedback::Consistent`] applies to among the `n` tasks [`plan`] makes: the CoM
/// (first) and the trunk orientation (before the posture, which is last).
pub(super) fn consistent_tasks(n: usize) -> [usize; 2] {
    [0, n - 2]
}

/// Moves every task's impedance onto the joints: the posture task (last) gets
/// `K_q,ii += Σ_k Σ_r K_k,r J_k[r, i]²` (and the damping likewise) over the other tasks, whose
/// gains become zero ([`WholeBodyKind::JointImpedance`]).
pub(super) fn joint_impedance_gains(
    plans: &mut [Planned],
    states: &[TaskState],
    actuated: &[usize],
) {
    let Some((posture, others)) = plans.split_last_mut() else {
        return;
    };
    for (plan, state) in others.iter_mut().zip(states) {
        for r in 0..plan.task.dim() {
            for (i, &dof) in actuated.iter().enumerate() {
                let j2 = state.jacobian[(r, dof)].powi(2);
                posture.stiffness[i] += plan.stiffness[r] * j2;
                posture.damping[i] += plan.damping[r] * j2;
            }
        }
        plan.stiffness.fill(0.0);
        plan.damping.fill(0.0);
    }
}

/// The trunk frame of `config`: the named one, or the root body's frame.
pub(crate) fn trunk_frame(model: &Model, config: &WholeBodyConfig) -> Result<String, TaskError> {
    match &config.trunk {
        Some(name) => Ok(name.clone()),
        None => model
            .frames()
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
        .joints()
        .iter()
        .filter(|j| actuated.contains(&j.idx_v))
        .map(|j| j.name.as_str())
        .collect()
}

pub(super) fn plan(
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
        WholeBodyKind::Rcf | WholeBodyKind::JointImpedance => {
            // The consistent feedback needs coordinates of the joints alone: the CoM in the
            // stance sole's axes (world axes turn with the whole robot).
            let com = if kind == WholeBodyKind::Rcf && g.feedback == Feedback::Consistent {
                Task::relative_com_in_frame(model, stance, &xyz)?
            } else {
                Task::relative_com_to_frame(model, stance, &xyz)?
            };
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

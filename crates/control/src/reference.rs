//! A whole-body controller in a user's own loop: build it from a model and a description of
//! the robot, set each task's reference every cycle, compute the torques.
//!
//! ```text
//! let config = WholeBodyConfig::standing(&["left_sole", "right_sole"], (0.20, 0.12));
//! let mut c = WholeBodyController::new(&model, &mut data, &config, WholeBodyKind::Rcf, &q0, &v0)?;
//! loop {
//!     c.set_reference(WholeBodyTask::Com, &x, &xdot, &xddot)?;   // any task, any cycle
//!     let tau = c.compute_references(&model, &mut data, &q, &v)?;
//!     let status = c.cycle_status();                          // allocation path, QP status
//! }
//! ```
//!
//! Reference values are the tasks' own coordinates (see [`WholeBodyTask`]); every task keeps
//! the value at the state the controller was built from until it is set. Setting a reference
//! and computing a cycle allocate nothing.

use crate::task_force::{actuated_dofs, ContactConstraints, TaskForceController};
use crate::whole_body::{WholeBodyConfig, WholeBodyController, WholeBodyGains, WholeBodyKind};
use crate::ControlError;
use nalgebra::DVector;
use saffron_multibody::{Data, Model};
use saffron_qp::QpStatus;
use thiserror::Error;

/// A task of a whole-body controller that takes a reference, and its coordinates (world
/// axes unless said otherwise). Foot `i` is `config.feet[i]`; foot 0 is the stance foot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WholeBodyTask {
    /// The CoM, 3 values: relative to the stance foot (`p_com − p_stance`) for
    /// [`WholeBodyKind::Rcf`] and [`WholeBodyKind::JointImpedance`], absolute for
    /// [`WholeBodyKind::AbsoluteCom`].
    Com,
    /// Foot `i`'s position, 3 values: relative to the stance foot (`p_i − p_stance`, `i ≥ 1`)
    /// for the relative controllers, absolute (every foot) for [`WholeBodyKind::AbsoluteCom`].
    FootPosition(usize),
    /// Foot `i`'s orientation relative to the stance foot (`i ≥ 1`), the rotation vector
    /// `log(R_stanceᵀ R_i)` in the stance foot's axes, 3 values.
    FootOrientation(usize),
    /// The trunk's orientation relative to the stance foot, the rotation vector
    /// `log(R_stanceᵀ R_trunk)` in the stance foot's axes, 3 values.
    Trunk,
    /// The actuated joints' positions, one value per actuated one-DoF joint in DoF order.
    Posture,
}

/// Why a reference cannot be set.
#[derive(Debug, Error, PartialEq)]
pub enum ReferenceError {
    #[error("{kind} controller has no {task} task ({feet} feet; foot 0 is the stance foot)")]
    NoSuchTask {
        kind: &'static str,
        task: String,
        feet: usize,
    },
    #[error("{what} of the {task} reference: expected {expected} values, got {got}")]
    WrongLength {
        task: String,
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("{what} of the {task} reference: entry {index} is not finite")]
    NonFinite {
        task: String,
        what: &'static str,
        index: usize,
    },
}

impl WholeBodyTask {
    /// A short name: `com`, `foot_position[1]`, `foot_orientation[1]`, `trunk`, `posture`.
    pub fn name(self) -> String {
        match self {
            WholeBodyTask::Com => "com".into(),
            WholeBodyTask::FootPosition(i) => format!("foot_position[{i}]"),
            WholeBodyTask::FootOrientation(i) => format!("foot_orientation[{i}]"),
            WholeBodyTask::Trunk => "trunk".into(),
            WholeBodyTask::Posture => "posture".into(),
        }
    }
}

/// What one cycle of [`WholeBodyController::compute_references`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleStatus {
    /// How the allocation QP was solved (closed form, clarabel, or failed).
    pub qp: QpStatus,
    /// The Lyapunov-like task error `Σ_k ‖x_ref,k − x_k‖` over every task, at the cycle's state.
    pub total_error: f64,
}

impl WholeBodyConfig {
    /// A configuration with the default gains, friction 0.8, the root body as the trunk and a
    /// 1 ms control period: `feet` are the contact frames (the first is the stance foot), each
    /// with a sole rectangle of `(length, width)` centred on it in its x and y axes.
    pub fn standing(feet: &[&str], sole: (f64, f64)) -> WholeBodyConfig {
        WholeBodyConfig {
            feet: feet.iter().map(|f| f.to_string()).collect(),
            trunk: None,
            contact: ContactConstraints {
                friction: 0.8,
                half_length: sole.0 / 2.0,
                half_width: sole.1 / 2.0,
            },
            dt: 1e-3,
            gains: WholeBodyGains::default(),
        }
    }
}

impl WholeBodyController {
    /// Number of feet the controller was built with (from its task layout).
    pub fn feet(&self) -> usize {
        let tasks = self.controller.tasks.len();
        match self.kind {
            // com, feet − 1 positions, feet − 1 orientations, trunk, posture.
            WholeBodyKind::Rcf | WholeBodyKind::JointImpedance => (tasks - 1) / 2,
            // com, every foot's position, feet − 1 orientations, trunk, posture.
            WholeBodyKind::AbsoluteCom => (tasks - 2) / 2,
        }
    }

    /// Index of `task` in the controller's tasks, or why it has none.
    pub fn task_index(&self, task: WholeBodyTask) -> Result<usize, ReferenceError> {
        let (feet, tasks) = (self.feet(), self.controller.tasks.len());
        let absolute = self.kind == WholeBodyKind::AbsoluteCom;
        let index = match task {
            WholeBodyTask::Com => Some(0),
            WholeBodyTask::FootPosition(i) if absolute && i < feet => Some(1 + i),
            WholeBodyTask::FootPosition(i) if !absolute && (1..feet).contains(&i) => Some(i),
            WholeBodyTask::FootOrientation(i) if (1..feet).contains(&i) => {
                Some(if absolute { feet + i } else { feet - 1 + i })
            }
            WholeBodyTask::Trunk => Some(tasks - 2),
            WholeBodyTask::Posture => Some(tasks - 1),
            _ => None,
        };
        index.ok_or_else(|| ReferenceError::NoSuchTask {
            kind: self.kind.name(),
            task: task.name(),
            feet,
        })
    }

    /// Number of reference values of `task`.
    pub fn task_dim(&self, task: WholeBodyTask) -> Result<usize, ReferenceError> {
        let k = self.task_index(task)?;
        Ok(self.controller.tasks[k].0.dim())
    }

    /// Sets `task`'s reference position, velocity and acceleration for the next cycles of
    /// [`Self::compute_references`] (see [`WholeBodyTask`] for the coordinates). Each slice
    /// holds [`Self::task_dim`] finite values. Allocates nothing (except to build an error).
    pub fn set_reference(
        &mut self,
        task: WholeBodyTask,
        position: &[f64],
        velocity: &[f64],
        acceleration: &[f64],
    ) -> Result<(), ReferenceError> {
        let k = self.task_index(task)?;
        let n = self.controller.tasks[k].0.dim();
        let parts = [
            ("position", position),
            ("velocity", velocity),
            ("acceleration", acceleration),
        ];
        for (what, values) in parts {
            if values.len() != n {
                return Err(ReferenceError::WrongLength {
                    task: task.name(),
                    what,
                    expected: n,
                    got: values.len(),
                });
            }
            if let Some(index) = values.iter().position(|x| !x.is_finite()) {
                return Err(ReferenceError::NonFinite {
                    task: task.name(),
                    what,
                    index,
                });
            }
        }
        let reference = &mut self.references[k];
        reference.x.as_mut_slice().copy_from_slice(position);
        reference.xdot.as_mut_slice().copy_from_slice(velocity);
        reference.xddot.as_mut_slice().copy_from_slice(acceleration);
        Ok(())
    }

    /// The reference position of `task` now in force.
    pub fn reference(&self, task: WholeBodyTask) -> Result<&DVector<f64>, ReferenceError> {
        Ok(&self.references[self.task_index(task)?].x)
    }

    /// `task`'s value at the state the controller was built from (its reference until set).
    pub fn initial_value(&self, task: WholeBodyTask) -> Result<&DVector<f64>, ReferenceError> {
        Ok(&self.initial[self.task_index(task)?])
    }

    /// Every task's reference back to its value at the state the controller was built from,
    /// at rest (zero velocity and acceleration).
    pub fn reset_references(&mut self) {
        for (reference, initial) in self.references.iter_mut().zip(&self.initial) {
            reference.x.copy_from(initial);
            reference.xdot.fill(0.0);
            reference.xddot.fill(0.0);
        }
    }

    /// One control cycle at `(q, v)` with the references as set by [`Self::set_reference`]:
    /// returns the actuated joint torques, one per actuated DoF in DoF order
    /// ([`Self::actuated_dofs`]). Allocates nothing.
    pub fn compute_references(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
    ) -> Result<&DVector<f64>, ControlError> {
        self.controller.compute(model, data, q, v, &self.references)
    }

    /// The DoFs the torques of [`Self::compute_references`] drive, in their order.
    pub fn actuated_dofs(&self) -> &[usize] {
        &self.controller.actuated
    }

    /// The task-force controller underneath: its tasks, gains and last cycle's states
    /// (read-only; the references and gains change through this controller's methods).
    pub fn task_force(&self) -> &TaskForceController {
        &self.controller
    }

    /// How the last cycle's allocation was solved.
    pub fn status(&self) -> &QpStatus {
        self.controller.status()
    }

    /// `task`'s error `x_ref − x` at the last cycle's state, written into `out` (3 values, or
    /// one per actuated joint for the posture). Allocates nothing.
    pub fn task_error(&self, task: WholeBodyTask, out: &mut [f64]) -> Result<(), ReferenceError> {
        let k = self.task_index(task)?;
        let state = &self.controller.task_states()[k];
        let reference = &self.references[k];
        if out.len() != state.x.len() {
            return Err(ReferenceError::WrongLength {
                task: task.name(),
                what: "error buffer",
                expected: state.x.len(),
                got: out.len(),
            });
        }
        for (r, e) in out.iter_mut().enumerate() {
            *e = reference.x[r] - state.x[r];
        }
        Ok(())
    }

    /// The last cycle's allocation status and total task error. Allocates nothing.
    pub fn cycle_status(&self) -> CycleStatus {
        let total_error = self
            .controller
            .task_states()
            .iter()
            .zip(&self.references)
            .map(|(state, reference)| {
                let squares = reference.x.iter().zip(state.x.iter());
                squares.map(|(r, x)| (r - x).powi(2)).sum::<f64>().sqrt()
            })
            .sum();
        CycleStatus {
            qp: *self.controller.status(),
            total_error,
        }
    }
}

/// Every task a controller of `kind` with `feet` feet takes a reference for, in task order.
pub fn whole_body_tasks(kind: WholeBodyKind, feet: usize) -> Vec<WholeBodyTask> {
    let mut tasks = vec![WholeBodyTask::Com];
    match kind {
        WholeBodyKind::AbsoluteCom => tasks.extend((0..feet).map(WholeBodyTask::FootPosition)),
        _ => tasks.extend((1..feet).map(WholeBodyTask::FootPosition)),
    }
    tasks.extend((1..feet).map(WholeBodyTask::FootOrientation));
    tasks.extend([WholeBodyTask::Trunk, WholeBodyTask::Posture]);
    tasks
}

/// Number of actuated DoFs of `model` (the length of the torques and of the posture task).
pub fn actuated_count(model: &Model) -> usize {
    actuated_dofs(model).len()
}

//! A controller that sets estimated task forces to desired task forces.
//!
//! With actuated joint torques `τ_j` entering as `Sᵀ τ_j` and contact wrenches `w` as `J_cᵀ w`,
//! the actual task force of task `k` is `f_k = T_k (Sᵀ τ_j + J_cᵀ w)` (eqs. 15, 10). The contact
//! wrench is not known when the torque is chosen, so it is either
//! - **estimated** ([`Allocation::ContactEstimate`]): the planned contacts are assumed not to
//!   accelerate (eq. 13 generalized, `J_c v̇ + J̇_c v = 0`), which gives
//!   `w_est = T_c h − Λ_c J̇_c v − T_c Sᵀ τ_j`, affine in `τ_j` (for SAFF, eq. 13:
//!   `w_2,est = m_2 g − τ_j` with z up); or
//! - **commanded** ([`Allocation::PseudoControl`]): `w` is an input like `τ_j` — the paper's
//!   "thruster in the foot" of Sec. V-B (eqs. 43–45) — and only `τ_j` is applied.
//!
//! Either way the estimated task forces are affine in the inputs `u`, `f_est = A u + c`, and the
//! controller solves `A u = f_des − c` (in the least-squares sense when tasks and inputs do not
//! match in number).
//!
//! How the impedance part `D x̃̇ + K x̃` of eq. (16) reaches the joints is a [`Feedback`]: through
//! the estimate like the rest of `f_des` (the paper's controllers), or passively as joint
//! torques `Sᵀ`-part of `Jᵀ (D x̃̇ + K x̃)` next to an estimated gravity allocation (what whole-body
//! RCF on an articulated robot needs; see [`Feedback::Passive`]).

mod allocation_rows;

pub use crate::contact_wrench::ContactConstraints;
pub use crate::error::ControlError;

use crate::checks::{check_finite_inputs, check_sizes, check_task_gains};
use crate::consistent_feedback::ConsistentFeedback;
use crate::contact_wrench::LINEAR_ROWS;
use crate::saturation::{add_saturated, serial_chains, Saturation};
use allocation_rows::{contact_blocks, contact_frame_count, ActuatedDofs, ContactBlock};
use nalgebra::{DMatrix, DVector};
use saffron_multibody::compute_all_terms;
use saffron_multibody::{Data, JointKind, Model};
use saffron_qp::{Allocator, QpData, QpSettings, QpShape, QpStatus};
use saffron_tasks::mptc::{
    desired_task_force, feedback_task_force, feedforward_task_force, lyapunov, transpose_into,
    update_task_dynamics,
};
use saffron_tasks::{Task, TaskGains, TaskReference, TaskState};
use std::time::Instant;

/// How contact wrenches enter the estimated task forces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Allocation {
    /// Contact wrenches estimated from the planned contacts' zero-acceleration assumption.
    ContactEstimate,
    /// Contact wrenches treated as commanded pseudo-inputs (Sec. V-B).
    PseudoControl,
}

/// Wall-clock time of the last cycle's phases, ns: the multibody pass ([`compute_all_terms`]),
/// the tasks and contacts (kinematics, task inertia, desired forces, allocation rows, feedback)
/// and the allocation QP.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CycleTimings {
    pub dynamics_ns: f64,
    pub tasks_ns: f64,
    pub qp_ns: f64,
}

/// How the impedance part `D x̃̇ + K x̃` of the desired task forces (eq. 16) is applied.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Feedback {
    /// Through the allocation, as part of `f_des` (eqs. 37, 44, 57): exact task dynamics
    /// (eq. 18 with zero right side) while the contact estimate holds. When it does not — in
    /// flight — the applied task force is `G (f_des − c)` with `G = T Sᵀ (A)⁺`; on SAFF
    /// `G = m/m₂ > 0` (eq. 64), but on an articulated robot `G` can have negative eigenvalues
    /// (a revolute ankle moves the sole opposite to the body), turning the feedback positive.
    #[default]
    TaskForce,
    /// Joint torques `τ_fb = S Σ_k J_kᵀ (D_k x̃̇_k + K_k x̃_k)` added to an allocation of the
    /// feedforward task forces `T τ_g + Λ ẍ_ref` evaluated at `v = 0`. For tasks whose
    /// coordinates are functions of the joints alone (joint posture, relative orientation)
    /// `S Jᵀ = Jᵀ` and this feedback is passive in every contact state: with the stiffness
    /// potential, the robot's internal energy can only decrease through `D` — in stance, in
    /// flight and at impact. Relative *positions* (CoM-to-sole, sole-to-sole) are in world
    /// axes: independent of where the base is, not of how the whole robot is turned, so `S`
    /// drops the moment `d × f` their force leaves on the base. Their stiffness is then not
    /// the gradient of a joint-space potential: in stance it has a circulatory part
    /// (≈ `K |d|²`), and joint damping can destabilize a slow mode (measured on the biped: a
    /// ≈ 1 Hz trunk pitch flutter with `K_com` = 20000 N/m and posture damping 20, whatever
    /// the control period). The estimated allocation carries gravity (a configuration-dependent,
    /// bounded torque in flight, whose effect is the paper's offset `m₂ g / k_R` of eq. 64).
    /// The QP constrains its own share; the sum is clipped to the torque limits.
    Passive,
    /// As [`Feedback::Passive`], but the tasks listed in
    /// [`AllocationSettings::consistent_tasks`] get their impedance through the planned
    /// contacts' dynamics, `S J_pᵀ Φ_s⁻¹ Λ_p⁻¹ (D x̃̇ + K x̃)`: exact task error dynamics
    /// (eq. 18) while the contacts hold, eq. (57) on SAFF, and a positive gain in flight for
    /// coordinates of the joints alone ([`crate::consistent_feedback`]).
    Consistent,
}

/// DoFs driven by joint torques: every joint but a free-flyer root and joints whose URDF effort
/// limit is zero (SAFF's trunk rides a passive prismatic root).
pub fn actuated_dofs(model: &Model) -> Vec<usize> {
    model
        .joints()
        .iter()
        .filter(|j| j.kind != JointKind::FreeFlyer && j.limits.effort > 0.0)
        .flat_map(|j| j.idx_v..j.idx_v + j.nv())
        .collect()
}

/// Tasks with gains, planned contacts, and every buffer of one control cycle.
pub struct TaskForceController {
    pub(crate) tasks: Vec<(Task, TaskGains)>,
    pub(crate) contacts: Vec<Task>,
    pub allocation: Allocation,
    /// The DoFs driven by joint torques, in the order of the torques.
    pub(crate) actuated: ActuatedDofs,
    task_states: Vec<TaskState>,
    contact_states: Vec<TaskState>,
    /// `f_est = A u + c`: the allocation matrix (stored transposed, one contiguous column per
    /// task row), offset and desired forces, stacked over tasks.
    a_t: DMatrix<f64>,
    /// `(T_c Sᵀ)ᵀ`, the planned contacts' pseudo-inverse on the inputs (nu × contact rows).
    contact_b_t: DMatrix<f64>,
    c: DVector<f64>,
    /// The planned contacts' `T_c h − Λ_c J̇_c v`, stacked (nc).
    contact_nonlinear: DVector<f64>,
    desired: DVector<f64>,
    desired_k: Vec<DVector<f64>>,
    /// The torque-allocation QP (closed form when feasible, clarabel otherwise) and its data.
    qp: Allocator,
    qp_data: QpData,
    status: QpStatus,
    settings: AllocationSettings,
    /// `T_k J_cᵀ` of every task row (nc × m, one contiguous column per row).
    coupling: DMatrix<f64>,
    /// The planned contacts' rows grouped by the DoFs where `J_c` can be non-zero.
    contact_blocks: Vec<ContactBlock>,
    /// Inputs `u = [τ_j; w]` and the commanded joint torques `τ_j` (the first part of `u`).
    u: DVector<f64>,
    torques: DVector<f64>,
    /// Passive feedback: `τ_fb` (actuated DoFs), one task's `D x̃̇ + K x̃`, `Jᵀ` of it (nv), and
    /// the zero velocity at which the feedforward is evaluated.
    feedback_torque: DVector<f64>,
    /// The serial chain of each actuated DoF, and one feedback scale per chain (scratch), for
    /// [`Saturation::PerChain`].
    chain_of: Vec<usize>,
    chain_scale: Vec<f64>,
    feedback_k: Vec<DVector<f64>>,
    generalized: DVector<f64>,
    zero_velocity: Vec<f64>,
    /// [`Feedback::Consistent`]: the chosen tasks and their buffers.
    consistent: ConsistentFeedback,
    timings: CycleTimings,
}

/// Weights, regularization and inequality constraints of the allocation.
///
/// The allocation minimizes `Σ_k weight_k ‖f_k,des − f_k,est(u)‖² + ε ‖u‖²` over the inputs;
/// with the defaults (unit weights, `ε = 0`, no constraints) and as many task rows as inputs
/// this is the exact solution of `f_est = f_des`, as the paper's controllers need.
#[derive(Clone, Debug, PartialEq)]
pub struct AllocationSettings {
    /// Weight of each task's squared task-force error, one per task.
    pub weights: Vec<f64>,
    /// Regularization `ε` on the inputs (makes redundant allocations unique).
    pub regularization: f64,
    /// `|τ_j| ≤ limit` per actuated DoF (e.g. the URDF efforts).
    pub torque_limits: Option<DVector<f64>>,
    /// Friction cones and centre-of-pressure rectangles on the estimated contact wrenches.
    pub contact: Option<ContactConstraints>,
    /// How the task impedance reaches the joints.
    pub feedback: Feedback,
    /// The tasks (indices) whose impedance [`Feedback::Consistent`] applies through the
    /// planned contacts' dynamics; ignored by the other feedbacks.
    pub consistent_tasks: Vec<usize>,
    /// The bound `G_max` on the consistent feedback's flight gain (infinite: the unblended
    /// law; see [`crate::consistent_feedback`]).
    pub max_flight_gain: f64,
    /// How the passive feedback meets the torque limits.
    pub saturation: Saturation,
}

impl AllocationSettings {
    pub fn exact(tasks: usize) -> Self {
        AllocationSettings {
            weights: vec![1.0; tasks],
            regularization: 0.0,
            torque_limits: None,
            contact: None,
            feedback: Feedback::TaskForce,
            consistent_tasks: Vec::new(),
            max_flight_gain: f64::INFINITY,
            saturation: Saturation::PerJoint,
        }
    }
}

/// The torque limits of the actuated DoFs from the URDF efforts.
pub fn effort_limits(model: &Model) -> DVector<f64> {
    let actuated = actuated_dofs(model);
    DVector::from_iterator(
        actuated.len(),
        actuated
            .iter()
            .map(|&k| model.joints()[model.dof_joint(k)].limits.effort),
    )
}

impl TaskForceController {
    /// Tasks and planned contacts with the exact allocation ([`AllocationSettings::exact`]).
    /// Give all planned contacts as one stacked task ([`Task::contact_frames`]) so that their
    /// wrenches are estimated jointly.
    pub fn new(
        model: &Model,
        tasks: Vec<(Task, TaskGains)>,
        contacts: Vec<Task>,
        allocation: Allocation,
    ) -> Self {
        let settings = AllocationSettings::exact(tasks.len());
        Self::with_settings(model, tasks, contacts, allocation, settings)
    }

    /// Tasks, planned contacts and allocation settings.
    pub fn with_settings(
        model: &Model,
        tasks: Vec<(Task, TaskGains)>,
        contacts: Vec<Task>,
        allocation: Allocation,
        settings: AllocationSettings,
    ) -> Self {
        let actuated = actuated_dofs(model);
        let chain_of = serial_chains(model, &actuated);
        let task_states: Vec<TaskState> = tasks
            .iter()
            .map(|(t, _)| TaskState::new(model, t))
            .collect();
        let contact_states: Vec<TaskState> =
            contacts.iter().map(|t| TaskState::new(model, t)).collect();
        let m: usize = tasks.iter().map(|(t, _)| t.dim()).sum();
        let nc: usize = contacts.iter().map(Task::dim).sum();
        let nu = actuated.len()
            + if allocation == Allocation::PseudoControl {
                nc
            } else {
                0
            };
        let contact_frames = contact_frame_count(&contacts);
        let contact_blocks = contact_blocks(&contact_states);
        let constrained = settings.contact.is_some() && allocation == Allocation::ContactEstimate;
        let shape = QpShape {
            n: nu,
            m,
            inequalities: if constrained {
                LINEAR_ROWS * contact_frames
            } else {
                0
            },
            cones: if constrained { contact_frames } else { 0 },
            bounds: settings.torque_limits.is_some(),
        };
        let tasks_dims: Vec<usize> = tasks.iter().map(|(t, _)| t.dim()).collect();
        let mut qp_data = QpData::new(&shape);
        qp_data.regularization = settings.regularization;
        let mut row = 0;
        for (k, (task, _)) in tasks.iter().enumerate() {
            let weight = settings.weights.get(k).copied().unwrap_or(1.0);
            qp_data.weights.rows_mut(row, task.dim()).fill(weight);
            row += task.dim();
        }
        if let Some(limits) = &settings.torque_limits {
            for i in 0..actuated.len().min(limits.len()) {
                qp_data.upper[i] = limits[i];
                qp_data.lower[i] = -limits[i];
            }
        }
        let consistent_tasks: &[usize] = if settings.feedback == Feedback::Consistent {
            &settings.consistent_tasks
        } else {
            &[]
        };
        let consistent = ConsistentFeedback::new(
            model,
            consistent_tasks,
            &tasks_dims,
            nc,
            settings.max_flight_gain,
        );
        TaskForceController {
            consistent,
            desired_k: tasks.iter().map(|(t, _)| DVector::zeros(t.dim())).collect(),
            tasks,
            contacts,
            allocation,
            task_states,
            contact_states,
            a_t: DMatrix::zeros(nu, m),
            contact_b_t: DMatrix::zeros(actuated.len(), nc),
            c: DVector::zeros(m),
            contact_nonlinear: DVector::zeros(nc),
            desired: DVector::zeros(m),
            qp: Allocator::new(shape, QpSettings::default()),
            qp_data,
            status: QpStatus::Unconstrained,
            settings,
            coupling: DMatrix::zeros(nc, m),
            contact_blocks,
            u: DVector::zeros(nu),
            torques: DVector::zeros(actuated.len()),
            feedback_torque: DVector::zeros(nu),
            chain_scale: vec![1.0; chain_of.iter().max().map_or(0, |c| c + 1)],
            chain_of,
            feedback_k: tasks_dims.iter().map(|&n| DVector::zeros(n)).collect(),
            generalized: DVector::zeros(model.nv()),
            zero_velocity: vec![0.0; model.nv()],
            timings: CycleTimings::default(),
            actuated: ActuatedDofs::new(actuated),
        }
    }

    /// The tasks and their gains, in the order of [`Self::task_states`].
    pub fn tasks(&self) -> &[(Task, TaskGains)] {
        &self.tasks
    }

    /// Task `task`'s gains to change (`None` past the last task). The next cycle checks them:
    /// [`ControlError::NonFiniteGain`], [`ControlError::GainLength`].
    pub fn task_gains_mut(&mut self, task: usize) -> Option<&mut TaskGains> {
        self.tasks.get_mut(task).map(|(_, gains)| gains)
    }

    /// The planned contacts.
    pub fn contacts(&self) -> &[Task] {
        &self.contacts
    }

    /// The DoFs (indices into `v`) the joint torques drive, in the order of the torques.
    pub fn actuated_dofs(&self) -> &[usize] {
        &self.actuated
    }

    pub fn task_states(&self) -> &[TaskState] {
        &self.task_states
    }

    pub fn contact_states(&self) -> &[TaskState] {
        &self.contact_states
    }

    /// Desired task forces of the last cycle, one vector per task.
    pub fn desired_task_forces(&self) -> &[DVector<f64>] {
        &self.desired_k
    }

    /// How the last cycle's allocation was solved.
    pub fn status(&self) -> &QpStatus {
        &self.status
    }

    /// Phase timings of the last cycle.
    pub fn timings(&self) -> CycleTimings {
        self.timings
    }

    /// Counts of the allocation's paths (closed form, clarabel, failures).
    pub fn allocation_stats(&self) -> &saffron_qp::QpStats {
        self.qp.stats()
    }

    /// All inputs of the last cycle: `τ_j`, then the commanded contact wrenches (pseudo-control).
    pub fn inputs(&self) -> &DVector<f64> {
        &self.u
    }

    /// One control cycle at `(q, v)`: returns the commanded joint torques `τ_j` (one per
    /// actuated DoF, in [`Self::actuated_dofs`] order).
    ///
    /// # Errors
    /// Before any work, without allocating: [`ControlError::References`] if `references` does
    /// not hold one reference per task; [`ControlError::ModelMismatch`] if `model` is not of
    /// the size the controller was built for; [`ControlError::Data`] if `data` was not built
    /// for `model`; [`ControlError::WrongLength`] if `q` does not have `model.nq()` entries or
    /// `v` `model.nv()`; [`ControlError::NonFiniteInput`] for a non-finite state or reference;
    /// [`ControlError::GainLength`] or [`ControlError::NonFiniteGain`] if a task's gains
    /// ([`Self::tasks`]) do not have one finite value per task row. Then the errors of the
    /// cycle itself (singular task inertias or allocation, non-finite torques).
    pub fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
        references: &[TaskReference],
    ) -> Result<&DVector<f64>, ControlError> {
        if references.len() != self.tasks.len() {
            return Err(ControlError::References {
                expected: self.tasks.len(),
                got: references.len(),
            });
        }
        check_sizes(self.zero_velocity.len(), model, data, q, v)?;
        check_finite_inputs(q, v, references, |k| self.tasks[k].0.describe(model))?;
        check_task_gains(model, &self.tasks)?;
        let passive = self.settings.feedback != Feedback::TaskForce;
        // Passive feedback: the allocation sees the robot at rest (gravity only).
        let dynamics_velocity = if passive { &self.zero_velocity[..] } else { v };
        let start = Instant::now();
        compute_all_terms(model, data, q, dynamics_velocity);
        let dynamics_done = Instant::now();
        for (contact, state) in self.contacts.iter().zip(&mut self.contact_states) {
            contact.update_kinematics(model, data, q, v, state);
            update_task_dynamics(model, data, state).map_err(|source| ControlError::Contact {
                contact: contact.describe(model),
                source,
            })?;
        }
        self.feedback_torque.as_mut_slice().fill(0.0);
        let mut row0 = 0;
        for (index, ((task, gains), state)) in
            self.tasks.iter().zip(&mut self.task_states).enumerate()
        {
            task.update_kinematics(model, data, q, v, state);
            update_task_dynamics(model, data, state).map_err(|source| ControlError::Task {
                task: task.describe(model),
                source,
            })?;
            let desired = &mut self.desired_k[index];
            if passive {
                feedforward_task_force(state, &references[index], desired);
                let feedback = &mut self.feedback_k[index];
                feedback_task_force(state, gains, &references[index], feedback);
                if !self.consistent.applies_to(index) {
                    state.jacobian_tr_mul(feedback, &mut self.generalized);
                    let generalized = self.generalized.as_slice();
                    for (torque, &dof) in self.feedback_torque.iter_mut().zip(self.actuated.iter())
                    {
                        *torque += generalized[dof];
                    }
                }
            } else {
                desired_task_force(state, gains, &references[index], desired);
            }
            self.desired.rows_mut(row0, task.dim()).copy_from(desired);
            row0 += task.dim();
        }
        if passive {
            self.consistent
                .add_torque(
                    (model, data),
                    (&self.task_states, &self.contact_states),
                    &self.feedback_k,
                    &self.actuated,
                    &mut self.feedback_torque,
                )
                .map_err(|_| ControlError::SingularStanceTasks)?;
        }
        self.assemble_allocation();
        if self.qp.shape().cones > 0 {
            self.assemble_contact_constraints(data);
        }
        let tasks_done = Instant::now();
        let solved = self.solve();
        let qp_done = Instant::now();
        self.timings = CycleTimings {
            dynamics_ns: (dynamics_done - start).as_secs_f64() * 1e9,
            tasks_ns: (tasks_done - dynamics_done).as_secs_f64() * 1e9,
            qp_ns: (qp_done - tasks_done).as_secs_f64() * 1e9,
        };
        solved?;
        if passive {
            self.add_clipped_feedback();
        }
        let na = self.actuated.len();
        self.torques.copy_from(&self.u.rows(0, na));
        match self.torques.iter().position(|t| !t.is_finite()) {
            Some(i) => Err(ControlError::NonFiniteTorque {
                dof: self.actuated[i],
            }),
            None => Ok(&self.torques),
        }
    }

    /// Passive feedback: the total torque `τ_ff + τ_fb` within the torque limits, as
    /// [`AllocationSettings::saturation`] says. The QP keeps the limits (and the cones and CoP
    /// rows) on its own share `τ_ff`, which makes it feasible whenever holding the robot's
    /// weight is; constraining the feedback's share too would make the allocation a second,
    /// non-passive feedback on the state in flight (where the estimate is wrong) and the QP
    /// infeasible whenever the feedback saturates.
    fn add_clipped_feedback(&mut self) {
        let Some(limits) = &self.settings.torque_limits else {
            self.u += &self.feedback_torque;
            return;
        };
        let n = self.actuated.len().min(limits.len());
        add_saturated(
            self.settings.saturation,
            (&self.chain_of[..n], &mut self.chain_scale),
            &limits.as_slice()[..n],
            &self.feedback_torque.as_slice()[..n],
            &mut self.u.as_mut_slice()[..n],
        );
        for i in n..self.u.len() {
            self.u[i] += self.feedback_torque[i];
        }
    }

    /// The allocation QP: `min Σ w ‖A u − (f_des − c)‖² + ε ‖u‖²` under the constraints; its
    /// closed-form optimum when that is feasible (exact), clarabel otherwise.
    fn solve(&mut self) -> Result<(), ControlError> {
        transpose_into(&self.a_t, &mut self.qp_data.a);
        self.qp_data.b.copy_from(&self.desired);
        self.qp_data.b -= &self.c;
        let (u, status) = self.qp.solve(&self.qp_data);
        self.u.copy_from(u);
        self.status = status;
        match &self.status {
            QpStatus::Failed { .. } if self.qp.shape().cones == 0 && !self.qp.shape().bounds => {
                Err(ControlError::SingularAllocation)
            }
            _ => Ok(()),
        }
    }

    /// Sum of the tasks' Lyapunov functions (eq. 14) at the last cycle's state.
    pub fn lyapunov(&self, references: &[TaskReference]) -> f64 {
        self.tasks
            .iter()
            .zip(&self.task_states)
            .zip(references)
            .map(|(((_, gains), state), reference)| lyapunov(state, gains, reference))
            .sum()
    }
}

//! A TSID-style inverse-dynamics whole-body controller: the baseline of deployed humanoid
//! controllers (TSID, mc_rtc), with absolute world-frame tasks and switched rigid contacts.
//!
//! # The QP, as TSID writes it
//! Variables `v̇` (nv), the wrenches `w` of the active feet (6 each) and the actuated torques
//! `τ`. Equalities: the floating-base dynamics `M v̇ + h = Sᵀτ + J_cᵀ w` and, per active foot,
//! the rigid contact `J_c v̇ + J̇_c v = −K_p e − K_d ė` (`e`: the foot's 6D pose error to its
//! anchored reference, `ė = J_c v`; small Baumgarte gains, TSID's tutorial values
//! `K_p = 10`, `K_d = 2√K_p` by default). Inequalities per active foot, in the foot frame:
//! the exact friction cone `‖(f_x, f_y)‖ ≤ μ f_z` (so `f_z ≥ 0`), the centre of pressure
//! inside the sole, `|n_x| ≤ half_width f_z`, `|n_y| ≤ half_length f_z`, and the yaw moment
//! the sole's corners can hold ([`crate::contact_wrench`]); the URDF torque
//! limits `|τ| ≤ τ_max`. Cost: weighted squared errors of the task accelerations
//! `J v̇ + J̇ v − ẍ_des` with `ẍ_des = ẍ_ref + K_p (x_ref − x) + K_d (ẋ_ref − ẋ)`:
//! CoM (world, 3D), trunk orientation (world, 3D), the pose of every *inactive* foot (world,
//! 6D), joint posture (low weight); plus `w_w ‖w − w_ref‖²` (`w_ref`: an equal vertical share
//! of the weight on each active foot; a zero reference, TSID's default, pulls the stance CoM
//! acceleration off its desired value: 4·10⁻² m/s² on the biped at rest with `w_w` = 1e-5)
//! and `ε ‖τ‖²`. The regularization still trades a little task accuracy: at rest on the biped
//! with the defaults, 3·10⁻³ m/s² of CoM acceleration (the sole moments pulled towards zero),
//! 4·10⁻⁶ m/s² from `ε` alone.
//!
//! # Elimination
//! The equalities fix `(v̇, w)` for every `τ` as long as the active contacts are independent
//! (`J_c M⁻¹ J_cᵀ` invertible): that is rigid-contact forward dynamics,
//!
//! ```text
//! w(τ)  = Λ_c (a_c + J_c M⁻¹ (h − Sᵀτ)),     Λ_c = (J_c M⁻¹ J_cᵀ)⁻¹,  a_c = −K_p e − K_d ė − J̇_c v
//! v̇(τ) = M⁻¹ (Sᵀτ − h + J_cᵀ w(τ)),
//! ```
//!
//! both affine in `τ`: `τ` is a null-space parametrization of the equalities (their solution
//! set has dimension `na` in every contact state). Substituted, the problem is a least-squares
//! problem in `τ` alone under box limits, cones and CoP rows, the [`saffron_qp::Allocator`]'s
//! form: its closed-form optimum (one `na × na` Cholesky) is returned when it satisfies every
//! inequality — then it is exactly the QP's optimum — and clarabel solves the reduced problem
//! otherwise. `M⁻¹` is applied through the sparse `U D Uᵀ` factors of `compute_all_terms`.
//!
//! # Conventions
//! Wrenches are world-aligned at each foot frame's origin, `[force; moment]` (the frame
//! Jacobians' `LOCAL_WORLD_ALIGNED` convention); the cones and CoP rows rotate them into the
//! foot frame. Pose errors are `e = [p − p_ref; log(R R_refᵀ)]` (world axes).
//!
//! With no active foot (flight) there are no contact rows: `v̇ = M⁻¹(Sᵀτ − h)` and the tasks
//! are tracked with `τ` alone, as TSID does after removing its contacts, except the CoM, whose
//! acceleration in flight is gravity's whatever the torques: its rows get weight 0 there.

mod anchoring;
mod elimination;
mod gains;
mod products;
mod rows;

pub use gains::InverseDynamicsGains;

use crate::checks::{check_finite_inputs, check_sizes};
use crate::contact_wrench::LINEAR_ROWS;
use crate::task_force::{actuated_dofs, effort_limits, ContactConstraints, ControlError};
use crate::whole_body::{actuated_joint_names, trunk_frame, WholeBodyConfig};
use elimination::ContactBlock;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};
use rows::Layout;
use saffron_multibody::compute_all_terms;
use saffron_multibody::spatial::Se3;
use saffron_multibody::{Data, Model};
use saffron_qp::{Allocator, QpData, QpSettings, QpShape, QpStats, QpStatus};
use saffron_tasks::{Task, TaskError, TaskState};

/// How far below its place on the floor a foot that lost contact while another stands is
/// sent, m ([`InverseDynamicsController::reanchor`]).
pub const TOUCHDOWN_SEARCH_DEPTH: f64 = 0.01;

/// The TSID-style controller (see the module documentation), with its references and every
/// buffer of a cycle.
pub struct InverseDynamicsController {
    gains: InverseDynamicsGains,
    contact: ContactConstraints,
    actuated: Vec<usize>,
    foot_frames: Vec<usize>,
    trunk_frame: usize,
    com_task: Task,
    trunk_task: Task,
    foot_tasks: Vec<Task>,
    posture_task: Task,
    com_state: TaskState,
    trunk_state: TaskState,
    foot_states: Vec<TaskState>,
    posture_state: TaskState,
    /// References: CoM (position, velocity, acceleration), trunk rotation, foot poses, posture.
    com_reference: [Vector3<f64>; 3],
    trunk_reference: Matrix3<f64>,
    foot_references: Vec<Se3>,
    posture_reference: DVector<f64>,
    /// The CoM and foot poses at construction (for [`Self::reanchor`]).
    com_nominal: Vector3<f64>,
    foot_nominal: Vec<Se3>,
    active: Vec<bool>,
    /// `M⁻¹ Sᵀ` (nv × na) and `M⁻¹ h`.
    minv_st: DMatrix<f64>,
    minv_h: DVector<f64>,
    blocks: Vec<ContactBlock>,
    /// `v̇(τ) = acceleration_offset + acceleration_map τ`.
    acceleration_map: DMatrix<f64>,
    acceleration_offset: DVector<f64>,
    layout: Layout,
    qp: Allocator,
    qp_data: QpData,
    status: QpStatus,
    com_desired: Vector3<f64>,
    /// The robot's weight `m |g|`, and the wrench `w_w` pulls each active foot's towards:
    /// an equal share of the weight.
    weight: f64,
    wrench_reference: Vector6<f64>,
    torques: DVector<f64>,
    accelerations: DVector<f64>,
    wrenches: DVector<f64>,
}

impl InverseDynamicsController {
    /// The controller at `q`: every reference is the task's value there (CoM, trunk rotation,
    /// foot poses, joint angles), every foot active. `config` names the feet, the trunk and
    /// the contact constraints (its RCF gains and period are not used).
    ///
    /// # Errors
    /// [`ControlError::NonFiniteGain`] for a non-finite gain or weight
    /// ([`InverseDynamicsGains::check`]); the errors of [`Self::compute`]'s state checks for
    /// `data` and `q`; [`ControlError::Task`] for feet or a trunk the model does not have.
    pub fn new(
        model: &Model,
        data: &mut Data,
        config: &WholeBodyConfig,
        gains: InverseDynamicsGains,
        q: &[f64],
    ) -> Result<Self, ControlError> {
        gains.check()?;
        if config.feet.is_empty() {
            return Err(ControlError::NoFeet);
        }
        let unknown = ControlError::UnknownName;
        let trunk_name = trunk_frame(model, config).map_err(unknown)?;
        let frame_id = |name: &str| {
            model
                .frame_id(name)
                .ok_or_else(|| unknown(TaskError::UnknownFrame(name.into())))
        };
        let trunk = frame_id(&trunk_name)?;
        let foot_frames = config
            .feet
            .iter()
            .map(|f| frame_id(f))
            .collect::<Result<Vec<_>, _>>()?;
        let nf = foot_frames.len();
        let com_task = Task::center_of_mass(&[0, 1, 2]).map_err(unknown)?;
        let trunk_task = Task::contact_frames(model, &[trunk_name.as_str()]).map_err(unknown)?;
        let foot_tasks = config
            .feet
            .iter()
            .map(|f| Task::contact_frames(model, &[f.as_str()]).map_err(unknown))
            .collect::<Result<Vec<_>, _>>()?;
        let posture_task =
            Task::joint_posture(model, &actuated_joint_names(model)).map_err(unknown)?;
        let actuated = actuated_dofs(model);
        let (nv, na) = (model.nv(), actuated.len());
        let layout = Layout::new(nf, na);
        let shape = QpShape {
            n: na,
            m: layout.rows,
            inequalities: LINEAR_ROWS * nf,
            cones: nf,
            bounds: true,
        };
        let mut qp_data = QpData::new(&shape);
        let limits = effort_limits(model);
        qp_data.upper.copy_from(&limits);
        qp_data.lower.copy_from(&(-&limits));
        let mut controller = InverseDynamicsController {
            contact: config.contact,
            com_state: TaskState::new(model, &com_task),
            trunk_state: TaskState::new(model, &trunk_task),
            foot_states: foot_tasks
                .iter()
                .map(|t| TaskState::new(model, t))
                .collect(),
            posture_state: TaskState::new(model, &posture_task),
            com_task,
            trunk_task,
            foot_tasks,
            posture_task,
            com_reference: [Vector3::zeros(); 3],
            trunk_reference: Matrix3::identity(),
            foot_references: vec![Se3::identity(); nf],
            posture_reference: DVector::zeros(na),
            com_nominal: Vector3::zeros(),
            foot_nominal: vec![Se3::identity(); nf],
            active: vec![true; nf],
            minv_st: DMatrix::zeros(nv, na),
            minv_h: DVector::zeros(nv),
            blocks: (0..=nf).map(|k| ContactBlock::new(6 * k, nv, na)).collect(),
            acceleration_map: DMatrix::zeros(nv, na),
            acceleration_offset: DVector::zeros(nv),
            layout,
            qp: Allocator::new(shape, QpSettings::default()),
            qp_data,
            status: QpStatus::Unconstrained,
            com_desired: Vector3::zeros(),
            weight: model.total_mass() * model.gravity.norm(),
            wrench_reference: Vector6::zeros(),
            torques: DVector::zeros(na),
            accelerations: DVector::zeros(nv),
            wrenches: DVector::zeros(6 * nf),
            foot_frames,
            trunk_frame: trunk,
            actuated,
            gains,
        };
        controller.check_state(model, data, q, &vec![0.0; nv])?;
        controller.set_references_at(model, data, q);
        Ok(controller)
    }

    /// Which feet are in rigid contact, one flag per foot of the configuration.
    pub fn set_active_contacts(&mut self, active: &[bool]) -> Result<(), ControlError> {
        if active.len() != self.active.len() {
            return Err(ControlError::WrongLength {
                what: "active contacts",
                expected: self.active.len(),
                got: active.len(),
            });
        }
        self.active.copy_from_slice(active);
        Ok(())
    }

    /// Sets the CoM reference: position, velocity and acceleration (world).
    pub fn set_com_reference(&mut self, reference: [Vector3<f64>; 3]) {
        self.com_reference = reference;
    }

    pub fn com_reference(&self) -> &[Vector3<f64>; 3] {
        &self.com_reference
    }

    /// Foot pose references (world), one per foot.
    pub fn foot_references(&self) -> &[Se3] {
        &self.foot_references
    }

    pub fn trunk_reference(&self) -> &Matrix3<f64> {
        &self.trunk_reference
    }

    pub fn active_contacts(&self) -> &[bool] {
        &self.active
    }

    /// The actuated DoFs, in the order of the returned torques.
    pub fn actuated(&self) -> &[usize] {
        &self.actuated
    }

    /// How the last cycle's QP was solved: [`QpStatus::Unconstrained`] is the closed form,
    /// `Solved` clarabel; on `Failed` the torques are the allocator's documented fallback
    /// (the closed form clamped to the torque limits).
    pub fn status(&self) -> &QpStatus {
        &self.status
    }

    /// Counts of the QP's paths since construction.
    pub fn qp_stats(&self) -> &QpStats {
        self.qp.stats()
    }

    /// The last cycle's `v̇` (nv).
    pub fn accelerations(&self) -> &DVector<f64> {
        &self.accelerations
    }

    /// The last cycle's wrenches, 6 per foot `[force; moment]` world-aligned at the foot
    /// frame's origin; zero for inactive feet.
    pub fn wrenches(&self) -> &DVector<f64> {
        &self.wrenches
    }

    /// The last cycle's desired CoM acceleration `ẍ_des`.
    pub fn desired_com_acceleration(&self) -> &Vector3<f64> {
        &self.com_desired
    }

    /// Sizes and finiteness of a state, and the model and `data` it comes with.
    fn check_state(
        &self,
        model: &Model,
        data: &Data,
        q: &[f64],
        v: &[f64],
    ) -> Result<(), ControlError> {
        check_sizes(self.accelerations.len(), model, data, q, v)?;
        check_finite_inputs(q, v, &[], |_| String::new())
    }

    /// One control cycle at `(q, v)`: the actuated torques, in [`Self::actuated`] order.
    ///
    /// # Errors
    /// Before any work, without allocating: [`ControlError::ModelMismatch`] if `model` is not
    /// of the size the controller was built for; [`ControlError::Data`] if `data` was not built
    /// for `model`; [`ControlError::WrongLength`] if `q` does not have `model.nq()` entries or
    /// `v` `model.nv()`; [`ControlError::NonFiniteInput`] for a non-finite state. Then
    /// [`ControlError::SingularContacts`] or [`ControlError::NonFiniteTorque`] from the cycle.
    pub fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
    ) -> Result<&DVector<f64>, ControlError> {
        self.check_state(model, data, q, v)?;
        compute_all_terms(model, data, q, v);
        self.place_lost_feet(data);
        self.update_tasks(model, data, q, v);
        self.eliminate_equalities(model, data)?;
        self.assemble_costs(data, v);
        self.assemble_constraints(data);
        let (tau, status) = self.qp.solve(&self.qp_data);
        self.torques.copy_from(tau);
        self.status = status;
        self.recover_accelerations_and_wrenches();
        match self.torques.iter().position(|t| !t.is_finite()) {
            Some(i) => Err(ControlError::NonFiniteTorque {
                dof: self.actuated[i],
            }),
            None => Ok(&self.torques),
        }
    }

    fn update_tasks(&mut self, model: &Model, data: &Data, q: &[f64], v: &[f64]) {
        self.com_task
            .update_kinematics(model, data, q, v, &mut self.com_state);
        self.trunk_task
            .update_kinematics(model, data, q, v, &mut self.trunk_state);
        for (task, state) in self.foot_tasks.iter().zip(&mut self.foot_states) {
            task.update_kinematics(model, data, q, v, state);
        }
        self.posture_task
            .update_kinematics(model, data, q, v, &mut self.posture_state);
    }

    fn active_count(&self) -> usize {
        self.active.iter().filter(|&&a| a).count()
    }
}

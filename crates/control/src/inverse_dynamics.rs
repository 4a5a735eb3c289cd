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
//! otherwise. `M⁻¹` is applied through the sparse `U D Uᵀ` factors of `update_dynamics`.
//!
//! # Conventions
//! Wrenches are world-aligned at each foot frame's origin, `[force; moment]` (the frame
//! Jacobians' `LOCAL_WORLD_ALIGNED` convention); the cones and CoP rows rotate them into the
//! foot frame. Pose errors are `e = [p − p_ref; log(R R_refᵀ)]` (world axes).
//!
//! With no active foot (flight) there are no contact rows: `v̇ = M⁻¹(Sᵀτ − h)` and the tasks
//! are tracked with `τ` alone, as TSID does after removing its contacts, except the CoM, whose
//! acceleration in flight is gravity's whatever the torques: its rows get weight 0 there.

use crate::checks::{check_finite_inputs, check_gain, check_sizes};
use crate::contact_wrench::LINEAR_ROWS;
use crate::task_force::{actuated_dofs, effort_limits, ContactConstraints, ControlError};
use crate::whole_body::{actuated_joint_names, trunk_frame, WholeBodyConfig, WholeBodyGains};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};
use saffron_multibody::spatial::{log3, Se3};
use saffron_multibody::{self as mb, cholesky, Data, Model};
use saffron_qp::{Allocator, QpData, QpSettings, QpShape, QpStats, QpStatus};
use saffron_tasks::mptc::invert_spd_in_place;
use saffron_tasks::{update_dynamics, Task, TaskError, TaskState};

/// How far below its place on the floor a foot that lost contact while another stands is
/// sent, m ([`InverseDynamicsController::reanchor`]).
pub const TOUCHDOWN_SEARCH_DEPTH: f64 = 0.01;

/// Gains (acceleration units: `K_p` in 1/s², `K_d` in 1/s) and weights of the QP.
#[derive(Clone, Debug, PartialEq)]
pub struct InverseDynamicsGains {
    pub com_kp: f64,
    /// `[horizontal, vertical]` CoM damping.
    pub com_kd: [f64; 2],
    pub orientation_kp: f64,
    pub orientation_kd: f64,
    /// Pose tasks of inactive (swing) feet.
    pub foot_kp: f64,
    pub foot_kd: f64,
    pub posture_kp: f64,
    pub posture_kd: f64,
    /// Baumgarte gains of the rigid-contact rows.
    pub contact_kp: f64,
    pub contact_kd: f64,
    pub com_weight: f64,
    pub orientation_weight: f64,
    pub foot_weight: f64,
    pub posture_weight: f64,
    /// `w_w` of `w_w ‖w − w_ref‖²` (TSID's demos weigh their force regularization 1e-5).
    pub wrench_weight: f64,
    /// `ε` of `ε ‖τ‖²`.
    pub torque_weight: f64,
}

impl InverseDynamicsGains {
    /// Gains with the same stance CoM dynamics as the RCF gains `rcf`: `K_p = K/m`,
    /// `K_d = D/m` per axis (`m` the total mass), i.e. the same natural frequency
    /// `ω = √(K/m)` and damping ratios `ζ = D/(2√(K m))`.
    ///
    /// Orientation, swing feet and posture take the CoM's horizontal design, `K_p = ω²`,
    /// `K_d = 2ζω`: the RCF orientation and posture impedances act on configuration-dependent
    /// task inertias (capped per row, see [`crate::whole_body`]), so there is no single
    /// acceleration gain they map to; one bandwidth for every task is the documented rule.
    /// Weights (TSID's demos): 1 for CoM, trunk and feet, 1e-3 for posture, `w_w` = 1e-5,
    /// `ε` = 1e-8; contacts `K_p = 10`, `K_d = 2√10` (TSID's tutorial).
    pub fn matching(rcf: &WholeBodyGains, total_mass: f64) -> Self {
        let kp = rcf.com_stiffness / total_mass;
        let kd = rcf.com_damping[0] / total_mass;
        let contact_kp = 10.0;
        InverseDynamicsGains {
            com_kp: kp,
            com_kd: [kd, rcf.com_damping[1] / total_mass],
            orientation_kp: kp,
            orientation_kd: kd,
            foot_kp: kp,
            foot_kd: kd,
            posture_kp: kp,
            posture_kd: kd,
            contact_kp,
            contact_kd: 2.0 * f64::sqrt(contact_kp),
            com_weight: 1.0,
            orientation_weight: 1.0,
            foot_weight: 1.0,
            posture_weight: 1e-3,
            wrench_weight: 1e-5,
            torque_weight: 1e-8,
        }
    }

    /// Every gain and weight is finite, or [`ControlError::NonFiniteGain`] names the first
    /// that is not.
    pub fn check(&self) -> Result<(), ControlError> {
        let gains = [
            ("com_kp", self.com_kp),
            ("com_kd[0]", self.com_kd[0]),
            ("com_kd[1]", self.com_kd[1]),
            ("orientation_kp", self.orientation_kp),
            ("orientation_kd", self.orientation_kd),
            ("foot_kp", self.foot_kp),
            ("foot_kd", self.foot_kd),
            ("posture_kp", self.posture_kp),
            ("posture_kd", self.posture_kd),
            ("contact_kp", self.contact_kp),
            ("contact_kd", self.contact_kd),
            ("com_weight", self.com_weight),
            ("orientation_weight", self.orientation_weight),
            ("foot_weight", self.foot_weight),
            ("posture_weight", self.posture_weight),
            ("wrench_weight", self.wrench_weight),
            ("torque_weight", self.torque_weight),
        ];
        gains
            .into_iter()
            .try_for_each(|(name, value)| check_gain(name, value))
    }
}

/// The eliminated contact equalities for `k` active feet (one block per `k`, sized once).
#[derive(Clone, Debug)]
struct ContactBlock {
    /// Stacked `J_c` (6k × nv) and `M⁻¹ J_cᵀ` (nv × 6k).
    jacobian: DMatrix<f64>,
    minv_jt: DMatrix<f64>,
    /// `Λ_c` (6k × 6k), after `J_c M⁻¹ J_cᵀ` in the same buffer.
    inertia: DMatrix<f64>,
    /// `a_c + J_c M⁻¹ h` (6k).
    rhs: DVector<f64>,
    /// `J_c M⁻¹ Sᵀ` (6k × na).
    jc_minv_st: DMatrix<f64>,
    /// `w(τ) = offset + map τ`.
    map: DMatrix<f64>,
    offset: DVector<f64>,
}

impl ContactBlock {
    fn new(rows: usize, nv: usize, na: usize) -> Self {
        ContactBlock {
            jacobian: DMatrix::zeros(rows, nv),
            minv_jt: DMatrix::zeros(nv, rows),
            inertia: DMatrix::zeros(rows, rows),
            rhs: DVector::zeros(rows),
            jc_minv_st: DMatrix::zeros(rows, na),
            map: DMatrix::zeros(rows, na),
            offset: DVector::zeros(rows),
        }
    }
}

/// Rows of the stacked least-squares problem.
#[derive(Clone, Copy, Debug)]
struct Layout {
    trunk: usize,
    feet: usize,
    posture: usize,
    wrenches: usize,
    rows: usize,
}

impl Layout {
    fn new(feet: usize, na: usize) -> Self {
        let trunk = 3;
        let feet_row = trunk + 3;
        let posture = feet_row + 6 * feet;
        let wrenches = posture + na;
        Layout {
            trunk,
            feet: feet_row,
            posture,
            wrenches,
            rows: wrenches + 6 * feet,
        }
    }
}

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

/// The nominal foot orientation `nominal` turned about the vertical to the heading of
/// `current`: `R_z(ψ − ψ_nom) R_nom`, with each heading `ψ` the direction of the frame's x
/// axis projected on the ground (its y axis when x is within 1e-6 of vertical). Nominal feet
/// standing flat stay flat at any heading.
fn levelled(nominal: &Matrix3<f64>, current: &Matrix3<f64>) -> Matrix3<f64> {
    let heading = |r: &Matrix3<f64>| {
        let (x, y) = (r.column(0), r.column(1));
        if x.x.hypot(x.y) > 1e-6 {
            x.y.atan2(x.x)
        } else {
            y.y.atan2(y.x) - std::f64::consts::FRAC_PI_2
        }
    };
    let turn = heading(current) - heading(nominal);
    let (sin, cos) = turn.sin_cos();
    let yaw = Matrix3::new(cos, -sin, 0.0, sin, cos, 0.0, 0.0, 0.0, 1.0);
    yaw * nominal
}

/// `e = [p − p_ref; log(R R_refᵀ)]`, world axes.
fn pose_error(pose: &Se3, reference: &Se3) -> Vector6<f64> {
    let p = pose.translation - reference.translation;
    let r = log3(&(pose.rotation * reference.rotation.transpose()));
    Vector6::new(p.x, p.y, p.z, r.x, r.y, r.z)
}

/// `out[out_row + i, j] = β out[out_row + i, j] + α Σ_k a[a_row + i, k] b[k, j]` for
/// `i < rows` over every column of `b`: column loops on contiguous slices (nalgebra's
/// products of dynamic matrices this size allocate a packing buffer).
#[allow(clippy::too_many_arguments)]
fn gemm(
    out: &mut [f64],
    out_stride: usize,
    out_row: usize,
    beta: f64,
    alpha: f64,
    a: &DMatrix<f64>,
    a_row: usize,
    rows: usize,
    b: &[f64],
    b_rows: usize,
) {
    let a_stride = a.nrows();
    let a = a.as_slice();
    for (j, b_col) in b.chunks_exact(b_rows.max(1)).enumerate() {
        let out_col = &mut out[j * out_stride + out_row..j * out_stride + out_row + rows];
        if beta == 0.0 {
            out_col.fill(0.0);
        } else if beta != 1.0 {
            out_col.iter_mut().for_each(|x| *x *= beta);
        }
        for (k, &bkj) in b_col.iter().enumerate() {
            if bkj != 0.0 {
                let a_col = &a[k * a_stride + a_row..k * a_stride + a_row + rows];
                let s = alpha * bkj;
                for (o, &x) in out_col.iter_mut().zip(a_col) {
                    *o += s * x;
                }
            }
        }
    }
}

/// `out = α a b + β out` for whole matrices (vectors as one-column slices).
fn product(out: &mut DMatrix<f64>, beta: f64, alpha: f64, a: &DMatrix<f64>, b: &DMatrix<f64>) {
    let stride = out.nrows();
    gemm(
        out.as_mut_slice(),
        stride,
        0,
        beta,
        alpha,
        a,
        0,
        a.nrows(),
        b.as_slice(),
        b.nrows(),
    );
}

fn product_vector(
    out: &mut DVector<f64>,
    beta: f64,
    alpha: f64,
    a: &DMatrix<f64>,
    x: &DVector<f64>,
) {
    let stride = out.len();
    gemm(
        out.as_mut_slice(),
        stride,
        0,
        beta,
        alpha,
        a,
        0,
        a.nrows(),
        x.as_slice(),
        x.len(),
    );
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
        let (nv, na) = (model.nv, actuated.len());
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

    /// References = the task values at `q`; they also become the nominal CoM and foot poses.
    fn set_references_at(&mut self, model: &Model, data: &mut Data, q: &[f64]) {
        let com = mb::center_of_mass(model, data, q);
        mb::update_frame_placements(model, data);
        self.com_reference = [com, Vector3::zeros(), Vector3::zeros()];
        self.com_nominal = com;
        self.trunk_reference = data.o_m_f[self.trunk_frame].rotation;
        for (i, &frame) in self.foot_frames.iter().enumerate() {
            self.foot_references[i] = data.o_m_f[frame];
            self.foot_nominal[i] = data.o_m_f[frame];
        }
        for (r, &dof) in self.actuated.iter().enumerate() {
            let joint = &model.joints[model.dof_joint[dof]];
            self.posture_reference[r] = q[joint.idx_q];
        }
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

    /// When the detected contacts change (touchdown or loss). Let `p̄` be the mean position
    /// of the active feet at `q` (of every foot when none is active) and `p̄_nom` that of the
    /// same feet at construction, `s = p̄ − p̄_nom` the support's displacement.
    /// - An active foot's reference becomes its position at `q` with its nominal orientation
    ///   turned to its heading at `q` ([`levelled`]): a sole that lands tilted is asked to lie
    ///   flat, as it does on a flat floor, instead of being held on its edge by a rigid
    ///   contact anchored tilted.
    /// - An inactive foot, while another one stands, is sent back to its nominal place
    ///   moved with the support and a little below the floor (`place_lost_feet`, every
    ///   cycle), levelled the same way: a foot that lost the floor while the robot stands is
    ///   put down beside the others. In flight (no foot active) each foot holds its pose at
    ///   `q` until touchdown.
    /// - The CoM reference becomes the nominal CoM moved with the support, `c_nom + s`: over
    ///   the new support at the nominal height above it, rate and acceleration zero.
    ///
    /// The trunk orientation and posture references are unchanged.
    pub fn reanchor(&mut self, model: &Model, data: &mut Data, q: &[f64]) {
        mb::forward_kinematics_positions(model, data, q);
        mb::update_frame_placements(model, data);
        let any_active = self.active.iter().any(|&a| a);
        for (i, &frame) in self.foot_frames.iter().enumerate() {
            let pose = &data.o_m_f[frame];
            let rotation = if any_active {
                levelled(&self.foot_nominal[i].rotation, &pose.rotation)
            } else {
                pose.rotation
            };
            self.foot_references[i] = Se3 {
                rotation,
                translation: pose.translation,
            };
        }
        self.place_lost_feet(data);
        let shift = self.support_shift(data);
        self.com_reference = [self.com_nominal + shift, Vector3::zeros(), Vector3::zeros()];
    }

    /// The support's displacement `s = p̄ − p̄_nom` at the placements in `data`: `p̄` the mean
    /// position of the active feet (of every foot when none is active), `p̄_nom` that of the
    /// same feet at construction.
    fn support_shift(&self, data: &Data) -> Vector3<f64> {
        let any_active = self.active.iter().any(|&a| a);
        let (mut now, mut nominal, mut count) = (Vector3::zeros(), Vector3::zeros(), 0.0);
        for (i, &frame) in self.foot_frames.iter().enumerate() {
            if self.active[i] || !any_active {
                now += data.o_m_f[frame].translation;
                nominal += self.foot_nominal[i].translation;
                count += 1.0;
            }
        }
        (now - nominal) / count
    }

    /// While some foot stands, every inactive foot's reference position is its nominal place
    /// moved with the support and [`TOUCHDOWN_SEARCH_DEPTH`] below it, `p_nom + s − d e_z`,
    /// every cycle: the foot is brought down beside the stance foot until it presses on the
    /// floor and the detector confirms the touchdown (a reference exactly at the floor holds
    /// it a tracking error above it). In flight the references stay.
    fn place_lost_feet(&mut self, data: &Data) {
        if !self.active.iter().any(|&a| a) {
            return;
        }
        let mut target = self.support_shift(data);
        target.z -= TOUCHDOWN_SEARCH_DEPTH;
        for i in 0..self.foot_frames.len() {
            if !self.active[i] {
                self.foot_references[i].translation = self.foot_nominal[i].translation + target;
            }
        }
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
    /// for `model`; [`ControlError::WrongLength`] if `q` does not have `model.nq` entries or
    /// `v` `model.nv`; [`ControlError::NonFiniteInput`] for a non-finite state. Then
    /// [`ControlError::SingularContacts`] or [`ControlError::NonFiniteTorque`] from the cycle.
    pub fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
    ) -> Result<&DVector<f64>, ControlError> {
        self.check_state(model, data, q, v)?;
        update_dynamics(model, data, q, v);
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

    /// `M⁻¹ Sᵀ`, `M⁻¹ h`, and `w(τ)`, `v̇(τ)` of the module documentation.
    fn eliminate_equalities(&mut self, model: &Model, data: &Data) -> Result<(), ControlError> {
        let nv = model.nv;
        self.minv_st.fill(0.0);
        for (i, &dof) in self.actuated.iter().enumerate() {
            let column = &mut self.minv_st.as_mut_slice()[i * nv..(i + 1) * nv];
            column[dof] = 1.0;
            cholesky::solve_in_place(model, data, column);
        }
        self.minv_h.copy_from(&data.nonlinear_effects);
        cholesky::solve_in_place(model, data, self.minv_h.as_mut_slice());
        // Flight: v̇ = M⁻¹ Sᵀ τ − M⁻¹ h.
        self.acceleration_map.copy_from(&self.minv_st);
        self.acceleration_offset.copy_from(&self.minv_h);
        self.acceleration_offset.neg_mut();
        let k = self.active_count();
        if k == 0 {
            return Ok(());
        }
        self.stack_contacts(model, data);
        let block = &mut self.blocks[k];
        // Λ_c⁻¹ = J_c M⁻¹ J_cᵀ, then Λ_c.
        product(
            &mut block.inertia,
            0.0,
            1.0,
            &block.jacobian,
            &block.minv_jt,
        );
        if !invert_spd_in_place(&mut block.inertia) {
            return Err(ControlError::SingularContacts);
        }
        // w = Λ_c (a_c + J_c M⁻¹ h) − Λ_c J_c M⁻¹ Sᵀ τ.
        gemm(
            block.rhs.as_mut_slice(),
            6 * k,
            0,
            1.0,
            1.0,
            &block.jacobian,
            0,
            6 * k,
            self.minv_h.as_slice(),
            nv,
        );
        product_vector(&mut block.offset, 0.0, 1.0, &block.inertia, &block.rhs);
        // J_c M⁻¹ Sᵀ = ((M⁻¹ J_cᵀ) at the actuated rows)ᵀ, M being symmetric.
        for (j, &dof) in self.actuated.iter().enumerate() {
            for row in 0..6 * k {
                block.jc_minv_st[(row, j)] = block.minv_jt[(dof, row)];
            }
        }
        product(&mut block.map, 0.0, -1.0, &block.inertia, &block.jc_minv_st);
        // v̇ = M⁻¹ Sᵀ τ − M⁻¹ h + M⁻¹ J_cᵀ w.
        product(
            &mut self.acceleration_map,
            1.0,
            1.0,
            &block.minv_jt,
            &block.map,
        );
        product_vector(
            &mut self.acceleration_offset,
            1.0,
            1.0,
            &block.minv_jt,
            &block.offset,
        );
        Ok(())
    }

    /// The active feet's `J_c`, `M⁻¹ J_cᵀ` and `a_c = −K_p e − K_d ė − J̇_c v` into their block
    /// (the `J_c M⁻¹ h` part of its right side is added by the caller).
    fn stack_contacts(&mut self, model: &Model, data: &Data) {
        let nv = model.nv;
        let k = self.active_count();
        let (kp, kd) = (self.gains.contact_kp, self.gains.contact_kd);
        let block = &mut self.blocks[k];
        let mut slot = 0;
        for (foot, state) in self.foot_states.iter().enumerate() {
            if !self.active[foot] {
                continue;
            }
            let frame = self.foot_frames[foot];
            let error = pose_error(&data.o_m_f[frame], &self.foot_references[foot]);
            for r in 0..6 {
                let row = 6 * slot + r;
                block.rhs[row] = -kp * error[r] - kd * state.xdot[r] - state.bias[r];
                for c in 0..nv {
                    block.jacobian[(row, c)] = state.jacobian[(r, c)];
                }
            }
            slot += 1;
        }
        for (c, column) in block
            .minv_jt
            .as_mut_slice()
            .chunks_exact_mut(nv)
            .enumerate()
        {
            for (i, x) in column.iter_mut().enumerate() {
                *x = block.jacobian[(c, i)];
            }
            cholesky::solve_in_place(model, data, column);
        }
    }

    /// The least-squares rows of every task, in the order of [`Layout`].
    fn assemble_costs(&mut self, data: &Data, v: &[f64]) {
        let g = &self.gains;
        let accel = (&self.acceleration_map, &self.acceleration_offset);
        let d = &mut self.qp_data;
        let layout = self.layout;
        // CoM.
        let [x_ref, xd_ref, xdd_ref] = &self.com_reference;
        let (x, xd) = (&self.com_state.x, &self.com_state.xdot);
        for axis in 0..3 {
            let kd = g.com_kd[if axis == 2 { 1 } else { 0 }];
            self.com_desired[axis] =
                xdd_ref[axis] + g.com_kp * (x_ref[axis] - x[axis]) + kd * (xd_ref[axis] - xd[axis]);
        }
        let desired = self.com_desired;
        // In flight the CoM accelerates with gravity whatever the torques: its rows would only
        // trade the reachable tasks against an unreachable one.
        let standing = self.active.iter().any(|&a| a);
        let com_weight = if standing { g.com_weight } else { 0.0 };
        task_rows(
            d,
            0,
            &self.com_state,
            0,
            desired.as_slice(),
            com_weight,
            accel,
        );
        // Trunk orientation.
        let rotation = data.o_m_f[self.trunk_frame].rotation;
        let turn = log3(&(self.trunk_reference * rotation.transpose()));
        let omega = self.trunk_state.xdot.fixed_rows::<3>(3);
        let alpha = turn * g.orientation_kp - omega * g.orientation_kd;
        let weight = g.orientation_weight;
        task_rows(
            d,
            layout.trunk,
            &self.trunk_state,
            3,
            alpha.as_slice(),
            weight,
            accel,
        );
        // Poses of the inactive feet.
        for (foot, state) in self.foot_states.iter().enumerate() {
            let row = layout.feet + 6 * foot;
            if self.active[foot] {
                clear_rows(d, row, 6);
                continue;
            }
            let frame = self.foot_frames[foot];
            let error = pose_error(&data.o_m_f[frame], &self.foot_references[foot]);
            let twist = state.xdot.fixed_rows::<6>(0);
            let desired = -error * g.foot_kp - twist * g.foot_kd;
            task_rows(d, row, state, 0, desired.as_slice(), g.foot_weight, accel);
        }
        // Posture: the actuated rows of v̇(τ).
        let m = layout.rows;
        for (r, &dof) in self.actuated.iter().enumerate() {
            let row = layout.posture + r;
            let joint_q = self.posture_state.x[r];
            let desired =
                g.posture_kp * (self.posture_reference[r] - joint_q) - g.posture_kd * v[dof];
            for (j, column) in d.a.as_mut_slice().chunks_exact_mut(m).enumerate() {
                column[row] = self.acceleration_map[(dof, j)];
            }
            d.b[row] = desired - self.acceleration_offset[dof];
            d.weights[row] = g.posture_weight;
        }
        // Wrench regularization: w(τ) of the active feet.
        let k = self.active.iter().filter(|&&a| a).count();
        let block = &self.blocks[k];
        self.wrench_reference[2] = self.weight / k.max(1) as f64;
        let mut slot = 0;
        for foot in 0..self.active.len() {
            let row = layout.wrenches + 6 * foot;
            if !self.active[foot] {
                clear_rows(d, row, 6);
                continue;
            }
            for r in 0..6 {
                for (j, column) in d.a.as_mut_slice().chunks_exact_mut(m).enumerate() {
                    column[row + r] = block.map[(6 * slot + r, j)];
                }
                d.b[row + r] = self.wrench_reference[r] - block.offset[6 * slot + r];
                d.weights[row + r] = g.wrench_weight;
            }
            slot += 1;
        }
        d.regularization = g.torque_weight;
    }

    /// The contact wrench cones ([`crate::contact_wrench`]) of the active feet on `w(τ)`, in
    /// each foot's frame; inactive feet get rows that always hold.
    fn assemble_constraints(&mut self, data: &Data) {
        let limits = self.contact;
        let block = &self.blocks[self.active.iter().filter(|&&a| a).count()];
        let d = &mut self.qp_data;
        let na = self.actuated.len();
        let mut slot = 0;
        for (foot, &frame) in self.foot_frames.iter().enumerate() {
            if !self.active[foot] {
                ContactConstraints::clear_rows(d, foot);
                continue;
            }
            // Component `k` of the foot's world-aligned wrench, on τ_j or the offset.
            let world = |k: usize, column: Option<usize>| match column {
                Some(j) => block.map[(6 * slot + k, j)],
                None => block.offset[6 * slot + k],
            };
            limits.write_rows(d, foot, na, &data.o_m_f[frame].rotation, world);
            slot += 1;
        }
    }

    /// `v̇ = v̇(τ)` and the wrenches `w(τ)` of the active feet at the solved `τ`.
    fn recover_accelerations_and_wrenches(&mut self) {
        let k = self.active_count();
        let block = &self.blocks[k];
        self.accelerations.copy_from(&self.acceleration_offset);
        product_vector(
            &mut self.accelerations,
            1.0,
            1.0,
            &self.acceleration_map,
            &self.torques,
        );
        self.wrenches.fill(0.0);
        let mut slot = 0;
        for foot in 0..self.active.len() {
            if !self.active[foot] {
                continue;
            }
            for r in 0..6 {
                let s = 6 * slot + r;
                let tau = self.torques.iter().enumerate();
                let mapped: f64 = tau.map(|(j, t)| block.map[(s, j)] * t).sum();
                self.wrenches[6 * foot + r] = block.offset[s] + mapped;
            }
            slot += 1;
        }
    }
}

/// Rows `row..row + rows` of the least squares as `√weight (J v̇(τ) + J̇ v − ẍ_des)`: the task
/// Jacobian rows `jacobian_row..` of `state` on `v̇(τ) = offset + map τ` (`accel`), with
/// `ẍ_des` in `desired`.
fn task_rows(
    d: &mut QpData,
    row: usize,
    state: &TaskState,
    jacobian_row: usize,
    desired: &[f64],
    weight: f64,
    accel: (&DMatrix<f64>, &DVector<f64>),
) {
    let (map, offset) = accel;
    let (rows, m, nv) = (desired.len(), d.a.nrows(), map.nrows());
    gemm(
        d.a.as_mut_slice(),
        m,
        row,
        0.0,
        1.0,
        &state.jacobian,
        jacobian_row,
        rows,
        map.as_slice(),
        nv,
    );
    for (r, &acceleration) in desired.iter().enumerate() {
        let jr = jacobian_row + r;
        let drift: f64 = (0..nv).map(|c| state.jacobian[(jr, c)] * offset[c]).sum();
        d.b[row + r] = acceleration - state.bias[jr] - drift;
        d.weights[row + r] = weight;
    }
}

/// Rows that do not count (zero, weight 0).
fn clear_rows(d: &mut QpData, row: usize, rows: usize) {
    for r in row..row + rows {
        d.a.row_mut(r).fill(0.0);
        d.b[r] = 0.0;
        d.weights[r] = 0.0;
    }
}

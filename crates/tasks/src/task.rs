//! Task coordinates: `x`, `J` and `J̇v` of the paper's tasks (Sec. IV), for any model.

use nalgebra::{DMatrix, DVector, Dyn, Matrix, Matrix6xX, RawStorage, Vector3, Vector6, U3};
use saffron_multibody::{self as mb, Data, JointKind, Model, Pass};
use thiserror::Error;

/// What a task controls.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskKind {
    /// Absolute centre of mass, world frame (Sec. IV-A).
    CenterOfMass,
    /// Absolute position of a frame's origin, world frame (Sec. IV-B, the foot task).
    FramePosition { frame: usize },
    /// Relative CoM-to-frame position `x_R = p_com − p_frame` (Sec. IV-C, eq. 27), world
    /// axes: independent of where the floating base is, not of how the whole robot is turned.
    RelativeComToFrame { frame: usize },
    /// Relative CoM-to-frame position in the frame's own axes, `x = R_fᵀ (p_com − p_frame)`
    /// (the kept `axes` are the frame's): a function of the joints alone, like a relative
    /// orientation — moving or turning the whole robot leaves `x` and `ẋ` unchanged.
    RelativeComInFrame { frame: usize },
    /// Relative frame-to-frame position `x = p_frame − p_base` (e.g. one foot relative to the
    /// other): like the relative CoM task, gravity-free on a free-floating robot.
    RelativeFramePosition { frame: usize, base: usize },
    /// Orientation of `frame` relative to `base` (e.g. the trunk relative to a sole): the
    /// rotation vector `x = log(R_baseᵀ R_frame)` in `base`'s axes, with the relative angular
    /// velocity in those axes, `R_baseᵀ (ω_frame − ω_base)`, as `ẋ` (the rate `Ṙ Rᵀ` of the
    /// relative rotation R; the derivative of `log R` at `R = I`). Gravity-free like the
    /// relative position tasks, and a function of the joints alone: moving or turning the
    /// whole robot leaves `x` and `ẋ` unchanged.
    RelativeOrientation { frame: usize, base: usize },
    /// Positions of one-DoF joints (a posture task).
    JointPosture { joints: Vec<usize> },
    /// The full 6D motion of frames, stacked `[linear; angular]` per frame (world-aligned, at
    /// each frame's origin): the planned contacts of a contact estimate, whose Jacobian and
    /// bias acceleration are what matter (`x` holds the positions and zeros).
    FrameMotions { frames: Vec<usize> },
}

/// Why a task cannot be built on a model.
#[derive(Debug, Error, PartialEq)]
pub enum TaskError {
    #[error("no frame named '{0}'")]
    UnknownFrame(String),
    #[error("no joint named '{0}'")]
    UnknownJoint(String),
    #[error("joint '{0}' has more than one degree of freedom; a posture task takes 1-DoF joints")]
    MultiDofJoint(String),
    #[error("task axes must be distinct entries of 0 (x), 1 (y), 2 (z); got {0:?}")]
    BadAxes(Vec<usize>),
    #[error("the task inertia is singular: the task is not controllable from this model")]
    SingularTaskInertia,
    #[error(
        "'{frame}' and '{base}' are on the same rigid body: their relative motion is always zero"
    )]
    SameBody { frame: String, base: String },
    #[error("'{0}' is named twice")]
    Duplicate(String),
    #[error("a {0} task needs at least one name")]
    Empty(&'static str),
}

/// A task: a kind and, for Cartesian tasks, the world axes it keeps (e.g. `[2]` for vertical).
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    pub kind: TaskKind,
    pub axes: Vec<usize>,
}

impl Task {
    fn cartesian(kind: TaskKind, axes: &[usize]) -> Result<Task, TaskError> {
        let mut sorted = axes.to_vec();
        sorted.sort_unstable();
        sorted.dedup();
        if axes.is_empty() || sorted.len() != axes.len() || sorted.iter().any(|&a| a > 2) {
            return Err(TaskError::BadAxes(axes.to_vec()));
        }
        Ok(Task {
            kind,
            axes: axes.to_vec(),
        })
    }

    fn frame(model: &Model, name: &str) -> Result<usize, TaskError> {
        model
            .frame_id(name)
            .ok_or_else(|| TaskError::UnknownFrame(name.to_string()))
    }

    /// Absolute CoM task on the given world axes.
    pub fn center_of_mass(axes: &[usize]) -> Result<Task, TaskError> {
        Task::cartesian(TaskKind::CenterOfMass, axes)
    }

    /// Absolute position task of a frame's origin.
    pub fn frame_position(model: &Model, frame: &str, axes: &[usize]) -> Result<Task, TaskError> {
        Task::cartesian(
            TaskKind::FramePosition {
                frame: Task::frame(model, frame)?,
            },
            axes,
        )
    }

    /// Relative CoM-to-frame task (eq. 27).
    pub fn relative_com_to_frame(
        model: &Model,
        frame: &str,
        axes: &[usize],
    ) -> Result<Task, TaskError> {
        Task::cartesian(
            TaskKind::RelativeComToFrame {
                frame: Task::frame(model, frame)?,
            },
            axes,
        )
    }

    /// Relative CoM-to-frame task in the frame's axes ([`TaskKind::RelativeComInFrame`]).
    pub fn relative_com_in_frame(
        model: &Model,
        frame: &str,
        axes: &[usize],
    ) -> Result<Task, TaskError> {
        Task::cartesian(
            TaskKind::RelativeComInFrame {
                frame: Task::frame(model, frame)?,
            },
            axes,
        )
    }

    /// Relative position of `frame` with respect to `base`, which must be on different bodies
    /// ([`TaskError::SameBody`]).
    pub fn relative_frame_position(
        model: &Model,
        frame: &str,
        base: &str,
        axes: &[usize],
    ) -> Result<Task, TaskError> {
        let (frame, base) = Task::frame_pair(model, frame, base)?;
        Task::cartesian(TaskKind::RelativeFramePosition { frame, base }, axes)
    }

    /// Relative orientation of `frame` with respect to `base` (3 rows), on different bodies.
    pub fn relative_orientation(model: &Model, frame: &str, base: &str) -> Result<Task, TaskError> {
        let (frame, base) = Task::frame_pair(model, frame, base)?;
        Task::cartesian(TaskKind::RelativeOrientation { frame, base }, &[0, 1, 2])
    }

    /// The ids of two frames that can move relative to each other: on different bodies.
    fn frame_pair(model: &Model, frame: &str, base: &str) -> Result<(usize, usize), TaskError> {
        let (f, b) = (Task::frame(model, frame)?, Task::frame(model, base)?);
        if model.frames()[f].body == model.frames()[b].body {
            return Err(TaskError::SameBody {
                frame: frame.to_string(),
                base: base.to_string(),
            });
        }
        Ok((f, b))
    }

    /// `Ok` if `names` is not empty and names nothing twice.
    fn distinct(what: &'static str, names: &[&str]) -> Result<(), TaskError> {
        if names.is_empty() {
            return Err(TaskError::Empty(what));
        }
        match names
            .iter()
            .enumerate()
            .find(|(i, name)| names[..*i].contains(name))
        {
            Some((_, name)) => Err(TaskError::Duplicate(name.to_string())),
            None => Ok(()),
        }
    }

    /// Planned 6D contacts at the named frames (at least one, each once; e.g. both soles), as
    /// one stacked task so that their wrenches are estimated jointly.
    pub fn contact_frames(model: &Model, names: &[&str]) -> Result<Task, TaskError> {
        Task::distinct("contact", names)?;
        let frames = names
            .iter()
            .map(|n| Task::frame(model, n))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Task {
            kind: TaskKind::FrameMotions { frames },
            axes: Vec::new(),
        })
    }

    /// Joint posture task over named one-DoF joints (at least one, each once).
    pub fn joint_posture(model: &Model, names: &[&str]) -> Result<Task, TaskError> {
        Task::distinct("posture", names)?;
        let joints = names
            .iter()
            .map(|name| {
                let id = model
                    .joint_id(name)
                    .ok_or_else(|| TaskError::UnknownJoint(name.to_string()))?;
                if model.joints()[id].kind == JointKind::FreeFlyer {
                    return Err(TaskError::MultiDofJoint(name.to_string()));
                }
                Ok(id)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Task {
            kind: TaskKind::JointPosture { joints },
            axes: Vec::new(),
        })
    }

    /// The DoFs where each row of the task Jacobian can be non-zero, ascending, one list per
    /// row, closed under ancestors (a union of paths to the root): a frame's rows are
    /// non-zero on the frame body's support (its DoFs and their ancestors, the non-zero
    /// columns of [`mb::frame_jacobian`]), a relative task's on the union of its two frames',
    /// a joint's on its DoF's path to the root; the CoM tasks' rows are dense. Products with a
    /// Jacobian row, and the solve `U y = Jᵀ` of the sparse factorization of `M`, then run
    /// over its support only (the tree's branch-induced sparsity, Featherstone, *RBDA* §6.5).
    pub fn row_supports(&self, model: &Model) -> Vec<Vec<usize>> {
        let dof_support = |dof: usize| -> Vec<usize> {
            let mut dofs: Vec<usize> = model.dof_support(dof).collect();
            dofs.reverse();
            dofs
        };
        let frame_support = |frame: usize| -> Vec<usize> {
            let Some(body) = model.frames()[frame].body else {
                return Vec::new();
            };
            let joint = &model.joints()[body];
            dof_support(joint.idx_v + joint.nv() - 1)
        };
        let union = |a: usize, b: usize| -> Vec<usize> {
            let mut dofs = frame_support(a);
            dofs.extend(frame_support(b));
            dofs.sort_unstable();
            dofs.dedup();
            dofs
        };
        match &self.kind {
            TaskKind::FrameMotions { frames } => frames
                .iter()
                .flat_map(|&frame| std::iter::repeat_n(frame_support(frame), 6))
                .collect(),
            TaskKind::FramePosition { frame } => vec![frame_support(*frame); self.dim()],
            TaskKind::RelativeFramePosition { frame, base }
            | TaskKind::RelativeOrientation { frame, base } => {
                vec![union(*frame, *base); self.dim()]
            }
            TaskKind::JointPosture { joints } => joints
                .iter()
                .map(|&j| dof_support(model.joints()[j].idx_v))
                .collect(),
            TaskKind::CenterOfMass
            | TaskKind::RelativeComToFrame { .. }
            | TaskKind::RelativeComInFrame { .. } => vec![(0..model.nv()).collect(); self.dim()],
        }
    }

    /// A name for the task in messages, with its frames' names: `com relative to 'left_sole'`,
    /// `orientation of 'pelvis' relative to 'left_sole'`, `posture`, `contacts at 'left_sole',
    /// 'right_sole'`.
    pub fn describe(&self, model: &Model) -> String {
        let name = |frame: &usize| {
            model
                .frames()
                .get(*frame)
                .map_or_else(|| format!("frame {frame}"), |f| format!("'{}'", f.name))
        };
        match &self.kind {
            TaskKind::CenterOfMass => "com".into(),
            TaskKind::FramePosition { frame } => format!("position of {}", name(frame)),
            TaskKind::RelativeComToFrame { frame } => format!("com relative to {}", name(frame)),
            TaskKind::RelativeComInFrame { frame } => {
                format!("com in the axes of {}", name(frame))
            }
            TaskKind::RelativeFramePosition { frame, base } => {
                format!("position of {} relative to {}", name(frame), name(base))
            }
            TaskKind::RelativeOrientation { frame, base } => {
                format!("orientation of {} relative to {}", name(frame), name(base))
            }
            TaskKind::JointPosture { .. } => "posture".into(),
            TaskKind::FrameMotions { frames } => format!(
                "contacts at {}",
                frames.iter().map(name).collect::<Vec<_>>().join(", ")
            ),
        }
    }

    /// Dimension of the task coordinate.
    pub fn dim(&self) -> usize {
        match &self.kind {
            TaskKind::JointPosture { joints } => joints.len(),
            TaskKind::FrameMotions { frames } => 6 * frames.len(),
            _ => self.axes.len(),
        }
    }
}

/// Everything MPTC computes for one task at one state; allocated once, reused every cycle.
#[derive(Clone, Debug)]
pub struct TaskState {
    /// Task coordinate `x`.
    pub x: DVector<f64>,
    /// Task velocity `ẋ = J v`.
    pub xdot: DVector<f64>,
    /// Task Jacobian `J` (dim × nv).
    pub jacobian: DMatrix<f64>,
    /// Bias acceleration `J̇ v`.
    pub bias: DVector<f64>,
    /// `Jᵀ` (nv × dim), contiguous columns.
    pub jacobian_t: DMatrix<f64>,
    /// `M⁻¹ Jᵀ` (nv × dim); not formed for a posture over every joint of a free-flyer robot.
    pub minv_jt: DMatrix<f64>,
    /// Task inertia `Λ = (J M⁻¹ Jᵀ)⁻¹` (the paper's `M_k`).
    pub inertia: DMatrix<f64>,
    /// Dynamically consistent pseudo-inverse of `Jᵀ`, `T = Λ J M⁻¹` (eq. 15).
    pub pinv: DMatrix<f64>,
    /// `Tᵀ` (nv × dim), contiguous columns.
    pub pinv_t: DMatrix<f64>,
    /// Gravity task force `T τ_g` (first term of eq. 16).
    pub gravity_force: DVector<f64>,
    /// Nonlinear task force `T h − Λ J̇ v`.
    pub nonlinear_force: DVector<f64>,
    pub(crate) frame_jacobian: Matrix6xX<f64>,
    /// A posture task over every joint of a free-flyer robot, in DoF order: its task dynamics
    /// have a closed form (see [`crate::mptc::update_task_dynamics`]).
    pub(crate) full_posture: bool,
    /// `M_bb⁻¹ M_bj` (6 × dim) of the closed form.
    pub(crate) base_coupling: DMatrix<f64>,
    /// One row of `Λ⁻¹` while it is formed (dim).
    pub(crate) row_scratch: Vec<f64>,
    /// [`Task::row_supports`] of the task.
    pub supports: Vec<Vec<usize>>,
}

impl TaskState {
    pub fn new(model: &Model, task: &Task) -> TaskState {
        let (n, nv) = (task.dim(), model.nv());
        TaskState {
            x: DVector::zeros(n),
            xdot: DVector::zeros(n),
            jacobian: DMatrix::zeros(n, nv),
            bias: DVector::zeros(n),
            jacobian_t: DMatrix::zeros(nv, n),
            minv_jt: DMatrix::zeros(nv, n),
            inertia: DMatrix::zeros(n, n),
            pinv: DMatrix::zeros(n, nv),
            pinv_t: DMatrix::zeros(nv, n),
            gravity_force: DVector::zeros(n),
            nonlinear_force: DVector::zeros(n),
            frame_jacobian: Matrix6xX::zeros(nv),
            full_posture: is_full_posture(model, task),
            base_coupling: DMatrix::zeros(6, n),
            row_scratch: vec![0.0; n],
            supports: task.row_supports(model),
        }
    }
}

/// Whether `task` is a posture over all joints of a free-flyer robot, row r on DoF 6 + r.
fn is_full_posture(model: &Model, task: &Task) -> bool {
    let TaskKind::JointPosture { joints } = &task.kind else {
        return false;
    };
    model.joints().first().map(|j| j.kind) == Some(JointKind::FreeFlyer)
        && joints.len() + 6 == model.nv()
        && joints
            .iter()
            .enumerate()
            .all(|(r, &j)| model.joints()[j].idx_v == 6 + r && model.joints()[j].nv() == 1)
}

impl Task {
    /// Task coordinate, Jacobian, velocity and bias from a `data` prepared by
    /// [`crate::update_dynamics`] at `(q, v)`.
    pub fn update_kinematics(
        &self,
        model: &Model,
        data: &Data,
        q: &[f64],
        v: &[f64],
        state: &mut TaskState,
    ) {
        debug_assert!(
            [
                Pass::FramePlacements,
                Pass::SubtreeMasses,
                Pass::Accelerations
            ]
            .into_iter()
            .all(|pass| data.holds(pass)),
            "Task::update_kinematics: data is not prepared by update_dynamics for this state"
        );
        state.x.as_mut_slice().fill(0.0);
        state.bias.as_mut_slice().fill(0.0);
        state.jacobian.as_mut_slice().fill(0.0);
        match &self.kind {
            TaskKind::CenterOfMass => add_com(self, data, state, 1.0),
            TaskKind::FramePosition { frame } => add_frame(self, model, data, *frame, state, 1.0),
            TaskKind::RelativeComToFrame { frame } => {
                add_com(self, data, state, 1.0);
                add_frame(self, model, data, *frame, state, -1.0);
            }
            TaskKind::RelativeComInFrame { frame } => {
                relative_com_in_frame(&self.axes, (model, data), v, *frame, state);
            }
            TaskKind::RelativeFramePosition { frame, base } => {
                add_frame(self, model, data, *frame, state, 1.0);
                add_frame(self, model, data, *base, state, -1.0);
            }
            TaskKind::RelativeOrientation { frame, base } => {
                relative_orientation(model, data, *frame, *base, state);
            }
            TaskKind::FrameMotions { frames } => {
                for (i, &frame) in frames.iter().enumerate() {
                    add_frame_motion(model, data, frame, 6 * i, state);
                }
            }
            TaskKind::JointPosture { joints } => {
                for (r, &j) in joints.iter().enumerate() {
                    let joint = &model.joints()[j];
                    state.x[r] = q[joint.idx_q];
                    state.jacobian[(r, joint.idx_v)] = 1.0;
                }
            }
        }
        // ẋ = J v, each row over its support (the other entries of the row are zero).
        for (r, support) in state.supports.iter().enumerate() {
            state.xdot[r] = support.iter().map(|&c| state.jacobian[(r, c)] * v[c]).sum();
        }
    }
}

/// Adds `sign ×` the kept `axes` of a 3D point, its 3×nv Jacobian and its bias acceleration
/// to a task's coordinate `x`, bias `b` and Jacobian `j`.
#[allow(clippy::too_many_arguments)]
fn add_point<S: RawStorage<f64, U3, Dyn>>(
    axes: &[usize],
    sign: f64,
    point: &Vector3<f64>,
    point_bias: &Vector3<f64>,
    point_jacobian: &Matrix<f64, U3, Dyn, S>,
    x: &mut DVector<f64>,
    b: &mut DVector<f64>,
    j: &mut DMatrix<f64>,
) {
    for (r, &axis) in axes.iter().enumerate() {
        x[r] += sign * point[axis];
        b[r] += sign * point_bias[axis];
        for c in 0..point_jacobian.ncols() {
            j[(r, c)] += sign * point_jacobian[(axis, c)];
        }
    }
}

fn add_com(task: &Task, data: &Data, state: &mut TaskState, sign: f64) {
    let TaskState {
        x, bias, jacobian, ..
    } = state;
    add_point(
        &task.axes,
        sign,
        &data.com,
        &data.com_bias_acceleration,
        &data.com_jacobian,
        x,
        bias,
        jacobian,
    );
}

fn add_frame(
    task: &Task,
    model: &Model,
    data: &Data,
    frame: usize,
    state: &mut TaskState,
    sign: f64,
) {
    let TaskState {
        x,
        bias,
        jacobian,
        frame_jacobian,
        ..
    } = state;
    mb::frame_jacobian(model, data, frame, frame_jacobian);
    let a = mb::frame_bias_acceleration(model, data, frame);
    let linear_bias = Vector3::new(a[0], a[1], a[2]);
    let point = data.o_m_f[frame].translation;
    let linear_jacobian = frame_jacobian.fixed_rows::<3>(0);
    add_point(
        &task.axes,
        sign,
        &point,
        &linear_bias,
        &linear_jacobian,
        x,
        bias,
        jacobian,
    );
}

fn angular(v: &Vector6<f64>) -> Vector3<f64> {
    v.fixed_rows::<3>(3).into()
}

/// `x = log(R_bᵀ R_f)`, the rotation of `frame` relative to `base` in `base`'s axes, with
/// `ẋ = R_bᵀ (ω_f − ω_b)`, `J = R_bᵀ (J_ω,f − J_ω,b)` and
/// `J̇ v = R_bᵀ (α_f − α_b − ω_b × (ω_f − ω_b))`.
fn relative_orientation(
    model: &Model,
    data: &Data,
    frame: usize,
    base: usize,
    state: &mut TaskState,
) {
    mb::frame_jacobian(model, data, frame, &mut state.frame_jacobian);
    state
        .jacobian
        .copy_from(&state.frame_jacobian.fixed_rows::<3>(3));
    mb::frame_jacobian(model, data, base, &mut state.frame_jacobian);
    state.jacobian -= state.frame_jacobian.fixed_rows::<3>(3);
    let (r_f, r_b) = (data.o_m_f[frame].rotation, data.o_m_f[base].rotation);
    let rotation_t = r_b.transpose();
    state.x.copy_from(&mb::spatial::log3(&(rotation_t * r_f)));
    let omega = |f| angular(&mb::frame_velocity(model, data, f));
    let alpha = |f| angular(&mb::frame_bias_acceleration(model, data, f));
    let omega_b = omega(base);
    let b = rotation_t * (alpha(frame) - alpha(base) - omega_b.cross(&(omega(frame) - omega_b)));
    state.bias.copy_from(&b);
    for c in 0..model.nv() {
        let mut column = state.jacobian.fixed_view_mut::<3, 1>(0, c);
        let world: Vector3<f64> = column.clone_owned();
        column.copy_from(&(rotation_t * world));
    }
}

/// `x = R_fᵀ d` with `d = p_com − p_f`: `ẋ = R_fᵀ (ḋ − ω × d)`, so
/// `J = R_fᵀ (J_com − J_v,f + [d]× J_ω,f)` and
/// `J̇ v = R_fᵀ (a_com − a_f − α_f × d − 2 ω × ḋ + ω × (ω × d))` (bias accelerations `a`, `α`),
/// kept rows `axes` of the frame's axes.
fn relative_com_in_frame(
    axes: &[usize],
    (model, data): (&Model, &Data),
    v: &[f64],
    frame: usize,
    state: &mut TaskState,
) {
    mb::frame_jacobian(model, data, frame, &mut state.frame_jacobian);
    let placement = &data.o_m_f[frame];
    let rotation_t = placement.rotation.transpose();
    let d = data.com - placement.translation;
    let skew_d = mb::spatial::skew(&d);
    let twist = mb::frame_velocity(model, data, frame);
    let bias = mb::frame_bias_acceleration(model, data, frame);
    let (velocity, omega) = (Vector3::new(twist[0], twist[1], twist[2]), angular(&twist));
    let mut com_velocity = Vector3::zeros();
    for (c, &vc) in v.iter().enumerate() {
        com_velocity += data.com_jacobian.column(c) * vc;
    }
    let d_dot = com_velocity - velocity;
    let linear_bias = Vector3::new(bias[0], bias[1], bias[2]);
    let relative_bias = data.com_bias_acceleration
        - linear_bias
        - angular(&bias).cross(&d)
        - 2.0 * omega.cross(&d_dot)
        + omega.cross(&omega.cross(&d));
    let x = rotation_t * d;
    let b = rotation_t * relative_bias;
    for (r, &axis) in axes.iter().enumerate() {
        state.x[r] = x[axis];
        state.bias[r] = b[axis];
    }
    for c in 0..model.nv() {
        let linear = data.com_jacobian.column(c) - state.frame_jacobian.fixed_view::<3, 1>(0, c);
        let angular = state.frame_jacobian.fixed_view::<3, 1>(3, c);
        let local = rotation_t * (linear + skew_d * angular);
        for (r, &axis) in axes.iter().enumerate() {
            state.jacobian[(r, c)] = local[axis];
        }
    }
}

/// Rows `row0 .. row0 + 6` of a stacked contact task: the frame's 6D Jacobian and bias.
fn add_frame_motion(model: &Model, data: &Data, frame: usize, row0: usize, state: &mut TaskState) {
    let TaskState {
        x,
        bias,
        jacobian,
        frame_jacobian,
        ..
    } = state;
    mb::frame_jacobian(model, data, frame, frame_jacobian);
    let a = mb::frame_bias_acceleration(model, data, frame);
    let p = data.o_m_f[frame].translation;
    for r in 0..6 {
        x[row0 + r] = if r < 3 { p[r] } else { 0.0 };
        bias[row0 + r] = a[r];
        for c in 0..frame_jacobian.ncols() {
            jacobian[(row0 + r, c)] = frame_jacobian[(r, c)];
        }
    }
}

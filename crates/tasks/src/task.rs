//! The paper's tasks (Sec. IV) for any model: what each controls, built and validated by name.

use saffron_multibody::{JointKind, Model};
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
    /// columns of [`saffron_multibody::frame_jacobian`]), a relative task's on the union of its two frames',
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

//! Joint models: the joint transform `X_J(q)` and the motion subspace `S`
//! (Featherstone, *RBDA*, Table 4.1).

use crate::spatial::{Force, Motion, Se3};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// The kinds of joint Saffron models. Fixed URDF joints never appear here: they are merged
/// into their parent body when the model is built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// Floating base: q = [x, y, z, qx, qy, qz, qw], v = [linear, angular] in the child frame.
    FreeFlyer,
    /// Rotation about a unit axis of the joint frame, bounded by limits.
    Revolute { axis: Unit<Vector3<f64>> },
    /// Rotation about a unit axis, unbounded. One angle (nq = 1), unlike Pinocchio's (cos, sin).
    Continuous { axis: Unit<Vector3<f64>> },
    /// Translation along a unit axis of the joint frame.
    Prismatic { axis: Unit<Vector3<f64>> },
}

/// The motion subspace `S` of a joint, in the joint's child frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MotionSubspace {
    /// One degree of freedom: `S` is a single constant twist.
    Axis(Motion),
    /// Six degrees of freedom with `S = I₆` (the free-flyer).
    Identity,
}

impl JointKind {
    pub fn nq(&self) -> usize {
        match self {
            JointKind::FreeFlyer => 7,
            _ => 1,
        }
    }

    pub fn nv(&self) -> usize {
        match self {
            JointKind::FreeFlyer => 6,
            _ => 1,
        }
    }

    /// Name used in `saffron inspect` output.
    pub fn type_name(&self) -> &'static str {
        match self {
            JointKind::FreeFlyer => "free-flyer",
            JointKind::Revolute { .. } => "revolute",
            JointKind::Continuous { .. } => "continuous",
            JointKind::Prismatic { .. } => "prismatic",
        }
    }

    pub fn motion_subspace(&self) -> MotionSubspace {
        match self {
            JointKind::FreeFlyer => MotionSubspace::Identity,
            JointKind::Revolute { axis } | JointKind::Continuous { axis } => {
                MotionSubspace::Axis(Motion::new(Vector3::zeros(), axis.into_inner()))
            }
            JointKind::Prismatic { axis } => {
                MotionSubspace::Axis(Motion::new(axis.into_inner(), Vector3::zeros()))
            }
        }
    }

    /// The joint transform `X_J(q)` (child frame in the joint's parent-side frame);
    /// `q` is this joint's slice of the configuration.
    #[inline]
    pub fn transform(&self, q: &[f64]) -> Se3 {
        match self {
            JointKind::FreeFlyer => {
                let quat = crate::configuration::free_flyer_rotation(q);
                Se3::from_quaternion(&quat, Vector3::new(q[0], q[1], q[2]))
            }
            JointKind::Revolute { axis } | JointKind::Continuous { axis } => Se3::new(
                Rotation3::from_axis_angle(axis, q[0]).into_inner(),
                Vector3::zeros(),
            ),
            JointKind::Prismatic { axis } => {
                Se3::new(Matrix3::identity(), axis.into_inner() * q[0])
            }
        }
    }

    /// Joint twist `S q̇` in the child frame; `qd` is this joint's slice of v.
    #[inline]
    pub fn velocity(&self, qd: &[f64]) -> Motion {
        match self.motion_subspace() {
            MotionSubspace::Identity => Motion::new(
                Vector3::new(qd[0], qd[1], qd[2]),
                Vector3::new(qd[3], qd[4], qd[5]),
            ),
            MotionSubspace::Axis(s) => s * qd[0],
        }
    }

    /// Projection `Sᵀ f` of a body force onto the joint's DoFs, written to `out`.
    #[inline]
    pub fn project_force(&self, f: &Force, out: &mut [f64]) {
        match self.motion_subspace() {
            MotionSubspace::Identity => out.copy_from_slice(f.to_vector().as_slice()),
            MotionSubspace::Axis(s) => out[0] = s.dot(f),
        }
    }
}

//! The paper's three controllers (Sec. V) on the SAFF model, each a [`TaskForceController`]
//! with one or two vertical tasks. z is up here; the paper's z points down.
//!
//! | controller | tasks | contact forces |
//! |---|---|---|
//! | `absolute-com` (Sec. V-A, eq. 37) | CoM height | estimated: foot acceleration 0 (eq. 13) |
//! | `absolute-com-foot` (Sec. V-B, eqs. 44–45) | CoM height, foot height | commanded (pseudo-control) |
//! | `rcf` (Sec. V-C, eq. 57) | CoM height above the foot | estimated: foot acceleration 0 |

use crate::task_force::{Allocation, TaskForceController};
use nalgebra::DVector;
use saffron_multibody::Model;
use saffron_tasks::{Task, TaskError, TaskGains, TaskReference};

/// The vertical world axis.
const Z: [usize; 1] = [2];

/// Name of SAFF's foot link in `models/saff.urdf`.
pub const FOOT_FRAME: &str = "foot";

/// Which of the paper's controllers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SaffControllerKind {
    AbsoluteCom,
    AbsoluteComFoot,
    Rcf,
}

impl SaffControllerKind {
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "absolute-com" => Some(Self::AbsoluteCom),
            "absolute-com-foot" => Some(Self::AbsoluteComFoot),
            "rcf" => Some(Self::Rcf),
            _ => None,
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Self::AbsoluteCom => "absolute-com",
            Self::AbsoluteComFoot => "absolute-com-foot",
            Self::Rcf => "rcf",
        }
    }
}

/// Gains: `stiffness`/`damping` are `k_R, d_R` for RCF and `k_com, d_com` for the absolute
/// controllers; `foot_*` are `k_2, d_2` (absolute-com-foot only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SaffGains {
    pub stiffness: f64,
    pub damping: f64,
    pub foot_stiffness: f64,
    pub foot_damping: f64,
}

/// A reference for the relative coordinate `z_R` (CoM height above the foot): value, rate and
/// acceleration at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelativeReference {
    pub z: f64,
    pub zdot: f64,
    pub zddot: f64,
}

/// One of the paper's controllers on a SAFF model, with its task references.
pub struct SaffController {
    pub kind: SaffControllerKind,
    pub(crate) inner: TaskForceController,
    references: Vec<TaskReference>,
}

fn scalar_reference(z: f64, zdot: f64, zddot: f64) -> TaskReference {
    TaskReference {
        x: DVector::from_element(1, z),
        xdot: DVector::from_element(1, zdot),
        xddot: DVector::from_element(1, zddot),
    }
}

/// Writes a scalar reference in place (no allocation per cycle).
fn set_scalar(reference: &mut TaskReference, z: f64, zdot: f64, zddot: f64) {
    reference.x[0] = z;
    reference.xdot[0] = zdot;
    reference.xddot[0] = zddot;
}

impl SaffController {
    /// The task-force controller underneath (read-only): its tasks, gains, last cycle's
    /// states and inputs.
    pub fn task_force(&self) -> &TaskForceController {
        &self.inner
    }

    /// Task `task`'s gains to change (see [`TaskForceController::task_gains_mut`]).
    pub fn task_gains_mut(&mut self, task: usize) -> Option<&mut TaskGains> {
        self.inner.task_gains_mut(task)
    }

    pub fn new(
        model: &Model,
        kind: SaffControllerKind,
        gains: SaffGains,
    ) -> Result<Self, TaskError> {
        let main = TaskGains::uniform(1, gains.stiffness, gains.damping);
        let foot = Task::frame_position(model, FOOT_FRAME, &Z)?;
        let (tasks, allocation) = match kind {
            SaffControllerKind::AbsoluteCom => (
                vec![(Task::center_of_mass(&Z)?, main)],
                Allocation::ContactEstimate,
            ),
            SaffControllerKind::AbsoluteComFoot => (
                vec![
                    (Task::center_of_mass(&Z)?, main),
                    (
                        foot.clone(),
                        TaskGains::uniform(1, gains.foot_stiffness, gains.foot_damping),
                    ),
                ],
                Allocation::PseudoControl,
            ),
            SaffControllerKind::Rcf => (
                vec![(Task::relative_com_to_frame(model, FOOT_FRAME, &Z)?, main)],
                Allocation::ContactEstimate,
            ),
        };
        let references = tasks
            .iter()
            .map(|_| scalar_reference(0.0, 0.0, 0.0))
            .collect();
        let inner = TaskForceController::new(model, tasks, vec![foot], allocation);
        Ok(SaffController {
            kind,
            inner,
            references,
        })
    }

    /// Sets the task references from the relative reference `z_R,ref(t)`: the absolute
    /// controllers track `z_com,ref = ground + z_R,ref` and a foot on the original ground.
    pub fn set_reference(&mut self, relative: RelativeReference, ground: f64) {
        let RelativeReference { z, zdot, zddot } = relative;
        match self.kind {
            SaffControllerKind::Rcf => set_scalar(&mut self.references[0], z, zdot, zddot),
            SaffControllerKind::AbsoluteCom => {
                set_scalar(&mut self.references[0], ground + z, zdot, zddot)
            }
            SaffControllerKind::AbsoluteComFoot => {
                set_scalar(&mut self.references[0], ground + z, zdot, zddot);
                set_scalar(&mut self.references[1], ground, 0.0, 0.0);
            }
        }
    }

    pub fn references(&self) -> &[TaskReference] {
        &self.references
    }

    /// The joint force `τ_j` for the state `q = [z_trunk, z_foot − z_trunk]`, `v = q̇`.
    pub fn torque(
        &mut self,
        model: &Model,
        data: &mut saffron_multibody::Data,
        q: &[f64],
        v: &[f64],
    ) -> Result<f64, crate::ControlError> {
        Ok(self.inner.compute(model, data, q, v, &self.references)?[0])
    }

    /// The controller's own Lyapunov function (eq. 14, summed over its tasks) at the last state.
    pub fn lyapunov(&self) -> f64 {
        self.inner.lyapunov(&self.references)
    }
}

//! Joint torques into rapier's multibody, by either [`TorqueMechanism`] (see the module docs of
//! [`super`]: *Joint torques*).

use super::convert::{quat_to_na, to_glam, to_na};
use super::multibody::{multibody, multibody_mut, Articulation};
use super::state::check_input;
use super::{RapierError, RapierSim};

/// Stiffness (N·m/rad or N/m) of the joint spring that carries the joint torque in
/// [`TorqueMechanism::JointSpring`]. Its side effects scale with it (see the module docs); its
/// rest offset `τ/k` is represented to f64 precision relative to `τ`, whatever `k`.
pub const TORQUE_SPRING_STIFFNESS: f64 = 1e-9;

/// How joint torques reach rapier's multibody.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TorqueMechanism {
    /// An implicit joint spring of negligible stiffness whose rest position carries `τ/k`: an
    /// exact generalized force on the joint's DoF.
    #[default]
    JointSpring,
    /// Equal and opposite force/torque pairs on the child and parent rigid bodies.
    BodyPairs,
}

impl RapierSim {
    /// Sets the joint torques (length nv) applied during the following steps, until changed.
    /// Entries of the free-flyer's six DoFs are ignored (the base is not actuated).
    ///
    /// # Errors
    /// Wrong length, or a non-finite entry: [`RapierError::NonFiniteTorque`] names the joint and
    /// the step it was meant for. The torques are then unchanged.
    pub fn apply_joint_torques(&mut self, tau: &[f64]) -> Result<(), RapierError> {
        if let Err(e) = check_input("tau", tau, self.nv, &self.v_names) {
            return Err(match e {
                RapierError::NonFiniteInput { quantity, value } => RapierError::NonFiniteTorque {
                    step: self.steps + 1,
                    quantity,
                    value,
                },
                other => other,
            });
        }
        self.tau.copy_from_slice(tau);
        Ok(())
    }

    /// The joint torques in use.
    pub fn joint_torques(&self) -> &[f64] {
        &self.tau
    }

    /// Hands the joint torques in use to rapier for the coming step.
    pub(super) fn push_torques(&mut self) {
        let Articulation::Multibody { index, .. } = self.articulation else {
            return;
        };
        match self.torque_mechanism {
            TorqueMechanism::JointSpring => {
                let mb = multibody_mut(&mut self.world.multibody_joints, index);
                for d in &self.dofs {
                    let link = mb.link_mut(d.link).expect("link exists");
                    let q = link.joint.coords()[d.coord];
                    let k = TORQUE_SPRING_STIFFNESS;
                    link.joint.set_spring(d.coord, k, q + self.tau[d.iv] / k);
                }
            }
            TorqueMechanism::BodyPairs => {
                for &h in &self.bodies {
                    self.world.bodies[h].reset_forces(false);
                    self.world.bodies[h].reset_torques(false);
                }
                let mb = multibody(&self.world.multibody_joints, index);
                for d in &self.dofs {
                    let tau = self.tau[d.iv];
                    if tau == 0.0 {
                        continue;
                    }
                    let child_pose = *mb.link(d.link).expect("link exists").local_to_world();
                    let axis = quat_to_na(child_pose.rotation) * d.axis * tau;
                    let child_com = to_na(child_pose * to_glam(&self.local_com[d.joint]));
                    let child = self.bodies[d.joint];
                    if d.prismatic {
                        self.world.bodies[child].add_force(to_glam(&axis), false);
                    } else {
                        self.world.bodies[child].add_torque(to_glam(&axis), false);
                    }
                    let Some(p) = d.parent else {
                        continue; // The world takes the reaction.
                    };
                    let parent = self.bodies[p];
                    if d.prismatic {
                        let parent_pose = *self.world.bodies[parent].position();
                        let parent_com = to_na(parent_pose * to_glam(&self.local_com[p]));
                        let moment = (child_com - parent_com).cross(&(-axis));
                        self.world.bodies[parent].add_force(to_glam(&(-axis)), false);
                        self.world.bodies[parent].add_torque(to_glam(&moment), false);
                    } else {
                        self.world.bodies[parent].add_torque(to_glam(&(-axis)), false);
                    }
                }
            }
        }
    }
}

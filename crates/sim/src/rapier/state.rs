//! The state in Saffron's conventions (Pinocchio's free-flyer `q`, `v`) and in rapier's
//! (the floating root's frame at its centre of mass, `[v_com, ω]`, rapier's generalized
//! coordinate order): setting it, reading it back after a step, and rapier's own view of it
//! for diagnostics.

use super::convert::{pose_to_se3, quat_to_glam, quat_to_na, to_glam, to_na};
use super::multibody::{multibody, multibody_mut, translation, Articulation};
use super::{RapierError, RapierSim};
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};
use rapier3d_f64::math::Pose;
use saffron_multibody::spatial::Se3;
use saffron_multibody::{JointKind, Model};

impl RapierSim {
    /// The current state `(q, v)` in Saffron's conventions (Pinocchio's free-flyer).
    pub fn state(&self) -> (&DVector<f64>, &DVector<f64>) {
        (&self.q, &self.v)
    }

    /// Sets the state `(q, v)` in Saffron's conventions. The base quaternion is normalized.
    ///
    /// # Errors
    /// Wrong lengths, non-finite entries or a zero quaternion; the state is then unchanged.
    pub fn set_state(&mut self, q: &[f64], v: &[f64]) -> Result<(), RapierError> {
        check_input("q", q, self.nq, &self.q_names)?;
        check_input("v", v, self.nv, &self.v_names)?;
        match self.articulation {
            Articulation::Static => {}
            Articulation::Single { body } => {
                let (pose, lin, ang) = self.root_to_rapier(q, v)?;
                let rb = &mut self.world.bodies[body];
                rb.set_position(pose, true);
                rb.set_linvel(lin, true);
                rb.set_angvel(ang, true);
            }
            Articulation::Multibody { index, root_free } => {
                self.gen_scratch.fill(0.0);
                let root = if root_free {
                    let (pose, lin, ang) = self.root_to_rapier(q, v)?;
                    self.world.bodies[self.bodies[0]].set_position(pose, true);
                    Some((lin, ang))
                } else {
                    None
                };
                let mb = multibody_mut(&mut self.world.multibody_joints, index);
                for d in &self.dofs {
                    let current = mb.link(d.link).expect("link exists").joint().coords()[d.coord];
                    self.gen_scratch[d.gen] = q[d.iq] - current;
                }
                mb.apply_displacements(&self.gen_scratch);
                let mut vel = mb.generalized_velocity_mut();
                if let Some((lin, ang)) = root {
                    for k in 0..3 {
                        vel[k] = lin[k];
                        vel[3 + k] = ang[k];
                    }
                }
                for d in &self.dofs {
                    vel[d.gen] = v[d.iv];
                }
                mb.forward_kinematics(&self.world.bodies, true);
                mb.update_rigid_bodies(&mut self.world.bodies, true);
            }
        }
        self.read_state();
        for c in &mut self.contacts {
            c.in_contact = false;
            c.normal_force = Vector3::zeros();
        }
        Ok(())
    }

    /// Rapier's generalized velocity in Saffron's DoF order: `[v_com, ω]` of a floating root
    /// (world axes, centre-of-mass velocity of the root body), then the joint rates.
    /// `None` unless the model is a rapier multibody.
    pub fn rapier_velocity(&self) -> Option<DVector<f64>> {
        let mb = self.multibody()?;
        Some(self.to_saffron_order(&mb.generalized_velocity().into_owned()))
    }

    /// Rapier's generalized accelerations of the last substep (free of constraints: gravity,
    /// Coriolis, applied forces), same coordinates as [`RapierSim::rapier_velocity`].
    pub fn rapier_free_acceleration(&self) -> Option<DVector<f64>> {
        let mb = self.multibody()?;
        Some(self.to_saffron_order(&mb.generalized_acceleration().into_owned()))
    }

    /// Rapier's joint-space mass matrix at the current configuration, in the coordinates of
    /// [`RapierSim::rapier_velocity`] (so `M_rapier = Xᵀ M_saffron X` with `v_saffron = X v_rapier`).
    /// Assembled by rapier (`Multibody::dof_inverse_inertia`, which refactors `M` with `dt = 0`),
    /// then rebuilt from its LU factors. Allocates; for diagnostics.
    pub fn rapier_mass_matrix(&mut self) -> Option<DMatrix<f64>> {
        let Articulation::Multibody { index, .. } = self.articulation else {
            return None;
        };
        let mb = self.world.multibody_joints.get_multibody_mut(index)?;
        mb.dof_inverse_inertia(&self.world.bodies);
        let m = mb.inv_augmented_mass().matrix();
        let n = m.nrows();
        let mut out = DMatrix::zeros(n, n);
        let order = self.gen_order();
        for (i, &gi) in order.iter().enumerate() {
            for (j, &gj) in order.iter().enumerate() {
                out[(i, j)] = m[(gi, gj)];
            }
        }
        Some(out)
    }

    /// World pose of a Model body's Saffron frame, as rapier holds it.
    pub fn body_pose(&self, body: usize) -> Se3 {
        let rb = &self.world.bodies[self.bodies[body]];
        let offset = if body == 0 {
            self.root_com
        } else {
            Vector3::zeros()
        };
        pose_to_se3(rb.position()).compose(&translation(-offset))
    }

    fn multibody(&self) -> Option<&rapier3d_f64::prelude::Multibody> {
        match self.articulation {
            Articulation::Multibody { index, .. } => {
                self.world.multibody_joints.get_multibody(index)
            }
            _ => None,
        }
    }

    /// Rapier generalized index of each Saffron DoF.
    fn gen_order(&self) -> Vec<usize> {
        let mut order = vec![0; self.nv];
        if matches!(
            self.articulation,
            Articulation::Multibody {
                root_free: true,
                ..
            }
        ) {
            for (k, o) in order.iter_mut().enumerate().take(6) {
                *o = k;
            }
        }
        for d in &self.dofs {
            order[d.iv] = d.gen;
        }
        order
    }

    fn to_saffron_order(&self, x: &DVector<f64>) -> DVector<f64> {
        let order = self.gen_order();
        DVector::from_iterator(self.nv, order.iter().map(|&g| x[g]))
    }

    /// Rapier pose, centre-of-mass velocity and angular velocity (world) of the floating root.
    fn root_to_rapier(
        &self,
        q: &[f64],
        v: &[f64],
    ) -> Result<(Pose, rapier3d_f64::math::Vector, rapier3d_f64::math::Vector), RapierError> {
        let quat = saffron_multibody::configuration::free_flyer_quaternion(q);
        if quat.norm() < 1e-12 {
            return Err(RapierError::NonFiniteInput {
                quantity: "q[3..7] (base quaternion, zero)".into(),
                value: quat.norm(),
            });
        }
        let r = UnitQuaternion::from_quaternion(quat);
        let c_world = r * self.root_com;
        let com = Vector3::new(q[0], q[1], q[2]) + c_world;
        let omega = r * Vector3::new(v[3], v[4], v[5]);
        let v_com = r * Vector3::new(v[0], v[1], v[2]) + omega.cross(&c_world);
        Ok((
            Pose::from_parts(to_glam(&com), quat_to_glam(&r)),
            to_glam(&v_com),
            to_glam(&omega),
        ))
    }

    /// Writes the floating root's Saffron `q[0..7]`, `v[0..6]` from its rapier pose and velocity.
    fn write_root(&mut self, pose: &Pose, v_com: Vector3<f64>, omega: Vector3<f64>) {
        let r = quat_to_na(pose.rotation);
        let c_world = r * self.root_com;
        let origin = to_na(pose.translation) - c_world;
        let v_origin = v_com - omega.cross(&c_world);
        let v_lin = r.inverse_transform_vector(&v_origin);
        let v_ang = r.inverse_transform_vector(&omega);
        // Keep rapier's quaternion as is (its sign is continuous along the trajectory).
        let rot = pose.rotation;
        let n = (rot.x * rot.x + rot.y * rot.y + rot.z * rot.z + rot.w * rot.w).sqrt();
        self.q.as_mut_slice()[..7].copy_from_slice(&[
            origin.x,
            origin.y,
            origin.z,
            rot.x / n,
            rot.y / n,
            rot.z / n,
            rot.w / n,
        ]);
        self.v.as_mut_slice()[..6]
            .copy_from_slice(&[v_lin.x, v_lin.y, v_lin.z, v_ang.x, v_ang.y, v_ang.z]);
    }

    /// Reads `q`, `v` back from rapier.
    pub(super) fn read_state(&mut self) {
        match self.articulation {
            Articulation::Static => {}
            Articulation::Single { body } => {
                let rb = &self.world.bodies[body];
                let (pose, lin, ang) = (*rb.position(), to_na(rb.linvel()), to_na(rb.angvel()));
                self.write_root(&pose, lin, ang);
            }
            Articulation::Multibody { index, root_free } => {
                let mb = multibody(&self.world.multibody_joints, index);
                let vel = mb.generalized_velocity();
                for d in &self.dofs {
                    self.q[d.iq] = mb.link(d.link).expect("link exists").joint().coords()[d.coord];
                    self.v[d.iv] = vel[d.gen];
                }
                if root_free {
                    let pose = *mb.link(0).expect("root link").local_to_world();
                    let lin = Vector3::new(vel[0], vel[1], vel[2]);
                    let ang = Vector3::new(vel[3], vel[4], vel[5]);
                    self.write_root(&pose, lin, ang);
                }
            }
        }
    }
}

/// Refuses an input of the wrong length or with a non-finite entry (named after the coordinate).
pub(super) fn check_input(
    quantity: &'static str,
    x: &[f64],
    expected: usize,
    names: &[String],
) -> Result<(), RapierError> {
    if x.len() != expected {
        return Err(RapierError::WrongLength {
            quantity,
            expected,
            got: x.len(),
        });
    }
    if let Some(k) = x.iter().position(|x| !x.is_finite()) {
        let name = &names[k];
        let quantity = match quantity {
            "tau" => format!("tau{}", &name[1..]),
            _ => name.clone(),
        };
        return Err(RapierError::NonFiniteInput {
            quantity,
            value: x[k],
        });
    }
    Ok(())
}

/// `q[k] (…)`, `v[k] (…)` names for error messages.
pub(super) fn coordinate_names(model: &Model) -> (Vec<String>, Vec<String>) {
    let mut q = Vec::with_capacity(model.nq());
    let mut v = Vec::with_capacity(model.nv());
    for joint in model.joints() {
        match joint.kind {
            JointKind::FreeFlyer => {
                for (k, what) in ["x", "y", "z", "qx", "qy", "qz", "qw"].iter().enumerate() {
                    q.push(format!("q[{}] (base {what})", joint.idx_q + k));
                }
                for (k, what) in ["vx", "vy", "vz", "wx", "wy", "wz"].iter().enumerate() {
                    v.push(format!("v[{}] (base {what})", joint.idx_v + k));
                }
            }
            _ => {
                q.push(format!("q[{}] (joint '{}')", joint.idx_q, joint.name));
                v.push(format!("v[{}] (joint '{}')", joint.idx_v, joint.name));
            }
        }
    }
    (q, v)
}

//! The references: set at construction, re-anchored when the detected contacts change, and the
//! lost feet sent back down beside the stance foot.

use super::{InverseDynamicsController, TOUCHDOWN_SEARCH_DEPTH};
use nalgebra::{Matrix3, Vector3, Vector6};
use saffron_multibody::spatial::{log3, Se3};
use saffron_multibody::{self as mb, Data, Model};

/// The nominal foot orientation `nominal` turned about the vertical to the heading of
/// `current`: `R_z(ψ − ψ_nom) R_nom`, with each heading `ψ` the direction of the frame's x
/// axis projected on the ground (its y axis when x is within 1e-6 of vertical). Nominal feet
/// standing flat stay flat at any heading.
pub(super) fn levelled(nominal: &Matrix3<f64>, current: &Matrix3<f64>) -> Matrix3<f64> {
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
pub(super) fn pose_error(pose: &Se3, reference: &Se3) -> Vector6<f64> {
    let p = pose.translation - reference.translation;
    let r = log3(&(pose.rotation * reference.rotation.transpose()));
    Vector6::new(p.x, p.y, p.z, r.x, r.y, r.z)
}

impl InverseDynamicsController {
    /// References = the task values at `q`; they also become the nominal CoM and foot poses.
    pub(super) fn set_references_at(&mut self, model: &Model, data: &mut Data, q: &[f64]) {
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
            let joint = &model.joints()[model.dof_joint(dof)];
            self.posture_reference[r] = q[joint.idx_q];
        }
    }

    /// When the detected contacts change (touchdown or loss). Let `p̄` be the mean position
    /// of the active feet at `q` (of every foot when none is active) and `p̄_nom` that of the
    /// same feet at construction, `s = p̄ − p̄_nom` the support's displacement.
    /// - An active foot's reference becomes its position at `q` with its nominal orientation
    ///   turned to its heading at `q` (`levelled`): a sole that lands tilted is asked to lie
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
    pub(super) fn support_shift(&self, data: &Data) -> Vector3<f64> {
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
    pub(super) fn place_lost_feet(&mut self, data: &Data) {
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
}

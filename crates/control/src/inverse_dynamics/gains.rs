//! The inverse-dynamics baseline's gains and weights, and the rule that matches them to the
//! RCF controller's stance CoM dynamics.

use crate::checks::check_gain;
use crate::error::ControlError;
use crate::whole_body::WholeBodyGains;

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

//! Which whole-body controller, and its desired impedances and weights.

use super::SamplingDesign;
use crate::checks::check_gain;
use crate::saturation::Saturation;
use crate::task_force::{ControlError, Feedback};

/// Which whole-body controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WholeBodyKind {
    /// Relative CoM-to-foot: every task relative to the stance foot.
    Rcf,
    /// Absolute CoM and absolute feet, same contact estimate and QP: the paper's naive
    /// absolute-CoM case (Sec. V-A) in 3D.
    AbsoluteCom,
    /// A joint PD on every actuated joint plus the contact estimate's gravity torques (the
    /// static torques that hold the nominal stance on the planned contacts). Its joint gains
    /// are the diagonal of the joint-space stiffness and damping that RCF's tasks give at the
    /// initial state, `K_q,ii = Σ_k (J_kᵀ K_k J_k)_ii`, plus RCF's posture gains: each joint
    /// alone as stiff as RCF makes it, without RCF's coupling between joints.
    JointImpedance,
}

impl WholeBodyKind {
    pub fn parse(name: &str) -> Option<WholeBodyKind> {
        match name {
            "rcf" => Some(WholeBodyKind::Rcf),
            "absolute-com" => Some(WholeBodyKind::AbsoluteCom),
            "joint-impedance" => Some(WholeBodyKind::JointImpedance),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            WholeBodyKind::Rcf => "rcf",
            WholeBodyKind::AbsoluteCom => "absolute-com",
            WholeBodyKind::JointImpedance => "joint-impedance",
        }
    }
}

/// Desired impedances (before the sampling caps) and task weights.
#[derive(Clone, Debug, PartialEq)]
pub struct WholeBodyGains {
    /// CoM stiffness, N/m (relative or absolute).
    pub com_stiffness: f64,
    /// CoM damping, N·s/m, horizontal and vertical.
    pub com_damping: [f64; 2],
    /// Foot position stiffness (N/m) and damping (N·s/m).
    pub foot_stiffness: f64,
    pub foot_damping: f64,
    /// Orientation stiffness (N·m/rad) and damping (N·m·s/rad), trunk and feet.
    pub orientation_stiffness: f64,
    pub orientation_damping: f64,
    /// Joint posture stiffness (N·m/rad) and damping (N·m·s/rad), the same on every joint
    /// before the caps.
    pub posture_stiffness: f64,
    pub posture_damping: f64,
    /// Weight of the posture task in the allocation (the others weigh 1).
    pub posture_weight: f64,
    /// Damping cap `D_i ≤ damping_cap · λ_i / dt` per task row (1: the limit of one row is
    /// `2 λ/dt`). Robots with chains of very light links, whose rows couple strongly (the G1's
    /// fingers on its wrists), need less: at 1 the G1's hand chatters, at 0.3 it does not.
    pub damping_cap: f64,
    /// Stiffness cap `K_i ≤ λ_i (stiffness_cap / dt)²` per task row: the row's natural
    /// frequency times `dt` (see the module documentation for the stability bound).
    pub stiffness_cap: f64,
    /// How the caps' level is chosen.
    pub sampling: SamplingDesign,
    /// How the impedance reaches the joints: [`Feedback::Passive`], or
    /// [`Feedback::Consistent`] for the CoM and trunk tasks of RCF, whose CoM is then kept in
    /// the stance sole's axes (a function of the joints alone, as the consistent law needs
    /// for a positive flight gain; the CoM offset of [`WholeBodyController::compute`](crate::whole_body::WholeBodyController::compute) is then
    /// in those axes). The other tasks stay passive: the planned contacts fix the feet
    /// relative to each other, and the posture is the redundancy.
    pub feedback: Feedback,
    /// The bound `G_max` on the consistent feedback's flight gain
    /// ([`crate::consistent_feedback`]).
    pub max_flight_gain: f64,
    /// How the passive feedback meets the torque limits ([`Saturation`]).
    pub saturation: Saturation,
}

impl Default for WholeBodyGains {
    fn default() -> Self {
        WholeBodyGains {
            com_stiffness: 5000.0,
            com_damping: [800.0, 2000.0],
            foot_stiffness: 20000.0,
            foot_damping: 400.0,
            orientation_stiffness: 2000.0,
            orientation_damping: 100.0,
            posture_stiffness: 200.0,
            posture_damping: 20.0,
            posture_weight: 1e-2,
            damping_cap: 1.0,
            stiffness_cap: 0.6,
            sampling: SamplingDesign::Analyzed { gain_margin: 1.5 },
            feedback: Feedback::Passive,
            max_flight_gain: 10.0,
            saturation: Saturation::PerJoint,
        }
    }
}

impl WholeBodyGains {
    /// Every impedance, weight and cap is finite (the sampling design's gain margin too), and
    /// the flight gain bound is not NaN (it may be infinite: the unblended consistent law), or
    /// [`ControlError::NonFiniteGain`] names the first that is not.
    pub fn check(&self) -> Result<(), ControlError> {
        let margin = match self.sampling {
            SamplingDesign::Analyzed { gain_margin } => gain_margin,
            SamplingDesign::Fixed => 1.0,
        };
        let gains = [
            ("com_stiffness", self.com_stiffness),
            ("com_damping[0]", self.com_damping[0]),
            ("com_damping[1]", self.com_damping[1]),
            ("foot_stiffness", self.foot_stiffness),
            ("foot_damping", self.foot_damping),
            ("orientation_stiffness", self.orientation_stiffness),
            ("orientation_damping", self.orientation_damping),
            ("posture_stiffness", self.posture_stiffness),
            ("posture_damping", self.posture_damping),
            ("posture_weight", self.posture_weight),
            ("damping_cap", self.damping_cap),
            ("stiffness_cap", self.stiffness_cap),
            ("sampling.gain_margin", margin),
        ];
        gains
            .into_iter()
            .try_for_each(|(name, value)| check_gain(name, value))?;
        if self.max_flight_gain.is_nan() {
            return Err(ControlError::NonFiniteGain {
                name: "max_flight_gain".into(),
                value: self.max_flight_gain,
            });
        }
        Ok(())
    }
}

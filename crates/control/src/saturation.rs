//! How the passive feedback torque is brought within the torque limits.
//!
//! The allocation keeps the limits on its own share `τ_ff`; the feedback `τ_fb` of
//! [`crate::Feedback::Passive`] is added after it, and the sum must be clipped. Clipping each
//! joint on its own ([`Saturation::PerJoint`]) changes the direction of the feedback: at a
//! landing from height, where the damping asks for many times the robot's weight, the knees
//! and hips keep their share while a weak ankle is cut to its limit, and the moment the leg
//! leaves on its foot, hence where the ground force acts, is no longer the one the tasks
//! asked for. [`Saturation::PerChain`] scales the feedback of each serial chain of the tree
//! (a leg from the hip to the ankle, an arm, a finger) by one factor, the largest in `[0, 1]`
//! that keeps every joint of the chain within its limit: each limb's feedback keeps its
//! direction and only its magnitude saturates, as a feedback through a single actuator would.
//! Neither rule keeps the passivity of [`crate::Feedback::Passive`] in general: one factor for
//! the whole robot would keep its damping dissipative, but with one factor per chain the
//! damping `diag(α) B` (B the feedback's joint damping) is no longer symmetric, and clipping
//! per joint is the same with each joint its own chain. Which works better is measured:
//! `docs/robustness.md`.

use saffron_multibody::Model;

/// How the sum of the allocation's torques and the passive feedback meets the limits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Saturation {
    /// Each joint's total torque clipped to its limit.
    #[default]
    PerJoint,
    /// The feedback of each serial chain scaled by one factor so that every joint of the
    /// chain stays within its limit; then, where the allocation's share alone exceeds a
    /// limit, clipped as [`Saturation::PerJoint`].
    PerChain,
}

impl Saturation {
    pub const ALL: [Saturation; 2] = [Saturation::PerJoint, Saturation::PerChain];

    /// The saturation named `name` ([`Saturation::name`]), or a message that lists the names.
    pub fn from_name(name: &str) -> Result<Saturation, String> {
        Self::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|s| s.name()).collect();
                format!("saturation = \"{name}\" is not one of {}", names.join(", "))
            })
    }

    pub fn name(self) -> &'static str {
        match self {
            Saturation::PerJoint => "per-joint",
            Saturation::PerChain => "per-chain",
        }
    }
}

/// The serial chain of each of the `actuated` DoFs (ascending, as [`crate::task_force::actuated_dofs`]
/// lists them), numbered from 0: a chain starts at a DoF whose parent is not actuated or is a
/// branch point of the tree (a DoF with more than one child), and runs down to the next one.
pub fn serial_chains(model: &Model, actuated: &[usize]) -> Vec<usize> {
    let mut children = vec![0usize; model.nv()];
    for parent in (0..model.nv()).filter_map(|k| model.dof_parent(k)) {
        children[parent] += 1;
    }
    let mut chain_of_dof: Vec<Option<usize>> = vec![None; model.nv()];
    let mut chains = 0;
    for &dof in actuated {
        let inherited = model
            .dof_parent(dof)
            .filter(|&parent| children[parent] == 1)
            .and_then(|parent| chain_of_dof[parent]);
        chain_of_dof[dof] = Some(inherited.unwrap_or_else(|| {
            chains += 1;
            chains - 1
        }));
    }
    actuated
        .iter()
        .map(|&dof| chain_of_dof[dof].unwrap_or(0))
        .collect()
}

/// The largest `α ∈ [0, 1]` with `|ff + α fb| ≤ limit`; 0 if `|ff|` alone exceeds the limit.
pub fn feedback_scale(ff: f64, fb: f64, limit: f64) -> f64 {
    if (ff + fb).abs() <= limit {
        1.0
    } else if ff.abs() >= limit {
        0.0
    } else {
        ((limit * fb.signum() - ff) / fb).clamp(0.0, 1.0)
    }
}

/// Adds `feedback` to `torques` under `limits`, as `saturation` says; `chain_of` from
/// [`serial_chains`], `scale` one entry per chain (scratch). Allocation-free.
pub fn add_saturated(
    saturation: Saturation,
    (chain_of, scale): (&[usize], &mut [f64]),
    limits: &[f64],
    feedback: &[f64],
    torques: &mut [f64],
) {
    if saturation == Saturation::PerChain {
        scale.fill(1.0);
        for (i, &chain) in chain_of.iter().enumerate() {
            let alpha = feedback_scale(torques[i], feedback[i], limits[i]);
            scale[chain] = scale[chain].min(alpha);
        }
    }
    for (i, torque) in torques.iter_mut().enumerate() {
        let alpha = match saturation {
            Saturation::PerJoint => 1.0,
            Saturation::PerChain => scale[chain_of[i]],
        };
        *torque = (*torque + alpha * feedback[i]).clamp(-limits[i], limits[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_is_the_largest_that_meets_the_limit() {
        assert_eq!(feedback_scale(1.0, 2.0, 5.0), 1.0);
        assert!((feedback_scale(1.0, 8.0, 5.0) - 0.5).abs() < 1e-15);
        assert!((feedback_scale(1.0, -12.0, 5.0) - 0.5).abs() < 1e-15);
        assert_eq!(feedback_scale(6.0, -0.5, 5.0), 0.0);
    }

    #[test]
    fn a_chain_keeps_its_direction_and_the_limits_hold() {
        // Two chains: DoFs 0, 1 and DoF 2.
        let chain_of = [0, 0, 1];
        let mut scale = [0.0; 2];
        let limits = [10.0, 2.0, 10.0];
        let feedback = [8.0, 4.0, 30.0];
        let mut torques = [0.0, 0.0, 1.0];
        add_saturated(
            Saturation::PerChain,
            (&chain_of, &mut scale),
            &limits,
            &feedback,
            &mut torques,
        );
        // Chain 0 is scaled by 1/2 (the second joint's limit), chain 1 by 9/30.
        assert!((torques[0] - 4.0).abs() < 1e-12 && (torques[1] - 2.0).abs() < 1e-12);
        assert!((torques[2] - 10.0).abs() < 1e-12);
        let mut clipped = [0.0, 0.0, 1.0];
        add_saturated(
            Saturation::PerJoint,
            (&chain_of, &mut scale),
            &limits,
            &feedback,
            &mut clipped,
        );
        assert_eq!(clipped, [8.0, 2.0, 10.0]);
    }
}

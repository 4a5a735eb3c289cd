//! The controller in a whole-body run's loop: RCF or one of the baselines it is compared with.
//!
//! | kind | what it is | contact handling |
//! |---|---|---|
//! | `rcf` | relative CoM-to-foot whole-body control ([`WholeBodyKind::Rcf`]) | the planned contacts' estimate, never switched |
//! | `rcf-consistent` | the same RCF tasks, the CoM and trunk impedance through the planned contacts' dynamics ([`Feedback::Consistent`]) | the planned contacts' estimate, never switched |
//! | `rcf-switching` | the same RCF tasks | the estimate over the feet a force-threshold detector finds in contact, switched |
//! | `inverse-dynamics` | a TSID-style acceleration QP ([`InverseDynamicsController`]) | detected contacts removed and added, references re-anchored at touchdown |
//! | `joint-impedance` | gravity compensation + joint PD ([`WholeBodyKind::JointImpedance`]) | the planned contacts' estimate (gravity only) |
//! | `absolute-com` | the paper's naive absolute-CoM case ([`WholeBodyKind::AbsoluteCom`]) | the planned contacts' estimate, never switched |
//!
//! The switching controllers read the ground's normal force on each foot body (what a foot's
//! force sensor measures) through a [`ContactDetector`] (threshold 5 % of the weight per foot,
//! a [`DETECTION_DELAY`] confirmation delay).

use nalgebra::{DVector, Vector3};
use saffron_control::whole_body::{
    LoopDesign, SamplingDesign, WholeBodyConfig, WholeBodyController, WholeBodyKind,
};
use saffron_control::{
    ContactDetector, ControlError, Feedback, InverseDynamicsController, InverseDynamicsGains,
};
use saffron_multibody::{Data, Model};
use saffron_qp::QpStatus;

/// Default confirmation delay of the contact detector, s (a scenario's
/// `[controller] detection_delay` overrides it): the baselines' value tuned on the biped. The rule is
/// the shortest delay of 10, 20 and 30 ms with which `inverse-dynamics` stands again in
/// ≥ 95 % of the benchmark's perturbed trials at drop 0: with 10 ms (the detector's
/// default) 18 of 20, a foot that starts in the air is declared lost before it lands; with
/// 20 ms 20 of 20. `rcf-switching` uses the same detection.
pub const DETECTION_DELAY: f64 = 0.020;

/// Which controller closes the loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ControllerKind {
    Rcf,
    RcfConsistent,
    RcfSwitching,
    InverseDynamics,
    JointImpedance,
    AbsoluteCom,
}

impl ControllerKind {
    /// Every kind, in the order tables list them.
    pub const ALL: [ControllerKind; 6] = [
        ControllerKind::Rcf,
        ControllerKind::RcfConsistent,
        ControllerKind::RcfSwitching,
        ControllerKind::InverseDynamics,
        ControllerKind::JointImpedance,
        ControllerKind::AbsoluteCom,
    ];

    pub fn parse(name: &str) -> Option<ControllerKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Rcf => "rcf",
            ControllerKind::RcfConsistent => "rcf-consistent",
            ControllerKind::RcfSwitching => "rcf-switching",
            ControllerKind::InverseDynamics => "inverse-dynamics",
            ControllerKind::JointImpedance => "joint-impedance",
            ControllerKind::AbsoluteCom => "absolute-com",
        }
    }

    /// The task-force whole-body controller this kind runs (the switching one's included).
    pub fn whole_body(self) -> Option<WholeBodyKind> {
        match self {
            ControllerKind::Rcf | ControllerKind::RcfConsistent | ControllerKind::RcfSwitching => {
                Some(WholeBodyKind::Rcf)
            }
            ControllerKind::JointImpedance => Some(WholeBodyKind::JointImpedance),
            ControllerKind::AbsoluteCom => Some(WholeBodyKind::AbsoluteCom),
            ControllerKind::InverseDynamics => None,
        }
    }
}

/// A built controller with whatever state its contact handling keeps.
pub enum LoopController {
    /// Planned contacts, never switched.
    Planned(Box<WholeBodyController>),
    /// One RCF controller per set of feet in contact (bit `i` of the index: foot `i`).
    Switching {
        by_contacts: Vec<WholeBodyController>,
        detector: ContactDetector,
        active: usize,
    },
    InverseDynamics {
        controller: Box<InverseDynamicsController>,
        detector: ContactDetector,
    },
}

impl LoopController {
    /// The controller of `kind` at the nominal state `q` at rest; the baselines that detect
    /// contacts confirm a change after `detection_delay` s.
    pub fn new(
        model: &Model,
        data: &mut Data,
        config: &WholeBodyConfig,
        kind: ControllerKind,
        q: &[f64],
        detection_delay: f64,
    ) -> Result<LoopController, ControlError> {
        let rest = vec![0.0; model.nv()];
        let feet = config.feet.len();
        let detector = || {
            let threshold =
                ContactDetector::default_threshold(model.total_mass(), -model.gravity.z);
            ContactDetector::new(feet, threshold, detection_delay)
        };
        let Some(task_force) = kind.whole_body() else {
            let gains = InverseDynamicsGains::matching(&config.gains, model.total_mass());
            let controller = InverseDynamicsController::new(model, data, config, gains, q)?;
            return Ok(LoopController::InverseDynamics {
                controller: Box::new(controller),
                detector: detector(),
            });
        };
        let mut config = config.clone();
        if kind == ControllerKind::RcfConsistent {
            config.gains.feedback = Feedback::Consistent;
        }
        let config = &config;
        let planned = WholeBodyController::new(model, data, config, task_force, q, &rest)?;
        if kind != ControllerKind::RcfSwitching {
            return Ok(LoopController::Planned(Box::new(planned)));
        }
        // Every contact set gets the caps designed for the planned contacts.
        let design = *planned.loop_design();
        let mut fixed = config.clone();
        fixed.gains.stiffness_cap = design.stiffness_cap;
        fixed.gains.damping_cap = design.damping_cap;
        fixed.gains.sampling = SamplingDesign::Fixed;
        let all = (1 << feet) - 1;
        let mut by_contacts = Vec::with_capacity(all + 1);
        for set in 0..all {
            let flags: Vec<bool> = (0..feet).map(|i| set & (1 << i) != 0).collect();
            by_contacts.push(WholeBodyController::with_planned_contacts(
                model, data, &fixed, task_force, q, &rest, &flags,
            )?);
        }
        by_contacts.push(planned);
        Ok(LoopController::Switching {
            by_contacts,
            detector: detector(),
            active: all,
        })
    }

    /// One cycle at time `t` and state `(q, v)`, with the ground's normal force on each foot
    /// (N, for the detectors) and the CoM reference offset (for the task-force controllers).
    /// Returns the actuated joint torques.
    pub fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        t: f64,
        (q, v): (&[f64], &[f64]),
        foot_forces: &[f64],
        com_offset: [Vector3<f64>; 3],
    ) -> Result<&DVector<f64>, ControlError> {
        match self {
            LoopController::Planned(controller) => {
                controller.compute(model, data, q, v, com_offset)
            }
            LoopController::Switching {
                by_contacts,
                detector,
                active,
            } => {
                let flags = detector.update(t, foot_forces)?;
                *active = flags
                    .iter()
                    .enumerate()
                    .filter(|(_, &on)| on)
                    .map(|(i, _)| 1 << i)
                    .sum();
                by_contacts[*active].compute(model, data, q, v, com_offset)
            }
            LoopController::InverseDynamics {
                controller,
                detector,
            } => {
                detector.update(t, foot_forces)?;
                let touchdown = detector.touchdown();
                if touchdown || detector.lost() {
                    controller.set_active_contacts(detector.active())?;
                }
                if touchdown {
                    controller.reanchor(model, data, q);
                }
                controller.compute(model, data, q, v)
            }
        }
    }

    /// How the last cycle's QP was solved.
    pub fn status(&self) -> &QpStatus {
        match self {
            LoopController::Planned(c) => c.status(),
            LoopController::Switching {
                by_contacts,
                active,
                ..
            } => by_contacts[*active].status(),
            LoopController::InverseDynamics { controller, .. } => controller.status(),
        }
    }

    /// The sampling design of the task-force controllers.
    pub fn loop_design(&self) -> Option<LoopDesign> {
        match self {
            LoopController::Planned(c) => Some(*c.loop_design()),
            LoopController::Switching { by_contacts, .. } => {
                by_contacts.last().map(|c| *c.loop_design())
            }
            LoopController::InverseDynamics { .. } => None,
        }
    }

    /// Moves the absolute references by the stance foot's displacement `delta` (see
    /// [`WholeBodyController::shift_absolute_references`]); the inverse-dynamics controller
    /// re-anchors on the feet where they are instead.
    pub fn shift_absolute_references(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        delta: Vector3<f64>,
    ) {
        match self {
            LoopController::Planned(c) => c.shift_absolute_references(delta),
            LoopController::Switching { by_contacts, .. } => {
                for c in by_contacts {
                    c.shift_absolute_references(delta);
                }
            }
            LoopController::InverseDynamics { controller, .. } => {
                controller.reanchor(model, data, q)
            }
        }
    }
}

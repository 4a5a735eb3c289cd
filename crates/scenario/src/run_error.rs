//! Why a run of a scenario cannot start or stopped: its model, its controller, its period, or
//! the simulator. Each error keeps the error it comes from and names the scenario item at fault.

use saffron_control::ControlError;
use saffron_sim::rapier::RapierError;
use saffron_sim::saff::SimError;
use saffron_tasks::TaskError;
use std::path::PathBuf;
use thiserror::Error;

/// Why a SAFF or whole-body run failed.
#[derive(Debug, Error)]
pub enum RunError {
    #[error("model: {0}")]
    Model(#[from] ScenarioModelError),
    #[error("controller: {0}")]
    Controller(#[from] ControllerError),
    #[error("simulation stopped: {0}")]
    Simulation(#[from] SimError),
    #[error("rapier: {0}")]
    Rapier(#[from] RapierError),
    #[error("dt = {dt} is too long for this model and these gains: the sampled closed loop is unstable (spectral radius {radius:.3} {plant}); shorten dt or lower the [controller] gains")]
    PeriodTooLong {
        dt: f64,
        radius: f64,
        plant: &'static str,
    },
}

/// Why the model of a scenario cannot be run.
#[derive(Debug, Error)]
pub enum ScenarioModelError {
    /// The URDF could not be loaded (the error names the file).
    #[error(transparent)]
    Load(#[from] saffron_multibody::ModelError),
    /// A SAFF scenario's model is not the two-mass chain the SAFF controllers need.
    #[error("'{model}' is not a SAFF model: it needs two vertical prismatic joints (trunk on the world, foot on the trunk) and a 'foot' link")]
    NotSaff { model: String },
    /// A table of joint angles (`[robot.initial_posture]`, …) names a joint the model does not
    /// have, or one that is not a one-DoF joint.
    #[error("{model}: [{table}] {joint}: no such one-DoF joint")]
    NoSuchJoint {
        model: String,
        table: String,
        joint: String,
    },
    /// `[robot] feet` names a link the URDF does not have.
    #[error("{}: [robot] feet: no link named '{foot}'", .urdf.display())]
    NoSuchFoot { urdf: PathBuf, foot: String },
    /// `[robot] feet` names links that cannot be the feet (`why` says which and why).
    #[error("{}: {why}", .urdf.display())]
    BadFeet { urdf: PathBuf, why: String },
}

/// Why the controller of a scenario cannot be built or failed.
#[derive(Debug, Error)]
pub enum ControllerError {
    /// The SAFF controller's tasks cannot be built on the model.
    #[error(transparent)]
    Tasks(#[from] TaskError),
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The whole-body controller's sampled loop is unstable at every gain cap: the scenario's
    /// period `dt` is too long for the robot.
    #[error("dt = {dt} is too long for this robot: {source}; shorten dt")]
    PeriodTooLong { dt: f64, source: ControlError },
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn a_controller_error_reads_as_one_line_and_keeps_its_source() {
        let unstable = ControlError::UnstableSampledLoop {
            flight: 2.5,
            stance: 0.9,
        };
        let e = RunError::from(ControllerError::PeriodTooLong {
            dt: 0.05,
            source: unstable,
        });
        assert_eq!(
            e.to_string(),
            "controller: dt = 0.05 is too long for this robot: the sampled closed loop is \
             unstable at the lowest gain caps (spectral radius 2.500 in flight, 0.900 in stance); \
             shorten dt"
        );
        let source = e.source().and_then(|c| c.source());
        assert!(matches!(
            source.and_then(|s| s.downcast_ref::<ControlError>()),
            Some(ControlError::UnstableSampledLoop { .. })
        ));
    }

    #[test]
    fn a_model_error_names_the_scenario_item() {
        let e = RunError::from(ScenarioModelError::NoSuchJoint {
            model: "biped".into(),
            table: "robot.initial_posture".into(),
            joint: "knee".into(),
        });
        assert_eq!(
            e.to_string(),
            "model: biped: [robot.initial_posture] knee: no such one-DoF joint"
        );
    }
}

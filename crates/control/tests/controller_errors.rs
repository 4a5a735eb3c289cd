//! What enters a controller is checked and refused with a typed error naming the argument:
//! a state of the wrong size, a `Data` or model other than the one the controller was built
//! for, a control period that is not finite and positive, gains that are not finite.

mod common;

use common::{biped, controller, matching_gains};
use nalgebra::Vector3;
use saffron_control::saff::{SaffController, SaffControllerKind, SaffGains};
use saffron_control::whole_body::{
    SamplingDesign, WholeBodyController, WholeBodyGains, WholeBodyKind,
};
use saffron_control::{ControlError, InverseDynamicsController};
use saffron_multibody::{load_urdf, Data, Model, Root, ShapeMismatch};

fn saff() -> Model {
    load_urdf(common::repo_path("models/saff.urdf"), Root::Fixed).unwrap()
}

fn saff_controller(model: &Model) -> SaffController {
    let gains = SaffGains {
        stiffness: 5000.0,
        damping: 500.0,
        foot_stiffness: 2000.0,
        foot_damping: 280.0,
    };
    SaffController::new(model, SaffControllerKind::Rcf, gains).unwrap()
}

/// SAFF standing: `q = [z_trunk, z_foot − z_trunk]`.
const Q: [f64; 2] = [1.1, -0.9];
const V: [f64; 2] = [0.1, -0.2];

#[test]
fn task_force_cycle_rejects_a_configuration_of_the_wrong_length() {
    let model = saff();
    let mut data = Data::new(&model);
    let mut c = saff_controller(&model);
    let error = c.torque(&model, &mut data, &Q[..1], &V).unwrap_err();
    assert_eq!(
        error,
        ControlError::WrongLength {
            what: "q",
            expected: 2,
            got: 1
        }
    );
    assert_eq!(error.to_string(), "q: expected 2 values, got 1");
}

#[test]
fn task_force_cycle_rejects_a_velocity_of_the_wrong_length() {
    let model = saff();
    let mut data = Data::new(&model);
    let mut c = saff_controller(&model);
    let error = c.torque(&model, &mut data, &Q, &[0.0; 3]).unwrap_err();
    assert_eq!(
        error,
        ControlError::WrongLength {
            what: "v",
            expected: 2,
            got: 3
        }
    );
}

#[test]
fn task_force_cycle_rejects_data_of_another_model() {
    let model = saff();
    let robot = biped();
    let mut wrong = Data::new(&robot.model);
    let mut c = saff_controller(&model);
    let error = c.torque(&model, &mut wrong, &Q, &V).unwrap_err();
    assert_eq!(
        error,
        ControlError::Data(ShapeMismatch {
            what: "nv",
            data: robot.model.nv(),
            model: 2
        })
    );
    assert!(
        error
            .to_string()
            .ends_with("(build it with Data::new(&model))"),
        "{error}"
    );
}

#[test]
fn task_force_cycle_rejects_a_model_other_than_its_own() {
    let model = saff();
    let robot = biped();
    let mut data = Data::new(&robot.model);
    let mut c = saff_controller(&model);
    let (q, v) = (robot.q.as_slice(), vec![0.0; robot.model.nv()]);
    let error = c.torque(&robot.model, &mut data, q, &v).unwrap_err();
    assert_eq!(
        error,
        ControlError::ModelMismatch {
            expected: 2,
            got: robot.model.nv()
        }
    );
}

#[test]
fn task_force_cycle_rejects_a_non_finite_gain() {
    let model = saff();
    let mut data = Data::new(&model);
    let mut c = saff_controller(&model);
    c.torque(&model, &mut data, &Q, &V).unwrap();
    c.task_gains_mut(0).unwrap().damping[0] = f64::INFINITY;
    let error = c.torque(&model, &mut data, &Q, &V).unwrap_err();
    assert_eq!(
        error.to_string(),
        "gain damping[0] of task com relative to 'foot' = inf is not finite"
    );
    c.task_gains_mut(0).unwrap().damping[0] = 500.0;
    c.task_gains_mut(0).unwrap().stiffness[0] = f64::NAN;
    let error = c.torque(&model, &mut data, &Q, &V).unwrap_err();
    assert!(
        matches!(&error, ControlError::NonFiniteGain { name, value }
            if name == "stiffness[0] of task com relative to 'foot'" && value.is_nan()),
        "{error}"
    );
}

#[test]
fn task_force_cycle_rejects_gains_of_the_wrong_length() {
    let model = saff();
    let mut data = Data::new(&model);
    let mut c = saff_controller(&model);
    c.task_gains_mut(0).unwrap().stiffness = nalgebra::DVector::from_element(2, 5000.0);
    let error = c.torque(&model, &mut data, &Q, &V).unwrap_err();
    assert_eq!(
        error,
        ControlError::GainLength {
            task: "com relative to 'foot'".into(),
            what: "stiffness",
            expected: 1,
            got: 2
        }
    );
}

/// The whole-body controller of the biped with the caps as given (no loop analysis): cheap
/// enough to build for each refused setting.
fn whole_body(
    dt: f64,
    change: impl FnOnce(&mut WholeBodyGains),
) -> Result<WholeBodyController, ControlError> {
    let robot = biped();
    let mut config = robot.config.clone();
    config.dt = dt;
    config.gains.sampling = SamplingDesign::Fixed;
    change(&mut config.gains);
    let mut data = Data::new(&robot.model);
    let v = vec![0.0; robot.model.nv()];
    let q = robot.q.as_slice();
    WholeBodyController::new(&robot.model, &mut data, &config, WholeBodyKind::Rcf, q, &v)
}

#[test]
fn whole_body_controller_rejects_a_zero_period() {
    let error = whole_body(0.0, |_| {}).err().unwrap();
    assert_eq!(error, ControlError::BadPeriod { dt: 0.0 });
    assert_eq!(
        error.to_string(),
        "dt = 0 s: the control period must be finite and positive"
    );
}

#[test]
fn whole_body_controller_rejects_a_negative_or_nan_period() {
    let negative = whole_body(-1e-3, |_| {}).err();
    assert_eq!(negative, Some(ControlError::BadPeriod { dt: -1e-3 }));
    let nan = whole_body(f64::NAN, |_| {}).err();
    assert!(
        matches!(nan, Some(ControlError::BadPeriod { dt }) if dt.is_nan()),
        "{nan:?}"
    );
    let infinite = whole_body(f64::INFINITY, |_| {}).err();
    assert!(
        matches!(infinite, Some(ControlError::BadPeriod { .. })),
        "{infinite:?}"
    );
}

#[test]
fn whole_body_controller_rejects_a_non_finite_gain() {
    let error = whole_body(1e-3, |g| g.com_stiffness = f64::INFINITY)
        .err()
        .unwrap();
    assert_eq!(error.to_string(), "gain com_stiffness = inf is not finite");
    let error = whole_body(1e-3, |g| g.com_damping[1] = f64::NAN).err();
    assert!(
        matches!(&error, Some(ControlError::NonFiniteGain { name, .. }) if name == "com_damping[1]"),
        "{error:?}"
    );
    let error = whole_body(1e-3, |g| g.max_flight_gain = f64::NAN).err();
    assert!(
        matches!(&error, Some(ControlError::NonFiniteGain { name, .. }) if name == "max_flight_gain"),
        "{error:?}"
    );
}

#[test]
fn whole_body_controller_checks_every_cycle_like_the_task_force_controller() {
    let robot = biped();
    let model = &robot.model;
    let mut c = whole_body(1e-3, |_| {}).unwrap();
    let mut data = Data::new(model);
    let q = robot.q.as_slice();
    let v = vec![0.0; model.nv()];
    let offset = [Vector3::zeros(); 3];
    let error = c
        .compute(model, &mut data, &q[..model.nq() - 1], &v, offset)
        .unwrap_err();
    assert_eq!(
        error,
        ControlError::WrongLength {
            what: "q",
            expected: model.nq(),
            got: model.nq() - 1
        }
    );
    let mut other = Data::new(&saff());
    let error = c.compute(model, &mut other, q, &v, offset).unwrap_err();
    assert!(matches!(error, ControlError::Data(_)), "{error}");
    c.compute(model, &mut data, q, &v, offset).unwrap();
}

#[test]
fn inverse_dynamics_controller_rejects_a_non_finite_gain() {
    let robot = biped();
    let mut data = Data::new(&robot.model);
    let mut gains = matching_gains(&robot);
    gains.com_kp = f64::NAN;
    let q = robot.q.as_slice();
    let error = InverseDynamicsController::new(&robot.model, &mut data, &robot.config, gains, q)
        .err()
        .unwrap();
    assert!(
        matches!(&error, ControlError::NonFiniteGain { name, .. } if name == "com_kp"),
        "{error}"
    );
}

#[test]
fn inverse_dynamics_cycle_rejects_data_and_models_of_other_sizes() {
    let robot = biped();
    let model = &robot.model;
    let mut data = Data::new(model);
    let mut c = controller(&robot, &mut data);
    let q = robot.q.as_slice();
    let v = vec![0.0; model.nv()];
    let small = saff();
    let mut other = Data::new(&small);
    let error = c.compute(model, &mut other, q, &v).unwrap_err();
    assert!(matches!(error, ControlError::Data(_)), "{error}");
    let error = c.compute(&small, &mut other, &Q, &V).unwrap_err();
    assert_eq!(
        error,
        ControlError::ModelMismatch {
            expected: model.nv(),
            got: 2
        }
    );
    let error = c.compute(model, &mut data, q, &v[1..]).unwrap_err();
    assert_eq!(
        error,
        ControlError::WrongLength {
            what: "v",
            expected: model.nv(),
            got: model.nv() - 1
        }
    );
    c.compute(model, &mut data, q, &v).unwrap();
}

#[test]
fn the_sampled_loop_analysis_rejects_a_zero_period() {
    use saffron_control::sampled_loop::{spectrum, Plant};
    let model = saff();
    let mut policy = |_: &[f64], _: &[f64], _: &mut [f64]| Ok(());
    let error = spectrum(&model, &Plant::Flight, 0.0, &Q, &V, &mut policy).unwrap_err();
    assert_eq!(error, ControlError::BadPeriod { dt: 0.0 });
}

#[test]
fn whole_body_errors_name_the_foot_or_the_missing_feet() {
    let robot = biped();
    let mut data = Data::new(&robot.model);
    let v = vec![0.0; robot.model.nv()];
    let q = robot.q.as_slice();
    let build = |config: &saffron_control::whole_body::WholeBodyConfig, data: &mut Data| {
        WholeBodyController::new(&robot.model, data, config, WholeBodyKind::Rcf, q, &v).err()
    };
    let mut no_feet = robot.config.clone();
    no_feet.feet.clear();
    let error = build(&no_feet, &mut data).unwrap();
    assert_eq!(error, ControlError::NoFeet);
    assert_eq!(
        error.to_string(),
        "a whole-body controller needs at least one foot (none given)"
    );
    let mut hoof = robot.config.clone();
    hoof.feet[1] = "hoof".into();
    let error = build(&hoof, &mut data).unwrap();
    assert_eq!(error.to_string(), "no frame named 'hoof'");
}

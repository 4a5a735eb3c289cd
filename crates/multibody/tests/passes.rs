//! A `Data` records which passes it holds, for the configuration of its last pass over the
//! placements: a pass for another configuration drops them, one for the same keeps them, and
//! the functions that read an earlier pass's results refuse (in debug builds) a `Data` that
//! does not hold it.

use nalgebra::{DVector, Matrix6xX};
use saffron_multibody::{self as mb, cholesky, com, Data, Model, Pass, Root};
use std::path::Path;

fn arm() -> Model {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/arm.urdf");
    mb::load_urdf(path, Root::FreeFlyer).unwrap_or_else(|e| panic!("{e}"))
}

/// A configuration other than the neutral one.
fn moved(model: &Model) -> DVector<f64> {
    let mut q = model.neutral();
    let last = q.len() - 1;
    q[last] += 0.3;
    q
}

#[test]
fn a_new_data_holds_nothing() {
    let model = arm();
    let data = Data::new(&model);
    for pass in [
        Pass::Placements,
        Pass::JointJacobians,
        Pass::FramePlacements,
        Pass::Twists,
        Pass::Accelerations,
        Pass::MassMatrix,
        Pass::Factorization,
        Pass::SubtreeMasses,
    ] {
        assert!(!data.holds(pass), "{pass:?}");
    }
}

#[test]
fn passes_for_the_same_configuration_keep_the_results_another_drops_them() {
    let model = arm();
    let mut data = Data::new(&model);
    let q = model.neutral();
    mb::crba(&model, &mut data, q.as_slice());
    cholesky::decompose(&model, &mut data);
    assert!(data.holds(Pass::MassMatrix) && data.holds(Pass::Factorization));
    assert!(data.holds(Pass::JointJacobians));

    // The RNEA places the bodies again for the same q: the factorization still holds.
    let zero = DVector::zeros(model.nv());
    mb::nonlinear_effects(&model, &mut data, q.as_slice(), zero.as_slice());
    assert!(data.holds(Pass::Factorization) && data.holds(Pass::Twists));
    assert!(
        !data.holds(Pass::Accelerations),
        "the RNEA does not write data.a"
    );

    mb::forward_kinematics_positions(&model, &mut data, moved(&model).as_slice());
    assert!(data.holds(Pass::Placements));
    for pass in [
        Pass::JointJacobians,
        Pass::MassMatrix,
        Pass::Factorization,
        Pass::Twists,
    ] {
        assert!(
            !data.holds(pass),
            "{pass:?} is from the previous configuration"
        );
    }
}

#[test]
fn the_com_passes_and_the_rest_state_record_what_they_compute() {
    let model = arm();
    let mut data = Data::new(&model);
    let q = model.neutral();
    let zero = DVector::zeros(model.nv());
    com::com_bias_acceleration(&model, &mut data, q.as_slice(), zero.as_slice());
    assert!(data.holds(Pass::SubtreeMasses) && data.holds(Pass::Accelerations));
    mb::gravity_torques(&model, &mut data, q.as_slice());
    assert!(
        !data.holds(Pass::Twists),
        "gravity alone leaves zero twists, not v's"
    );
    mb::kinematics::set_at_rest(&model, &mut data);
    assert!(data.holds(Pass::Twists) && data.holds(Pass::Accelerations));
    data.forget_passes();
    assert!(!data.holds(Pass::Placements));
}

#[test]
#[cfg(debug_assertions)]
#[should_panic(expected = "frame_jacobian: data does not hold the joint Jacobians")]
fn a_frame_jacobian_needs_the_joint_jacobians() {
    let model = arm();
    let mut data = Data::new(&model);
    mb::forward_kinematics_positions(&model, &mut data, model.neutral().as_slice());
    let mut out = Matrix6xX::zeros(model.nv());
    mb::frame_jacobian(&model, &data, 0, &mut out);
}

#[test]
#[cfg(debug_assertions)]
#[should_panic(expected = "solve_in_place: data does not hold the factorization")]
fn a_solve_needs_the_factorization_of_this_configuration() {
    let model = arm();
    let mut data = Data::new(&model);
    mb::crba(&model, &mut data, model.neutral().as_slice());
    cholesky::decompose(&model, &mut data);
    mb::crba(&model, &mut data, moved(&model).as_slice());
    let mut x = vec![1.0; model.nv()];
    cholesky::solve_in_place(&model, &data, &mut x);
}

#[test]
#[cfg(debug_assertions)]
#[should_panic(expected = "frame_bias_acceleration: data does not hold the body accelerations")]
fn a_bias_acceleration_needs_the_accelerations_of_the_twists() {
    let model = arm();
    let mut data = Data::new(&model);
    let q = model.neutral();
    let v = DVector::from_element(model.nv(), 0.1);
    mb::forward_kinematics_bias(&model, &mut data, q.as_slice(), v.as_slice());
    // The RNEA overwrites the twists (for another velocity) but not the accelerations.
    mb::nonlinear_effects(&model, &mut data, q.as_slice(), (2.0 * &v).as_slice());
    mb::frame_bias_acceleration(&model, &data, 0);
}

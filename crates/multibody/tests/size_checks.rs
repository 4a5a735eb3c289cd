//! Every algorithm checks the sizes of its arguments on entry and panics with a message that
//! names the algorithm, the argument and both sizes: configurations, tangent vectors, output
//! buffers, frame ids, and the `Data` against the model it is used with (another model's, or
//! one built before a frame was added).
//!
//! The two-link arm of the fixtures with a free-flyer root has `nq = 9`, `nv = 8`; with a
//! fixed root `nq = nv = 2`.

use nalgebra::{DVector, Matrix3, Matrix6xX, Vector3};
use saffron_multibody::spatial::Se3;
use saffron_multibody::{self as mb, cholesky, com, Data, Model, Root, ShapeMismatch};
use std::path::Path;

fn arm(root: Root) -> Model {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/arm.urdf");
    mb::load_urdf(path, root).unwrap_or_else(|e| panic!("{e}"))
}

/// The floating arm, its `Data`, a neutral configuration and zero tangent vectors.
struct Setup {
    model: Model,
    data: Data,
    q: DVector<f64>,
    zero: DVector<f64>,
}

fn floating() -> Setup {
    let model = arm(Root::FreeFlyer);
    Setup {
        data: Data::new(&model),
        q: model.neutral(),
        zero: DVector::zeros(model.nv()),
        model,
    }
}

/// A slice one entry shorter than `x`.
fn short(x: &DVector<f64>) -> &[f64] {
    &x.as_slice()[..x.len() - 1]
}

fn sole_offset() -> Se3 {
    Se3::new(Matrix3::identity(), Vector3::new(0.0, 0.0, -0.05))
}

#[test]
fn right_sizes_pass_every_check() {
    let Setup {
        model,
        mut data,
        q,
        zero,
    } = floating();
    let (q, z) = (q.as_slice(), zero.as_slice());
    mb::rnea(&model, &mut data, q, z, z);
    mb::aba(&model, &mut data, q, z, z);
    mb::crba(&model, &mut data, q);
    cholesky::decompose(&model, &mut data);
    let mut x = zero.clone();
    cholesky::solve_in_place(&model, &data, x.as_mut_slice());
    mb::centroidal_momentum_matrix(&model, &mut data, q);
    mb::com_bias_acceleration(&model, &mut data, q, z);
    let mut jacobian = Matrix6xX::zeros(model.nv());
    let last = model.frames().len() - 1;
    mb::compute_frame_jacobian(&model, &mut data, q, last, &mut jacobian);
    mb::frame_velocity(&model, &data, last);
    mb::update_frame_placements(&model, &mut data);
    let mut out = vec![0.0; model.nq()];
    mb::integrate(&model, q, z, 0.01, &mut out);
    assert_eq!(data.check_shape(&model), Ok(()));
}

#[test]
#[should_panic(expected = "crba: q has length 8, the model has nq = 9")]
fn crba_rejects_a_configuration_of_the_wrong_length() {
    let Setup {
        model, mut data, q, ..
    } = floating();
    mb::crba(&model, &mut data, short(&q));
}

#[test]
#[should_panic(expected = "rnea: v has length 7, the model has nv = 8")]
fn rnea_rejects_a_velocity_of_the_wrong_length() {
    let Setup {
        model,
        mut data,
        q,
        zero,
    } = floating();
    mb::rnea(
        &model,
        &mut data,
        q.as_slice(),
        short(&zero),
        zero.as_slice(),
    );
}

#[test]
#[should_panic(expected = "rnea: a has length 9, the model has nv = 8")]
fn rnea_rejects_an_acceleration_of_the_wrong_length() {
    let Setup {
        model,
        mut data,
        q,
        zero,
    } = floating();
    // A configuration-sized acceleration: nq entries where nv are needed.
    mb::rnea(
        &model,
        &mut data,
        q.as_slice(),
        zero.as_slice(),
        q.as_slice(),
    );
}

#[test]
#[should_panic(expected = "aba: tau has length 7, the model has nv = 8")]
fn aba_rejects_torques_of_the_wrong_length() {
    let Setup {
        model,
        mut data,
        q,
        zero,
    } = floating();
    mb::aba(
        &model,
        &mut data,
        q.as_slice(),
        zero.as_slice(),
        short(&zero),
    );
}

#[test]
#[should_panic(expected = "nonlinear_effects: v has length 7, the model has nv = 8")]
fn nonlinear_effects_rejects_a_velocity_of_the_wrong_length() {
    let Setup {
        model,
        mut data,
        q,
        zero,
    } = floating();
    mb::nonlinear_effects(&model, &mut data, q.as_slice(), short(&zero));
}

#[test]
#[should_panic(expected = "forward_kinematics: a has length 7, the model has nv = 8")]
fn forward_kinematics_rejects_an_acceleration_of_the_wrong_length() {
    let Setup {
        model,
        mut data,
        q,
        zero,
    } = floating();
    mb::forward_kinematics(
        &model,
        &mut data,
        q.as_slice(),
        zero.as_slice(),
        short(&zero),
    );
}

#[test]
#[should_panic(expected = "center_of_mass: q has length 8, the model has nq = 9")]
fn center_of_mass_rejects_a_configuration_of_the_wrong_length() {
    let Setup {
        model, mut data, q, ..
    } = floating();
    mb::center_of_mass(&model, &mut data, short(&q));
}

#[test]
#[should_panic(expected = "com_bias_acceleration: v has length 7, the model has nv = 8")]
fn com_bias_acceleration_rejects_a_velocity_of_the_wrong_length() {
    let Setup {
        model,
        mut data,
        q,
        zero,
    } = floating();
    mb::com_bias_acceleration(&model, &mut data, q.as_slice(), short(&zero));
}

#[test]
#[should_panic(expected = "centroidal_momentum_matrix: q has length 8, the model has nq = 9")]
fn centroidal_momentum_matrix_rejects_a_configuration_of_the_wrong_length() {
    let Setup {
        model, mut data, q, ..
    } = floating();
    mb::centroidal_momentum_matrix(&model, &mut data, short(&q));
}

#[test]
#[should_panic(expected = "compute_joint_jacobians: q has length 8, the model has nq = 9")]
fn joint_jacobians_reject_a_configuration_of_the_wrong_length() {
    let Setup {
        model, mut data, q, ..
    } = floating();
    mb::compute_joint_jacobians(&model, &mut data, short(&q));
}

#[test]
#[should_panic(expected = "frame_jacobian: out has 7 columns, the model has nv = 8")]
fn frame_jacobian_rejects_an_output_of_the_wrong_width() {
    let Setup {
        model, mut data, q, ..
    } = floating();
    mb::compute_joint_jacobians(&model, &mut data, q.as_slice());
    let mut out = Matrix6xX::zeros(model.nv() - 1);
    mb::frame_jacobian(&model, &data, 0, &mut out);
}

#[test]
#[should_panic(expected = "solve_in_place: x has length 7, the model has nv = 8")]
fn cholesky_solve_rejects_a_right_side_of_the_wrong_length() {
    let Setup {
        model, mut data, q, ..
    } = floating();
    mb::crba(&model, &mut data, q.as_slice());
    cholesky::decompose(&model, &mut data);
    let mut x = vec![1.0; model.nv() - 1];
    cholesky::solve_in_place(&model, &data, &mut x);
}

#[test]
#[should_panic(expected = "integrate: out has length 8, the model has nq = 9")]
fn integrate_rejects_an_output_of_the_wrong_length() {
    let Setup { model, q, zero, .. } = floating();
    let mut out = vec![0.0; model.nq() - 1];
    mb::integrate(&model, q.as_slice(), zero.as_slice(), 0.01, &mut out);
}

#[test]
#[should_panic(expected = "integrate: v has length 9, the model has nv = 8")]
fn integrate_rejects_a_velocity_of_the_wrong_length() {
    let Setup { model, q, .. } = floating();
    let mut out = vec![0.0; model.nq()];
    mb::integrate(&model, q.as_slice(), q.as_slice(), 0.01, &mut out);
}

#[test]
#[should_panic(expected = "frame_velocity: frame_id 99 is out of range, the model has ")]
fn frame_velocity_rejects_a_frame_id_out_of_range() {
    let Setup { model, data, .. } = floating();
    mb::frame_velocity(&model, &data, 99);
}

#[test]
#[should_panic(expected = "frame_bias_acceleration: frame_id 99 is out of range")]
fn frame_bias_acceleration_rejects_a_frame_id_out_of_range() {
    let Setup { model, data, .. } = floating();
    mb::frame_bias_acceleration(&model, &data, 99);
}

#[test]
#[should_panic(expected = "compute_frame_jacobian: frame_id 99 is out of range")]
fn frame_jacobian_rejects_a_frame_id_out_of_range() {
    let Setup {
        model, mut data, q, ..
    } = floating();
    let mut out = Matrix6xX::zeros(model.nv());
    mb::compute_frame_jacobian(&model, &mut data, q.as_slice(), 99, &mut out);
}

#[test]
#[should_panic(
    expected = "crba: data was built for a model with nv = 2, this model has nv = 8 \
                           (build it with Data::new(&model))"
)]
fn crba_rejects_data_of_another_model() {
    let Setup { model, q, .. } = floating();
    let mut fixed_data = Data::new(&arm(Root::Fixed));
    mb::crba(&model, &mut fixed_data, q.as_slice());
}

#[test]
#[should_panic(
    expected = "decompose: data was built for a model with nv = 8, this model has nv = 2"
)]
fn cholesky_rejects_data_of_another_model() {
    let Setup { mut data, .. } = floating();
    cholesky::decompose(&arm(Root::Fixed), &mut data);
}

#[test]
#[should_panic(expected = "kinetic_energy: data was built for a model with nv = 2")]
fn kinetic_energy_rejects_data_of_another_model() {
    let Setup { model, .. } = floating();
    mb::kinetic_energy(&model, &Data::new(&arm(Root::Fixed)));
}

#[test]
#[should_panic(expected = "gravity_torques_from_subtrees: data was built for a model with nv = 8")]
fn gravity_from_subtrees_rejects_data_of_another_model() {
    let Setup { mut data, .. } = floating();
    com::gravity_torques_from_subtrees(&arm(Root::Fixed), &mut data);
}

#[test]
fn check_shape_names_the_first_size_that_differs() {
    let Setup { model, data, .. } = floating();
    let fixed = arm(Root::Fixed);
    assert_eq!(
        data.check_shape(&fixed),
        Err(ShapeMismatch {
            what: "nv",
            data: 8,
            model: 2
        })
    );
    assert_eq!(Data::new(&fixed).check_shape(&fixed), Ok(()));
    assert_eq!(data.check_shape(&model), Ok(()));
}

#[test]
#[should_panic(
    expected = "forward_kinematics_positions: data was built for a model with \
                           frames.len() = 3, this model has frames.len() = 4 \
                           (build it with Data::new(&model) after the last add_frame)"
)]
fn a_frame_added_after_data_new_is_refused_with_a_hint() {
    let Setup {
        mut model,
        mut data,
        q,
        ..
    } = floating();
    let last = model.frames().len() - 1;
    model.add_frame("sole", last, &sole_offset());
    mb::forward_kinematics_positions(&model, &mut data, q.as_slice());
}

#[test]
#[should_panic(expected = "update_frame_placements: data was built for a model with \
                           frames.len() = 3, this model has frames.len() = 4")]
fn frame_placements_refuse_a_data_one_frame_short() {
    let Setup {
        mut model,
        mut data,
        ..
    } = floating();
    let last = model.frames().len() - 1;
    model.add_frame("sole", last, &sole_offset());
    mb::update_frame_placements(&model, &mut data);
}

#[test]
#[should_panic(expected = "frame_velocity: data was built for a model with frames.len() = 3")]
fn the_added_frame_is_not_read_through_a_stale_data() {
    let Setup {
        mut model, data, ..
    } = floating();
    let last = model.frames().len() - 1;
    let sole = model.add_frame("sole", last, &sole_offset());
    mb::frame_velocity(&model, &data, sole);
}

#[test]
fn a_data_built_after_add_frame_places_the_new_frame() {
    let Setup { mut model, q, .. } = floating();
    let last = model.frames().len() - 1;
    let sole = model.add_frame("sole", last, &sole_offset());
    let mut data = Data::new(&model);
    mb::forward_kinematics_positions(&model, &mut data, q.as_slice());
    mb::update_frame_placements(&model, &mut data);
    let expected = data.o_m_f[last].compose(&sole_offset());
    assert!((data.o_m_f[sole].translation - expected.translation).norm() < 1e-12);
}

#[test]
#[should_panic(expected = "add_frame: parent frame 7 is out of range, the model has 3 frames")]
fn add_frame_rejects_a_parent_out_of_range() {
    let Setup { mut model, .. } = floating();
    model.add_frame("sole", 7, &sole_offset());
}

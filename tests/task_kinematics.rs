//! Task kinematics against finite differences, for every task kind on every fixture robot at
//! random states: `ẋ = J v` is the derivative of `x` along `q(t) = q ⊕ t v`, and the bias
//! `J̇ v` is the derivative of `J v` along the same path (constant `v`, so `q̈ = 0`). For a
//! relative orientation `x = log R` the derivative is the rotation rate `log(R(t+ε) R(t−ε)ᵀ)/2ε`.

mod common;

use common::{far_and_near_frames, fixture, load_fixture_model, FIXTURE_ROBOTS};
use nalgebra::{DVector, Rotation3, Vector3};
use rand::rngs::StdRng;
use rand::SeedableRng;
use saffron::multibody::compute_all_terms;
use saffron::multibody::{self as mb, Data, Model};
use saffron::scenario::whole_body_run::base_rotation;
use saffron::tasks::{Task, TaskKind, TaskState};

const EPSILON: f64 = 1e-6;

/// `(x, J v, J̇ v)` of `task` at `(q, v)`.
fn evaluate(model: &Model, task: &Task, q: &DVector<f64>, v: &DVector<f64>) -> [DVector<f64>; 3] {
    let mut data = Data::new(model);
    let mut state = TaskState::new(model, task);
    compute_all_terms(model, &mut data, q.as_slice(), v.as_slice());
    task.update_kinematics(model, &data, q.as_slice(), v.as_slice(), &mut state);
    let jv = &state.jacobian * v;
    assert!((&jv - &state.xdot).norm() <= 1e-12 * (1.0 + jv.norm()));
    [state.x, jv, state.bias]
}

/// Largest relative deviation of `J v` and `J̇ v` from their central differences.
fn deviation(model: &Model, task: &Task, q: &DVector<f64>, v: &DVector<f64>) -> f64 {
    let shifted = |sign: f64| {
        let mut out = DVector::zeros(model.nq());
        mb::integrate(
            model,
            q.as_slice(),
            v.as_slice(),
            sign * EPSILON,
            out.as_mut_slice(),
        );
        evaluate(model, task, &out, v)
    };
    let [_, jv, bias] = evaluate(model, task, q, v);
    let ([x_plus, jv_plus, _], [x_minus, jv_minus, _]) = (shifted(1.0), shifted(-1.0));
    let rate = match task.kind {
        TaskKind::RelativeOrientation { .. } => {
            let rotation = |x: &DVector<f64>| {
                Rotation3::from_scaled_axis(Vector3::from_column_slice(x.as_slice()))
            };
            let step = rotation(&x_plus) * rotation(&x_minus).transpose();
            DVector::from_column_slice(mb::spatial::log3(step.matrix()).as_slice())
                / (2.0 * EPSILON)
        }
        _ => (x_plus - x_minus) / (2.0 * EPSILON),
    };
    let bias_rate = (jv_plus - jv_minus) / (2.0 * EPSILON);
    let relative = |a: &DVector<f64>, b: &DVector<f64>| (a - b).norm() / (1.0 + b.norm());
    relative(&jv, &rate).max(relative(&bias, &bias_rate))
}

#[test]
fn task_velocities_and_biases_are_the_derivatives_along_the_motion() {
    let mut rng = StdRng::seed_from_u64(17);
    let mut checked = 0;
    for robot in FIXTURE_ROBOTS {
        let model = load_fixture_model(&fixture(robot));
        let (far, near) = far_and_near_frames(&model);
        let xyz = [0, 1, 2];
        let tasks = [
            Task::center_of_mass(&xyz).unwrap(),
            Task::frame_position(&model, far, &xyz).unwrap(),
            Task::relative_com_to_frame(&model, near, &xyz).unwrap(),
            Task::relative_com_to_frame(&model, far, &[2, 0]).unwrap(),
            Task::relative_com_in_frame(&model, near, &xyz).unwrap(),
            Task::relative_com_in_frame(&model, far, &[1, 2]).unwrap(),
            Task::relative_frame_position(&model, far, near, &xyz).unwrap(),
            Task::relative_orientation(&model, far, near).unwrap(),
        ];
        for _ in 0..3 {
            let q = mb::random_configuration(&model, &mut rng);
            let v = mb::random_tangent(&model, &mut rng, 1.0);
            for task in &tasks {
                let error = deviation(&model, task, &q, &v);
                assert!(
                    error < 1e-6,
                    "{robot}, {:?}: deviation {error:e}",
                    task.kind
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, FIXTURE_ROBOTS.len() * 3 * 8);
}

/// On a free-floating robot the relative tasks do not see where the base is: no base linear
/// column in `J`, the same `x` with the whole robot moved. A relative orientation does not see
/// how it is turned either. A relative position, in world axes, turns with the whole robot:
/// its base angular columns are `−[d]× R_base` (`ω × d`, `ω` in base axes), so its impedance
/// applied as joint torques `S Jᵀ f` leaves the moment `d × f` on the unactuated base.
#[test]
fn relative_tasks_do_not_see_where_the_base_is() {
    let mut rng = StdRng::seed_from_u64(23);
    let mut checked = 0;
    for robot in FIXTURE_ROBOTS {
        let model = load_fixture_model(&fixture(robot));
        if !model.is_floating() {
            continue;
        }
        let (far, near) = far_and_near_frames(&model);
        let xyz = [0, 1, 2];
        let tasks = [
            Task::relative_com_to_frame(&model, far, &xyz).unwrap(),
            Task::relative_frame_position(&model, far, near, &xyz).unwrap(),
            Task::relative_orientation(&model, far, near).unwrap(),
            Task::relative_com_in_frame(&model, far, &xyz).unwrap(),
        ];
        for _ in 0..3 {
            let q = mb::random_configuration(&model, &mut rng);
            let v = mb::random_tangent(&model, &mut rng, 1.0);
            let mut moved = q.clone();
            let mut turned = mb::random_configuration(&model, &mut rng);
            moved.rows_mut(0, 3).copy_from(&turned.rows(0, 3));
            turned
                .rows_mut(7, model.nq() - 7)
                .copy_from(&q.rows(7, model.nq() - 7));
            let base_rotation = base_rotation(&q);
            for task in &tasks {
                let [x, _, _] = evaluate(&model, task, &q, &v);
                let [x_moved, _, _] = evaluate(&model, task, &moved, &v);
                assert!(
                    (&x - &x_moved).norm() < 1e-12,
                    "{robot}, {:?}: x moved",
                    task.kind
                );
                let mut data = Data::new(&model);
                let mut state = TaskState::new(&model, task);
                compute_all_terms(&model, &mut data, q.as_slice(), v.as_slice());
                task.update_kinematics(&model, &data, q.as_slice(), v.as_slice(), &mut state);
                let linear = state.jacobian.columns(0, 3).amax();
                assert!(
                    linear < 1e-12,
                    "{robot}, {:?}: base linear columns {linear:e}",
                    task.kind
                );
                let angular = state.jacobian.columns(3, 3).clone_owned();
                let [x_turned, _, _] = evaluate(&model, task, &turned, &v);
                if let TaskKind::RelativeOrientation { .. } | TaskKind::RelativeComInFrame { .. } =
                    task.kind
                {
                    assert!(
                        (&x - &x_turned).norm() < 1e-12,
                        "{robot}, {:?}: turned",
                        task.kind
                    );
                    assert!(
                        angular.amax() < 1e-12,
                        "{robot}, {:?}: base angular columns",
                        task.kind
                    );
                } else {
                    let d = Vector3::from_column_slice(x.as_slice());
                    let expected =
                        -mb::spatial::skew(&d) * base_rotation.to_rotation_matrix().matrix();
                    let error = (angular - expected).amax();
                    assert!(
                        error < 1e-12,
                        "{robot}, {:?}: base angular columns off by {error:e}",
                        task.kind
                    );
                    assert!(
                        (&x - &x_turned).norm() > 1e-3,
                        "{robot}, {:?}: x did not turn",
                        task.kind
                    );
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 3 * 3 * 3, "{checked} checks");
}

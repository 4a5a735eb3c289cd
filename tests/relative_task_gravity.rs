//! Eq. (35)'s insight in 3D: on every free-floating robot, gravity exerts no force on a
//! relative CoM-to-frame task, `T_R τ_g = 0`, for every frame and state, while it does on the
//! absolute CoM task (`T_com τ_g = m g ẑ` with z up; `−m g` in the paper's z-down eq. 19).
//! The same holds for a frame relative to another frame.

mod common;

use common::{fixture, load_fixture_model, FIXTURE_ROBOTS};
use rand::rngs::StdRng;
use rand::SeedableRng;
use saffron::multibody::compute_all_terms;
use saffron::multibody::{self as mb, Data};
use saffron::tasks::mptc::update_task_dynamics;
use saffron::tasks::{Task, TaskState};

#[test]
fn relative_com_to_frame_tasks_feel_no_gravity_on_free_floating_robots() {
    let mut rng = StdRng::seed_from_u64(11);
    let mut checked = 0;
    for robot in FIXTURE_ROBOTS {
        let model = load_fixture_model(&fixture(robot));
        if !model.is_floating() {
            continue;
        }
        let mut data = Data::new(&model);
        let weight = model.total_mass() * 9.81;
        let com = Task::center_of_mass(&[0, 1, 2]).unwrap();
        let mut com_state = TaskState::new(&model, &com);
        for _ in 0..3 {
            let q = mb::random_configuration(&model, &mut rng);
            let v = mb::random_tangent(&model, &mut rng, 1.0);
            compute_all_terms(&model, &mut data, q.as_slice(), v.as_slice());
            com.update_kinematics(&model, &data, q.as_slice(), v.as_slice(), &mut com_state);
            update_task_dynamics(&model, &data, &mut com_state).unwrap();
            let expected = nalgebra::Vector3::new(0.0, 0.0, weight);
            assert!(
                (com_state.gravity_force.fixed_rows::<3>(0) - expected).amax() < 1e-9 * weight,
                "{robot}: T_com τ_g"
            );
            // Frames on moving bodies only (a frame on the base link is still a valid target).
            for frame in model.frames().iter().filter(|f| f.body.is_some()) {
                let task = Task::relative_com_to_frame(&model, &frame.name, &[0, 1, 2]).unwrap();
                let mut state = TaskState::new(&model, &task);
                task.update_kinematics(&model, &data, q.as_slice(), v.as_slice(), &mut state);
                if update_task_dynamics(&model, &data, &mut state).is_err() {
                    // A frame whose relative position no joint moves (e.g. at the CoM of a
                    // symmetric body) has a singular task inertia: nothing to check.
                    continue;
                }
                let g = state.gravity_force.amax();
                assert!(
                    g < 1e-9 * weight,
                    "{robot} {}: |T_R τ_g| = {g:e} N",
                    frame.name
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "checked {checked} frame tasks");
}

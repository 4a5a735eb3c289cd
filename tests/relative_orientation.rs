//! The relative orientation task (trunk or foot relative to the stance sole) near the identity:
//! the biped's parallel soles, one ankle rolled by δ from 1e-10 to 1e-2 rad, with the whole
//! robot turned arbitrarily. The task coordinate is the rotation vector of `R_rightᵀ R_left`;
//! rounded, that product can have a trace above 3, where `acos` gives NaN — the controller then
//! returned NaN torques from a valid state (found on ideal sole contacts, where both soles stay
//! parallel to 1e-7 rad).

mod common;

use common::repo_path;
use nalgebra::{UnitQuaternion, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use saffron::multibody::compute_all_terms;
use saffron::multibody::{load_urdf, Data, Root};
use saffron::tasks::{Task, TaskState};

#[test]
fn sole_to_sole_orientation_is_the_ankle_roll_however_small() {
    let model = load_urdf(repo_path("models/biped.urdf"), Root::FreeFlyer).unwrap();
    let task = Task::relative_orientation(&model, "left_sole", "right_sole").unwrap();
    let mut state = TaskState::new(&model, &task);
    let mut data = Data::new(&model);
    let roll = model.joints()[model.joint_id("left_ankle_roll_joint").unwrap()].idx_q;
    let v = vec![0.0; model.nv()];
    let mut rng = StdRng::seed_from_u64(3);
    let mut checked = 0;
    for _ in 0..50 {
        let mut q = model.neutral();
        let turn = Vector3::from_fn(|_, _| rng.random_range(-3.0..3.0));
        let base = UnitQuaternion::from_scaled_axis(turn);
        q.fixed_rows_mut::<4>(3).copy_from(&base.coords);
        for exponent in -10..=-2 {
            let delta = 10f64.powi(exponent);
            q[roll] = delta;
            compute_all_terms(&model, &mut data, q.as_slice(), &v);
            task.update_kinematics(&model, &data, q.as_slice(), &v, &mut state);
            // The rolled sole turns about its ankle's axis (x of the soles, which stay
            // parallel otherwise): the rotation vector, in the right sole's axes, is δ x̂.
            let expected = delta * Vector3::x();
            let error = (&state.x - expected).norm();
            assert!(
                error <= 1e-12 + 1e-6 * delta,
                "turn {turn:?}, δ = {delta:e}: x = {:?}, expected {expected:?}",
                state.x.as_slice()
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 450);
}

//! MPTC task dynamics (eq. 15) against a dense oracle on every free-floating fixture robot:
//! `Λ = (J M⁻¹ Jᵀ)⁻¹`, `T = Λ J M⁻¹`, `T τ_g`, `T h − Λ J̇ v`, with `M⁻¹` from nalgebra's LU —
//! for the closed-form posture over every joint and for the general (sparse-solve) path.

mod common;

use common::{fixture, load_fixture_model, FIXTURE_ROBOTS};
use nalgebra::DMatrix;
use rand::rngs::StdRng;
use rand::SeedableRng;
use saffron::multibody::compute_all_terms;
use saffron::multibody::{self as mb, Data, Model};
use saffron::tasks::mptc::update_task_dynamics;
use saffron::tasks::{Task, TaskState};

fn check(model: &Model, task: &Task, label: &str) -> f64 {
    let mut rng = StdRng::seed_from_u64(5);
    let mut data = Data::new(model);
    let mut state = TaskState::new(model, task);
    let mut worst: f64 = 0.0;
    for _ in 0..4 {
        let q = mb::random_configuration(model, &mut rng);
        let v = mb::random_tangent(model, &mut rng, 1.0);
        compute_all_terms(model, &mut data, q.as_slice(), v.as_slice());
        task.update_kinematics(model, &data, q.as_slice(), v.as_slice(), &mut state);
        update_task_dynamics(model, &data, &mut state).unwrap();
        let minv = data.mass_matrix.clone().lu().try_inverse().unwrap();
        let j = &state.jacobian;
        let lambda = (j * &minv * j.transpose()).try_inverse().unwrap();
        let t: DMatrix<f64> = &lambda * j * &minv;
        let gravity = &t * &data.gravity_torques;
        let nonlinear = &t * &data.nonlinear_effects - &lambda * &state.bias;
        let rel = |a: &DMatrix<f64>, b: &DMatrix<f64>| (a - b).amax() / b.amax().max(1e-3);
        let errors = [
            rel(&state.inertia, &lambda),
            rel(&state.pinv, &t),
            rel(&state.pinv_t, &t.transpose()),
            rel(
                &DMatrix::from_column_slice(gravity.len(), 1, state.gravity_force.as_slice()),
                &DMatrix::from_column_slice(gravity.len(), 1, gravity.as_slice()),
            ),
            rel(
                &DMatrix::from_column_slice(nonlinear.len(), 1, state.nonlinear_force.as_slice()),
                &DMatrix::from_column_slice(nonlinear.len(), 1, nonlinear.as_slice()),
            ),
        ];
        worst = errors.iter().fold(worst, |w, e| w.max(*e));
    }
    eprintln!("{label}: worst relative error {worst:.2e}");
    worst
}

#[test]
fn task_inertia_and_pseudo_inverse_match_the_dense_oracle() {
    let biped = saffron::multibody::load_urdf(
        common::repo_path("models/biped.urdf"),
        saffron::multibody::Root::FreeFlyer,
    )
    .unwrap();
    let models = FIXTURE_ROBOTS
        .iter()
        .map(|robot| (robot.to_string(), load_fixture_model(&fixture(robot))))
        .chain(std::iter::once(("biped".to_string(), biped)));
    for (robot, model) in models {
        if !model.is_floating() {
            continue;
        }
        let joints = common::joints_below_root(&model);
        let full = Task::joint_posture(&model, &joints).unwrap();
        assert!(check(&model, &full, &format!("{robot} full posture")) < 1e-9);
        let partial = Task::joint_posture(&model, &joints[1..]).unwrap();
        assert!(check(&model, &partial, &format!("{robot} partial posture")) < 1e-9);
        let frame = model.frames().last().unwrap().name.clone();
        let relative = Task::relative_com_to_frame(&model, &frame, &[0, 1, 2]).unwrap();
        assert!(
            check(
                &model,
                &relative,
                &format!("{robot} relative CoM-to-{frame}")
            ) < 1e-9
        );
    }
}

/// `Task::row_supports` holds every non-zero of the Jacobian rows, and the solve restricted to
/// a row's support gives the full solve's values, bit for bit, on every task kind whose rows
/// are sparse; so does the solve of several rows of one support together.
#[test]
fn jacobian_rows_vanish_outside_their_supports_and_the_restricted_solve_is_the_full_one() {
    let mut rng = StdRng::seed_from_u64(11);
    for robot in FIXTURE_ROBOTS {
        let model = load_fixture_model(&fixture(robot));
        let (last, first) = common::far_and_near_frames(&model);
        let joints = common::joints_below_root(&model);
        let tasks = [
            Task::frame_position(&model, last, &[0, 2]).unwrap(),
            Task::relative_frame_position(&model, last, first, &[0, 1, 2]).unwrap(),
            Task::relative_orientation(&model, last, first).unwrap(),
            Task::contact_frames(&model, &[first, last]).unwrap(),
            Task::joint_posture(&model, &joints[joints.len() / 2..]).unwrap(),
            Task::relative_com_to_frame(&model, last, &[1]).unwrap(),
        ];
        let mut data = Data::new(&model);
        for _ in 0..3 {
            let q = mb::random_configuration(&model, &mut rng);
            let v = mb::random_tangent(&model, &mut rng, 1.0);
            compute_all_terms(&model, &mut data, q.as_slice(), v.as_slice());
            for task in &tasks {
                let mut state = TaskState::new(&model, task);
                task.update_kinematics(&model, &data, q.as_slice(), v.as_slice(), &mut state);
                for (r, support) in state.supports.iter().enumerate() {
                    for c in (0..model.nv()).filter(|c| !support.contains(c)) {
                        assert_eq!(
                            state.jacobian[(r, c)],
                            0.0,
                            "{robot} {task:?} row {r} DoF {c}"
                        );
                    }
                    let row: Vec<f64> = state.jacobian.row(r).iter().copied().collect();
                    let (mut full, mut restricted) = (row.clone(), row);
                    mb::cholesky::solve_in_place(&model, &data, &mut full);
                    mb::cholesky::solve_in_place_on(&model, &data, &mut restricted, support);
                    assert_eq!(full, restricted, "{robot} {task:?} row {r}");
                    // The same solve of this row and the next rows of its support, together.
                    let rows = (r..state.supports.len())
                        .take_while(|&s| state.supports[s] == *support)
                        .collect::<Vec<_>>();
                    let mut together: Vec<f64> = rows
                        .iter()
                        .flat_map(|&s| state.jacobian.row(s).iter().copied().collect::<Vec<_>>())
                        .collect();
                    mb::cholesky::solve_columns_in_place_on(&model, &data, &mut together, support);
                    assert_eq!(
                        &together[..model.nv()],
                        &restricted[..],
                        "{robot} {task:?} rows {rows:?}"
                    );
                }
            }
        }
    }
}

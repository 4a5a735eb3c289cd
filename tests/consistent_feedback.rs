//! The dynamically consistent task feedback (`saffron_control::consistent_feedback`) on the
//! shipped humanoids: exact task error dynamics with the planned contacts held, and the gain
//! it leaves in flight, `G = Λ_p Φ_f Φ_s⁻¹ Λ_p⁻¹`, against dense constrained and free-floating
//! forward dynamics.

mod common;

use common::repo_path;
use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use saffron::control::consistent_feedback::ConsistentFeedback;
use saffron::control::whole_body::{SamplingDesign, WholeBodyController, WholeBodyKind};
use saffron::control::Feedback;
use saffron::multibody::{Data, Model};
use saffron::scenario::whole_body_run::setup;
use saffron::scenario::whole_body_scenario::WholeBodyScenario;

const SCENARIOS: [&str; 2] = ["scenarios/biped_fall.toml", "scenarios/g1_fall.toml"];

/// The scenario's RCF controller at its nominal stance, with `data` prepared there.
fn rcf_at_nominal(scenario: &str) -> (Model, Data, WholeBodyController) {
    let mut scenario = WholeBodyScenario::load(&repo_path(scenario)).expect("scenario loads");
    scenario.gains.sampling = SamplingDesign::Fixed;
    scenario.gains.feedback = Feedback::Consistent;
    let setup = setup(&scenario).expect("setup");
    let mut data = Data::new(&setup.model);
    let controller = setup
        .controller(&scenario, WholeBodyKind::Rcf, &mut data)
        .unwrap_or_else(|e| panic!("{e}"));
    (setup.model, data, controller)
}

/// Dense `M⁻¹` and, with contacts, `M⁻¹ − M⁻¹ J_cᵀ (J_c M⁻¹ J_cᵀ)⁻¹ J_c M⁻¹`.
fn inverse_inertia(data: &Data, contact_jacobian: Option<&DMatrix<f64>>) -> DMatrix<f64> {
    let minv = data
        .mass_matrix
        .clone()
        .try_inverse()
        .expect("M invertible");
    match contact_jacobian {
        None => minv,
        Some(jc) => {
            let lambda_c = (jc * &minv * jc.transpose())
                .try_inverse()
                .expect("independent contacts");
            &minv - &minv * jc.transpose() * lambda_c * jc * &minv
        }
    }
}

#[test]
fn consistent_feedback_is_exact_in_stance_and_positive_in_flight() {
    let mut rng = StdRng::seed_from_u64(11);
    for scenario in SCENARIOS {
        let (model, data, controller) = rcf_at_nominal(scenario);
        let inner = controller.task_force();
        let tasks = inner.task_states();
        let contacts = inner.contact_states();
        let chosen = [0, tasks.len() - 2];
        let dims: Vec<usize> = tasks.iter().map(|t| t.x.len()).collect();
        let nc: usize = contacts.iter().map(|c| c.x.len()).sum();
        let mut law = ConsistentFeedback::new(&model, &chosen, &dims, nc, f64::INFINITY);
        let feedback: Vec<DVector<f64>> = dims
            .iter()
            .map(|&n| DVector::from_fn(n, |_, _| rng.random_range(-50.0..50.0)))
            .collect();
        let na = inner.actuated_dofs().len();
        let mut torque = DVector::zeros(na);
        law.add_torque(
            (&model, &data),
            (tasks, contacts),
            &feedback,
            inner.actuated_dofs(),
            &mut torque,
        )
        .expect("the CoM and trunk are controllable in double support");
        let mut generalized = DVector::zeros(model.nv());
        for (i, &dof) in inner.actuated_dofs().iter().enumerate() {
            generalized[dof] = torque[i];
        }
        // Stance: each chosen task's Λ_k ẍ_k equals its own impedance force.
        let jc = &contacts[0].jacobian;
        let stance = inverse_inertia(&data, Some(jc)) * &generalized;
        let flight = inverse_inertia(&data, None) * &generalized;
        let mut applied_flight = Vec::new();
        for &k in &chosen {
            let state = &tasks[k];
            let in_stance = &state.inertia * (&state.jacobian * &stance);
            let error = (&in_stance - &feedback[k]).norm() / feedback[k].norm();
            println!("{scenario} task {k}: stance relative error {error:.2e}");
            assert!(error < 1e-8, "{scenario} task {k}: {error}");
            applied_flight.push(&state.inertia * (&state.jacobian * &flight));
        }
        // Flight: Λ_p ẍ_p = G f with G = Λ_p Φ_f Φ_s⁻¹ Λ_p⁻¹.
        let phi_s = law
            .stance_map(&model, &data, tasks, contacts, inner.actuated_dofs())
            .clone();
        let phi_f = law
            .stance_map(&model, &data, tasks, &[], inner.actuated_dofs())
            .clone();
        let m: usize = chosen.iter().map(|&k| dims[k]).sum();
        let mut lambda = DMatrix::zeros(m, m);
        let mut f = DVector::zeros(m);
        let mut row = 0;
        for &k in &chosen {
            let n = dims[k];
            lambda
                .view_mut((row, row), (n, n))
                .copy_from(&tasks[k].inertia);
            f.rows_mut(row, n).copy_from(&feedback[k]);
            row += n;
        }
        let g = &lambda
            * &phi_f
            * phi_s.clone().try_inverse().unwrap()
            * lambda.clone().try_inverse().unwrap();
        let predicted = &g * &f;
        let applied =
            DVector::from_iterator(m, applied_flight.iter().flat_map(|a| a.iter().copied()));
        let error = (&predicted - &applied).norm() / applied.norm();
        assert!(error < 1e-8, "{scenario}: flight gain {error}");
        let eigenvalues = (&phi_f * phi_s.try_inverse().unwrap()).complex_eigenvalues();
        let mut sorted: Vec<_> = eigenvalues.iter().map(|z| (z.re, z.im)).collect();
        sorted.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
        println!("{scenario}: eig(G) = {sorted:.3?}");
        assert!(
            sorted.iter().all(|&(re, _)| re > 0.0),
            "{scenario}: the flight gain has an eigenvalue with a negative real part: {sorted:?}"
        );
    }
}

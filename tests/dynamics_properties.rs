//! Oracle-free properties of the dynamics on every fixture robot at random states.

mod common;

use common::{fixture, load_fixture_model, FIXTURE_ROBOTS};
use nalgebra::{DMatrix, DVector, Matrix3};
use rand::rngs::StdRng;
use rand::SeedableRng;
use saffron::multibody::{self as mb, Data, Model};

const STATES: usize = 20;

fn models() -> Vec<(String, Model)> {
    FIXTURE_ROBOTS
        .iter()
        .map(|r| (r.to_string(), load_fixture_model(&fixture(r))))
        .collect()
}

fn for_all_states(mut check: impl FnMut(&str, &Model, &mut Data, &[f64], &[f64], &mut StdRng)) {
    let mut rng = StdRng::seed_from_u64(7);
    for (name, model) in models() {
        let mut data = Data::new(&model);
        for _ in 0..STATES {
            let q = mb::random_configuration(&model, &mut rng);
            let v = mb::random_tangent(&model, &mut rng, 2.0);
            check(
                &name,
                &model,
                &mut data,
                q.as_slice(),
                v.as_slice(),
                &mut rng,
            );
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    for_all_states(|name, model, data, q, _, _| {
        let m = mb::crba(model, data, q).clone();
        assert_eq!(m, m.transpose(), "{name}: M symmetric");
        let eig = m.symmetric_eigenvalues();
        assert!(
            eig.min() > 0.0,
            "{name}: M positive definite, smallest eigenvalue {}",
            eig.min()
        );
    });
}

#[test]
fn inverse_dynamics_inverts_forward_dynamics() {
    for_all_states(|name, model, data, q, v, rng| {
        let tau = mb::random_tangent(model, rng, 20.0);
        let ddq = mb::aba(model, data, q, v, tau.as_slice()).clone();
        let back = mb::rnea(model, data, q, v, ddq.as_slice());
        let err = (back - &tau).amax() / tau.amax().max(1.0);
        // Round-off grows with the condition number of M (up to ~1e7 on gripper fingers).
        assert!(err < 1e-8, "{name}: rnea(aba(τ)) − τ = {err:e}");
    });
}

#[test]
fn kinetic_energy_is_half_v_m_v() {
    for_all_states(|name, model, data, q, v, _| {
        let m = mb::crba(model, data, q).clone();
        let vv = DVector::from_column_slice(v);
        let quadratic = 0.5 * vv.dot(&(&m * &vv));
        mb::forward_kinematics(model, data, q, v, &vec![0.0; model.nv()]);
        let energy = mb::kinetic_energy(model, data);
        assert!(
            (quadratic - energy).abs() <= 1e-12 * energy.max(1.0),
            "{name}: {quadratic} vs {energy}"
        );
    });
}

#[test]
fn com_jacobian_inverse_inertia_is_identity_over_mass_for_free_floating_robots() {
    for_all_states(|name, model, data, q, _, _| {
        if !model.is_floating() {
            return;
        }
        mb::crba(model, data, q);
        mb::cholesky::decompose(model, data);
        let j = mb::com_jacobian(model, data, q).clone();
        // M⁻¹ J_comᵀ column by column through the sparse factorization.
        let mut minv_jt = DMatrix::zeros(model.nv(), 3);
        for c in 0..3 {
            let mut x: Vec<f64> = j.row(c).iter().copied().collect();
            mb::cholesky::solve_in_place(model, data, &mut x);
            minv_jt.set_column(c, &DVector::from_vec(x));
        }
        let product = &j * &minv_jt * model.total_mass();
        let err = (product - Matrix3::identity()).amax();
        assert!(err < 1e-10, "{name}: m J_com M⁻¹ J_comᵀ − I = {err:e}");
    });
}

#[test]
fn saff_mass_matrix_is_paper_equation_9() {
    let model = load_fixture_model(&fixture("saff"));
    let mut data = Data::new(&model);
    let (m1, m2) = (40.0, 10.0);
    let m = m1 + m2;
    for q in [[0.0, -1.0], [1.3, -0.4], [-2.0, -2.2]] {
        let mass = mb::crba(&model, &mut data, &q).clone();
        assert_eq!(mass, DMatrix::from_row_slice(2, 2, &[m, m2, m2, m2]));
        // τ_g = −J_comᵀ m g (eq. 9); z up here, so −g = (0, 0, 9.81).
        let g = mb::gravity_torques(&model, &mut data, &q);
        assert!((g[0] - m * 9.81).abs() < 1e-12 && (g[1] - m2 * 9.81).abs() < 1e-12);
        let j = mb::com_jacobian(&model, &mut data, &q);
        assert!(
            (j[(2, 0)] - 1.0).abs() < 1e-15 && (j[(2, 1)] - m2 / m).abs() < 1e-15,
            "eq. (4)"
        );
        let com = mb::center_of_mass(&model, &mut data, &q);
        assert!((com.z - (q[0] + m2 / m * q[1])).abs() < 1e-15, "eq. (3)");
    }
}

#[test]
fn prismatic_root_option_equals_a_urdf_prismatic_joint() {
    // SAFF without its world link, loaded with `Root::Prismatic(z)`, is the same model as
    // models/saff.urdf, whose trunk rides a URDF prismatic joint on the world.
    let text = std::fs::read_to_string(common::repo_path("models/saff.urdf")).unwrap();
    let start = text.find("<joint name=\"trunk_z\"").unwrap();
    let end = start + text[start..].find("</joint>").unwrap() + "</joint>".len();
    let floating = text[..start].replace("<link name=\"world\"/>", "") + &text[end..];
    let options = saffron::multibody::LoadOptions::new(saffron::multibody::Root::Prismatic(
        nalgebra::Vector3::z(),
    ));
    let rooted =
        saffron::multibody::load_urdf_str(&floating, std::path::Path::new("saff-rooted"), options)
            .unwrap();
    let urdf = load_fixture_model(&fixture("saff"));
    assert_eq!(rooted.joints()[0].name, "root_joint");
    let (mut a, mut b) = (Data::new(&rooted), Data::new(&urdf));
    for q in [[0.3, -0.8], [1.2, -1.1]] {
        assert_eq!(mb::crba(&rooted, &mut a, &q), mb::crba(&urdf, &mut b, &q));
        assert_eq!(
            mb::rnea(&rooted, &mut a, &q, &[0.2, 0.1], &[1.0, -2.0]),
            mb::rnea(&urdf, &mut b, &q, &[0.2, 0.1], &[1.0, -2.0])
        );
    }
}

/// The generalized gravity from the subtree masses and moments equals the RNEA's at rest, and
/// the fused multibody pass of the tasks gives `h = τ_g` at rest and the RNEA's `τ_g` and `h`
/// when moving.
#[test]
fn gravity_from_subtrees_is_the_rnea_gravity() {
    for_all_states(|name, model, data, q, v, _| {
        let rnea = mb::gravity_torques(model, data, q).clone();
        let h = mb::nonlinear_effects(model, data, q, v).clone();
        let scale = rnea.amax().max(1.0);
        mb::com_jacobian(model, data, q);
        let subtrees = mb::com::gravity_torques_from_subtrees(model, data).clone();
        assert!((&subtrees - &rnea).amax() < 1e-12 * scale, "{name}");
        let rest = vec![0.0; model.nv()];
        saffron::multibody::compute_all_terms(model, data, q, &rest);
        assert!(
            (&data.gravity_torques - &rnea).amax() < 1e-12 * scale,
            "{name}"
        );
        assert_eq!(data.nonlinear_effects, data.gravity_torques, "{name}");
        saffron::multibody::compute_all_terms(model, data, q, v);
        assert_eq!(data.gravity_torques, rnea, "{name}");
        assert_eq!(data.nonlinear_effects, h, "{name}");
    });
}

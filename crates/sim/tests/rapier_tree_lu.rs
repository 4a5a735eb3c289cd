//! The tree-sparse factorization of the multibody's mass matrices (`MassLu` with a DoF tree,
//! `RapierOptions::factorization = Tree`, `vendor/rapier3d-f64/SAFFRON.md`): it solves the
//! systems the dense LU solves, to rounding; it refuses a matrix off the tree's pattern (the
//! dense LU then factors it); and the simulator with it follows the dense one's trajectories.

mod rapier_common;

use nalgebra::{DMatrix, DVector};
use rapier3d_f64::dynamics::{DenseLu, MassLu};
use rapier_common::*;
use saffron_multibody::{
    forward_kinematics_positions, load_urdf, update_frame_placements, Data, Model, Root,
};
use saffron_sim::rapier::{
    collision_shapes_from_urdf, MassFactorization, RapierOptions, RapierSim,
};

const BIPED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/biped.urdf");

/// A tree of 12 DoFs: a 3-DoF root chain 0–2, a branch 3–5 and a branch 6–7 off it, and off 7
/// the branches {8} and {9–11}.
fn parents() -> Vec<Option<usize>> {
    vec![
        None,
        Some(0),
        Some(1),
        Some(2),
        Some(3),
        Some(4),
        Some(2),
        Some(6),
        Some(7),
        Some(7),
        Some(9),
        Some(10),
    ]
}

fn ancestors(parents: &[Option<usize>], mut k: usize) -> Vec<usize> {
    let mut out = vec![k];
    while let Some(p) = parents[k] {
        out.push(p);
        k = p;
    }
    out
}

/// A non-symmetric, diagonally dominant matrix with the tree's pattern (an entry wherever one
/// DoF is an ancestor of the other), inside a larger matrix (the multibody factors a leading
/// block).
fn tree_matrix(parents: &[Option<usize>]) -> DMatrix<f64> {
    let n = parents.len();
    let mut m = DMatrix::from_element(n + 2, n + 2, 7.0);
    for i in 0..n {
        for j in 0..n {
            let related = ancestors(parents, i).contains(&j) || ancestors(parents, j).contains(&i);
            m[(i, j)] = match (i == j, related) {
                (true, _) => 5.0 + i as f64,
                (false, true) => ((i * 5 + j * 3) % 7) as f64 / 7.0 - 0.4 + 0.01 * i as f64,
                (false, false) => 0.0,
            };
        }
    }
    m
}

#[test]
fn tree_factorization_solves_what_the_dense_lu_solves() {
    let parents = parents();
    let n = parents.len();
    let m = tree_matrix(&parents);
    let mut dense = DenseLu::default();
    dense.factor(&m, n);
    let mut tree = MassLu::default();
    tree.factor(&m, n, Some(&parents));
    assert!(tree.is_tree());
    let rhs = DMatrix::from_fn(n, 3, |i, j| ((i * 3 + j) as f64 * 0.37).sin());
    let (mut x_dense, mut x_tree) = (rhs.clone(), rhs.clone());
    assert!(dense.solve_mut(&mut x_dense));
    assert!(tree.solve_mut(&mut x_tree));
    let block = m.view((0, 0), (n, n)).into_owned();
    let residual = (&block * &x_tree - &rhs).abs().max();
    assert!(residual < 1e-13, "residual {residual:e}");
    assert!((&x_tree - &x_dense).abs().max() < 1e-13);
    // The factors rebuild the matrix.
    assert!((tree.matrix() - &block).abs().max() < 1e-13);
}

#[test]
fn a_matrix_off_the_tree_pattern_goes_to_the_dense_lu() {
    let parents = parents();
    let n = parents.len();
    let mut m = tree_matrix(&parents);
    // DoFs 5 and 8 are on different branches.
    m[(5, 8)] = 0.3;
    let mut lu = MassLu::default();
    lu.factor(&m, n, Some(&parents));
    assert!(!lu.is_tree());
    assert_solves_ones(&lu, &m, n);
    // A parent that is not smaller than its child is not a tree either.
    let mut wrong = parents.clone();
    wrong[3] = Some(4);
    let m = tree_matrix(&parents);
    lu.factor(&m, n, Some(&wrong));
    assert!(!lu.is_tree());
    assert_solves_ones(&lu, &m, n);
    // The right tree again afterwards.
    lu.factor(&m, n, Some(&parents));
    assert!(lu.is_tree());
    assert_solves_ones(&lu, &m, n);
    // No DoF at all.
    lu.factor(&DMatrix::zeros(0, 0), 0, Some(&[]));
    assert!(lu.solve_mut(&mut DVector::zeros(0)));
}

/// `lu` solves `A x = (1, …, 1)` for the leading `n × n` block `A` of `m`, to 1e-13.
fn assert_solves_ones(lu: &MassLu, m: &DMatrix<f64>, n: usize) {
    let ones = DVector::from_element(n, 1.0);
    let mut x = ones.clone();
    assert!(lu.solve_mut(&mut x));
    let residual = (m.view((0, 0), (n, n)) * &x - ones).abs().max();
    assert!(residual < 1e-13, "residual {residual:e}");
}

fn uses_tree(sim: &RapierSim) -> bool {
    sim.world()
        .multibody_joints
        .multibodies()
        .all(|mb| mb.uses_tree_factorization())
}

/// Runs `steps` steps of 1 ms with zero torques and returns the final state.
fn run(mut sim: RapierSim, steps: usize) -> (DVector<f64>, DVector<f64>, RapierSim) {
    let zeros = vec![0.0; sim.nv()];
    for _ in 0..steps {
        sim.apply_joint_torques(&zeros).unwrap();
        sim.step().unwrap();
    }
    let (q, v) = sim.state();
    (q.clone_owned(), v.clone_owned(), sim)
}

#[test]
fn the_humanoid_tumbling_in_free_space_follows_the_dense_trajectory() {
    let model = humanoid();
    let (q0, v0) = random_state(&model, 11, 0.6, 2.0);
    let sim = |factorization| {
        let options = RapierOptions {
            ground: None,
            factorization,
            ..RapierOptions::default()
        };
        let mut sim = RapierSim::new(&model, &options).unwrap();
        sim.set_state(q0.as_slice(), v0.as_slice()).unwrap();
        sim
    };
    let (q_dense, v_dense, dense) = run(sim(MassFactorization::Dense), 300);
    let (q_tree, v_tree, tree) = run(sim(MassFactorization::Tree), 300);
    assert!(!uses_tree(&dense));
    assert!(
        uses_tree(&tree),
        "the G1's mass matrices did not take the tree factorization"
    );
    let (dq, dv) = (
        (&q_tree - &q_dense).abs().max(),
        (&v_tree - &v_dense).abs().max(),
    );
    assert!(dq < 1e-10 && dv < 1e-9, "|Δq| = {dq:e}, |Δv| = {dv:e}");
}

#[test]
fn the_biped_collapsing_on_its_soles_follows_the_dense_trajectory() {
    let model: Model = load_urdf(BIPED, Root::FreeFlyer).unwrap();
    let (contact_shapes, _) = collision_shapes_from_urdf(BIPED, &model).unwrap();
    let mut q0 = model.neutral();
    let mut data = Data::new(&model);
    forward_kinematics_positions(&model, &mut data, q0.as_slice());
    update_frame_placements(&model, &mut data);
    q0[2] += 1e-3
        - data.o_m_f[model.frame_id("left_sole").unwrap()]
            .translation
            .z;
    let sim = |factorization| {
        let options = RapierOptions {
            contact_shapes: contact_shapes.clone(),
            factorization,
            ..RapierOptions::default()
        };
        let mut sim = RapierSim::new(&model, &options).unwrap();
        sim.set_state(q0.as_slice(), &vec![0.0; model.nv()])
            .unwrap();
        sim
    };
    let (q_dense, v_dense, _) = run(sim(MassFactorization::Dense), 300);
    let (q_tree, v_tree, tree) = run(sim(MassFactorization::Tree), 300);
    assert!(uses_tree(&tree));
    let (dq, dv) = (
        (&q_tree - &q_dense).abs().max(),
        (&v_tree - &v_dense).abs().max(),
    );
    assert!(dq < 1e-8 && dv < 1e-6, "|Δq| = {dq:e}, |Δv| = {dv:e}");
}

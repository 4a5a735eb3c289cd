//! The rapier multibody of the humanoid (G1, 29 DoF + hands, nv = 49) against Saffron's own
//! dynamics: mass matrix, instantaneous accelerations, and a 0.5 s torque-free fall.

mod rapier_common;

use nalgebra::DVector;
use rapier_common::*;
use saffron_multibody::{aba, crba, Data};
use saffron_sim::rapier::{RapierOptions, RapierSim};

fn free_space(dt: f64) -> RapierOptions {
    RapierOptions {
        dt,
        ground: None,
        ..RapierOptions::default()
    }
}

fn max_abs(x: impl IntoIterator<Item = f64>) -> f64 {
    x.into_iter().map(f64::abs).fold(0.0, f64::max)
}

/// `M_rapier = Xᵀ M_saffron X` with `v_saffron = X v_rapier`. Both matrices are assembled in
/// f64 from the same inertias (rapier re-diagonalizes each rotational inertia), so they agree to
/// rounding: 1e-9 of the largest entry leaves three orders of magnitude of margin. The humanoid's
/// pelvis has its centre of mass 7.6 cm below its frame: a root whose offset were ignored would
/// miss the `m [c]×` coupling blocks, entries of order 0.1–1 here.
#[test]
fn mass_matrix_matches_crba_up_to_the_velocity_coordinates() {
    let model = humanoid();
    assert!(
        model.inertias()[0].lever.norm() > 0.05,
        "the test needs a root CoM offset"
    );
    let mut sim = RapierSim::new(&model, &free_space(1e-3)).unwrap();
    let mut data = Data::new(&model);
    for seed in [1, 2, 3] {
        let (q, v) = random_state(&model, seed, 0.6, 1.0);
        sim.set_state(q.as_slice(), v.as_slice()).unwrap();
        let m_rapier = sim.rapier_mass_matrix().unwrap();
        let m_saffron = crba(&model, &mut data, q.as_slice()).clone();
        let x = velocity_map(
            model.nv(),
            &base_rotation(q.as_slice()),
            &sim.root_com_offset(),
        );
        let expected = x.transpose() * &m_saffron * &x;
        let scale = max_abs(expected.iter().copied());
        let err = max_abs((&m_rapier - &expected).iter().copied());
        println!("seed {seed}: max |M_rapier − Xᵀ M X| = {err:.3e} (max |M| = {scale:.3e})");
        assert!(err <= 1e-9 * scale, "mass matrices differ by {err:e}");
        // The same with the root's CoM offset ignored (X built with c = 0) is far off.
        let x0 = velocity_map(
            model.nv(),
            &base_rotation(q.as_slice()),
            &nalgebra::Vector3::zeros(),
        );
        let naive = x0.transpose() * &m_saffron * &x0;
        assert!(max_abs((&m_rapier - &naive).iter().copied()) > 1e-2);
    }
}

/// Rapier's free accelerations (gravity + Coriolis, no torque) against ABA in rapier's
/// coordinates. Rapier solves `(M + h C) a = f` with its velocity terms linearly implicit, a
/// change of `a` proportional to the substep `h` (measured: 1.2e-7 relative at `dt = 1e-7`,
/// 1.2e-9 at `dt = 1e-9`). At `dt = 1e-9` the bound is 1e-7 of the largest acceleration.
#[test]
fn free_accelerations_match_aba() {
    let model = humanoid();
    let mut sim = RapierSim::new(&model, &free_space(1e-9)).unwrap();
    let mut data = Data::new(&model);
    for seed in [4, 5] {
        let (q, v) = random_state(&model, seed, 0.6, 1.0);
        sim.set_state(q.as_slice(), v.as_slice()).unwrap();
        sim.step().unwrap();
        let a_rapier = sim.rapier_free_acceleration().unwrap();
        let a = aba(
            &model,
            &mut data,
            q.as_slice(),
            v.as_slice(),
            &vec![0.0; model.nv()],
        )
        .clone();
        let c = sim.root_com_offset();
        let expected = rapier_acceleration(q.as_slice(), v.as_slice(), a.as_slice(), &c);
        let scale = max_abs(expected.iter().copied());
        let err = max_abs((&a_rapier - &expected).iter().copied());
        println!("seed {seed}: max |a_rapier − a_aba| = {err:.3e} (max |a| = {scale:.3e})");
        assert!(err <= 1e-7 * scale, "accelerations differ by {err:e}");
    }
}

type State = (DVector<f64>, DVector<f64>);

/// Rapier's trajectory at step `dt`, sampled every `sample` seconds over `duration`.
fn rapier_fall(
    q0: &DVector<f64>,
    v0: &DVector<f64>,
    dt: f64,
    sample: f64,
    duration: f64,
) -> Vec<State> {
    let model = humanoid();
    let mut sim = RapierSim::new(&model, &free_space(dt)).unwrap();
    sim.set_state(q0.as_slice(), v0.as_slice()).unwrap();
    let per_sample = (sample / dt).round() as usize;
    let samples = (duration / sample).round() as usize;
    let mut out = Vec::with_capacity(samples);
    for _ in 0..samples {
        for _ in 0..per_sample {
            sim.step().unwrap();
        }
        let (q, v) = sim.state();
        out.push((q.clone(), v.clone()));
    }
    out
}

/// ABA integrated with rapier's scheme at substep `h`, sampled the same way.
fn reference_fall(
    q0: &DVector<f64>,
    v0: &DVector<f64>,
    h: f64,
    sample: f64,
    duration: f64,
) -> Vec<State> {
    let model = humanoid();
    let mut reference = RapierSchemeReference::new(&model, q0.as_slice(), v0.as_slice());
    let per_sample = (sample / h).round() as usize;
    let samples = (duration / sample).round() as usize;
    (0..samples)
        .map(|_| {
            for _ in 0..per_sample {
                reference.step(h);
            }
            reference.saffron_state()
        })
        .collect()
}

/// Max over the samples of the (base position m, base rotation rad, joint angle rad, velocity)
/// distances of two trajectories.
fn distance(a: &[State], b: &[State]) -> [f64; 4] {
    let mut worst = [0.0f64; 4];
    for ((qa, va), (qb, vb)) in a.iter().zip(b) {
        let d = state_distance(qa.as_slice(), va.as_slice(), qb.as_slice(), vb.as_slice());
        for (w, x) in worst.iter_mut().zip([d.0, d.1, d.2, d.3]) {
            *w = w.max(x);
        }
    }
    worst
}

/// 0.5 s of torque-free fall of the humanoid from a generic state (base twist ≈ 1 rad/s, joint
/// rates up to 1 rad/s), rapier at dt = 1 ms (4 substeps, h = 0.25 ms) against Saffron's ABA
/// integrated with rapier's own scheme at the same substep.
///
/// Tolerance from the integrator: both are first-order schemes (rapier makes the velocity terms
/// linearly implicit, the reference keeps them explicit; otherwise the update is the same), so
/// each is `C h` away from the exact trajectory, and Richardson estimates each error as twice its
/// distance to the same scheme at `h/2`. By the triangle inequality
/// `|rapier − ref| ≤ 2 |rapier(h) − rapier(h/2)| + 2 |ref(h) − ref(h/2)|`; the test allows 1.5×
/// that for the second-order remainder. A modelling error (a wrong inertia, anchor or axis)
/// would not shrink with `h`: the test also checks that halving the step halves the distance.
#[test]
fn torque_free_fall_matches_aba_with_rapiers_integrator() {
    let model = humanoid();
    let (q0, v0) = random_state(&model, 7, 0.6, 1.0);
    let (sample, duration, dt) = (1e-3, 0.5, 1e-3);
    let h = dt / RapierOptions::default().substeps as f64;
    let rapier1 = rapier_fall(&q0, &v0, dt, sample, duration);
    let rapier2 = rapier_fall(&q0, &v0, dt / 2.0, sample, duration);
    let ref1 = reference_fall(&q0, &v0, h, sample, duration);
    let ref2 = reference_fall(&q0, &v0, h / 2.0, sample, duration);
    let d1 = distance(&rapier1, &ref1);
    let d2 = distance(&rapier2, &ref2);
    let e_rapier = distance(&rapier1, &rapier2);
    let e_ref = distance(&ref1, &ref2);
    let names = [
        "base position (m)",
        "base rotation (rad)",
        "joint angles (rad)",
        "velocities",
    ];
    for k in 0..4 {
        let bound = 1.5 * 2.0 * (e_rapier[k] + e_ref[k]);
        println!(
            "{:20} rapier−ABA {:.3e} (dt/2: {:.3e}, ratio {:.2}); rapier(h)−rapier(h/2) {:.3e}, \
             ABA(h)−ABA(h/2) {:.3e}; bound {:.3e}",
            names[k],
            d1[k],
            d2[k],
            d1[k] / d2[k],
            e_rapier[k],
            e_ref[k],
            bound
        );
        assert!(
            d1[k] <= bound,
            "{}: rapier is {:e} from ABA, bound {bound:e}",
            names[k],
            d1[k]
        );
        // First order: halving the step halves the distance (1.6–2.5 for higher-order terms).
        let ratio = d1[k] / d2[k];
        assert!(
            (1.6..2.5).contains(&ratio),
            "{}: ratio {ratio} is not first order",
            names[k]
        );
    }
}

/// Every body's rotational inertia reaches rapier intact: rapier's reconstruction of the tensor
/// from the principal moments and frame we give it equals the input to 1e-12 of its largest
/// entry (an eigen-decomposition in f64 is accurate to about 1e-15 relative). Printed for
/// comparison: rapier's own `MassProperties::with_inertia_matrix` on the same tensors.
#[test]
fn rotational_inertias_reach_rapier_intact() {
    use rapier3d_f64::math::{Matrix, Vector};
    use rapier3d_f64::prelude::MassProperties;
    let model = humanoid();
    let glam = |r: &nalgebra::Matrix3<f64>| {
        let col = |k: usize| Vector::new(r[(0, k)], r[(1, k)], r[(2, k)]);
        Matrix::from_cols(col(0), col(1), col(2))
    };
    let (mut worst_ours, mut worst_upstream) = (0.0f64, 0.0f64);
    for inertia in model.inertias() {
        let r = inertia.rotational;
        let scale = max_abs(r.iter().copied());
        let ours = saffron_sim::rapier::mass_properties(inertia.mass, &inertia.lever, &r)
            .reconstruct_inertia_matrix();
        let upstream = MassProperties::with_inertia_matrix(Vector::ZERO, inertia.mass, glam(&r))
            .reconstruct_inertia_matrix();
        let err = |m: Matrix| max_abs((m - glam(&r)).to_cols_array()) / scale;
        worst_ours = worst_ours.max(err(ours));
        worst_upstream = worst_upstream.max(err(upstream));
    }
    println!(
        "worst relative tensor error: ours {worst_ours:.2e}, with_inertia_matrix {worst_upstream:.2e}"
    );
    assert!(
        worst_ours <= 1e-12,
        "inertia reconstructed with relative error {worst_ours:e}"
    );
}

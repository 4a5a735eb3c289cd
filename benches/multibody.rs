//! Criterion benchmarks of every multibody algorithm on the 49-DoF humanoid fixture
//! (Unitree G1 with hands, free-flyer). `cargo bench --bench multibody`.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use nalgebra::Matrix6xX;
use rand::rngs::StdRng;
use rand::SeedableRng;
use saffron::multibody::{self as mb, Data, LoadOptions, Model, RandomState as State, Root};
use std::hint::black_box;

const HUMANOID: &str = "tests/fixtures/robots/humanoid/g1_29dof_with_hand_rev_1_0.urdf";

fn setup() -> (Model, Vec<State>) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(HUMANOID);
    let (model, _warnings) =
        mb::load_urdf_with(path, &LoadOptions::new(Root::FreeFlyer)).expect("humanoid loads");
    let mut rng = StdRng::seed_from_u64(1);
    let states = (0..64).map(|_| State::new(&model, &mut rng)).collect();
    (model, states)
}

fn bench(
    c: &mut Criterion,
    name: &str,
    model: &Model,
    states: &[State],
    mut f: impl FnMut(&Model, &mut Data, &State),
) {
    let mut data = Data::new(model);
    let mut i = 0;
    c.bench_function(name, |b| {
        b.iter_batched(
            || {
                i = (i + 1) % states.len();
                i
            },
            |k| f(model, black_box(&mut data), black_box(&states[k])),
            BatchSize::SmallInput,
        )
    });
}

fn multibody(c: &mut Criterion) {
    let (model, states) = setup();
    let s = &states[..];
    let m = &model;
    bench(c, "fk", m, s, |m, d, s| {
        mb::forward_kinematics(m, d, s.q.as_slice(), s.v.as_slice(), s.a.as_slice())
    });
    bench(c, "crba", m, s, |m, d, s| {
        black_box(mb::crba(m, d, s.q.as_slice()));
    });
    bench(c, "rnea", m, s, |m, d, s| {
        black_box(mb::rnea(
            m,
            d,
            s.q.as_slice(),
            s.v.as_slice(),
            s.a.as_slice(),
        ));
    });
    bench(c, "nle", m, s, |m, d, s| {
        black_box(mb::nonlinear_effects(m, d, s.q.as_slice(), s.v.as_slice()));
    });
    bench(c, "gravity", m, s, |m, d, s| {
        black_box(mb::gravity_torques(m, d, s.q.as_slice()));
    });
    bench(c, "aba", m, s, |m, d, s| {
        black_box(mb::aba(
            m,
            d,
            s.q.as_slice(),
            s.v.as_slice(),
            s.tau.as_slice(),
        ));
    });
    bench(c, "jacobians", m, s, |m, d, s| {
        mb::compute_joint_jacobians(m, d, s.q.as_slice())
    });
    let mut jacobian = Matrix6xX::zeros(model.nv());
    let foot = model.frame_id("left_ankle_roll_link").expect("foot frame");
    bench(c, "frame_jacobian", m, s, |m, d, s| {
        mb::compute_joint_jacobians(m, d, s.q.as_slice());
        mb::frame_jacobian(m, d, foot, &mut jacobian);
    });
    bench(c, "com", m, s, |m, d, s| {
        black_box(mb::center_of_mass(m, d, s.q.as_slice()));
    });
    bench(c, "com_jacobian", m, s, |m, d, s| {
        black_box(mb::com_jacobian(m, d, s.q.as_slice()));
    });
    bench(c, "com_bias_acceleration", m, s, |m, d, s| {
        black_box(mb::com_bias_acceleration(
            m,
            d,
            s.q.as_slice(),
            s.v.as_slice(),
        ));
    });
    bench(c, "centroidal", m, s, |m, d, s| {
        black_box(mb::centroidal_momentum_matrix(m, d, s.q.as_slice()));
    });
    bench(c, "cholesky", m, s, |m, d, s| {
        mb::crba(m, d, s.q.as_slice());
        mb::cholesky::decompose(m, d);
    });
    let mut out = vec![0.0; model.nq()];
    bench(c, "integrate", m, s, |m, _, s| {
        mb::integrate(m, s.q.as_slice(), s.v.as_slice(), 1e-3, &mut out)
    });
}

criterion_group!(benches, multibody);
criterion_main!(benches);

//! Time per solve of the humanoid allocation QP (n = 30 torques, 12 task rows, 60 torque-limit
//! rows, 8 centre-of-pressure rows, 2 friction cones): closed-form path vs clarabel path, torque
//! limits as a sparse box or as dense rows of G, and clarabel's one-time setup.

#[path = "../tests/common/mod.rs"]
mod common;

use common::*;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use saffron_qp::{Allocator, QpData, QpSettings, QpStatus};
use std::hint::black_box;
use std::time::Duration;

const PROBLEMS: usize = 16;

fn problems(limits: Limits, demand: f64, seed: u64) -> Vec<QpData> {
    let mut rng = rng(seed);
    (0..PROBLEMS)
        .map(|_| humanoid(&mut rng, limits, demand).1)
        .collect()
}

fn bench(c: &mut Criterion) {
    for limits in [Limits::Box, Limits::Rows] {
        let shape = humanoid(&mut rng(0), limits, 0.1).0;
        let easy = problems(limits, 0.05, 1);
        let hard = problems(limits, 3.0, 2);
        let mut group = c.benchmark_group(format!("humanoid_{limits:?}").to_lowercase());

        // Closed form: every problem's u* is feasible.
        let mut qp = Allocator::new(shape.clone(), QpSettings::default());
        assert!(easy
            .iter()
            .all(|d| qp.solve(d).1 == QpStatus::Unconstrained));
        let mut i = 0;
        group.bench_function("closed_form", |b| {
            b.iter(|| {
                i = (i + 1) % PROBLEMS;
                black_box(qp.solve(black_box(&easy[i])).1)
            })
        });

        // Clarabel on binding problems (u* infeasible), solver built once, updated per solve.
        let mut qp = Allocator::new(shape.clone(), QpSettings::default());
        assert!(hard
            .iter()
            .all(|d| matches!(qp.solve(d).1, QpStatus::Solved { .. })));
        let mut i = 0;
        group.bench_function("clarabel_binding", |b| {
            b.iter(|| {
                i = (i + 1) % PROBLEMS;
                black_box(qp.solve(black_box(&hard[i])).1)
            })
        });

        // Clarabel forced on the easy problems (same problems as the closed form).
        let forced = QpSettings {
            closed_form_first: false,
            ..QpSettings::default()
        };
        let mut qp = Allocator::new(shape.clone(), forced);
        assert!(easy
            .iter()
            .all(|d| matches!(qp.solve(d).1, QpStatus::Solved { .. })));
        let mut i = 0;
        group.bench_function("clarabel_nonbinding", |b| {
            b.iter(|| {
                i = (i + 1) % PROBLEMS;
                black_box(qp.solve(black_box(&easy[i])).1)
            })
        });

        // One-time cost: allocator plus clarabel's DefaultSolver::new.
        group.bench_function("setup", |b| {
            b.iter_batched(
                || Allocator::new(shape.clone(), QpSettings::default()),
                |mut qp| {
                    qp.prepare_solver(&hard[0]).unwrap();
                    qp
                },
                BatchSize::SmallInput,
            )
        });
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(60)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    targets = bench
}
criterion_main!(benches);

//! Criterion benchmarks of the whole-body controller cycle on the project's 31-DoF biped, over
//! the states of its own scenarios (`scenarios/biped_fall.toml`: stance, fall, landing;
//! `scenarios/biped_sine.toml`: standing with a CoM sine), RCF and absolute-com.
//! `cargo bench --bench controller`. `saffron bench SCENARIO.toml` reports the same cycle with
//! its phase breakdown.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::DVector;
use saffron::control::whole_body::WholeBodyKind;
use saffron::multibody::Data;
use saffron::scenario::whole_body_run::{com_offset, run_whole_body_with, setup, Setup};
use saffron::scenario::whole_body_scenario::WholeBodyScenario;
use std::hint::black_box;

type States = Vec<(f64, DVector<f64>, DVector<f64>)>;

fn scenario(file: &str) -> (WholeBodyScenario, Setup, States) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let scenario = WholeBodyScenario::load(&path).expect("scenario loads");
    let initial = setup(&scenario).expect("scenario sets up");
    let mut states = Vec::new();
    run_whole_body_with(&scenario, &initial, |t, q, v| {
        states.push((t, q.clone(), v.clone()))
    })
    .expect("scenario runs");
    (scenario, initial, states)
}

fn cycles(c: &mut Criterion) {
    for (file, label) in [
        ("scenarios/biped_fall.toml", "fall"),
        ("scenarios/biped_sine.toml", "sine"),
    ] {
        let (scenario, initial, states) = scenario(file);
        let model = &initial.model;
        for kind in [WholeBodyKind::Rcf, WholeBodyKind::AbsoluteCom] {
            let mut data = Data::new(model);
            let mut controller = initial
                .controller(&scenario, kind, &mut data)
                .expect("controller builds");
            let mut i = 0;
            c.bench_function(&format!("biped_{label}_{}_cycle", kind.name()), |b| {
                b.iter(|| {
                    i = (i + 1) % states.len();
                    let (t, q, v) = &states[i];
                    let offset = com_offset(&scenario, *t);
                    black_box(
                        controller
                            .compute(model, &mut data, q.as_slice(), v.as_slice(), offset)
                            .map(|tau| tau[0]),
                    )
                })
            });
        }
    }
}

criterion_group!(benches, cycles);
criterion_main!(benches);

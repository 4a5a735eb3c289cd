//! Criterion benchmark of one rapier step of the project's 31-DoF biped standing under
//! whole-body RCF (`scenarios/biped_sine.toml`: both soles on the ground, CoM sine 3 cm at
//! 0.5 Hz), with rapier's default 4 substeps and with 1, the mass matrices factored by dense LU
//! (the default) and along the kinematic tree (`factorization = "tree"`). Only
//! `RapierSim::step` (torques in,
//! rapier's step, state and contacts out) is timed; the controller runs between steps, untimed.
//! `cargo bench --bench simulator`. The open-loop real-time factor (a PD, also the G1) is
//! `cargo run -p saffron-sim --release --example rapier_humanoid_rtf`.

use criterion::{criterion_group, criterion_main, Criterion};
use saffron::control::task_force::actuated_dofs;
use saffron::control::whole_body::WholeBodyKind;
use saffron::multibody::Data;
use saffron::scenario::whole_body_run::{com_offset, setup};
use saffron::scenario::whole_body_scenario::WholeBodyScenario;
use saffron::sim::rapier::MassFactorization;
use std::time::{Duration, Instant};

fn rapier_steps(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/biped_sine.toml");
    let mut scenario = WholeBodyScenario::load(&path).expect("scenario loads");
    let cases = [
        (4, MassFactorization::Dense, ""),
        (1, MassFactorization::Dense, ""),
        (4, MassFactorization::Tree, "_tree_factorization"),
        (1, MassFactorization::Tree, "_tree_factorization"),
    ];
    for (substeps, factorization, name) in cases {
        scenario.substeps = substeps;
        scenario.factorization = factorization;
        let initial = setup(&scenario).expect("scenario sets up");
        let model = &initial.model;
        let mut data = Data::new(model);
        let mut controller = initial
            .controller(&scenario, WholeBodyKind::Rcf, &mut data)
            .expect("controller builds");
        let mut sim = initial.simulator(&scenario).expect("simulator builds");
        let actuated = actuated_dofs(model);
        let mut tau = vec![0.0; model.nv()];
        c.bench_function(
            &format!("biped_standing_rapier_step_{substeps}_substeps{name}"),
            |b| {
                b.iter_custom(|steps| {
                    let mut stepping = Duration::ZERO;
                    for _ in 0..steps {
                        let (q, v) = sim.state();
                        let offset = com_offset(&scenario, sim.time());
                        let torques = controller
                            .compute(model, &mut data, q.as_slice(), v.as_slice(), offset)
                            .expect("controller cycle");
                        for (&dof, &t) in actuated.iter().zip(torques.iter()) {
                            tau[dof] = t;
                        }
                        let start = Instant::now();
                        sim.apply_joint_torques(&tau).expect("finite torques");
                        sim.step().expect("rapier step");
                        stepping += start.elapsed();
                    }
                    stepping
                })
            },
        );
        // The figures are of a standing robot: the base is still at its height.
        let (height, start) = (sim.state().0[2], initial.q[2]);
        assert!(
            (height - start).abs() < 0.05,
            "the biped fell during the benchmark: base at {height:.3} m, started at {start:.3} m"
        );
    }
}

criterion_group!(benches, rapier_steps);
criterion_main!(benches);

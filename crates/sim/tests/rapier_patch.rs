//! The vendored, patched rapier (`vendor/rapier3d-f64/SAFFRON.md`) reproduces trajectories
//! recorded with the published rapier3d-f64 0.36.1: the patch changes how the multibody mass
//! matrix is summed, not what it is.
//!
//! Recorded cases, 300 steps of 1 ms with rapier's default 4 substeps and zero joint torques:
//! - the G1 humanoid (nv = 49) tumbling in free space from a generic state (base twist up to
//!   1 rad/s, joint rates up to 2 rad/s): the gyroscopic and Coriolis terms of the implicit
//!   integrator matter;
//! - the biped released 1 mm above the ground on its two URDF sole boxes, collapsing: contacts
//!   and the multibody together.
//!
//! Recording: with the workspace's `rapier3d-f64` dependency pointed at the registry
//! (`rapier3d-f64 = "0.36.1"`, the published crate), `SAFFRON_RAPIER_REFERENCE=write cargo test
//! -p saffron-sim --test rapier_patch` writes the fixture.

mod rapier_common;

use nalgebra::DVector;
use rapier_common::*;
use saffron_multibody::{
    forward_kinematics_positions, load_urdf, update_frame_placements, Data, Model, Root,
};
use saffron_sim::rapier::{collision_shapes_from_urdf, RapierOptions, RapierSim};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/fixtures/rapier/published_0.36.1_trajectories.json"
);
const BIPED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/biped.urdf");
const STEPS: u64 = 300;
const RECORD_EVERY: u64 = 50;

/// States every [`RECORD_EVERY`] steps, the initial one included.
#[derive(Serialize, Deserialize, Default)]
struct Trajectory {
    steps: Vec<u64>,
    q: Vec<Vec<f64>>,
    v: Vec<Vec<f64>>,
}

fn run(mut sim: RapierSim) -> Trajectory {
    let mut trajectory = Trajectory::default();
    let zeros = vec![0.0; sim.nv()];
    loop {
        if sim.steps() % RECORD_EVERY == 0 {
            let (q, v) = sim.state();
            trajectory.steps.push(sim.steps());
            trajectory.q.push(q.as_slice().to_vec());
            trajectory.v.push(v.as_slice().to_vec());
        }
        if sim.steps() == STEPS {
            return trajectory;
        }
        sim.apply_joint_torques(&zeros).unwrap();
        sim.step().unwrap();
    }
}

fn humanoid_tumbling() -> Trajectory {
    let model = humanoid();
    let options = RapierOptions {
        ground: None,
        ..RapierOptions::default()
    };
    let mut sim = RapierSim::new(&model, &options).unwrap();
    let (q, v) = random_state(&model, 11, 0.6, 2.0);
    sim.set_state(q.as_slice(), v.as_slice()).unwrap();
    run(sim)
}

fn biped_collapsing() -> Trajectory {
    let model: Model = load_urdf(BIPED, Root::FreeFlyer).unwrap();
    let (contact_shapes, warnings) = collision_shapes_from_urdf(BIPED, &model).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    let options = RapierOptions {
        contact_shapes,
        ..RapierOptions::default()
    };
    let mut sim = RapierSim::new(&model, &options).unwrap();
    let mut q = model.neutral();
    let mut data = Data::new(&model);
    forward_kinematics_positions(&model, &mut data, q.as_slice());
    update_frame_placements(&model, &mut data);
    let sole_height = data.o_m_f[model.frame_id("left_sole").unwrap()]
        .translation
        .z;
    q[2] += 1e-3 - sole_height;
    sim.set_state(q.as_slice(), DVector::zeros(model.nv()).as_slice())
        .unwrap();
    run(sim)
}

fn cases() -> BTreeMap<String, Trajectory> {
    BTreeMap::from([
        ("g1_tumbling_free_fall".to_string(), humanoid_tumbling()),
        (
            "biped_collapsing_on_the_ground".to_string(),
            biped_collapsing(),
        ),
    ])
}

fn max_abs_difference(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Every recorded coordinate within 1e-11 (m, rad, m/s, rad/s). The patch only reorders sums of
/// the mass matrices (relative rounding 1e-16); over 300 steps of a tumbling and of a collapsing
/// robot this measured 5e-15 in q and 5e-14 in v. Leaving out the implicit integrator's
/// `h (gyroscopic + Coriolis)` term, the smallest one, moves the states by 6e-6 and 2e-4.
#[test]
fn patched_rapier_reproduces_the_published_trajectories() {
    let cases = cases();
    if std::env::var("SAFFRON_RAPIER_REFERENCE").as_deref() == Ok("write") {
        let json = serde_json::to_string_pretty(&cases).unwrap();
        std::fs::create_dir_all(std::path::Path::new(FIXTURE).parent().unwrap()).unwrap();
        std::fs::write(FIXTURE, json + "\n").unwrap();
        eprintln!("wrote {FIXTURE}");
        return;
    }
    let text = std::fs::read_to_string(FIXTURE).expect("fixture present");
    let recorded: BTreeMap<String, Trajectory> = serde_json::from_str(&text).unwrap();
    assert_eq!(
        recorded.keys().collect::<Vec<_>>(),
        cases.keys().collect::<Vec<_>>()
    );
    for (name, expected) in &recorded {
        let got = &cases[name];
        assert_eq!(got.steps, expected.steps, "{name}");
        let dq = max_abs_difference(&got.q, &expected.q);
        let dv = max_abs_difference(&got.v, &expected.v);
        let moved = max_abs_difference(&expected.q[..1], &expected.q[expected.q.len() - 1..]);
        println!("{name}: max |Δq| = {dq:.2e}, max |Δv| = {dv:.2e} (the robot moved {moved:.2})");
        assert!(moved > 0.05, "{name}: the case must move the robot");
        assert!(dq <= 1e-11 && dv <= 1e-11, "{name}: Δq {dq:e}, Δv {dv:e}");
    }
}

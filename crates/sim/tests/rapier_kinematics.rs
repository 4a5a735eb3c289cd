//! The backend builds from any Model: on every fixture robot (floating and fixed bases,
//! revolute, continuous and prismatic joints, unaligned axes, world-attached prismatic chains)
//! rapier's body poses equal Saffron's forward kinematics, the state round-trips, and rapier's
//! mass matrix equals CRBA's.

mod rapier_common;

use nalgebra::Vector3;
use rapier_common::*;
use saffron_multibody::{
    crba, forward_kinematics_positions, load_urdf_with, Data, LoadOptions, Root,
};
use saffron_sim::rapier::{RapierOptions, RapierSim};

const ROBOTS: [(&str, Root); 6] = [
    (
        "tests/fixtures/robots/humanoid/g1_29dof_with_hand_rev_1_0.urdf",
        Root::FreeFlyer,
    ),
    (
        "tests/fixtures/robots/anymal_c/anymal.urdf",
        Root::FreeFlyer,
    ),
    ("tests/fixtures/robots/solo12/solo12.urdf", Root::FreeFlyer),
    ("tests/fixtures/robots/panda/panda.urdf", Root::Fixed),
    ("tests/fixtures/robots/pr2/pr2.urdf", Root::Fixed),
    ("models/saff.urdf", Root::Fixed),
];

/// Tolerances: poses come from the same placements composed in f64 on both sides (rapier in
/// quaternions, Saffron in rotation matrices), so they agree to about 1e-15 per joint; 1e-12 m
/// and 1e-12 (rotation-matrix entries) leave margin for 50-joint chains. The state goes through
/// the root's centre-of-mass frame and back: 1e-12. Mass matrices as in rapier_free_fall.rs.
#[test]
fn every_fixture_robot_matches_saffron() {
    for (path, root) in ROBOTS {
        let full = format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"));
        // Placeholder inertias on sensor links load as written (with a warning).
        let (model, _warnings) = load_urdf_with(&full, &LoadOptions::new(root)).unwrap();
        let sim_options = RapierOptions {
            ground: None,
            ..RapierOptions::default()
        };
        let mut sim = RapierSim::new(&model, &sim_options).unwrap();
        let mut data = Data::new(&model);
        for seed in [21, 22] {
            let (q, v) = random_state(&model, seed, 0.8, 1.0);
            sim.set_state(q.as_slice(), v.as_slice()).unwrap();
            let (q_back, v_back) = sim.state();
            let dq = (q_back - &q).amax();
            let dv = (v_back - &v).amax();
            forward_kinematics_positions(&model, &mut data, q.as_slice());
            let mut worst_t = 0.0f64;
            let mut worst_r = 0.0f64;
            for i in 0..model.njoints() {
                let pose = sim.body_pose(i);
                worst_t = worst_t.max((pose.translation - data.o_m_i[i].translation).amax());
                worst_r = worst_r.max((pose.rotation - data.o_m_i[i].rotation).amax());
            }
            let m_saffron = crba(&model, &mut data, q.as_slice()).clone();
            let x = if model.is_floating() {
                velocity_map(
                    model.nv(),
                    &base_rotation(q.as_slice()),
                    &model.inertias()[0].lever,
                )
            } else {
                nalgebra::DMatrix::identity(model.nv(), model.nv())
            };
            let expected = x.transpose() * &m_saffron * &x;
            let dm = (sim.rapier_mass_matrix().unwrap() - &expected).amax() / expected.amax();
            println!(
                "{:9} nv {:2}: pose error {worst_t:.1e} m, {worst_r:.1e}; state round trip {dq:.1e}, \
                 {dv:.1e}; mass matrix {dm:.1e} relative",
                model.name, model.nv()
            );
            assert!(
                worst_t < 1e-12 && worst_r < 1e-12,
                "{path}: body poses differ"
            );
            assert!(
                dq < 1e-12 && dv < 1e-12,
                "{path}: state does not round-trip"
            );
            assert!(dm < 1e-9, "{path}: mass matrices differ by {dm:e}");
        }
    }
    let _ = Vector3::<f64>::zeros();
}

//! The serial chains of real robots' trees, along which the passive feedback saturates when
//! [`Saturation::PerChain`] is chosen: a leg from the hip to the ankle is one chain, the two
//! legs are two, the joints after a branch point start new ones.

mod common;

use common::repo_path;
use saffron::control::saturation::serial_chains;
use saffron::control::task_force::actuated_dofs;
use saffron::multibody::{load_urdf, Model, Root};

fn chain_of_joints(model: &Model, names: &[&str]) -> Vec<usize> {
    let actuated = actuated_dofs(model);
    let chains = serial_chains(model, &actuated);
    names
        .iter()
        .map(|name| {
            let joint = model.joint_id(name).unwrap_or_else(|| panic!("{name}"));
            let dof = model.joints()[joint].idx_v;
            chains[actuated.iter().position(|&d| d == dof).unwrap()]
        })
        .collect()
}

const LEG: [&str; 6] = [
    "hip_pitch_joint",
    "hip_roll_joint",
    "hip_yaw_joint",
    "knee_joint",
    "ankle_pitch_joint",
    "ankle_roll_joint",
];

#[test]
fn each_leg_of_the_g1_is_one_chain_and_the_hands_branch_off() {
    let model = load_urdf(
        repo_path("tests/fixtures/robots/humanoid/g1_29dof_with_hand_rev_1_0.urdf"),
        Root::FreeFlyer,
    )
    .unwrap();
    let side = |s: &str| -> Vec<String> { LEG.iter().map(|j| format!("{s}_{j}")).collect() };
    let (left, right) = (side("left"), side("right"));
    let left = chain_of_joints(&model, &left.iter().map(String::as_str).collect::<Vec<_>>());
    let right = chain_of_joints(
        &model,
        &right.iter().map(String::as_str).collect::<Vec<_>>(),
    );
    assert!(left.iter().all(|&c| c == left[0]), "left leg {left:?}");
    assert!(right.iter().all(|&c| c == right[0]), "right leg {right:?}");
    assert_ne!(left[0], right[0]);
    // The wrist carries the hand's fingers: the arm ends there, each finger is a chain.
    let hand = chain_of_joints(
        &model,
        &[
            "left_wrist_yaw_joint",
            "left_hand_index_0_joint",
            "left_hand_index_1_joint",
            "left_hand_middle_0_joint",
        ],
    );
    assert_eq!(hand[1], hand[2], "one finger {hand:?}");
    assert_ne!(hand[0], hand[1], "the arm is not the finger {hand:?}");
    assert_ne!(hand[1], hand[3], "two fingers {hand:?}");
    // Chains are numbered densely from 0.
    let actuated = actuated_dofs(&model);
    let chains = serial_chains(&model, &actuated);
    let count = chains.iter().max().unwrap() + 1;
    assert!((0..count).all(|c| chains.contains(&c)));
}

#[test]
fn the_biped_has_one_chain_per_leg_and_per_arm() {
    let model = load_urdf(repo_path("models/biped.urdf"), Root::FreeFlyer).unwrap();
    let leg: Vec<String> = LEG.iter().map(|j| format!("left_{j}")).collect();
    let leg = chain_of_joints(&model, &leg.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(leg.iter().all(|&c| c == leg[0]), "left leg {leg:?}");
    let arm = chain_of_joints(
        &model,
        &[
            "left_shoulder_pitch_joint",
            "left_elbow_joint",
            "left_wrist_yaw_joint",
        ],
    );
    assert!(arm.iter().all(|&c| c == arm[0]), "left arm {arm:?}");
    assert_ne!(leg[0], arm[0]);
}

//! Locked joints (Pinocchio's `buildReducedModel`): the reduced model is the full model with
//! those joints held at their lock angle, restricted to the remaining degrees of freedom.

use nalgebra::DVector;
use saffron_multibody::{
    crba, forward_kinematics_positions, gravity_torques, load_urdf_with, update_frame_placements,
    Data, LoadOptions, Model, ModelError, Root,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn robot(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures/robots")
        .join(relative)
}

fn load(path: &Path, options: &LoadOptions) -> Model {
    load_urdf_with(path, options)
        .unwrap_or_else(|e| panic!("{e}"))
        .0
}

/// A configuration of `reduced` away from the neutral one, and the full model's configuration
/// with the same values on the joints both have and the lock angles on the others.
fn configurations(
    full: &Model,
    reduced: &Model,
    angles: &BTreeMap<String, f64>,
) -> (DVector<f64>, DVector<f64>) {
    let mut q_reduced = reduced.neutral();
    for (k, x) in q_reduced.iter_mut().enumerate() {
        if *x == 0.0 {
            *x = 0.05 * ((k % 7) as f64 - 3.0);
        }
    }
    let mut q_full = full.neutral();
    for joint in full.joints() {
        match reduced.joint_id(&joint.name) {
            Some(r) => {
                let start = reduced.joints()[r].idx_q;
                q_full
                    .rows_mut(joint.idx_q, joint.nq())
                    .copy_from(&q_reduced.rows(start, joint.nq()));
            }
            None => q_full[joint.idx_q] = angles.get(&joint.name).copied().unwrap_or(0.0),
        }
    }
    (q_full, q_reduced)
}

/// For each degree of freedom of `reduced`, the full model's degree of freedom it is.
fn dof_map(full: &Model, reduced: &Model) -> Vec<usize> {
    let mut map = vec![0; reduced.nv()];
    for joint in reduced.joints() {
        let f = full
            .joint_id(&joint.name)
            .expect("reduced joints are full joints");
        for k in 0..joint.nv() {
            map[joint.idx_v + k] = full.joints()[f].idx_v + k;
        }
    }
    map
}

/// The reduced model's M and gravity torques are the full model's, restricted; every frame of
/// the full model exists in the reduced one at the same place.
fn assert_reduction(path: &Path, root: Root, patterns: &[&str], angles: &[(&str, f64)]) {
    let angles: BTreeMap<String, f64> = angles.iter().map(|(n, a)| (n.to_string(), *a)).collect();
    let full = load(path, &LoadOptions::new(root));
    let options = LoadOptions {
        locked_joints: patterns.iter().map(|p| p.to_string()).collect(),
        locked_angles: angles.clone(),
        ..LoadOptions::new(root)
    };
    let reduced = load(path, &options);
    assert!(reduced.nv() < full.nv(), "some joints are locked");
    let (q_full, q_reduced) = configurations(&full, &reduced, &angles);
    let map = dof_map(&full, &reduced);

    let mut full_data = Data::new(&full);
    let mut reduced_data = Data::new(&reduced);
    let m_full = crba(&full, &mut full_data, q_full.as_slice()).clone();
    let m_reduced = crba(&reduced, &mut reduced_data, q_reduced.as_slice()).clone();
    let g_full = gravity_torques(&full, &mut full_data, q_full.as_slice()).clone();
    let g_reduced = gravity_torques(&reduced, &mut reduced_data, q_reduced.as_slice()).clone();
    let scale = m_full.amax().max(g_full.amax());
    for (i, &fi) in map.iter().enumerate() {
        let g_error = (g_reduced[i] - g_full[fi]).abs();
        assert!(g_error <= 1e-12 * scale, "g[{i}] differs by {g_error}");
        for (j, &fj) in map.iter().enumerate() {
            let m_error = (m_reduced[(i, j)] - m_full[(fi, fj)]).abs();
            assert!(m_error <= 1e-12 * scale, "M[{i}, {j}] differs by {m_error}");
        }
    }

    forward_kinematics_positions(&full, &mut full_data, q_full.as_slice());
    update_frame_placements(&full, &mut full_data);
    forward_kinematics_positions(&reduced, &mut reduced_data, q_reduced.as_slice());
    update_frame_placements(&reduced, &mut reduced_data);
    for (f, frame) in full.frames().iter().enumerate() {
        let r = reduced
            .frame_id(&frame.name)
            .unwrap_or_else(|| panic!("frame {} is kept", frame.name));
        let (a, b) = (&full_data.o_m_f[f], &reduced_data.o_m_f[r]);
        let error = (a.translation - b.translation).norm() + (a.rotation - b.rotation).norm();
        assert!(error < 1e-12, "frame {} moved by {error}", frame.name);
    }
}

#[test]
fn locked_legs_of_a_floating_quadruped() {
    assert_reduction(
        &robot("solo12/solo12.urdf"),
        Root::FreeFlyer,
        &["FL_*", "*_KFE"],
        &[
            ("FL_HAA", 0.2),
            ("FL_HFE", -0.4),
            ("FL_KFE", 0.9),
            ("HR_KFE", -1.1),
        ],
    );
}

#[test]
fn locked_prismatic_fingers_of_a_fixed_arm() {
    assert_reduction(
        &robot("panda/panda.urdf"),
        Root::Fixed,
        &["panda_finger_joint?", "panda_joint4"],
        &[("panda_finger_joint1", 0.03), ("panda_joint4", -1.5)],
    );
}

#[test]
fn lock_patterns_and_angles_must_name_joints() {
    let path = robot("solo12/solo12.urdf");
    let with = |patterns: &[&str], angles: &[(&str, f64)]| {
        let options = LoadOptions {
            locked_joints: patterns.iter().map(|p| p.to_string()).collect(),
            locked_angles: angles.iter().map(|(n, a)| (n.to_string(), *a)).collect(),
            ..LoadOptions::new(Root::FreeFlyer)
        };
        load_urdf_with(&path, &options).expect_err("refused")
    };
    let error = with(&["FL_*", "*gripper*"], &[]);
    assert!(
        matches!(&error, ModelError::LockMatchesNothing { pattern, .. } if pattern == "*gripper*"),
        "{error}"
    );
    assert!(error.to_string().contains("solo12.urdf"));
    // A fixed joint cannot be locked: the pattern names no movable joint.
    let error = with(&["FL_ANKLE"], &[]);
    assert!(
        matches!(error, ModelError::LockMatchesNothing { .. }),
        "{error}"
    );
    let error = with(&["FL_*"], &[("HR_KFE", 0.3)]);
    assert!(
        matches!(&error, ModelError::LockAngleUnused { joint, .. } if joint == "HR_KFE"),
        "{error}"
    );
    let error = with(&["FL_*"], &[("FL_KFE", f64::NAN)]);
    assert!(matches!(error, ModelError::BadLockAngle { .. }), "{error}");
}

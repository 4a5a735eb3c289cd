//! The project's humanoid `models/biped.urdf`: structure, masses, the standing pose, the feet
//! and the physical soundness of its inertias.

mod common;

use common::repo_path;
use nalgebra::{Matrix3, Vector3};
use rand::rngs::StdRng;
use rand::SeedableRng;
use saffron::multibody::{self as mb, load_urdf, Data, JointKind, Model, Root};
use saffron::sim::rapier::{collision_shapes_from_urdf, Shape};

const URDF: &str = "models/biped.urdf";
const SIDES: [&str; 2] = ["left", "right"];
/// Height of the pelvis frame above the soles in the zero configuration (the URDF header).
const PELVIS_HEIGHT: f64 = 0.98;

fn biped() -> Model {
    load_urdf(repo_path(URDF), Root::FreeFlyer).unwrap_or_else(|e| panic!("{e}"))
}

fn frame(model: &Model, name: &str) -> usize {
    model
        .frame_id(name)
        .unwrap_or_else(|| panic!("frame {name} missing"))
}

/// World placements of every frame at configuration `q`.
fn placements(model: &Model, data: &mut Data, q: &[f64]) {
    mb::forward_kinematics_positions(model, data, q);
    mb::update_frame_placements(model, data);
}

#[test]
fn has_25_revolute_joints_and_nv_31() {
    let model = biped();
    assert!(model.is_floating());
    assert_eq!(model.nv(), 31);
    assert_eq!(model.nq(), 32);
    assert_eq!(model.njoints(), 26, "root + 25");
    let mut expected = vec!["waist_yaw_joint", "neck_yaw_joint", "neck_pitch_joint"]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
    for side in SIDES {
        for j in [
            "hip_yaw",
            "hip_roll",
            "hip_pitch",
            "knee",
            "ankle_pitch",
            "ankle_roll",
            "shoulder_pitch",
            "shoulder_roll",
            "shoulder_yaw",
            "elbow",
            "wrist_yaw",
        ] {
            expected.push(format!("{side}_{j}_joint"));
        }
    }
    for name in &expected {
        let id = model
            .joint_id(name)
            .unwrap_or_else(|| panic!("joint {name} missing"));
        assert!(
            matches!(model.joints()[id].kind, JointKind::Revolute { .. }),
            "{name} revolute"
        );
    }
    assert_eq!(expected.len(), 25);
    for name in [
        "pelvis",
        "torso",
        "head",
        "left_sole",
        "right_sole",
        "left_hand",
        "right_hand",
    ] {
        frame(&model, name);
    }
}

#[test]
fn leg_joints_follow_the_specified_chain_and_axes() {
    let model = biped();
    for side in SIDES {
        let chain = [
            ("hip_yaw", Vector3::z()),
            ("hip_roll", Vector3::x()),
            ("hip_pitch", Vector3::y()),
            ("knee", Vector3::y()),
            ("ankle_pitch", Vector3::y()),
            ("ankle_roll", Vector3::x()),
        ];
        let mut parent = Some(0); // the pelvis (free-flyer body)
        for (j, axis) in chain {
            let name = format!("{side}_{j}_joint");
            let id = model.joint_id(&name).unwrap();
            assert_eq!(model.joints()[id].parent, parent, "{name} parent");
            match model.joints()[id].kind {
                JointKind::Revolute { axis: a } => assert_eq!(a.into_inner(), axis, "{name}"),
                other => panic!("{name}: {other:?}"),
            }
            parent = Some(id);
        }
        let sole = &model.frames()[frame(&model, &format!("{side}_sole"))];
        assert_eq!(sole.body, parent, "{side}_sole on the ankle_roll body");
    }
}

#[test]
fn total_mass_is_that_of_a_small_humanoid() {
    let model = biped();
    let mass = model.total_mass();
    assert!((50.0..=60.0).contains(&mass), "total mass {mass}");
}

#[test]
fn every_joint_has_positive_effort_and_velocity_and_limits_around_zero() {
    let model = biped();
    for joint in &model.joints()[1..] {
        let l = joint.limits;
        assert!(l.effort > 0.0, "{}: effort {}", joint.name, l.effort);
        assert!(l.velocity > 0.0, "{}: velocity {}", joint.name, l.velocity);
        assert!(
            l.lower < 0.0 && 0.0 < l.upper,
            "{}: zero configuration inside [{}, {}]",
            joint.name,
            l.lower,
            l.upper
        );
    }
}

#[test]
fn body_inertias_are_physical_with_margin() {
    let model = biped();
    for (joint, inertia) in model.joints().iter().zip(model.inertias()) {
        assert!(inertia.mass > 0.0, "{}: mass", joint.name);
        let mut moments = inertia.rotational.symmetric_eigenvalues();
        moments.as_mut_slice().sort_by(f64::total_cmp);
        assert!(moments[0] > 0.0, "{}: moments {moments:?}", joint.name);
        // Solid boxes and cylinders: the triangle inequality holds with a few percent to spare.
        assert!(
            moments[0] + moments[1] > 1.02 * moments[2],
            "{}: moments {moments:?}",
            joint.name
        );
    }
}

#[test]
fn neutral_pose_stands_on_level_parallel_feet_with_the_com_between_them() {
    let model = biped();
    let mut data = Data::new(&model);
    let q = model.neutral();
    placements(&model, &mut data, q.as_slice());
    let [left, right] = SIDES.map(|s| data.o_m_f[frame(&model, &format!("{s}_sole"))]);
    for (side, sole) in SIDES.iter().zip([&left, &right]) {
        let tilt = (sole.rotation - Matrix3::identity()).amax();
        assert!(
            tilt < 1e-12,
            "{side}_sole rotation off identity by {tilt:e}"
        );
        let height = -sole.translation.z;
        assert!(
            (height - PELVIS_HEIGHT).abs() < 1e-12,
            "{side}_sole {height} m below the pelvis"
        );
    }
    let (pl, pr) = (left.translation, right.translation);
    assert!((pl.z - pr.z).abs() < 1e-12, "soles at one height");
    assert!((pl.x - pr.x).abs() < 1e-12, "soles side by side");
    assert!(
        (pl.y - pr.y - 0.18).abs() < 1e-3,
        "soles {} m apart",
        pl.y - pr.y
    );

    let com = mb::center_of_mass(&model, &mut data, q.as_slice());
    let mid = (pl + pr) / 2.0;
    let over = com - mid;
    assert!(over.x.abs() < 0.03, "CoM {} m ahead of the feet", over.x);
    assert!(over.y.abs() < 1e-3, "CoM {} m left of the feet", over.y);
    assert!(
        (0.7..1.1).contains(&over.z),
        "CoM {} m above the soles",
        over.z
    );
}

#[test]
fn each_foot_has_a_sole_box_whose_bottom_face_is_the_sole_frame() {
    let model = biped();
    let (shapes, warnings) =
        collision_shapes_from_urdf(repo_path(URDF), &model).unwrap_or_else(|e| panic!("{e}"));
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(shapes.len(), 2, "only the feet collide");
    for side in SIDES {
        let body = model.joint_id(&format!("{side}_ankle_roll_joint")).unwrap();
        let sole = &model.frames()[frame(&model, &format!("{side}_sole"))];
        let shape = shapes
            .iter()
            .find(|s| s.body == Some(body))
            .unwrap_or_else(|| panic!("no collision shape on {side}_ankle_roll_link"));
        let Shape::Box { half_extents } = shape.shape else {
            panic!("{side}: {:?}", shape.shape)
        };
        assert!(
            (half_extents - Vector3::new(0.10, 0.06, 0.015)).amax() < 1e-15,
            "{side}: {half_extents:?}"
        );
        assert!((shape.placement.rotation - Matrix3::identity()).amax() < 1e-15);
        // The centre of the box's bottom face, seen from the sole frame.
        let bottom = shape.placement.act_point(&Vector3::new(0.0, 0.0, -0.015));
        let in_sole = sole.placement.inverse().act_point(&bottom);
        assert!(in_sole.amax() < 1e-12, "{side}: bottom face at {in_sole:?}");
        assert!((sole.placement.rotation - Matrix3::identity()).amax() < 1e-15);
    }
}

#[test]
fn mass_matrix_is_positive_definite_at_neutral_and_random_configurations() {
    let model = biped();
    let mut data = Data::new(&model);
    let mut rng = StdRng::seed_from_u64(11);
    let mut configurations = vec![model.neutral()];
    configurations.extend((0..10).map(|_| mb::random_configuration(&model, &mut rng)));
    for q in configurations {
        let m = mb::crba(&model, &mut data, q.as_slice()).clone();
        assert_eq!(m, m.transpose(), "M symmetric");
        let eig = m.symmetric_eigenvalues();
        assert!(eig.min() > 0.0, "smallest eigenvalue {} at {q}", eig.min());
    }
}

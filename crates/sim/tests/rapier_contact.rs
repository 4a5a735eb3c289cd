//! Contact with the ground: a box comes to rest on it, falls through when it breaks away and rests
//! on the lower ground; contact readout; shapes read from a URDF.

use nalgebra::{DVector, UnitQuaternion, Vector3};
use saffron_multibody::{load_urdf_str, LoadOptions, Model, Root};
use saffron_sim::rapier::{
    collision_shapes_from_urdf, collision_shapes_from_urdf_str, ContactShape, GroundSpec,
    RapierError, RapierOptions, RapierSim, Shape,
};
use std::path::Path;

/// A 2 kg box, 0.2 × 0.3 × 0.1 m, its centre of mass at its frame origin.
const BOX: &str = r#"<robot name="box">
  <link name="box">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01667" ixy="0" ixz="0" iyy="0.00833" iyz="0" izz="0.02167"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.3 0.1"/></geometry>
    </collision>
    <visual><geometry><mesh filename="package://nowhere/box.stl"/></geometry></visual>
  </link>
</robot>"#;

fn load(urdf: &str, root: Root) -> Model {
    load_urdf_str(urdf, Path::new("test.urdf"), LoadOptions::new(root)).unwrap()
}

/// The box is dropped from 0.3 m with a 0.2 rad tilt; the ground breaks at 1.5 s, the lower ground
/// is 0.5 m below.
/// - At rest (t = 1.4 s) its centre is at its half height 0.05 m: rapier's soft contacts correct
///   penetration to zero with no deadzone, so the residual is the spring's static deflection under
///   m g, sub-millimetre; tolerance 1 mm. Speed below 1 mm/s, tilt (of its z axis) below 1e-3 rad.
/// - The ground holds it with `m g` (normal force from the solver's impulses / dt): at rest the
///   velocity does not change, so the step's normal impulse is `m g dt` up to the solver's
///   convergence (measured 2.5e-9 relative); tolerance 1e-6 relative.
/// - Right after the break it falls freely: no contact, `ż` follows `−g (t − 1.5)` to 1 %, and
///   it never touched the lower ground before the break.
/// - At t = 3 s it rests on the lower ground, centre at −0.5 + 0.05 m ± 1 mm.
#[test]
fn box_rests_on_the_ground_then_falls_to_the_lower_ground() {
    let model = load(BOX, Root::FreeFlyer);
    let (shapes, warnings) = collision_shapes_from_urdf_str(BOX, &model).unwrap();
    assert_eq!(shapes.len(), 1);
    assert!(warnings.is_empty(), "{warnings:?}");
    let options = RapierOptions {
        ground: Some(GroundSpec {
            breaks_at: Some(1.5),
            drop: 0.5,
        }),
        contact_shapes: shapes,
        ..RapierOptions::default()
    };
    let mut sim = RapierSim::new(&model, &options).unwrap();
    let mut q = model.neutral();
    q[2] = 0.3;
    let tilt = UnitQuaternion::from_scaled_axis(Vector3::new(0.2, 0.1, 0.0));
    q.as_mut_slice()[3..7].copy_from_slice(tilt.as_ref().coords.as_slice());
    sim.set_state(q.as_slice(), DVector::zeros(6).as_slice())
        .unwrap();
    let mg = 2.0 * 9.81;

    let mut touched_early = false;
    while sim.time() < 1.4 - 1e-9 {
        sim.step().unwrap();
    }
    let (q, v) = sim.state();
    let rot = saffron_multibody::configuration::free_flyer_rotation(q.as_slice());
    // Tilt: angle between the box's z axis and the vertical (its yaw is free).
    let tilt = (rot * Vector3::z()).angle(&Vector3::z());
    let contact = sim.contacts()[0];
    println!(
        "t = 1.4 s: z = {:.6} m, |v| = {:.2e}, tilt = {:.2e} rad, F = {:?} N ({} contact)",
        q[2],
        v.norm(),
        tilt,
        contact.normal_force.as_slice(),
        if contact.in_contact { "in" } else { "no" }
    );
    assert!((q[2] - 0.05).abs() < 1e-3, "resting height {}", q[2]);
    assert!(v.norm() < 1e-3);
    assert!(tilt < 1e-3);
    assert!(contact.in_contact);
    assert!(
        (contact.normal_force.z - mg).abs() < 1e-6 * mg,
        "normal force {}",
        contact.normal_force
    );
    assert!(contact.normal_force.xy().norm() < 1e-6 * mg);

    while sim.time() < 1.6 - 1e-9 {
        sim.step().unwrap();
        touched_early |= sim.ground_broken() && sim.time() < 1.55 && sim.contacts()[0].in_contact;
    }
    assert!(sim.ground_broken());
    assert_eq!(sim.ground_height(), Some(-0.5));
    assert!(
        !touched_early,
        "the box touched a ground right after the break"
    );
    let (_, v) = sim.state();
    let expected_vz = -9.81 * (sim.time() - 1.5);
    println!(
        "t = 1.6 s: ż = {:.5} m/s (free fall: {expected_vz:.5})",
        v[2]
    );
    assert!((v[2] - expected_vz).abs() < 0.01 * expected_vz.abs());

    while sim.time() < 3.0 - 1e-9 {
        sim.step().unwrap();
    }
    let (q, v) = sim.state();
    let contact = sim.contacts()[0];
    println!(
        "t = 3 s: z = {:.6} m, |v| = {:.2e}, F_z = {:.4} N",
        q[2],
        v.norm(),
        contact.normal_force.z
    );
    assert!(
        (q[2] - (-0.5 + 0.05)).abs() < 1e-3,
        "height on the lower ground {}",
        q[2]
    );
    assert!(v.norm() < 1e-3);
    assert!((contact.normal_force.z - mg).abs() < 1e-6 * mg);
}

/// Contact on a multibody: a floating box carrying a second box on a hinge, both resting on the
/// ground (the hinge held at 0 by the ground itself). The total normal force on the two bodies
/// equals the total weight (to 1e-6 relative, as for the box), and each body reports contact.
#[test]
fn multibody_links_report_their_contact_forces() {
    let urdf = r#"<robot name="two">
  <link name="a">
    <inertial><mass value="3.0"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
  </link>
  <link name="b">
    <inertial><origin xyz="0.2 0 0"/><mass value="1.0"/><inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.008"/></inertial>
  </link>
  <joint name="hinge" type="revolute">
    <origin xyz="0.1 0 0"/><parent link="a"/><child link="b"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="10"/>
  </joint>
</robot>"#;
    let model = load(urdf, Root::FreeFlyer);
    let half = Vector3::new(0.1, 0.1, 0.05);
    let options = RapierOptions {
        contact_shapes: vec![
            ContactShape::aligned_box(0, Vector3::zeros(), half),
            ContactShape::aligned_box(
                1,
                Vector3::new(0.2, 0.0, 0.0),
                Vector3::new(0.09, 0.1, 0.05),
            ),
        ],
        ..RapierOptions::default()
    };
    let mut sim = RapierSim::new(&model, &options).unwrap();
    let mut q = model.neutral();
    q[2] = 0.06;
    sim.set_state(q.as_slice(), DVector::zeros(model.nv()).as_slice())
        .unwrap();
    for _ in 0..1000 {
        sim.step().unwrap();
    }
    let weight = 4.0 * 9.81;
    let total: f64 = sim.contacts().iter().map(|c| c.normal_force.z).sum();
    let (q, _) = sim.state();
    println!(
        "z = {:.5}, hinge = {:.2e} rad, forces {:?}, total {total:.9} N (weight {weight:.9} N)",
        q[2],
        q[7],
        sim.contacts()
            .iter()
            .map(|c| c.normal_force.z)
            .collect::<Vec<_>>()
    );
    assert!(sim.contacts().iter().all(|c| c.in_contact));
    assert!((total - weight).abs() < 1e-6 * weight, "total {total} N");
    assert!((q[2] - 0.05).abs() < 1e-3);
}

/// Shapes from a real URDF: the humanoid's spheres, cylinders and boxes are placed on the right
/// bodies, meshes are skipped with one warning each, and a bad path is a typed error.
#[test]
fn collision_shapes_come_from_the_urdf() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/fixtures/robots/humanoid/g1_29dof_with_hand_rev_1_0.urdf"
    );
    let model = saffron_multibody::load_urdf(path, Root::FreeFlyer).unwrap();
    let (shapes, warnings) = collision_shapes_from_urdf(path, &model).unwrap();
    let text = std::fs::read_to_string(path).unwrap();
    let collisions = text.matches("<collision").count();
    let meshes = warnings.iter().filter(|w| w.contains("mesh")).count();
    println!(
        "{} shapes, {} warnings ({meshes} meshes), {collisions} <collision> elements",
        shapes.len(),
        warnings.len()
    );
    assert_eq!(shapes.len() + warnings.len(), collisions);
    // The left foot's four contact spheres, on the left ankle roll body, at the URDF's origins.
    let foot = model.joint_id("left_ankle_roll_joint").unwrap();
    let spheres: Vec<_> = shapes
        .iter()
        .filter(|s| s.body == Some(foot) && matches!(s.shape, Shape::Sphere { .. }))
        .collect();
    assert_eq!(spheres.len(), 4);
    assert!(spheres
        .iter()
        .any(|s| (s.placement.translation - Vector3::new(-0.05, 0.025, -0.03)).norm() < 1e-12));
    // The shapes build a simulator.
    let options = RapierOptions {
        contact_shapes: shapes,
        ..RapierOptions::default()
    };
    RapierSim::new(&model, &options).unwrap();
    assert!(matches!(
        collision_shapes_from_urdf("/nonexistent.urdf", &model),
        Err(RapierError::Urdf { .. })
    ));
}

/// Bad inputs are typed errors, not panics.
#[test]
fn bad_options_and_shapes_are_rejected() {
    let model = load(BOX, Root::FreeFlyer);
    let bad_dt = RapierOptions {
        dt: 0.0,
        ..RapierOptions::default()
    };
    assert!(matches!(
        RapierSim::new(&model, &bad_dt),
        Err(RapierError::BadOption { name: "dt", .. })
    ));
    let bad_drop = RapierOptions {
        ground: Some(GroundSpec {
            breaks_at: Some(1.0),
            drop: -1.0,
        }),
        ..RapierOptions::default()
    };
    assert!(matches!(
        RapierSim::new(&model, &bad_drop),
        Err(RapierError::BadOption {
            name: "ground.drop",
            ..
        })
    ));
    let bad_body = RapierOptions {
        contact_shapes: vec![ContactShape::aligned_box(
            3,
            Vector3::zeros(),
            Vector3::repeat(0.1),
        )],
        ..RapierOptions::default()
    };
    assert!(matches!(
        RapierSim::new(&model, &bad_body),
        Err(RapierError::BadContactShape { index: 0, .. })
    ));
    let bad_size = RapierOptions {
        contact_shapes: vec![ContactShape::aligned_box(
            0,
            Vector3::zeros(),
            Vector3::new(0.1, 0.0, 0.1),
        )],
        ..RapierOptions::default()
    };
    assert!(matches!(
        RapierSim::new(&model, &bad_size),
        Err(RapierError::BadContactShape { index: 0, .. })
    ));
}

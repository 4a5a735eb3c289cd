//! The floating root's centre-of-mass offset: DESIGN.md's pitfall confirmed on raw rapier, and
//! handled by the backend (root frame at the centre of mass).

mod rapier_common;

use nalgebra::Vector3;
use rapier3d_f64::math::{Pose, Vector};
use rapier3d_f64::prelude::{
    GenericJointBuilder, JointAxesMask, MassProperties, PhysicsWorld, RigidBodyBuilder,
};
use rapier_common::*;
use saffron_multibody::{crba, load_urdf_str, Data, LoadOptions, Model, Root};
use saffron_sim::rapier::{RapierOptions, RapierSim};
use std::path::Path;

/// A floating base whose centre of mass is 0.3 m off its frame, carrying one arm.
const OFFSET_BASE: &str = r#"<robot name="offset">
  <link name="base">
    <inertial>
      <origin xyz="0.3 -0.2 0.1" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="0.25"/>
    </inertial>
  </link>
  <link name="arm">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="hinge" type="revolute">
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
    <parent link="base"/>
    <child link="arm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
</robot>"#;

fn offset_model() -> Model {
    load_urdf_str(
        OFFSET_BASE,
        Path::new("offset.urdf"),
        LoadOptions::new(Root::FreeFlyer),
    )
    .unwrap()
}

/// The pitfall, on raw rapier, with the root's centre of mass given as a local offset (its frame
/// at the link origin). What this shows, more precisely than DESIGN.md's "the offset is
/// ignored": rapier's root velocity coordinates are the root's *centre-of-mass* velocity and its
/// mass matrix is right in those coordinates (to 1e-12), but the position update adds them to the
/// root's *frame origin* (`coords += h v`, the root link having no `shift23`). A spinning root then
/// drifts: in zero gravity the system's centre of mass, which must move in a straight line, leaves
/// it by about the offset (0.37 m) within 2 s; the test requires more than 5 cm.
#[test]
fn raw_rapier_moves_an_offset_roots_frame_with_its_com_velocity() {
    let model = offset_model();
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = 1e-3;
    let base = &model.inertias()[0];
    let arm = &model.inertias()[1];
    let props = |i: &saffron_multibody::spatial::Inertia| {
        let r = i.rotational;
        MassProperties::new(
            Vector::new(i.lever.x, i.lever.y, i.lever.z),
            i.mass,
            Vector::new(r[(0, 0)], r[(1, 1)], r[(2, 2)]),
        )
    };
    let start = Pose::from_translation(Vector::new(0.0, 0.0, 1.0));
    let b0 = world.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(start)
            .additional_mass_properties(props(base))
            .can_sleep(false),
    );
    let b1 = world.insert_body(
        RigidBodyBuilder::dynamic()
            .additional_mass_properties(props(arm))
            .can_sleep(false),
    );
    for h in [b0, b1] {
        let colliders = &world.colliders;
        world.bodies[h].recompute_mass_properties_from_colliders(colliders);
    }
    // Revolute about y: rapier's joint axis is local x, so rotate x onto y (z by 90°).
    let frame = |t: Vector| {
        Pose::from_parts(
            t,
            rapier3d_f64::math::Rotation::from_rotation_z(std::f64::consts::FRAC_PI_2),
        )
    };
    let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
        .local_frame1(frame(Vector::new(0.0, 0.0, -0.1)))
        .local_frame2(frame(Vector::ZERO))
        .build();
    world.multibody_joints.insert(b0, b1, joint, true).unwrap();
    let index = world
        .multibody_joints
        .rigid_body_link(b1)
        .unwrap()
        .multibody;

    let mut q = model.neutral();
    q[2] = 1.0;
    let mut v = nalgebra::DVector::zeros(model.nv());
    v[0] = 0.3;
    v[3] = 1.0;
    v[4] = -1.5;
    v[5] = 0.8;
    v[6] = 2.0;
    let mb = world.multibody_joints.get_multibody_mut(index).unwrap();
    mb.forward_kinematics(&world.bodies, true);
    mb.damping_mut().fill(0.0);
    mb.update_rigid_bodies(&mut world.bodies, true);
    let u = rapier_velocity(q.as_slice(), v.as_slice(), &base.lever);
    mb.generalized_velocity_mut().copy_from(&u);
    mb.dof_inverse_inertia(&world.bodies);
    let m_raw = mb.inv_augmented_mass().matrix();

    let mut data = Data::new(&model);
    let m_true = crba(&model, &mut data, q.as_slice()).clone();
    let x = velocity_map(model.nv(), &base_rotation(q.as_slice()), &base.lever);
    let err = (&m_raw - x.transpose() * &m_true * &x).amax();
    println!("raw rapier mass matrix vs CRBA in [v_com, ω] coordinates: {err:.3e}");
    assert!(err < 1e-12);

    let com0 = saffron_multibody::center_of_mass(&model, &mut data, q.as_slice());
    let vcom0 = saffron_multibody::com_jacobian(&model, &mut data, q.as_slice()).clone() * &v;
    let system_com = |world: &PhysicsWorld| {
        let mut sum = Vector3::zeros();
        for (h, m) in [(b0, base.mass), (b1, arm.mass)] {
            let c = world.bodies[h].position() * world.bodies[h].local_center_of_mass();
            sum += Vector3::new(c.x, c.y, c.z) * m;
        }
        sum / (base.mass + arm.mass)
    };
    assert!((system_com(&world) - com0).norm() < 1e-12);
    let mut worst = 0.0f64;
    for k in 1..=2000 {
        world.step();
        let t = k as f64 * 1e-3;
        worst = worst.max((system_com(&world) - (com0 + vcom0 * t)).norm());
    }
    println!("raw rapier: the CoM leaves its straight line by {worst:.3e} m in 2 s");
    assert!(
        worst > 0.05,
        "raw rapier kept the CoM on its line ({worst:e} m)"
    );
}

/// The backend on the same model: its mass matrix equals CRBA's (up to the velocity
/// coordinates, to 1e-12), and in zero gravity the system's centre of mass (computed by Saffron
/// from the backend's state) moves in a straight line at constant speed over 2 s from a state
/// spinning at 2 rad/s. Rapier conserves the momentum of the free system only to its integration
/// error (measured: 5e-5 m over the 2 s); with the offset mishandled it leaves the line by 0.45 m
/// (the raw rapier test above). Bound: 1 mm.
#[test]
fn backend_handles_the_roots_com_offset() {
    let model = offset_model();
    let options = RapierOptions {
        ground: None,
        gravity: Vector3::zeros(),
        ..RapierOptions::default()
    };
    let mut sim = RapierSim::new(&model, &options).unwrap();
    let mut data = Data::new(&model);
    let mut q = model.neutral();
    q[2] = 1.0;
    let mut v = nalgebra::DVector::zeros(model.nv());
    v[0] = 0.3;
    v[3] = 1.0;
    v[4] = -1.5;
    v[5] = 0.8;
    v[6] = 2.0;
    sim.set_state(q.as_slice(), v.as_slice()).unwrap();

    let m_rapier = sim.rapier_mass_matrix().unwrap();
    let m_true = crba(&model, &mut data, q.as_slice()).clone();
    let x = velocity_map(
        model.nv(),
        &base_rotation(q.as_slice()),
        &model.inertias()[0].lever,
    );
    let err = (&m_rapier - x.transpose() * &m_true * &x).amax();
    println!("backend mass matrix error {err:.3e}");
    assert!(err < 1e-12);

    let com0 = saffron_multibody::center_of_mass(&model, &mut data, q.as_slice());
    let jcom = saffron_multibody::com_jacobian(&model, &mut data, q.as_slice()).clone();
    let vcom0 = jcom * &v;
    let mut worst = 0.0f64;
    for _ in 0..2000 {
        sim.step().unwrap();
        let (q, _) = sim.state();
        let com = saffron_multibody::center_of_mass(&model, &mut data, q.as_slice());
        worst = worst.max((com - (com0 + vcom0 * sim.time())).norm());
    }
    println!("max distance of the CoM from its straight line over 2 s: {worst:.3e} m");
    // After stepping, rapier's rigid-body poses agree with the state read from the multibody.
    let (q, _) = sim.state();
    saffron_multibody::forward_kinematics_positions(&model, &mut data, q.as_slice());
    for i in 0..model.njoints() {
        let pose = sim.body_pose(i);
        assert!((pose.translation - data.o_m_i[i].translation).amax() < 1e-12);
        assert!((pose.rotation - data.o_m_i[i].rotation).amax() < 1e-12);
    }
    assert!(worst < 1e-3, "CoM off its line by {worst:e} m");
}

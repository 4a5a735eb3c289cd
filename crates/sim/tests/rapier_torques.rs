//! Joint torques reach rapier's multibody as generalized forces `Sᵀτ`, with both mechanisms.

mod rapier_common;

use nalgebra::{DVector, Vector3};
use rapier_common::*;
use saffron_multibody::{aba, load_urdf_str, Data, LoadOptions, Model, Root};
use saffron_sim::rapier::{RapierError, RapierOptions, RapierSim, TorqueMechanism};
use std::path::Path;

const MECHANISMS: [TorqueMechanism; 2] = [TorqueMechanism::JointSpring, TorqueMechanism::BodyPairs];

/// One link on a joint of the given type, axis deliberately not a coordinate axis, with a
/// centre of mass off the axis and a full inertia tensor.
fn one_dof_arm(kind: &str) -> Model {
    let urdf = format!(
        r#"<robot name="arm">
  <link name="base"/>
  <link name="arm">
    <inertial>
      <origin xyz="0.3 0.05 -0.1" rpy="0.2 -0.4 0.7"/>
      <mass value="2.5"/>
      <inertia ixx="0.04" ixy="0.003" ixz="-0.002" iyy="0.05" iyz="0.001" izz="0.03"/>
    </inertial>
  </link>
  <joint name="j" type="{kind}">
    <origin xyz="0.1 -0.2 0.5" rpy="0.3 0.1 -0.2"/>
    <parent link="base"/>
    <child link="arm"/>
    <axis xyz="0.3 -0.5 0.8"/>
    <limit lower="-10" upper="10" effort="100" velocity="100"/>
  </joint>
</robot>"#
    );
    load_urdf_str(&urdf, Path::new("arm.urdf"), LoadOptions::new(Root::Fixed)).unwrap()
}

/// A fixed-base 1-DoF arm from rest, no gravity, constant τ (or force): the joint acceleration is
/// the constant `α = τ / I_axis` (ABA gives it; no velocity term exists for one DoF about a fixed
/// axis). Rapier's semi-implicit Euler then gives `v(t) = α t` exactly, so `v(t)/t` must equal
/// ABA's α to rounding: 1e-9 relative (the joint spring's own terms are 1e-12 of τ).
#[test]
fn constant_torque_on_a_one_dof_arm_gives_tau_over_inertia() {
    for kind in ["revolute", "prismatic"] {
        let mut model = one_dof_arm(kind);
        model.gravity = Vector3::zeros();
        let tau = 1.7;
        let mut data = Data::new(&model);
        let alpha = aba(&model, &mut data, &[0.0], &[0.0], &[tau])[0];
        for mechanism in MECHANISMS {
            let options = RapierOptions {
                gravity: Vector3::zeros(),
                ground: None,
                torque_mechanism: mechanism,
                ..RapierOptions::default()
            };
            let mut sim = RapierSim::new(&model, &options).unwrap();
            sim.apply_joint_torques(&[tau]).unwrap();
            let steps = 300;
            for _ in 0..steps {
                sim.step().unwrap();
            }
            let t = sim.time();
            let (q, v) = sim.state();
            let alpha_rapier = v[0] / t;
            let rel = (alpha_rapier - alpha).abs() / alpha.abs();
            println!(
                "{kind:9} {mechanism:?}: α = {alpha_rapier:.12} (ABA {alpha:.12}), rel. error {rel:.2e}; \
                 q = {:.9} (½αt² = {:.9})",
                q[0],
                0.5 * alpha * t * t
            );
            assert!(rel < 1e-9, "{kind} {mechanism:?}: α off by {rel:e}");
            // Position: semi-implicit Euler's q_N = α h² N(N+1)/2 at substep h.
            let n = (steps * options.substeps) as f64;
            let h = t / n;
            let expected_q = alpha * h * h * n * (n + 1.0) / 2.0;
            assert!((q[0] - expected_q).abs() < 1e-9 * expected_q.abs());
        }
    }
}

/// The humanoid, floating, at a generic state: rapier's free accelerations with random joint
/// torques (scaled by the joints' inertias) equal ABA's `M⁻¹(Sᵀτ − h)` in rapier's coordinates.
/// Rapier's velocity terms are linearly implicit, `(M + h C) a = f`, which moves `a` by a part
/// proportional to the substep: measured 4e-7 relative at `dt = 1e-7`, 4e-9 at `dt = 1e-9`. At
/// `dt = 1e-9` the bound is 1e-7 of the largest acceleration. The body-pair mechanism's world vectors are exact at the
/// step's start, which this instantaneous check sees.
#[test]
fn random_torques_on_the_humanoid_match_aba() {
    let model = humanoid();
    let mut data = Data::new(&model);
    let (q, v) = random_state(&model, 11, 0.6, 1.0);
    let mut rng = Rng::new(99);
    // Torques scaled by each joint's inertia, so every joint accelerates by O(10) rad/s².
    let m = saffron_multibody::crba(&model, &mut data, q.as_slice()).clone();
    let mut tau = DVector::from_fn(model.nv(), |k, _| 10.0 * m[(k, k)] * rng.next());
    for k in 0..6 {
        tau[k] = 0.0;
    }
    let a = aba(
        &model,
        &mut data,
        q.as_slice(),
        v.as_slice(),
        tau.as_slice(),
    )
    .clone();
    let c = model.inertias()[0].lever;
    let expected = rapier_acceleration(q.as_slice(), v.as_slice(), a.as_slice(), &c);
    let scale = expected.amax();
    for mechanism in MECHANISMS {
        let options = RapierOptions {
            dt: 1e-9,
            ground: None,
            torque_mechanism: mechanism,
            ..RapierOptions::default()
        };
        let mut sim = RapierSim::new(&model, &options).unwrap();
        sim.set_state(q.as_slice(), v.as_slice()).unwrap();
        sim.apply_joint_torques(tau.as_slice()).unwrap();
        sim.step().unwrap();
        let err = (sim.rapier_free_acceleration().unwrap() - &expected).amax();
        println!("{mechanism:?}: max |a_rapier − a_aba| = {err:.3e} (max |a| {scale:.3e})");
        assert!(
            err < 1e-7 * scale,
            "{mechanism:?}: accelerations differ by {err:e}"
        );
    }
}

/// Torques persist until changed; entries of the free-flyer are ignored; wrong lengths and
/// non-finite entries are typed errors.
#[test]
fn torque_input_is_checked() {
    let model = humanoid();
    let mut sim = RapierSim::new(&model, &RapierOptions::default()).unwrap();
    assert!(matches!(
        sim.apply_joint_torques(&[0.0; 3]),
        Err(RapierError::WrongLength {
            expected: 49,
            got: 3,
            ..
        })
    ));
    let mut tau = vec![0.0; model.nv()];
    tau[9] = f64::NAN;
    let err = sim.apply_joint_torques(&tau).unwrap_err();
    println!("{err}");
    assert!(
        matches!(&err, RapierError::NonFiniteTorque { step: 1, quantity, .. }
        if quantity == "tau[9] (joint 'left_knee_joint')")
    );
    assert_eq!(sim.joint_torques(), &vec![0.0; model.nv()][..]);
}

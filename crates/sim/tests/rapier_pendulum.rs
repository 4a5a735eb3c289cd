//! A torque-free pendulum on a fixed root keeps its energy over 10 s.

use nalgebra::Vector3;
use saffron_multibody::{
    center_of_mass, forward_kinematics, kinetic_energy, load_urdf_str, Data, LoadOptions, Model,
    Root,
};
use saffron_sim::rapier::{RapierOptions, RapierSim};
use std::path::Path;

/// One link hanging from a revolute joint about an axis tilted off the horizontal, its centre
/// of mass 0.5 m from the axis, with a full inertia tensor (so the joint axis is not principal).
const PENDULUM: &str = r#"<robot name="pendulum">
  <link name="base"/>
  <link name="bob">
    <inertial>
      <origin xyz="0.02 0.01 -0.5" rpy="0.1 0.2 0.3"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0.001" ixz="0.0005" iyy="0.02" iyz="-0.001" izz="0.015"/>
    </inertial>
  </link>
  <joint name="hinge" type="continuous">
    <origin xyz="0 0 1.0" rpy="0 0 0"/>
    <parent link="base"/>
    <child link="bob"/>
    <axis xyz="0.1 1 0.2"/>
  </joint>
</robot>"#;

fn pendulum() -> Model {
    load_urdf_str(
        PENDULUM,
        Path::new("pendulum.urdf"),
        LoadOptions::new(Root::Fixed),
    )
    .unwrap()
}

/// `(E, P)`: total energy and the power of gravity `m g·v_com` (Saffron's kinematics).
fn energy_and_gravity_power(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> (f64, f64) {
    let g = model.gravity;
    let m = model.total_mass();
    let com = center_of_mass(model, data, q);
    forward_kinematics(model, data, q, v, &[0.0]);
    let ke = kinetic_energy(model, data);
    let h = 1e-7;
    let com_ahead = center_of_mass(model, data, &[q[0] + h * v[0]]);
    let v_com = (com_ahead - com) / h;
    (ke - m * g.dot(&com), m * g.dot(&v_com))
}

/// 10 s at dt = 1 ms (4 substeps, h = 0.25 ms), released from 90° at rest.
///
/// The bound: for one DoF, rapier's step is the symplectic Euler method (velocity first, with
/// the gravity torque evaluated at the substep's start), which exactly conserves a modified
/// energy `Ẽ = E − (h/2) P + O(h²)`, `P` the power of gravity. So `E` oscillates within
/// `(h/2) max|P|` of its initial value and does not drift; the test allows twice that.
/// A dissipative scheme (or rapier's default joint damping of 0.1, which this backend zeroes)
/// would lose several percent of the energy over 10 s.
#[test]
fn pendulum_energy_is_bounded_over_ten_seconds() {
    let model = pendulum();
    let mut data = Data::new(&model);
    let options = RapierOptions {
        ground: None,
        ..RapierOptions::default()
    };
    let h = options.dt / options.substeps as f64;
    let mut sim = RapierSim::new(&model, &options).unwrap();
    sim.set_state(&[std::f64::consts::FRAC_PI_2], &[0.0])
        .unwrap();
    let (e0, _) =
        energy_and_gravity_power(&model, &mut data, &[std::f64::consts::FRAC_PI_2], &[0.0]);
    let (mut worst, mut max_power) = (0.0f64, 0.0f64);
    let mut first_second = Vec::new();
    let mut last_second = Vec::new();
    let steps = 10_000;
    for k in 0..steps {
        sim.step().unwrap();
        let (q, v) = sim.state();
        let (e, p) = energy_and_gravity_power(&model, &mut data, q.as_slice(), v.as_slice());
        worst = worst.max((e - e0).abs());
        max_power = max_power.max(p.abs());
        if k < 1000 {
            first_second.push(e);
        } else if k >= steps - 1000 {
            last_second.push(e);
        }
    }
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    let drift = mean(&last_second) - mean(&first_second);
    let bound = 2.0 * 0.5 * h * max_power;
    println!(
        "E0 = {e0:.6} J, max |E − E0| = {worst:.3e} J (bound {bound:.3e} J = h·max|P|, \
         max|P| = {max_power:.3} W), drift of the 1 s mean over 9 s = {drift:.3e} J"
    );
    assert!(worst <= bound, "energy error {worst:e} J above {bound:e} J");
    assert!(drift.abs() <= 0.1 * bound, "energy drifts by {drift:e} J");
    let _ = Vector3::<f64>::zeros();
}

//! Non-finite inputs and states are typed errors naming the step and the quantity, never panics.

mod rapier_common;

use rapier_common::*;
use saffron_sim::rapier::{RapierError, RapierOptions, RapierSim};

/// A NaN joint torque is refused before it reaches rapier (whose quarantine would otherwise
/// silently disable the body), naming the step it was meant for and the joint.
#[test]
fn nan_torque_is_a_typed_error_naming_step_and_joint() {
    let model = humanoid();
    let mut sim = RapierSim::new(&model, &RapierOptions::default()).unwrap();
    for _ in 0..3 {
        sim.step().unwrap();
    }
    let mut tau = vec![0.0; model.nv()];
    tau[20] = f64::NAN;
    let err = sim.apply_joint_torques(&tau).unwrap_err();
    println!("{err}");
    assert!(
        matches!(&err, RapierError::NonFiniteTorque { step: 4, quantity, value }
        if quantity == "tau[20] (joint 'waist_pitch_joint')" && value.is_nan())
    );
    assert!(err
        .to_string()
        .starts_with("step 4: joint torque tau[20] (joint 'waist_pitch_joint') is NaN"));
    tau[20] = f64::INFINITY;
    assert!(matches!(
        sim.apply_joint_torques(&tau),
        Err(RapierError::NonFiniteTorque { .. })
    ));
    // The simulator is still usable.
    sim.step().unwrap();
}

/// An absurd but finite state: a knee spinning at 1e200 rad/s. Rapier squares it (Coriolis
/// terms), gets non-finite free accelerations and silently replaces them with zero, so its state
/// stays finite (1e197 rad after one step); the backend reports a velocity whose square overflows
/// as it reports a NaN: a typed error naming step 1 and the joint, not a panic.
#[test]
fn absurd_velocity_is_a_typed_error_naming_the_step() {
    let model = humanoid();
    let mut sim = RapierSim::new(&model, &RapierOptions::default()).unwrap();
    let (q, mut v) = random_state(&model, 3, 0.3, 0.1);
    v[9] = 1e200;
    sim.set_state(q.as_slice(), v.as_slice()).unwrap();
    let err = sim.step().unwrap_err();
    println!("{err}");
    assert!(
        matches!(&err, RapierError::NonFiniteState { step: 1, quantity, .. }
        if quantity == "v[9] (joint 'left_knee_joint') (its square overflows)")
    );
    assert!(err.to_string().starts_with("step 1 (t = 0.001 s): v[9]"));
}

/// An absurd but finite torque (1e300 N·m on the knee) is accepted, and the step it breaks is
/// reported with the first broken coordinate.
#[test]
fn absurd_torque_is_a_typed_error_naming_the_step() {
    let model = humanoid();
    let mut sim = RapierSim::new(&model, &RapierOptions::default()).unwrap();
    sim.step().unwrap();
    let mut tau = vec![0.0; model.nv()];
    tau[9] = 1e300;
    sim.apply_joint_torques(&tau).unwrap();
    let err = sim.step().unwrap_err();
    println!("{err}");
    match &err {
        RapierError::NonFiniteState { step, quantity, .. } => {
            assert_eq!(*step, 2);
            assert!(
                quantity.starts_with("q[") || quantity.starts_with("v["),
                "{quantity}"
            );
        }
        RapierError::Quarantined { step, .. } => assert_eq!(*step, 2),
        other => panic!("unexpected error {other}"),
    }
    assert!(err.to_string().starts_with("step 2 "));
}

/// Non-finite or malformed states are refused by `set_state`, naming the entry.
#[test]
fn non_finite_state_input_is_refused() {
    let model = humanoid();
    let mut sim = RapierSim::new(&model, &RapierOptions::default()).unwrap();
    let (mut q, v) = random_state(&model, 3, 0.3, 0.1);
    q[12] = f64::NAN;
    let err = sim.set_state(q.as_slice(), v.as_slice()).unwrap_err();
    println!("{err}");
    assert!(matches!(&err, RapierError::NonFiniteInput { quantity, .. }
        if quantity == "q[12] (joint 'left_ankle_roll_joint')"));
    assert!(matches!(
        sim.set_state(&q.as_slice()[..10], v.as_slice()),
        Err(RapierError::WrongLength { quantity: "q", .. })
    ));
    q[12] = 0.0;
    for k in 3..7 {
        q[k] = 0.0;
    }
    assert!(matches!(
        sim.set_state(q.as_slice(), v.as_slice()),
        Err(RapierError::NonFiniteInput { .. })
    ));
}

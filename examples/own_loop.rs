//! The README's Rust example, compiled: the biped under whole-body RCF in your own loop (a CoM
//! sway, then the ground breaks away 0.2 m down). `examples/standing_loop.rs` is the full
//! version, which prints what happens.

use saffron::control::reference::WholeBodyTask;
use saffron::control::whole_body::{WholeBodyConfig, WholeBodyController, WholeBodyKind};
use saffron::multibody::{load_urdf, Data, Root};
use saffron::sim::standing::{stand_on_ground, standing_simulator, StandingOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = load_urdf("models/biped.urdf", Root::FreeFlyer)?; // run from the repository root
    let mut data = Data::new(&model);
    let feet = ["left_sole", "right_sole"]; // contact frames; the first is the stance foot
    let sole = (0.20, 0.12); // sole length and width, m

    let mut q0 = model.neutral(); // a mild crouch, soles level on the ground
    for side in ["left", "right"] {
        for (joint, angle) in [("hip_pitch", -0.3), ("knee", 0.6), ("ankle_pitch", -0.3)] {
            let j = model
                .joint_id(&format!("{side}_{joint}_joint"))
                .ok_or("no such joint")?;
            q0[model.joints[j].idx_q] = angle;
        }
    }
    let q0 = stand_on_ground(&model, q0.as_slice(), feet[0])?;
    let v0 = vec![0.0; model.nv];

    let config = WholeBodyConfig::standing(&feet, sole);
    let mut controller = WholeBodyController::new(
        &model,
        &mut data,
        &config,
        WholeBodyKind::Rcf,
        q0.as_slice(),
        &v0,
    )?;
    let mut options = StandingOptions::new(&feet, sole);
    options.ground = Some((2.0, 0.2)); // the ground breaks away at 2 s onto one 0.2 m lower
    let mut sim = standing_simulator(&model, &options, q0.as_slice(), &v0)?;

    let com0 = controller.initial_value(WholeBodyTask::Com)?.clone();
    let actuated = controller.actuated_dofs().to_vec();
    let mut tau = vec![0.0; model.nv];
    let w = std::f64::consts::TAU * 0.5;
    for _ in 0..4000 {
        // The CoM sways 2 cm sideways for 2 s, then holds its initial place.
        let t = sim.time();
        let (mut x, mut xd, mut xdd) = (com0.clone(), [0.0; 3], [0.0; 3]);
        if t < 2.0 {
            x[1] += 0.02 * (w * t).sin();
            xd[1] = 0.02 * w * (w * t).cos();
            xdd[1] = -0.02 * w * w * (w * t).sin();
        }
        controller.set_reference(WholeBodyTask::Com, x.as_slice(), &xd, &xdd)?;
        let (q, v) = sim.state();
        let torques =
            controller.compute_references(&model, &mut data, q.as_slice(), v.as_slice())?;
        for (&dof, &torque) in actuated.iter().zip(torques.iter()) {
            tau[dof] = torque;
        }
        sim.apply_joint_torques(&tau)?;
        sim.step()?;
    }
    Ok(())
}

//! Whole-body RCF in your own loop, without a scenario file: the biped stands on rapier's
//! ground while its CoM sways sideways (a reference set every cycle), then the ground breaks
//! away at t = 2 s, it falls 0.2 m, lands and stands again.
//!
//! `cargo run --release --example standing_loop`

use saffron::control::reference::WholeBodyTask;
use saffron::control::whole_body::{WholeBodyConfig, WholeBodyController, WholeBodyKind};
use saffron::multibody::{load_urdf, Data, Root};
use saffron::sim::standing::{stand_on_ground, standing_simulator, StandingOptions};
use std::f64::consts::TAU;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/biped.urdf");
    let model = load_urdf(urdf, Root::FreeFlyer)?;
    let mut data = Data::new(&model);
    let feet = ["left_sole", "right_sole"];
    let sole = (0.20, 0.12);

    // A mild crouch, soles level on the ground.
    let mut q0 = model.neutral();
    for side in ["left", "right"] {
        for (joint, angle) in [("hip_pitch", -0.3), ("knee", 0.6), ("ankle_pitch", -0.3)] {
            let j = model
                .joint_id(&format!("{side}_{joint}_joint"))
                .ok_or("no such joint")?;
            q0[model.joints()[j].idx_q] = angle;
        }
    }
    let q0 = stand_on_ground(&model, q0.as_slice(), feet[0])?;
    let v0 = vec![0.0; model.nv()];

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
    options.ground = Some((2.0, 0.2));
    let mut sim = standing_simulator(&model, &options, q0.as_slice(), &v0)?;

    let com0 = controller.initial_value(WholeBodyTask::Com)?.clone();
    let (amplitude, frequency) = (0.02, 0.5);
    let w = TAU * frequency;
    let actuated = controller.actuated_dofs().to_vec();
    let mut tau = vec![0.0; model.nv()];
    let mut worst_error: f64 = 0.0;
    for step in 0..4000 {
        let t = sim.time();
        // The CoM sways sideways for 2 s, then holds its initial place over the stance sole.
        let (mut x, mut xd, mut xdd) = (com0.clone(), [0.0; 3], [0.0; 3]);
        if t < 2.0 {
            x[1] += amplitude * (w * t).sin();
            xd[1] = amplitude * w * (w * t).cos();
            xdd[1] = -amplitude * w * w * (w * t).sin();
        }
        controller.set_reference(WholeBodyTask::Com, x.as_slice(), &xd, &xdd)?;
        let (q, v) = sim.state();
        let torques =
            controller.compute_references(&model, &mut data, q.as_slice(), v.as_slice())?;
        for (&dof, &t) in actuated.iter().zip(torques.iter()) {
            tau[dof] = t;
        }
        let mut error = [0.0; 3];
        controller.task_error(WholeBodyTask::Com, &mut error)?;
        worst_error = worst_error.max(error.iter().map(|e| e * e).sum::<f64>().sqrt());
        if step % 500 == 0 {
            let status = controller.cycle_status();
            println!(
                "t = {t:.2} s  base z = {:+.3} m  CoM error = {:.2} mm  feet in contact = {}  allocation: {:?}",
                q[2],
                1e3 * error.iter().map(|e| e * e).sum::<f64>().sqrt(),
                sim.contacts().iter().filter(|c| c.in_contact).count(),
                status.qp,
            );
        }
        sim.apply_joint_torques(&tau)?;
        sim.step()?;
    }
    let (q, _) = sim.state();
    println!(
        "after {:.1} s: base at z = {:+.3} m (ground at −0.2 m), largest CoM error {:.1} mm",
        sim.time(),
        q[2],
        1e3 * worst_error
    );
    Ok(())
}

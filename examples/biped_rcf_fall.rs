//! EXPERIMENT (issue 5, not working yet): whole-body RCF on the project's biped in rapier —
//! stand, lose the ground at `BREAK` s, fall `drop` m, land, stand again. Relative
//! CoM-to-left-sole (`r`) and sole-to-sole (`f`) tasks, a low-weight posture (`p`), the joint 6D
//! contact estimate of both soles (never switched); torque limits (`LIMITS=1`) and friction cones
//! with CoP (`CONES=1`) through the QP.
//!
//! As of this commit the closed loop diverges within ~10–50 ms — even in the air from t = 0
//! (`BREAK=0`) and with any single task (`TASKS=p`, `TASKS=r`) — while the same controller
//! code reproduces every SAFF claim and the static standing allocation is consistent
//! (`tests/whole_body_allocation.rs`). It is the starting point for diagnosing issue 5.
//!
//! `[TASKS=rfp] [BREAK=1.0] [LIMITS=1] [CONES=1] [EVERY=100] cargo run --release --example biped_rcf_fall [drop]`

use nalgebra::DVector;
use saffron::control::task_force::actuated_dofs;
use saffron::control::{
    effort_limits, Allocation, AllocationSettings, ContactConstraints, TaskForceController,
};
use saffron::multibody::{self as mb, load_urdf, Data, Model, Root};
use saffron::sim::rapier::{collision_shapes_from_urdf, GroundSpec, RapierOptions, RapierSim};
use saffron::tasks::{Task, TaskGains, TaskReference};

fn controller(model: &Model) -> TaskForceController {
    let joints: Vec<&str> = model
        .joints
        .iter()
        .skip(1)
        .map(|j| j.name.as_str())
        .collect();
    let which = std::env::var("TASKS").unwrap_or_else(|_| "rfp".into());
    let mut tasks = vec![
        (
            Task::relative_com_to_frame(model, "left_sole", &[0, 1, 2]).unwrap(),
            TaskGains::uniform(3, 1500.0, 300.0),
        ),
        (
            Task::relative_frame_position(model, "right_sole", "left_sole", &[0, 1, 2]).unwrap(),
            TaskGains::uniform(3, 1500.0, 100.0),
        ),
        (
            Task::joint_posture(model, &joints).unwrap(),
            TaskGains::uniform(joints.len(), 10.0, 1.0),
        ),
    ];
    let keep: Vec<bool> = ['r', 'f', 'p'].iter().map(|c| which.contains(*c)).collect();
    let weights_all = [1.0, 1.0, 1e-2];
    let weights: Vec<f64> = (0..3)
        .filter(|&k| keep[k])
        .map(|k| weights_all[k])
        .collect();
    let mut k = 0;
    tasks.retain(|_| {
        k += 1;
        keep[k - 1]
    });
    let settings = AllocationSettings {
        weights,
        regularization: 1e-6,
        torque_limits: std::env::var("LIMITS").ok().map(|_| effort_limits(model)),
        contact: std::env::var("CONES").ok().map(|_| ContactConstraints {
            friction: 0.8,
            half_length: 0.10,
            half_width: 0.06,
        }),
    };
    let contacts = vec![Task::contact_frames(model, &["left_sole", "right_sole"]).unwrap()];
    TaskForceController::with_settings(
        model,
        tasks,
        contacts,
        Allocation::ContactEstimate,
        settings,
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let drop: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.3);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/biped.urdf");
    let model = load_urdf(&path, Root::FreeFlyer)?;
    let (shapes, _) = collision_shapes_from_urdf(&path, &model)?;
    let options = RapierOptions {
        ground: Some(GroundSpec {
            breaks_at: Some(
                std::env::var("BREAK")
                    .ok()
                    .and_then(|s| s.parse().ok())
                    .unwrap_or(1.0),
            ),
            drop,
        }),
        contact_shapes: shapes,
        ..RapierOptions::default()
    };
    let mut sim = RapierSim::new(&model, &options)?;
    // A mild crouch, soles 1 mm above the ground.
    let mut q = model.neutral();
    for (name, angle) in [("hip_pitch", -0.3), ("knee", 0.6), ("ankle_pitch", -0.3)] {
        for side in ["left", "right"] {
            let j = model.joint_id(&format!("{side}_{name}_joint")).unwrap();
            q[model.joints[j].idx_q] = angle;
        }
    }
    let mut data = Data::new(&model);
    mb::forward_kinematics_positions(&model, &mut data, q.as_slice());
    mb::update_frame_placements(&model, &mut data);
    let sole = data.o_m_f[model.frame_id("left_sole").unwrap()]
        .translation
        .z;
    q[2] -= sole - 0.001;
    let v = DVector::zeros(model.nv);
    sim.set_state(q.as_slice(), v.as_slice())?;
    let mut ctrl = controller(&model);
    let zero: Vec<TaskReference> = ctrl
        .task_states()
        .iter()
        .map(|s| TaskReference::constant(DVector::zeros(s.x.len())))
        .collect();
    ctrl.compute(&model, &mut data, q.as_slice(), v.as_slice(), &zero)?;
    let refs: Vec<TaskReference> = ctrl
        .task_states()
        .iter()
        .map(|s| TaskReference::constant(s.x.clone()))
        .collect();
    let actuated = actuated_dofs(&model);
    let limits = effort_limits(&model);
    let mut tau_full = vec![0.0; model.nv];
    let mut worst_fall = 0.0f64;
    for step in 0..=3000 {
        let (q, v) = sim.state();
        let (q, v) = (q.clone(), v.clone());
        let tau = ctrl
            .compute(&model, &mut data, q.as_slice(), v.as_slice(), &refs)?
            .clone();
        let rel = (&ctrl.task_states()[0].x - &refs[0].x).norm();
        let feet = 0.0;
        let quat = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[6], q[3], q[4], q[5],
        ));
        let (roll, pitch, _) = quat.euler_angles();
        let ratio = tau
            .iter()
            .zip(limits.iter())
            .map(|(t, l)| t.abs() / l)
            .fold(0.0, f64::max);
        let t = sim.time();
        if t > 1.0 && !sim.contacts().iter().any(|c| c.in_contact) {
            worst_fall = worst_fall.max(rel);
        }
        if step
            % std::env::var("EVERY")
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(100)
            == 0
        {
            let contacts: Vec<bool> = sim.contacts().iter().map(|c| c.in_contact).collect();
            println!(
                "t {t:.2} com_z {:.3} rel {rel:.4} feet {feet:.4} roll {:.3} pitch {:.3} tau/limit {ratio:.2} {:?} {:?}",
                data.com.z, roll, pitch, contacts, ctrl.status()
            );
        }
        for (i, &dof) in actuated.iter().enumerate() {
            tau_full[dof] = tau[i];
        }
        sim.apply_joint_torques(&tau_full)?;
        sim.step()?;
    }
    println!("max relative CoM-to-sole error in the fall: {worst_fall:.4} m");
    Ok(())
}

//! Whole-body RCF (or `KIND=absolute-com`) on the project's biped in rapier: stand, lose the
//! ground at `BREAK` s, fall `drop` m, land, stand again. Prints the main signals every
//! `EVERY` steps. `[KIND=rcf] [BREAK=1.0] [EVERY=100] cargo run --release --example biped_rcf_fall [drop]`

use nalgebra::Vector3;
use saffron::control::task_force::actuated_dofs;
use saffron::control::whole_body::{
    WholeBodyConfig, WholeBodyController, WholeBodyGains, WholeBodyKind,
};
use saffron::control::{effort_limits, ContactConstraints};
use saffron::multibody::{self as mb, load_urdf, Data, Root};
use saffron::sim::rapier::{collision_shapes_from_urdf, GroundSpec, RapierOptions, RapierSim};

fn env<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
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
            breaks_at: Some(env("BREAK", 1.0)),
            drop,
        }),
        contact_shapes: shapes,
        ..RapierOptions::default()
    };
    let mut sim = RapierSim::new(&model, &options)?;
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
    q[2] -= sole;
    let v = nalgebra::DVector::zeros(model.nv);
    sim.set_state(q.as_slice(), v.as_slice())?;
    let kind = WholeBodyKind::parse(&env("KIND", "rcf".to_string())).unwrap();
    let config = WholeBodyConfig {
        feet: vec!["left_sole".into(), "right_sole".into()],
        trunk: None,
        contact: ContactConstraints {
            friction: 0.8,
            half_length: 0.10,
            half_width: 0.06,
        },
        dt: 1e-3,
        gains: WholeBodyGains::default(),
    };
    let mut ctrl =
        WholeBodyController::new(&model, &mut data, &config, kind, q.as_slice(), v.as_slice())?;
    for (task, gains) in &ctrl.controller.tasks {
        println!(
            "{:?}: K {:.1} D {:.1}",
            task.kind,
            gains.stiffness.transpose(),
            gains.damping.transpose()
        );
    }
    let actuated = actuated_dofs(&model);
    let limits = effort_limits(&model);
    let mut tau_full = vec![0.0; model.nv];
    let every: usize = env("EVERY", 100);
    for step in 0..=env("STEPS", 3000usize) {
        let (q, v) = sim.state();
        let (q, v) = (q.clone(), v.clone());
        let tau = ctrl
            .compute(
                &model,
                &mut data,
                q.as_slice(),
                v.as_slice(),
                [Vector3::zeros(); 3],
            )?
            .clone();
        let errors: Vec<f64> = ctrl
            .controller
            .task_states()
            .iter()
            .zip(&ctrl.controller.tasks)
            .enumerate()
            .map(|(k, (s, _))| {
                let _ = k;
                s.x.norm()
            })
            .collect();
        let _ = errors;
        let quat = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[6], q[3], q[4], q[5],
        ));
        let (roll, pitch, _) = quat.euler_angles();
        let ratio = tau
            .iter()
            .zip(limits.iter())
            .map(|(t, l)| t.abs() / l)
            .fold(0.0, f64::max);
        if step % every == 0 {
            let contacts: Vec<bool> = sim.contacts().iter().map(|c| c.in_contact).collect();
            let rel = data.com - data.o_m_f[model.frame_id("left_sole").unwrap()].translation;
            println!("t {:.3} com {:.3?} rel {:.3?} roll {roll:.3} pitch {pitch:.3} tau/limit {ratio:.2} {:?} {:?}",
                sim.time(), data.com.as_slice(), rel.as_slice(), contacts, ctrl.controller.status());
        }
        for (i, &dof) in actuated.iter().enumerate() {
            tau_full[dof] = tau[i];
        }
        sim.apply_joint_torques(&tau_full)?;
        sim.step()?;
    }
    Ok(())
}

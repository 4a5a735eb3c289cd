//! Real-time factor of the rapier backend: a humanoid standing on two sole boxes, held by a
//! joint PD around the static-equilibrium torques of its posture, at dt = 1 ms. The robot is the
//! G1 humanoid (nv = 49, the default) or the project's own biped (`models/biped.urdf`, nv = 31).
//!
//! ```text
//! cargo run -p saffron-sim --release --example rapier_humanoid_rtf [seconds] [substeps] [g1|biped] [links|soles]
//! ```
//!
//! With `links` (the default) every other link collides with the ground too
//! ([`link_shapes_from_urdf`]: URDF primitives, meshes as convex hulls, fitted capsules); with
//! `soles` only the two sole boxes do.
//!
//! Prints steps per second, the real-time factor, and where the time goes: rapier's
//! `PhysicsPipeline::step`, the backend's own work inside `RapierSim::step`, and the PD.

use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3};
use saffron_multibody::{compute_frame_jacobian, crba, gravity_torques, Data, Model, Root};
use saffron_sim::rapier::{
    collision_shapes_from_urdf, link_shapes_from_urdf, ContactShape, LinkShapeOptions,
    RapierOptions, RapierSim, Shape,
};
use std::time::{Duration, Instant};

/// The two feet of either robot: the links carrying the sole boxes, where the contact wrenches
/// of the equilibrium are taken.
const FEET: [&str; 2] = ["left_ankle_roll_link", "right_ankle_roll_link"];

/// A slight crouch, shared by both robots (same joint names, knee flexion positive).
const LEG_CROUCH: [(&str, f64); 6] = [
    ("left_hip_pitch_joint", -0.3),
    ("left_knee_joint", 0.6),
    ("left_ankle_pitch_joint", -0.3),
    ("right_hip_pitch_joint", -0.3),
    ("right_knee_joint", 0.6),
    ("right_ankle_pitch_joint", -0.3),
];

/// G1 sole box half extents (0.2 × 0.1 × 0.02 m) and centre in the ankle roll frame. The URDF's
/// four contact spheres of each foot sit at x ∈ [−0.05, 0.12], |y| ≤ 0.03, z = −0.03 with
/// radius 0.005: the box spans x ∈ [−0.065, 0.135] with its bottom at z = −0.035, their lowest
/// point. At q = 0 the ankle roll frame is aligned with the pelvis, so the sole is flat.
const G1_SOLE_HALF: [f64; 3] = [0.1, 0.05, 0.01];
const G1_SOLE_CENTER: [f64; 3] = [0.035, 0.0, -0.025];

#[derive(Clone, Copy, Debug)]
enum Robot {
    G1,
    /// The biped's feet carry URDF collision boxes (0.20 × 0.12 × 0.03 m) whose bottom faces
    /// lie on the `<side>_sole` frames, 0.98 m below the pelvis at q = 0.
    Biped,
}

impl Robot {
    fn from_arg(arg: Option<&str>) -> Robot {
        match arg {
            None | Some("g1") => Robot::G1,
            Some("biped") => Robot::Biped,
            Some(other) => {
                eprintln!("unknown robot '{other}': expected g1 or biped");
                std::process::exit(2)
            }
        }
    }

    fn label(self) -> &'static str {
        match self {
            Robot::G1 => "G1 humanoid",
            Robot::Biped => "Saffron biped",
        }
    }

    fn urdf(self) -> &'static str {
        match self {
            Robot::G1 => concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../tests/fixtures/robots/humanoid/g1_29dof_with_hand_rev_1_0.urdf"
            ),
            Robot::Biped => concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/biped.urdf"),
        }
    }

    /// The sole boxes, one per foot of [`FEET`].
    fn sole_boxes(self, model: &Model) -> Vec<ContactShape> {
        match self {
            Robot::G1 => FEET
                .iter()
                .map(|name| {
                    let frame = &model.frames()[model.frame_id(name).expect("foot frame")];
                    ContactShape::aligned_box(
                        frame.body.expect("feet move"),
                        frame.placement.act_point(&Vector3::from(G1_SOLE_CENTER)),
                        Vector3::from(G1_SOLE_HALF),
                    )
                })
                .collect(),
            Robot::Biped => {
                let (shapes, warnings) =
                    collision_shapes_from_urdf(self.urdf(), model).expect("biped URDF reads");
                for warning in &warnings {
                    eprintln!("warning: {warning}");
                }
                assert_eq!(shapes.len(), FEET.len(), "one collision box per foot");
                shapes
            }
        }
    }

    /// The reference posture: the crouch, elbows slightly flexed (flexion is positive on the G1,
    /// negative on the biped).
    fn posture(self) -> impl Iterator<Item = (&'static str, f64)> {
        let elbow = match self {
            Robot::G1 => 0.5,
            Robot::Biped => -0.5,
        };
        LEG_CROUCH
            .into_iter()
            .chain([("left_elbow_joint", elbow), ("right_elbow_joint", elbow)])
    }

    /// The shapes of every link but the feet (which carry the sole boxes).
    fn link_shapes(self, model: &Model) -> Vec<ContactShape> {
        let shapes = link_shapes_from_urdf(self.urdf(), model, &LinkShapeOptions::default())
            .expect("URDF reads");
        if let Some(summary) = shapes.skipped_meshes_summary() {
            eprintln!("warning: {summary}");
        }
        let feet: Vec<_> = FEET
            .iter()
            .map(|f| model.frames()[model.frame_id(f).expect("foot frame")].body)
            .collect();
        shapes
            .shapes
            .into_iter()
            .filter(|s| !feet.contains(&s.body))
            .collect()
    }

    /// Gap (m) between the soles and the ground at the start.
    fn clearance(self) -> f64 {
        match self {
            Robot::G1 => 0.0,
            Robot::Biped => 1e-3,
        }
    }
}

/// Height of the lowest corner of the (box) contact shapes in the configuration of `data`.
fn lowest_point(data: &Data, shapes: &[ContactShape]) -> f64 {
    shapes
        .iter()
        .flat_map(|s| {
            let Shape::Box { half_extents: h } = &s.shape else {
                panic!("the soles are boxes, got {:?}", s.shape)
            };
            let pose = data.o_m_i[s.body.expect("feet move")].compose(&s.placement);
            (0..8).map(move |k| {
                let sign = |bit: usize| if k >> bit & 1 == 0 { -1.0 } else { 1.0 };
                let corner = Vector3::new(sign(0) * h.x, sign(1) * h.y, sign(2) * h.z);
                pose.act_point(&corner).z
            })
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seconds: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(3.0);
    let substeps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(4);
    let robot = Robot::from_arg(args.get(3).map(String::as_str));
    let every_link = match args.get(4).map(String::as_str) {
        None | Some("links") => true,
        Some("soles") => false,
        Some(other) => {
            eprintln!("unknown shape set '{other}': expected links or soles");
            std::process::exit(2)
        }
    };

    let model = saffron_multibody::load_urdf(robot.urdf(), Root::FreeFlyer).expect("robot loads");
    let soles = robot.sole_boxes(&model);
    let mut contact_shapes = soles.clone();
    if every_link {
        contact_shapes.extend(robot.link_shapes(&model));
    }
    let options = RapierOptions {
        substeps,
        contact_shapes,
        ..RapierOptions::default()
    };
    let mut sim = RapierSim::new(&model, &options).expect("simulator builds");

    // The reference posture; the base height puts the soles on the ground (or just above it).
    let mut q_ref = model.neutral();
    for (joint, angle) in robot.posture() {
        let j = model.joint_id(joint).expect("joint");
        q_ref[model.joints()[j].idx_q] = angle;
    }
    let mut data = Data::new(&model);
    saffron_multibody::forward_kinematics_positions(&model, &mut data, q_ref.as_slice());
    q_ref[2] += robot.clearance() - lowest_point(&data, &soles);
    sim.set_state(q_ref.as_slice(), DVector::zeros(model.nv()).as_slice())
        .expect("state");

    // Feedforward: the joint torques of static equilibrium in the reference posture with the
    // feet on the ground, τ_ff = g_j − J_c,jᵀ f, where the contact wrenches f (minimum norm)
    // balance gravity on the floating base, J_c,baseᵀ f = g_base.
    let g = gravity_torques(&model, &mut data, q_ref.as_slice()).clone();
    let mut jc = DMatrix::zeros(12, model.nv());
    let mut jf = Matrix6xX::zeros(model.nv());
    for (i, name) in FEET.iter().enumerate() {
        let f = model.frame_id(name).unwrap();
        compute_frame_jacobian(&model, &mut data, q_ref.as_slice(), f, &mut jf);
        jc.view_mut((6 * i, 0), (6, model.nv())).copy_from(&jf);
    }
    let jc_base_t = jc.columns(0, 6).transpose(); // 6 × 12
    let f = jc_base_t
        .clone()
        .pseudo_inverse(1e-12)
        .expect("pseudo-inverse")
        * g.rows(0, 6);
    let tau_ff = &g - jc.transpose() * f;
    // PD around it, critically damped at ω = 60 rad/s on each joint's apparent inertia in
    // stance, I_stance = 1/P_kk with P = M⁻¹ − M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹J M⁻¹ (feet held by the ground),
    // so that the ankles hold the body up; both gains capped on the free apparent inertia
    // I_free = 1/(M⁻¹)_kk, at kp ≤ 0.5 I_free/dt² and kd ≤ 0.5 I_free/dt, so that the explicit
    // (zero-order hold) PD stays stable even where the ground holds a foot only softly. Scaling
    // the gains by M_kk instead diverges on the hands within 30 steps (their apparent inertias
    // are far below M_kk); without the caps the ankle roll diverges with 1 or 2 substeps.
    let m_inv = crba(&model, &mut data, q_ref.as_slice())
        .clone()
        .try_inverse()
        .expect("M is invertible");
    let minv_jt = &m_inv * jc.transpose();
    let lambda = (&jc * &minv_jt)
        .try_inverse()
        .expect("feet Jacobian has full rank");
    let p = &m_inv - &minv_jt * lambda * minv_jt.transpose();
    let (omega, dt) = (60.0, options.dt);
    let stance = |k: usize| 1.0 / p[(k, k)].max(1e-12);
    let free = |k: usize| 1.0 / m_inv[(k, k)];
    let kp: Vec<f64> = (0..model.nv())
        .map(|k| f64::min(omega * omega * stance(k), 0.5 * free(k) / (dt * dt)))
        .collect();
    let kd: Vec<f64> = (0..model.nv())
        .map(|k| f64::min(2.0 * omega * stance(k), 0.5 * free(k) / dt))
        .collect();
    let joint_dofs: Vec<(usize, usize)> = model
        .joints()
        .iter()
        .filter(|j| j.nv() == 1)
        .map(|j| (j.idx_q, j.idx_v))
        .collect();
    let mut tau = vec![0.0; model.nv()];

    let steps = (seconds / options.dt).round() as usize;
    // TRACE=n prints the state every n steps.
    let trace: u64 = std::env::var("TRACE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let mut pd_time = Duration::ZERO;
    let start = Instant::now();
    for _ in 0..steps {
        let t0 = Instant::now();
        {
            let (q, v) = sim.state();
            for &(iq, iv) in &joint_dofs {
                tau[iv] = tau_ff[iv] + kp[iv] * (q_ref[iq] - q[iq]) - kd[iv] * v[iv];
            }
        }
        sim.apply_joint_torques(&tau).expect("finite torques");
        pd_time += t0.elapsed();
        sim.step().expect("step");
        if trace > 0 && sim.steps() % trace == 0 {
            let (q, v) = sim.state();
            let worst = joint_dofs
                .iter()
                .max_by(|a, b| {
                    (q[a.0] - q_ref[a.0])
                        .abs()
                        .total_cmp(&(q[b.0] - q_ref[b.0]).abs())
                })
                .unwrap();
            println!(
                "t {:.3} z {:.4} quat {:.3?} worst joint q[{}] err {:.3} max|v| {:.2} (v[{}]) F {:?}",
                sim.time(),
                q[2],
                &q.as_slice()[3..7],
                worst.0,
                q[worst.0] - q_ref[worst.0],
                v.amax(),
                v.iamax(),
                sim.contacts()[..soles.len()].iter().map(|c| c.normal_force.z).collect::<Vec<_>>()
            );
        }
    }
    let wall = start.elapsed();
    let timings = sim.step_timings();
    let (q, _) = sim.state();
    // The sole bodies come first: their shapes were given first.
    let forces: Vec<f64> = sim.contacts()[..soles.len()]
        .iter()
        .map(|c| c.normal_force.z)
        .collect();
    let weight = model.total_mass() * 9.81;
    let per_step = |d: Duration| d.as_secs_f64() / steps as f64 * 1e6;
    println!(
        "{} (nv = {}), {} sole boxes and {} other shapes, dt = {} ms, {substeps} substeps, \
         {seconds} s simulated",
        robot.label(),
        model.nv(),
        soles.len(),
        options.contact_shapes.len() - soles.len(),
        options.dt * 1e3
    );
    println!(
        "{:.0} steps/s, real-time factor {:.3} ({:.1} µs per step)",
        steps as f64 / wall.as_secs_f64(),
        seconds / wall.as_secs_f64(),
        per_step(wall)
    );
    println!(
        "per step: rapier PhysicsPipeline::step {:.1} µs, backend (torques in, state and contacts \
         out) {:.2} µs, PD {:.2} µs",
        per_step(timings.rapier),
        per_step(timings.backend),
        per_step(pd_time)
    );
    println!(
        "final base height {:.4} m (start {:.4}), foot normal forces {:?} N (weight {:.1} N), \
         feet in contact: {:?}, other bodies in contact: {}",
        q[2],
        q_ref[2],
        forces,
        weight,
        sim.contacts()[..soles.len()]
            .iter()
            .map(|c| c.in_contact)
            .collect::<Vec<_>>(),
        sim.contacts()[soles.len()..]
            .iter()
            .filter(|c| c.in_contact)
            .count()
    );
}

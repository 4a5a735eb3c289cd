//! Shared helpers of the control integration tests: the biped and the G1 standing in the
//! scenarios' crouch, and the inverse-dynamics controller on them.
#![allow(dead_code)]

use nalgebra::{DVector, Matrix3, UnitQuaternion, Vector3};
use saffron_control::whole_body::{WholeBodyConfig, WholeBodyGains};
use saffron_control::{ContactConstraints, InverseDynamicsController, InverseDynamicsGains};
use saffron_multibody::spatial::Se3;
use saffron_multibody::{self as mb, load_urdf, Data, Model, Root};
use std::path::{Path, PathBuf};

pub const DT: f64 = 1e-3;

pub fn repo_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(relative)
}

/// A robot standing in the scenarios' mild crouch, soles level on z = 0.
pub struct Robot {
    pub model: Model,
    pub q: DVector<f64>,
    pub config: WholeBodyConfig,
}

/// Hips −0.3, knees 0.6, ankles −0.3 (`scenarios/biped_fall.toml`, `g1_fall.toml`).
pub const CROUCH: [(&str, f64); 6] = [
    ("left_hip_pitch_joint", -0.3),
    ("left_knee_joint", 0.6),
    ("left_ankle_pitch_joint", -0.3),
    ("right_hip_pitch_joint", -0.3),
    ("right_knee_joint", 0.6),
    ("right_ankle_pitch_joint", -0.3),
];

pub fn base_rotation(q: &DVector<f64>) -> UnitQuaternion<f64> {
    saffron_multibody::configuration::free_flyer_rotation(q.as_slice())
}

pub fn placements(model: &Model, q: &DVector<f64>) -> Data {
    let mut data = Data::new(model);
    mb::forward_kinematics_positions(model, &mut data, q.as_slice());
    mb::update_frame_placements(model, &mut data);
    data
}

/// The base turned so that the first foot is level, then lowered so that the lowest foot
/// frame is at z = 0.
pub fn stand(model: &Model, feet: &[String], q: &mut DVector<f64>) {
    let first = model.frame_id(&feet[0]).unwrap();
    let data = placements(model, q);
    let level = UnitQuaternion::from_matrix(&data.o_m_f[first].rotation.transpose());
    let base = level * base_rotation(q);
    let p = level * Vector3::new(q[0], q[1], q[2]);
    q.fixed_rows_mut::<3>(0).copy_from(&p);
    q.fixed_rows_mut::<4>(3).copy_from(&base.as_ref().coords);
    let data = placements(model, q);
    let lowest = feet
        .iter()
        .map(|f| data.o_m_f[model.frame_id(f).unwrap()].translation.z)
        .fold(f64::INFINITY, f64::min);
    q[2] -= lowest;
}

pub fn robot(urdf: &str, feet: Vec<String>, trunk: Option<&str>, sole: (f64, f64)) -> Robot {
    let model = load_urdf(repo_path(urdf), Root::FreeFlyer).unwrap();
    let mut q = model.neutral();
    for (name, angle) in CROUCH {
        let joint = &model.joints()[model.joint_id(name).unwrap()];
        q[joint.idx_q] = angle;
    }
    stand(&model, &feet, &mut q);
    let config = WholeBodyConfig {
        feet,
        trunk: trunk.map(String::from),
        contact: ContactConstraints {
            friction: 0.8,
            half_length: sole.0 / 2.0,
            half_width: sole.1 / 2.0,
        },
        dt: DT,
        gains: WholeBodyGains::default(),
    };
    Robot { model, q, config }
}

pub fn biped() -> Robot {
    let feet = vec!["left_sole".to_string(), "right_sole".to_string()];
    robot("models/biped.urdf", feet, None, (0.20, 0.12))
}

/// The G1 with sole-centre frames 3.5 cm ahead of and below its ankle-roll frames
/// (`scenarios/g1_fall.toml`).
pub fn g1() -> Robot {
    let urdf = "tests/fixtures/robots/humanoid/g1_29dof_with_hand_rev_1_0.urdf";
    let mut model = load_urdf(repo_path(urdf), Root::FreeFlyer).unwrap();
    let mut feet = Vec::new();
    for side in ["left", "right"] {
        let ankle = model.frame_id(&format!("{side}_ankle_roll_link")).unwrap();
        let offset = Se3::new(Matrix3::identity(), Vector3::new(0.035, 0.0, -0.035));
        let name = format!("{side}_sole_centre");
        model.add_frame(&name, ankle, &offset);
        feet.push(name);
    }
    let mut q = model.neutral();
    for (name, angle) in CROUCH {
        let joint = &model.joints()[model.joint_id(name).unwrap()];
        q[joint.idx_q] = angle;
    }
    stand(&model, &feet, &mut q);
    let config = WholeBodyConfig {
        feet,
        trunk: Some("pelvis".into()),
        contact: ContactConstraints {
            friction: 0.8,
            half_length: 0.09,
            half_width: 0.035,
        },
        dt: DT,
        gains: WholeBodyGains::default(),
    };
    Robot { model, q, config }
}

pub fn matching_gains(robot: &Robot) -> InverseDynamicsGains {
    InverseDynamicsGains::matching(&robot.config.gains, robot.model.total_mass())
}

pub fn controller(robot: &Robot, data: &mut Data) -> InverseDynamicsController {
    let gains = matching_gains(robot);
    let q = robot.q.as_slice();
    InverseDynamicsController::new(&robot.model, data, &robot.config, gains, q).unwrap()
}

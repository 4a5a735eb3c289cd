//! Shared helpers of the integration tests: the Pinocchio fixtures and the robots they use.
#![allow(dead_code)]

use saffron::multibody::{load_urdf_with, LoadOptions, Model, Root};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub fn repo_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// Two frames on bodies that move relative to each other: the last frame of the model (a
/// limb's end) and the one nearest the middle of the frame list that is on another body.
pub fn far_and_near_frames(model: &Model) -> (&str, &str) {
    let frames: Vec<_> = model.frames().iter().filter(|f| f.body.is_some()).collect();
    let far = frames[frames.len() - 1];
    let middle = frames.len() / 2;
    let near = (middle..frames.len())
        .chain((0..middle).rev())
        .map(|i| frames[i])
        .find(|f| f.body != far.body)
        .expect("a frame on another body");
    (far.name.as_str(), near.name.as_str())
}

/// The names of every joint but the root: the joints a posture task over the whole robot names.
pub fn joints_below_root(model: &Model) -> Vec<&str> {
    model
        .joints()
        .iter()
        .skip(1)
        .map(|j| j.name.as_str())
        .collect()
}

#[derive(Deserialize)]
pub struct JointFixture {
    pub name: String,
    #[serde(rename = "type")]
    pub kind: String,
    pub idx_q: usize,
    pub nq: usize,
    pub idx_v: usize,
    pub nv: usize,
}

#[derive(Deserialize)]
pub struct FrameFixture {
    pub translation: Vec<f64>,
    pub rotation: Vec<Vec<f64>>,
    pub jacobian: Vec<Vec<f64>>,
    pub bias_acceleration: Vec<f64>,
}

#[derive(Deserialize)]
pub struct IntegrateFixture {
    pub dt: f64,
    pub q_next: Vec<f64>,
}

#[derive(Deserialize)]
pub struct StateFixture {
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    pub tau: Vec<f64>,
    pub mass_matrix: Vec<Vec<f64>>,
    pub nonlinear_effects: Vec<f64>,
    pub gravity_torques: Vec<f64>,
    pub inverse_dynamics: Vec<f64>,
    pub forward_dynamics: Vec<f64>,
    pub kinetic_energy: f64,
    pub com: Vec<f64>,
    pub com_jacobian: Vec<Vec<f64>>,
    pub com_bias_acceleration: Vec<f64>,
    pub centroidal_momentum_matrix: Vec<Vec<f64>>,
    pub frames: BTreeMap<String, FrameFixture>,
    pub integrate: IntegrateFixture,
}

#[derive(Deserialize)]
pub struct RobotFixture {
    pub robot: String,
    pub urdf: String,
    pub root: String,
    pub pinocchio_version: String,
    pub nq: usize,
    pub nv: usize,
    pub total_mass: f64,
    pub joints: Vec<JointFixture>,
    pub mimic_joints: Vec<String>,
    pub states: Vec<StateFixture>,
}

/// Robots with Pinocchio fixtures, as named in `tests/fixtures/pinocchio/`.
pub const FIXTURE_ROBOTS: [&str; 6] = ["humanoid", "anymal_c", "solo12", "panda", "pr2", "saff"];

pub fn fixture(robot: &str) -> RobotFixture {
    let path = repo_path(&format!("tests/fixtures/pinocchio/{robot}.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

pub fn root_of(name: &str) -> Root {
    match name {
        "free-flyer" => Root::FreeFlyer,
        "fixed" => Root::Fixed,
        other => panic!("unknown root {other}"),
    }
}

/// Real URDFs carry placeholder inertias on sensor links (ANYmal's cameras, PR2's mounts)
/// that break the triangle inequality: they load as written, their warning ignored here.
pub fn load_fixture_model(f: &RobotFixture) -> Model {
    let options = LoadOptions::new(root_of(&f.root));
    let (model, _warnings) =
        load_urdf_with(repo_path(&f.urdf), &options).unwrap_or_else(|e| panic!("{e}"));
    model
}

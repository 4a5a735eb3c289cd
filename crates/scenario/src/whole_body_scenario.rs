//! Whole-body scenario files (TOML, `kind = "whole-body"`): any floating-base URDF standing on
//! its feet in rapier, under whole-body RCF or the absolute-CoM baseline. Unknown keys are
//! rejected and every error names the file and the key.
//!
//! ```toml
//! kind = "whole-body"
//! model = "../models/biped.urdf"        # relative to this file
//! root = "free-flyer"
//! simulator = "rapier"
//! substeps = 4                          # rapier substeps per step (default 4, rapier's own)
//! factorization = "dense"                # or "tree": how rapier factors the mass matrices
//! duration = 4.0
//! dt = 0.001
//! [robot]
//! feet = ["left_sole", "right_sole"]     # contact frames; the first is the stance foot
//! sole = { length = 0.20, width = 0.12 } # rectangle centred on each foot frame
//! sole_offset = [0.0, 0.0, 0.0]          # sole centre in the foot frame (for ankle-frame feet)
//! friction = 0.8
//! trunk = "pelvis"                       # default: the root link
//! package_path = ["../meshes"]           # package:// roots (relative to this file), then ROS_PACKAGE_PATH
//! locked_joints = ["*_finger_*"]         # joints welded at load (names or * ? patterns)
//! [robot.locked_angles]                  # the angle each locked joint is welded at (default 0)
//! [robot.initial_posture]                # joint name (or name without "_joint") = angle
//! left_knee = 0.6
//! [controller]
//! kind = "rcf"                           # or "rcf-switching", "inverse-dynamics",
//!                                        # "joint-impedance", "absolute-com"
//! com_stiffness = 20000.0                # optional gains, see WholeBodyGains
//! damping_cap = 1.0                      # D ≤ damping_cap · λ/dt per task row
//! stiffness_cap = 0.6                    # K ≤ λ (stiffness_cap/dt)² per task row
//! gain_margin = 1.5                      # caps lowered until the sampled loop is stable with
//!                                        # every gain × 1.5 (0: the caps as given)
//! feedback = "passive"                   # or "consistent": CoM and trunk impedance through
//!                                        # the planned contacts' dynamics
//! max_flight_gain = 10.0                 # the consistent law's flight gain bound (≥ 1)
//! saturation = "per-chain"               # or "per-joint" (default): how the passive feedback
//!                                        # meets the torque limits (see control::saturation)
//! detection_delay = 0.02                 # s, the contact detector's confirmation delay
//!                                        # (rcf-switching, inverse-dynamics; default 0.02)
//! [reference]
//! com_sine = { axis = "y", amplitude = 0.03, frequency = 0.5 }
//! [ground]
//! breaks_at = 1.0
//! drop = 0.3
//! [perturbation]                         # optional, initial state
//! base_offset = [0.0, 0.0, 0.0]          # m, added to the base position (z: lift)
//! base_velocity = [0.0, 0.0, 0.0]        # m/s, a push
//! joint_offsets = { left_knee = 0.05 }   # rad, added to the posture
//! ```

use crate::file::{
    check_steps, expect_kind, mass_factorization, positive, rapier_substeps, read, toml_error,
    urdf_path, ScenarioError, ScenarioKind,
};
use crate::loop_controller::ControllerKind;
use saffron_control::whole_body::{SamplingDesign, WholeBodyConfig, WholeBodyGains};
use saffron_control::{ContactConstraints, Feedback, Saturation};
use saffron_sim::rapier::MassFactorization;
use serde::de::IgnoredAny;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    /// `"whole-body"`, checked before this table is read.
    #[serde(rename = "kind")]
    _kind: IgnoredAny,
    model: String,
    #[serde(default = "free_flyer")]
    root: String,
    #[serde(default = "rapier")]
    simulator: String,
    substeps: Option<i64>,
    factorization: Option<String>,
    duration: f64,
    #[serde(default = "default_dt")]
    dt: f64,
    robot: RobotTable,
    controller: ControllerTable,
    reference: Option<ReferenceTable>,
    ground: Option<GroundTable>,
    perturbation: Option<PerturbationTable>,
}

fn free_flyer() -> String {
    "free-flyer".into()
}

fn rapier() -> String {
    "rapier".into()
}

fn default_dt() -> f64 {
    0.001
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotTable {
    feet: Vec<String>,
    sole: Sole,
    #[serde(default)]
    sole_offset: [f64; 3],
    #[serde(default = "default_friction")]
    friction: f64,
    trunk: Option<String>,
    #[serde(default)]
    package_path: Vec<String>,
    #[serde(default)]
    initial_posture: BTreeMap<String, f64>,
    #[serde(default)]
    locked_joints: Vec<String>,
    #[serde(default)]
    locked_angles: BTreeMap<String, f64>,
}

fn default_friction() -> f64 {
    0.8
}

/// The sole rectangle centred on each foot frame, in its x (length) and y (width) axes.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Sole {
    pub length: f64,
    pub width: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ControllerTable {
    kind: String,
    com_stiffness: Option<f64>,
    com_damping_horizontal: Option<f64>,
    com_damping_vertical: Option<f64>,
    foot_stiffness: Option<f64>,
    foot_damping: Option<f64>,
    orientation_stiffness: Option<f64>,
    orientation_damping: Option<f64>,
    posture_stiffness: Option<f64>,
    posture_damping: Option<f64>,
    damping_cap: Option<f64>,
    stiffness_cap: Option<f64>,
    gain_margin: Option<f64>,
    posture_weight: Option<f64>,
    feedback: Option<String>,
    max_flight_gain: Option<f64>,
    saturation: Option<String>,
    detection_delay: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ReferenceTable {
    com_sine: Option<ComSine>,
}

/// A sinusoidal CoM reference offset `amplitude · sin(2π frequency t)` along a world axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComSine {
    pub axis: usize,
    pub amplitude: f64,
    pub frequency: f64,
}

impl<'de> Deserialize<'de> for ComSine {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            axis: String,
            amplitude: f64,
            frequency: f64,
        }
        let raw = Raw::deserialize(d)?;
        let axis = match raw.axis.as_str() {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            other => {
                return Err(serde::de::Error::custom(format!(
                    "axis = \"{other}\" is not one of \"x\", \"y\", \"z\""
                )))
            }
        };
        Ok(ComSine {
            axis,
            amplitude: raw.amplitude,
            frequency: raw.frequency,
        })
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GroundTable {
    breaks_at: Option<f64>,
    drop: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PerturbationTable {
    #[serde(default)]
    base_offset: [f64; 3],
    #[serde(default)]
    base_velocity: [f64; 3],
    #[serde(default)]
    joint_offsets: BTreeMap<String, f64>,
}

/// Initial-state perturbations (the robustness benchmark draws them at random).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Perturbation {
    pub base_offset: [f64; 3],
    pub base_velocity: [f64; 3],
    /// Joint name (as written) → offset, rad.
    pub joint_offsets: BTreeMap<String, f64>,
}

/// A validated whole-body scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct WholeBodyScenario {
    pub model: PathBuf,
    pub duration: f64,
    pub dt: f64,
    /// Rapier substeps per step.
    pub substeps: usize,
    /// How rapier factors the multibody's mass matrices (`"dense"`, the default, or `"tree"`).
    pub factorization: MassFactorization,
    pub feet: Vec<String>,
    pub sole: Sole,
    /// Sole centre in each foot frame, m (zero when the foot frames are at the soles).
    pub sole_offset: [f64; 3],
    pub friction: f64,
    pub trunk: Option<String>,
    /// Directories searched for the URDF's `package://` meshes (before `ROS_PACKAGE_PATH`).
    pub package_path: Vec<PathBuf>,
    /// Joint name (as written in the file) → angle, rad.
    pub initial_posture: BTreeMap<String, f64>,
    /// Joints welded when the URDF is loaded (names or `*`/`?` patterns), and the angles
    /// they are welded at (0 for those not listed).
    pub locked_joints: Vec<String>,
    pub locked_angles: BTreeMap<String, f64>,
    pub controller: ControllerKind,
    pub gains: WholeBodyGains,
    /// Confirmation delay of the contact detector of `rcf-switching` and
    /// `inverse-dynamics`, s (`[controller] detection_delay`, default
    /// [`crate::loop_controller::DETECTION_DELAY`]).
    pub detection_delay: f64,
    pub com_sine: Option<ComSine>,
    /// `(breaks_at, drop)`, or firm ground.
    pub ground: Option<(f64, f64)>,
    pub perturbation: Perturbation,
}

impl WholeBodyScenario {
    /// The whole-body controller's configuration for this scenario.
    pub fn controller_config(&self) -> WholeBodyConfig {
        WholeBodyConfig {
            feet: self.feet.clone(),
            trunk: self.trunk.clone(),
            contact: ContactConstraints {
                friction: self.friction,
                half_length: self.sole.length / 2.0,
                half_width: self.sole.width / 2.0,
            },
            dt: self.dt,
            gains: self.gains.clone(),
        }
    }

    /// Reads and validates a scenario file of kind `"whole-body"`.
    pub fn load(path: &Path) -> Result<WholeBodyScenario, ScenarioError> {
        WholeBodyScenario::parse(&read(path)?, path)
    }

    /// Parses scenario text of kind `"whole-body"`; `path` names it in errors and anchors the
    /// relative paths in it.
    pub fn parse(text: &str, path: &Path) -> Result<WholeBodyScenario, ScenarioError> {
        expect_kind(text, path, ScenarioKind::WholeBody)?;
        WholeBodyScenario::from_text(text, path)
    }

    /// Parses scenario text whose `kind` is known to be `"whole-body"`.
    pub(crate) fn from_text(text: &str, path: &Path) -> Result<WholeBodyScenario, ScenarioError> {
        let file: File = toml::from_str(text).map_err(|e| toml_error(text, path, &e))?;
        let err = |message: String| ScenarioError::new(path, message);
        let positive = |key: &str, v: f64| positive(path, key, v);
        let directory = path.parent().unwrap_or(Path::new("."));
        let model = urdf_path(path, &file.model)?;
        if file.root != "free-flyer" {
            return Err(err(format!(
                "root = \"{}\": whole-body scenarios need \"free-flyer\"",
                file.root
            )));
        }
        if file.simulator != "rapier" {
            return Err(err(format!(
                "simulator = \"{}\": whole-body scenarios run in \"rapier\"",
                file.simulator
            )));
        }
        let dt = positive("dt", file.dt)?;
        let duration = positive("duration", file.duration)?;
        check_steps(dt, duration).map_err(err)?;
        if file.robot.sole_offset.iter().any(|x| !x.is_finite()) {
            return Err(err("[robot] sole_offset must be finite".into()));
        }
        if file.robot.feet.is_empty() {
            return Err(err("[robot] feet must name at least one foot frame".into()));
        }
        let sole = Sole {
            length: positive("[robot] sole.length", file.robot.sole.length)?,
            width: positive("[robot] sole.width", file.robot.sole.width)?,
        };
        let finite_map = |table: &str, map: &BTreeMap<String, f64>| {
            for (name, value) in map {
                if !value.is_finite() {
                    return Err(err(format!("[{table}] {name} = {value} must be finite")));
                }
            }
            Ok(())
        };
        finite_map("robot.initial_posture", &file.robot.initial_posture)?;
        finite_map("robot.locked_angles", &file.robot.locked_angles)?;
        let controller = ControllerKind::parse(&file.controller.kind).ok_or_else(|| {
            let kinds: Vec<String> = ControllerKind::ALL
                .iter()
                .map(|k| format!("\"{}\"", k.name()))
                .collect();
            err(format!(
                "[controller] kind = \"{}\" is not one of {}",
                file.controller.kind,
                kinds.join(", ")
            ))
        })?;
        let gains = gains(&file.controller, &positive, &err)?;
        let detection_delay = match file.controller.detection_delay {
            Some(delay) => positive("[controller] detection_delay", delay)?,
            None => crate::loop_controller::DETECTION_DELAY,
        };
        let com_sine = match file.reference.and_then(|r| r.com_sine) {
            Some(s) if s.amplitude.is_finite() && s.frequency.is_finite() => Some(s),
            Some(_) => {
                return Err(err(
                    "[reference] com_sine amplitude and frequency must be finite".into(),
                ))
            }
            None => None,
        };
        let ground = match file.ground {
            Some(GroundTable {
                breaks_at: Some(at),
                drop: Some(drop),
            }) => {
                if !at.is_finite() || !drop.is_finite() || drop < 0.0 {
                    return Err(err(format!(
                        "[ground] breaks_at = {at}, drop = {drop}: finite, drop ≥ 0"
                    )));
                }
                if !(0.0..duration).contains(&at) {
                    return Err(err(format!(
                        "[ground] breaks_at = {at} must lie in [0, duration = {duration}) s"
                    )));
                }
                Some((at, drop))
            }
            Some(GroundTable {
                breaks_at: None,
                drop: None,
            })
            | None => None,
            Some(_) => return Err(err("[ground] breaks_at and drop go together".into())),
        };
        let p = file.perturbation.unwrap_or_default();
        finite_map("perturbation.joint_offsets", &p.joint_offsets)?;
        if p.base_offset
            .iter()
            .chain(&p.base_velocity)
            .any(|x| !x.is_finite())
        {
            return Err(err(
                "[perturbation] base_offset and base_velocity must be finite".into(),
            ));
        }
        Ok(WholeBodyScenario {
            model,
            duration,
            dt,
            substeps: rapier_substeps(path, true, file.substeps)?,
            factorization: mass_factorization(path, file.factorization.as_deref())?,
            feet: file.robot.feet,
            sole,
            sole_offset: file.robot.sole_offset,
            friction: positive("[robot] friction", file.robot.friction)?,
            trunk: file.robot.trunk,
            package_path: file
                .robot
                .package_path
                .iter()
                .map(|p| directory.join(p))
                .collect(),
            initial_posture: file.robot.initial_posture,
            locked_joints: file.robot.locked_joints,
            locked_angles: file.robot.locked_angles,
            controller,
            gains,
            detection_delay,
            com_sine,
            ground,
            perturbation: Perturbation {
                base_offset: p.base_offset,
                base_velocity: p.base_velocity,
                joint_offsets: p.joint_offsets,
            },
        })
    }
}

/// The default gains with the file's overrides.
fn gains(
    table: &ControllerTable,
    positive: &dyn Fn(&str, f64) -> Result<f64, ScenarioError>,
    err: &dyn Fn(String) -> ScenarioError,
) -> Result<WholeBodyGains, ScenarioError> {
    let mut g = WholeBodyGains::default();
    let [horizontal, vertical] = &mut g.com_damping;
    let fields: [(&str, Option<f64>, &mut f64); 12] = [
        ("com_stiffness", table.com_stiffness, &mut g.com_stiffness),
        (
            "com_damping_horizontal",
            table.com_damping_horizontal,
            horizontal,
        ),
        ("com_damping_vertical", table.com_damping_vertical, vertical),
        (
            "foot_stiffness",
            table.foot_stiffness,
            &mut g.foot_stiffness,
        ),
        ("foot_damping", table.foot_damping, &mut g.foot_damping),
        (
            "orientation_stiffness",
            table.orientation_stiffness,
            &mut g.orientation_stiffness,
        ),
        (
            "orientation_damping",
            table.orientation_damping,
            &mut g.orientation_damping,
        ),
        (
            "posture_stiffness",
            table.posture_stiffness,
            &mut g.posture_stiffness,
        ),
        (
            "posture_damping",
            table.posture_damping,
            &mut g.posture_damping,
        ),
        (
            "posture_weight",
            table.posture_weight,
            &mut g.posture_weight,
        ),
        ("damping_cap", table.damping_cap, &mut g.damping_cap),
        ("stiffness_cap", table.stiffness_cap, &mut g.stiffness_cap),
    ];
    for (key, value, slot) in fields {
        if let Some(v) = value {
            *slot = positive(&format!("[controller] {key}"), v)?;
        }
    }
    match table.feedback.as_deref() {
        None | Some("passive") => g.feedback = Feedback::Passive,
        Some("consistent") => g.feedback = Feedback::Consistent,
        Some(other) => {
            return Err(err(format!(
                "[controller] feedback = \"{other}\" is not one of passive, consistent"
            )))
        }
    }
    if let Some(name) = table.saturation.as_deref() {
        g.saturation = Saturation::from_name(name).map_err(|e| err(format!("[controller] {e}")))?;
    }
    if let Some(bound) = table.max_flight_gain {
        if bound.is_nan() || bound < 1.0 {
            return Err(err(format!(
                "[controller] max_flight_gain = {bound} must be a bound ≥ 1"
            )));
        }
        g.max_flight_gain = bound;
    }
    match table.gain_margin {
        None => {}
        Some(0.0) => g.sampling = SamplingDesign::Fixed,
        Some(m) if m.is_finite() && m >= 1.0 => {
            g.sampling = SamplingDesign::Analyzed { gain_margin: m }
        }
        Some(m) => {
            return Err(err(format!(
                "[controller] gain_margin = {m} must be 0 (the caps as given) or a margin ≥ 1"
            )))
        }
    }
    Ok(g)
}

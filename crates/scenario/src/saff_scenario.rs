//! SAFF scenario files (TOML, `kind = "saff"`): what to simulate, with which controller,
//! reference and ground. Unknown keys are rejected; every error names the file and the key.
//!
//! ```toml
//! kind = "saff"
//! model = "saff"            # built-in SAFF, or a URDF path (relative to the scenario file)
//! simulator = "exact"      # or "rapier"
//! substeps = 4              # rapier only: substeps per step (default 4, rapier's own)
//! duration = 3.0
//! dt = 0.001
//! [saff]
//! m_trunk = 40.0
//! m_foot = 10.0
//! [controller]
//! kind = "rcf"              # "rcf" | "absolute-com" | "absolute-com-foot"
//! stiffness = 5000.0        # k_R for rcf, k_com for the absolute controllers
//! damping = 500.0           # d_R or d_com (default: critical damping)
//! foot_stiffness = 5000.0   # k_2, absolute-com-foot only (default: stiffness)
//! foot_damping = 500.0      # d_2 (default: damping)
//! [reference]
//! z_r = 1.0                 # or: sine = { offset = 1.0, amplitude = 0.1, frequency = 0.5 }
//! [initial]
//! z_r = 0.9                 # at rest, foot on the ground
//! [ground]
//! breaks_at = 1.0           # omit breaks_at and drop for firm ground
//! drop = 1.8
//! friction = 0.8            # rapier only (default 0.8)
//! ```

use crate::file::{
    check_steps, expect_kind, finite, positive, rapier_substeps, read, toml_error, urdf_path,
    ScenarioError, ScenarioKind,
};
use saffron_control::saff::{RelativeReference, SaffControllerKind};
use serde::de::IgnoredAny;
use serde::Deserialize;
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    /// `"saff"`, checked before this table is read.
    #[serde(rename = "kind")]
    _kind: IgnoredAny,
    model: String,
    #[serde(default = "default_simulator")]
    simulator: String,
    substeps: Option<i64>,
    duration: f64,
    #[serde(default = "default_dt")]
    dt: f64,
    saff: Option<SaffTable>,
    controller: ControllerTable,
    reference: ReferenceTable,
    initial: Option<InitialTable>,
    ground: Option<GroundTable>,
}

fn default_simulator() -> String {
    "exact".into()
}

fn default_dt() -> f64 {
    0.001
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SaffTable {
    m_trunk: f64,
    m_foot: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ControllerTable {
    kind: String,
    stiffness: f64,
    damping: Option<f64>,
    foot_stiffness: Option<f64>,
    foot_damping: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ReferenceTable {
    z_r: Option<f64>,
    sine: Option<Sine>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct InitialTable {
    z_r: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GroundTable {
    breaks_at: Option<f64>,
    drop: Option<f64>,
    friction: Option<f64>,
}

/// `z(t) = offset + amplitude · sin(2π frequency t)`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Sine {
    pub offset: f64,
    pub amplitude: f64,
    pub frequency: f64,
}

/// The relative reference `z_R,ref(t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reference {
    Constant(f64),
    Sine(Sine),
}

impl Reference {
    pub fn at(&self, t: f64) -> RelativeReference {
        match *self {
            Reference::Constant(z) => RelativeReference {
                z,
                zdot: 0.0,
                zddot: 0.0,
            },
            Reference::Sine(Sine {
                offset,
                amplitude,
                frequency,
            }) => {
                let w = TAU * frequency;
                RelativeReference {
                    z: offset + amplitude * (w * t).sin(),
                    zdot: amplitude * w * (w * t).cos(),
                    zddot: -amplitude * w * w * (w * t).sin(),
                }
            }
        }
    }
}

/// Where the robot model comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelSource {
    /// The built-in SAFF model with the `[saff]` masses.
    BuiltinSaff,
    /// A URDF file of a SAFF-like robot (two vertical prismatic joints, a `foot` link).
    Urdf(PathBuf),
}

/// Which simulator runs the scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Simulator {
    /// The exact SAFF simulator ([`saffron_sim::ExactSaffSim`]).
    Exact,
    /// Rapier's reduced-coordinate multibody with contacts ([`saffron_sim::rapier::RapierSim`]).
    Rapier,
}

/// A validated SAFF scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct SaffScenario {
    pub model: ModelSource,
    pub simulator: Simulator,
    pub duration: f64,
    pub dt: f64,
    pub m_trunk: f64,
    pub m_foot: f64,
    pub controller: SaffControllerKind,
    pub stiffness: f64,
    /// `None`: critical damping for the controller's task inertia.
    pub damping: Option<f64>,
    pub foot_stiffness: Option<f64>,
    pub foot_damping: Option<f64>,
    pub reference: Reference,
    pub initial_z_r: f64,
    /// `(breaks_at, drop)`, or firm ground.
    pub ground: Option<(f64, f64)>,
    /// Coulomb friction of the ground (rapier only).
    pub friction: f64,
    /// Rapier substeps per step (rapier only).
    pub substeps: usize,
}

impl SaffScenario {
    /// Reads and validates a scenario file of kind `"saff"`.
    pub fn load(path: &Path) -> Result<SaffScenario, ScenarioError> {
        SaffScenario::parse(&read(path)?, path)
    }

    /// Parses scenario text of kind `"saff"`; `path` names it in errors and anchors a
    /// relative URDF path.
    pub fn parse(text: &str, path: &Path) -> Result<SaffScenario, ScenarioError> {
        expect_kind(text, path, ScenarioKind::Saff)?;
        SaffScenario::from_text(text, path)
    }

    /// Parses scenario text whose `kind` is known to be `"saff"`.
    pub(crate) fn from_text(text: &str, path: &Path) -> Result<SaffScenario, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text).map_err(|e| toml_error(text, path, &e))?;
        let err = |message: String| ScenarioError::new(path, message);
        let model = if file.model == "saff" {
            ModelSource::BuiltinSaff
        } else {
            ModelSource::Urdf(urdf_path(path, &file.model)?)
        };
        let simulator = match file.simulator.as_str() {
            "exact" => Simulator::Exact,
            "rapier" => Simulator::Rapier,
            other => {
                return Err(err(format!(
                    "simulator = \"{other}\" is not one of \"exact\", \"rapier\""
                )))
            }
        };
        let controller = SaffControllerKind::parse(&file.controller.kind).ok_or_else(|| {
            err(format!(
                "[controller] kind = \"{}\" is not one of \"rcf\", \"absolute-com\", \"absolute-com-foot\"",
                file.controller.kind
            ))
        })?;
        let saff = file.saff.unwrap_or(SaffTable {
            m_trunk: 40.0,
            m_foot: 10.0,
        });
        let optional_positive =
            |key: &str, v: Option<f64>| v.map(|v| positive(path, key, v)).transpose();
        let reference = match (file.reference.z_r, file.reference.sine) {
            (Some(z), None) => Reference::Constant(positive(path, "[reference] z_r", z)?),
            (None, Some(sine)) => {
                positive(path, "[reference] sine.offset", sine.offset)?;
                finite(path, "[reference] sine.amplitude", sine.amplitude)?;
                finite(path, "[reference] sine.frequency", sine.frequency)?;
                Reference::Sine(sine)
            }
            _ => return Err(err("[reference] needs exactly one of z_r or sine".into())),
        };
        let dt = positive(path, "dt", file.dt)?;
        let duration = positive(path, "duration", file.duration)?;
        check_steps(dt, duration).map_err(err)?;
        let (ground, friction) = match file.ground {
            Some(g) => {
                let friction = positive(path, "[ground] friction", g.friction.unwrap_or(0.8))?;
                let ground = match (g.breaks_at, g.drop) {
                    (Some(at), Some(drop)) => {
                        let drop = finite(path, "[ground] drop", drop)?;
                        if drop < 0.0 {
                            return Err(err(format!(
                                "[ground] drop = {drop} must not be negative"
                            )));
                        }
                        let at = finite(path, "[ground] breaks_at", at)?;
                        if !(0.0..duration).contains(&at) {
                            return Err(err(format!(
                                "[ground] breaks_at = {at} must lie in [0, duration = {duration}) s"
                            )));
                        }
                        Some((at, drop))
                    }
                    (None, None) => None,
                    _ => return Err(err("[ground] breaks_at and drop go together".into())),
                };
                (ground, friction)
            }
            None => (None, 0.8),
        };
        let substeps = rapier_substeps(path, simulator == Simulator::Rapier, file.substeps)?;
        Ok(SaffScenario {
            model,
            simulator,
            substeps,
            duration,
            dt,
            m_trunk: positive(path, "[saff] m_trunk", saff.m_trunk)?,
            m_foot: positive(path, "[saff] m_foot", saff.m_foot)?,
            controller,
            stiffness: positive(path, "[controller] stiffness", file.controller.stiffness)?,
            damping: optional_positive("[controller] damping", file.controller.damping)?,
            foot_stiffness: optional_positive(
                "[controller] foot_stiffness",
                file.controller.foot_stiffness,
            )?,
            foot_damping: optional_positive(
                "[controller] foot_damping",
                file.controller.foot_damping,
            )?,
            reference,
            initial_z_r: positive(path, "[initial] z_r", file.initial.map_or(1.0, |i| i.z_r))?,
            ground,
            friction,
        })
    }
}

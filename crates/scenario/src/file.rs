//! Reading a scenario file, whatever its kind: its text, its top-level `kind` key, and the
//! checks every kind shares (positive numbers, the step count, rapier's substeps, TOML errors
//! as one line naming the file and the line).

use saffron_sim::rapier::MassFactorization;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a scenario file cannot be used: its path and what is wrong, naming the key.
#[derive(Debug, Error)]
#[error("{path}: {message}")]
pub struct ScenarioError {
    pub path: PathBuf,
    pub message: String,
}

impl ScenarioError {
    pub(crate) fn new(path: &Path, message: String) -> ScenarioError {
        ScenarioError {
            path: path.into(),
            message,
        }
    }
}

/// The two kinds of scenario, as the `kind` key names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScenarioKind {
    /// `kind = "saff"`: [`crate::SaffScenario`].
    Saff,
    /// `kind = "whole-body"`: [`crate::WholeBodyScenario`].
    WholeBody,
}

impl ScenarioKind {
    /// Every kind, in the order errors list them.
    pub const ALL: [ScenarioKind; 2] = [ScenarioKind::Saff, ScenarioKind::WholeBody];

    /// The value of the `kind` key.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::Saff => "saff",
            ScenarioKind::WholeBody => "whole-body",
        }
    }

    /// The kind a `kind` value names, if any.
    pub fn parse(name: &str) -> Option<ScenarioKind> {
        ScenarioKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// `"saff", "whole-body"`: the accepted values, for error messages.
    fn names() -> String {
        let names: Vec<String> = ScenarioKind::ALL
            .iter()
            .map(|k| format!("\"{}\"", k.name()))
            .collect();
        names.join(", ")
    }
}

/// The top-level `kind` key; each kind's own table checks every other key.
#[derive(Deserialize)]
struct Header {
    kind: Option<String>,
}

/// The text of a scenario file; an error names the file.
pub(crate) fn read(path: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(path)
        .map_err(|e| ScenarioError::new(path, format!("cannot read file: {e}")))
}

/// The kind a scenario text's `kind` key names; an error when it is missing or unknown.
pub(crate) fn scenario_kind(text: &str, path: &Path) -> Result<ScenarioKind, ScenarioError> {
    let header: Header = toml::from_str(text).map_err(|e| toml_error(text, path, &e))?;
    let Some(kind) = header.kind else {
        return Err(ScenarioError::new(
            path,
            format!(
                "kind is missing: a scenario starts with kind = one of {}",
                ScenarioKind::names()
            ),
        ));
    };
    ScenarioKind::parse(&kind).ok_or_else(|| {
        ScenarioError::new(
            path,
            format!("kind = \"{kind}\" is not one of {}", ScenarioKind::names()),
        )
    })
}

/// Parses a scenario text that must be of kind `expected`; another kind is an error naming
/// the `kind` key.
pub(crate) fn expect_kind(
    text: &str,
    path: &Path,
    expected: ScenarioKind,
) -> Result<(), ScenarioError> {
    let kind = scenario_kind(text, path)?;
    if kind == expected {
        Ok(())
    } else {
        Err(ScenarioError::new(
            path,
            format!(
                "kind = \"{}\": this needs a scenario of kind = \"{}\"",
                kind.name(),
                expected.name()
            ),
        ))
    }
}

/// The `model` key naming a URDF file, relative to the scenario file; an error when there is
/// no such file.
pub(crate) fn urdf_path(path: &Path, model: &str) -> Result<PathBuf, ScenarioError> {
    let urdf = path.parent().unwrap_or(Path::new(".")).join(model);
    if urdf.is_file() {
        Ok(urdf)
    } else {
        Err(ScenarioError::new(
            path,
            format!(
                "model = \"{model}\": no such URDF file ({})",
                urdf.display()
            ),
        ))
    }
}

pub(crate) fn positive(path: &Path, key: &str, value: f64) -> Result<f64, ScenarioError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ScenarioError {
            path: path.into(),
            message: format!("{key} = {value} must be a positive number"),
        })
    }
}

pub(crate) fn finite(path: &Path, key: &str, value: f64) -> Result<f64, ScenarioError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ScenarioError {
            path: path.into(),
            message: format!("{key} = {value} must be finite"),
        })
    }
}

/// Most steps a scenario may take (`duration / dt`): beyond it the rows alone outgrow memory.
pub const MAX_STEPS: f64 = 1e8;

/// `dt` no longer than `duration`, and at most [`MAX_STEPS`] steps.
pub(crate) fn check_steps(dt: f64, duration: f64) -> Result<(), String> {
    if dt > duration {
        return Err(format!("dt = {dt} is longer than duration = {duration}"));
    }
    if duration / dt > MAX_STEPS {
        return Err(format!(
            "duration = {duration} over dt = {dt} is {:.3e} steps, more than {MAX_STEPS:e}",
            duration / dt
        ));
    }
    Ok(())
}

/// Largest `substeps` a scenario may ask for: beyond it a step costs more than a millisecond of
/// the biped's dynamics without the contacts getting any stiffer.
pub const MAX_SUBSTEPS: i64 = 64;

/// The `substeps` key: rapier's substeps per step, 1 to [`MAX_SUBSTEPS`]; only with the rapier
/// simulator; default [`saffron_sim::rapier::DEFAULT_SUBSTEPS`].
pub(crate) fn rapier_substeps(
    path: &Path,
    rapier: bool,
    substeps: Option<i64>,
) -> Result<usize, ScenarioError> {
    let error = |message: String| ScenarioError {
        path: path.into(),
        message,
    };
    match substeps {
        None => Ok(saffron_sim::rapier::DEFAULT_SUBSTEPS),
        Some(n) if !rapier => Err(error(format!(
            "substeps = {n}: only the rapier simulator takes substeps"
        ))),
        Some(n) if (1..=MAX_SUBSTEPS).contains(&n) => Ok(n as usize),
        Some(n) => Err(error(format!(
            "substeps = {n} must be an integer from 1 to {MAX_SUBSTEPS}"
        ))),
    }
}

/// The `factorization` key: how rapier factors the multibody's mass matrices, `"dense"` (the
/// default, rapier's LU) or `"tree"` (the tree-sparse elimination).
pub(crate) fn mass_factorization(
    path: &Path,
    factorization: Option<&str>,
) -> Result<MassFactorization, ScenarioError> {
    let Some(name) = factorization else {
        return Ok(MassFactorization::default());
    };
    MassFactorization::from_name(name).ok_or_else(|| ScenarioError {
        path: path.into(),
        message: format!("factorization = \"{name}\" must be \"dense\" or \"tree\""),
    })
}

/// Line number (1-based) of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// A TOML parse error as one line naming the file, the line and its text.
pub(crate) fn toml_error(text: &str, path: &Path, e: &toml::de::Error) -> ScenarioError {
    let line = e.span().map(|s| {
        let n = line_of(text, s.start);
        match text
            .lines()
            .nth(n - 1)
            .map(str::trim)
            .filter(|l| !l.is_empty())
        {
            Some(source) => format!("line {n} `{source}`: "),
            None => format!("line {n}: "),
        }
    });
    ScenarioError {
        path: path.into(),
        message: format!("{}{}", line.unwrap_or_default(), e.message().trim()),
    }
}

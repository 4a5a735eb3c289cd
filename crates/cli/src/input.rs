//! Parsing and checking of command-line input: the root choice, CSV vectors, the model.

use clap::Args;
use nalgebra::DVector;
use saffron_multibody::{load_urdf_with, print_warnings, LoadOptions, Model, Root};
use std::collections::BTreeMap;
use std::path::Path;

/// `fixed`, `free-flyer`, `prismatic-x|y|z`, `revolute-x|y|z`, or `prismatic:X,Y,Z` /
/// `revolute:X,Y,Z` for any axis.
pub fn parse_root(text: &str) -> Result<Root, String> {
    Root::parse(text, "--root")
}

/// Comma-separated numbers; names the flag and the offending entry on error.
pub fn parse_csv(flag: &str, text: &str) -> Result<Vec<f64>, String> {
    text.split(',')
        .enumerate()
        .map(|(i, item)| {
            let item = item.trim();
            let value: f64 = item
                .parse()
                .map_err(|_| format!("{flag}: entry {i} '{item}' is not a number"))?;
            if value.is_finite() {
                Ok(value)
            } else {
                Err(format!("{flag}: entry {i} '{item}' is not finite"))
            }
        })
        .collect()
}

/// How a URDF is loaded: the flags of every command that loads one.
#[derive(Args)]
pub struct LoadArgs {
    /// Refuse inertias that are not physical (principal moments breaking the triangle
    /// inequality, or negative within rounding) instead of loading them as written with a
    /// warning.
    #[arg(long)]
    strict_inertia: bool,
    /// Accepted for older scripts: such inertias load by default.
    #[arg(long, hide = true, conflicts_with = "strict_inertia")]
    allow_unphysical_inertia: bool,
    /// Weld the joints matching NAME, or a pattern where * is any run of characters and ? one
    /// character (repeatable).
    #[arg(long = "lock-joint", value_name = "PATTERN")]
    lock_joints: Vec<String>,
    /// The angle (or displacement) a locked joint is welded at, NAME=VALUE (repeatable; 0 for
    /// locked joints not listed).
    #[arg(
        long = "lock-angle",
        value_name = "NAME=VALUE",
        allow_hyphen_values = true
    )]
    lock_angles: Vec<String>,
}

impl LoadArgs {
    fn options(&self, root: Root) -> Result<LoadOptions, String> {
        Ok(LoadOptions {
            strict_inertia: self.strict_inertia,
            locked_joints: self.lock_joints.clone(),
            locked_angles: parse_lock_angles(&self.lock_angles)?,
            ..LoadOptions::new(root)
        })
    }
}

/// `NAME=VALUE` pairs of `--lock-angle`.
fn parse_lock_angles(items: &[String]) -> Result<BTreeMap<String, f64>, String> {
    items
        .iter()
        .map(|item| {
            let (name, value) = item
                .split_once('=')
                .ok_or_else(|| format!("--lock-angle: '{item}' is not NAME=VALUE"))?;
            let value = parse_csv("--lock-angle", value)?;
            match value.as_slice() {
                [angle] => Ok((name.to_string(), *angle)),
                _ => Err(format!("--lock-angle: '{item}' needs one number")),
            }
        })
        .collect()
}

/// Loads the model; its load warnings go to stderr, one line per kind.
pub fn load_model(path: &Path, root: &str, load: &LoadArgs) -> Result<Model, String> {
    let options = load.options(parse_root(root)?)?;
    let (model, warnings) = load_urdf_with(path, &options).map_err(|e| e.to_string())?;
    print_warnings(&warnings);
    Ok(model)
}

/// A CSV vector given on the command line, or `default` when omitted; checked against the model.
pub fn state_vector(
    flag: &'static str,
    text: Option<&str>,
    default: DVector<f64>,
    check: impl Fn(&'static str, &[f64]) -> Result<(), saffron_multibody::StateError>,
) -> Result<DVector<f64>, String> {
    let value = match text {
        Some(text) => DVector::from_vec(parse_csv(flag, text)?),
        None => default,
    };
    check(flag, value.as_slice()).map_err(|e| e.to_string())?;
    Ok(value)
}

//! Parsing and checking of command-line input: the root choice, CSV vectors, the model.

use nalgebra::{DVector, Vector3};
use saffron_multibody::{load_urdf_with, LoadOptions, Model, Root};
use std::path::Path;

/// `fixed`, `free-flyer`, `prismatic-x|y|z`, `revolute-x|y|z`, or `prismatic:X,Y,Z` /
/// `revolute:X,Y,Z` for any axis.
pub fn parse_root(text: &str) -> Result<Root, String> {
    let axis_of = |spec: &str| -> Result<Vector3<f64>, String> {
        match spec {
            "x" => Ok(Vector3::x()),
            "y" => Ok(Vector3::y()),
            "z" => Ok(Vector3::z()),
            _ => {
                let values = parse_csv("--root axis", spec)?;
                match values.as_slice() {
                    [x, y, z] => Ok(Vector3::new(*x, *y, *z)),
                    _ => Err(format!("--root: axis '{spec}' needs three numbers")),
                }
            }
        }
    };
    match text {
        "fixed" => Ok(Root::Fixed),
        "free-flyer" => Ok(Root::FreeFlyer),
        _ => {
            if let Some(axis) = text
                .strip_prefix("prismatic-")
                .or_else(|| text.strip_prefix("prismatic:"))
            {
                Ok(Root::Prismatic(axis_of(axis)?))
            } else if let Some(axis) = text
                .strip_prefix("revolute-")
                .or_else(|| text.strip_prefix("revolute:"))
            {
                Ok(Root::Revolute(axis_of(axis)?))
            } else {
                Err(format!(
                    "--root: '{text}' is not one of fixed, free-flyer, prismatic-x|y|z, revolute-x|y|z, prismatic:X,Y,Z, revolute:X,Y,Z"
                ))
            }
        }
    }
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

pub fn load_model(
    path: &Path,
    root: &str,
    allow_unphysical_inertia: bool,
) -> Result<Model, String> {
    let root = parse_root(root)?;
    load_urdf_with(
        path,
        LoadOptions {
            root,
            allow_unphysical_inertia,
        },
    )
    .map_err(|e| e.to_string())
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

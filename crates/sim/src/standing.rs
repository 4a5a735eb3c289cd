//! A rapier simulation of a robot standing on its soles, for a user's own control loop: the
//! same sole boxes, ground and options as a whole-body scenario builds, from a model and the
//! names of its feet instead of a scenario file.

use crate::rapier::{ContactShape, GroundSpec, RapierError, RapierOptions, RapierSim};
use crate::whole_body_run::place_soles_on_ground;
use nalgebra::{DVector, Vector3};
use saffron_multibody::Model;

/// Thickness of the sole boxes (their bottom face is the foot frame), as in scenarios.
pub const SOLE_THICKNESS: f64 = 0.02;

/// What a standing simulation needs besides the model.
#[derive(Clone, Debug, PartialEq)]
pub struct StandingOptions {
    /// Contact frames of the feet; each carries a sole box whose bottom face is the frame.
    pub feet: Vec<String>,
    /// Sole `(length, width)`, m, along the foot frame's x and y axes.
    pub sole: (f64, f64),
    /// Step, s.
    pub dt: f64,
    /// Coulomb friction of the ground and the soles.
    pub friction: f64,
    /// Rapier substeps per step.
    pub substeps: usize,
    /// `(breaks_at, drop)`: the ground breaks away at `breaks_at` s onto a lower ground
    /// `drop` m below; `None`: it never breaks.
    pub ground: Option<(f64, f64)>,
    /// Other shapes that can touch the ground (e.g. a URDF's collision shapes).
    pub extra_shapes: Vec<ContactShape>,
}

impl StandingOptions {
    /// 1 ms steps, 4 substeps, friction 0.8, an unbreakable ground, the soles only.
    pub fn new(feet: &[&str], sole: (f64, f64)) -> StandingOptions {
        StandingOptions {
            feet: feet.iter().map(|f| f.to_string()).collect(),
            sole,
            dt: 1e-3,
            friction: 0.8,
            substeps: 4,
            ground: None,
            extra_shapes: Vec::new(),
        }
    }
}

/// Index of the frame named `name`, or an error naming it.
fn frame(model: &Model, name: &str) -> Result<usize, RapierError> {
    model
        .frame_id(name)
        .ok_or_else(|| RapierError::BadContactShape {
            index: 0,
            why: format!("{}: no frame named '{name}'", model.name),
        })
}

/// Sole boxes `length × width × SOLE_THICKNESS` on the bodies of the frames `feet`, their
/// bottom face on the frame, their axes the frame's.
pub fn sole_shapes(
    model: &Model,
    feet: &[String],
    sole: (f64, f64),
) -> Result<Vec<ContactShape>, RapierError> {
    let mut shapes = Vec::new();
    for name in feet {
        let frame = &model.frames[frame(model, name)?];
        let Some(body) = frame.body else { continue };
        let centre = frame.placement.rotation * Vector3::new(0.0, 0.0, SOLE_THICKNESS / 2.0)
            + frame.placement.translation;
        let half = Vector3::new(sole.0 / 2.0, sole.1 / 2.0, SOLE_THICKNESS / 2.0);
        let mut shape = ContactShape::aligned_box(body, centre, half);
        shape.placement.rotation = frame.placement.rotation;
        shapes.push(shape);
    }
    Ok(shapes)
}

/// `q` turned and lowered so that the frame `stance` is level and the lowest body frame
/// stands on z = 0 (how scenarios place a robot on the ground).
pub fn stand_on_ground(
    model: &Model,
    q: &[f64],
    stance: &str,
) -> Result<DVector<f64>, RapierError> {
    let stance = frame(model, stance)?;
    let mut q = DVector::from_column_slice(q);
    place_soles_on_ground(model, &mut q, stance);
    Ok(q)
}

/// The rapier simulation of `model` on its soles, at the state `(q, v)`.
pub fn standing_simulator(
    model: &Model,
    options: &StandingOptions,
    q: &[f64],
    v: &[f64],
) -> Result<RapierSim, RapierError> {
    let mut contact_shapes = sole_shapes(model, &options.feet, options.sole)?;
    contact_shapes.extend(options.extra_shapes.iter().cloned());
    let rapier = RapierOptions {
        dt: options.dt,
        friction: options.friction,
        ground: Some(GroundSpec {
            breaks_at: options.ground.map(|g| g.0),
            drop: options.ground.map_or(0.0, |g| g.1),
        }),
        contact_shapes,
        substeps: options.substeps,
        ..RapierOptions::default()
    };
    let mut sim = RapierSim::new(model, &rapier)?;
    sim.set_state(q, v)?;
    Ok(sim)
}

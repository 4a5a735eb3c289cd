//! A rapier simulation of a robot standing on its soles, for a user's own control loop: the
//! same sole boxes, ground and options as a whole-body scenario builds, from a model and the
//! names of its feet instead of a scenario file.

use crate::rapier::{
    ContactShape, GroundSpec, MassFactorization, RapierError, RapierOptions, RapierSim,
};
use nalgebra::{DVector, Matrix3, UnitQuaternion, Vector3};
use saffron_multibody::configuration::free_flyer_rotation;
use saffron_multibody::{self as mb, Data, Model};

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
    /// How rapier factors the multibody's mass matrices.
    pub factorization: MassFactorization,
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
            factorization: MassFactorization::Dense,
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

/// Sole boxes `length × width × SOLE_THICKNESS` on the bodies of the frames named `feet`,
/// their bottom face on the frame, their axes the frame's; an error names a missing frame.
pub fn sole_shapes(
    model: &Model,
    feet: &[String],
    sole: (f64, f64),
) -> Result<Vec<ContactShape>, RapierError> {
    let frames = feet
        .iter()
        .map(|name| frame(model, name))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(sole_boxes(model, &frames, sole))
}

/// [`sole_shapes`] on the frames of indices `feet`, in their order; a frame fixed to the world
/// gets no box.
pub fn sole_boxes(model: &Model, feet: &[usize], sole: (f64, f64)) -> Vec<ContactShape> {
    let mut shapes = Vec::new();
    for &f in feet {
        let frame = &model.frames()[f];
        let Some(body) = frame.body else { continue };
        let centre = frame.placement.rotation * Vector3::new(0.0, 0.0, SOLE_THICKNESS / 2.0)
            + frame.placement.translation;
        let half = Vector3::new(sole.0 / 2.0, sole.1 / 2.0, SOLE_THICKNESS / 2.0);
        let mut shape = ContactShape::aligned_box(body, centre, half);
        shape.placement.rotation = frame.placement.rotation;
        shapes.push(shape);
    }
    shapes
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

/// Height of the lowest frame of a body at `q`.
pub fn lowest_frame_height(model: &Model, q: &DVector<f64>) -> f64 {
    let mut data = Data::new(model);
    mb::forward_kinematics_positions(model, &mut data, q.as_slice());
    mb::update_frame_placements(model, &mut data);
    model
        .frames()
        .iter()
        .enumerate()
        .filter(|(_, f)| f.body.is_some())
        .map(|(i, _)| data.o_m_f[i].translation.z)
        .fold(f64::INFINITY, f64::min)
}

/// Rotates the free-flyer base of `q` so that the frame `stance` is level (world-aligned) and
/// lowers it so that the lowest of the stance frame and the body frames is at z = 0.
pub fn place_soles_on_ground(model: &Model, q: &mut DVector<f64>, stance: usize) {
    let mut data = Data::new(model);
    mb::forward_kinematics_positions(model, &mut data, q.as_slice());
    mb::update_frame_placements(model, &mut data);
    let foot: Matrix3<f64> = data.o_m_f[stance].rotation;
    let correction = UnitQuaternion::from_matrix(&foot.transpose());
    let base = correction * free_flyer_rotation(q.as_slice());
    let p = correction * Vector3::new(q[0], q[1], q[2]);
    q[0] = p.x;
    q[1] = p.y;
    q[2] = p.z;
    q[3] = base.i;
    q[4] = base.j;
    q[5] = base.k;
    q[6] = base.w;
    let lowest = lowest_frame_height(model, q);
    mb::forward_kinematics_positions(model, &mut data, q.as_slice());
    mb::update_frame_placements(model, &mut data);
    let stance_z = data.o_m_f[stance].translation.z;
    q[2] -= stance_z.min(lowest);
}

/// Rapier's options for `contact_shapes` on a ground that breaks away at `ground =
/// (breaks_at, drop)` onto a lower ground `drop` m below (`None`: never), with step `dt`,
/// Coulomb `friction`, `substeps` per step and the mass matrices' `factorization`; everything
/// else rapier's default.
pub fn ground_options(
    dt: f64,
    friction: f64,
    substeps: usize,
    factorization: MassFactorization,
    ground: Option<(f64, f64)>,
    contact_shapes: Vec<ContactShape>,
) -> RapierOptions {
    RapierOptions {
        dt,
        friction,
        ground: Some(GroundSpec {
            breaks_at: ground.map(|g| g.0),
            drop: ground.map_or(0.0, |g| g.1),
        }),
        contact_shapes,
        substeps,
        factorization,
        ..RapierOptions::default()
    }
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
    let rapier = ground_options(
        options.dt,
        options.friction,
        options.substeps,
        options.factorization,
        options.ground,
        contact_shapes,
    );
    let mut sim = RapierSim::new(model, &rapier)?;
    sim.set_state(q, v)?;
    Ok(sim)
}

//! Recording a whole-body run: the scenario's robot drawn with its URDF visuals, the poses of
//! its bodies computed by forward kinematics at each displayed frame.

use crate::recording::{
    pack_poses, pose, round, Body, BodyShape, Configuration, FrameRate, Geometry, GroundInfo,
    Recording, Series, FORMAT, VERSION,
};
use nalgebra::{DVector, Vector3};
use rapier3d_f64::parry::transformation::try_convex_hull;
use saffron_multibody::{self as mb, Data, JointKind, Model};
use saffron_scenario::run_error::RunError;
use saffron_scenario::whole_body_run::{
    run_whole_body_observed, setup, RunObserver, Setup, StepView, Unobserved, WholeBodyRow,
    WholeBodyRun,
};
use saffron_scenario::whole_body_scenario::WholeBodyScenario;
use saffron_sim::rapier::{visual_shapes_from_urdf, LinkShapeOptions, Shape};

/// The state and the ground's forces at one displayed frame.
struct Frame {
    t: f64,
    q: DVector<f64>,
    /// `(body, force)` of every body the ground pushes.
    forces: Vec<(usize, Vector3<f64>)>,
}

/// Runs a whole-body scenario ([`saffron_scenario::whole_body_run::run_whole_body`]) and records it
/// at `fps` frames per second. `title` names the run in the replay.
///
/// Contact forces are drawn at the sole centre of a foot and below the origin of any other body
/// (at the height of the ground under it): the simulator reports each body's total ground force,
/// not its point of application.
///
/// # Errors
/// As `run_whole_body`: the model or the setup failed before the first step. A run that stops
/// early is recorded up to there, with its error.
pub fn record_whole_body(
    scenario: &WholeBodyScenario,
    title: &str,
    fps: f64,
) -> Result<(WholeBodyRun, Recording), RunError> {
    record_whole_body_observed(scenario, title, fps, &mut Unobserved)
}

/// [`record_whole_body`], showing the run to `observer` as well (e.g. to stream its rows or to
/// stop it on a signal; a stopped run is recorded up to there).
pub fn record_whole_body_observed(
    scenario: &WholeBodyScenario,
    title: &str,
    fps: f64,
    observer: &mut impl RunObserver,
) -> Result<(WholeBodyRun, Recording), RunError> {
    let setup = setup(scenario)?;
    let mut recorder = Recorder {
        stride: FrameRate::new(scenario.dt, fps).stride,
        frames: Vec::new(),
        last: None,
        step: 0,
        observer,
    };
    let run = run_whole_body_observed(scenario, &setup, &mut recorder)?;
    let (stride, mut frames) = (recorder.stride, recorder.frames);
    frames.extend(recorder.last);
    let recording = recording(scenario, &setup, &run, &frames, stride, title)?;
    Ok((run, recording))
}

/// Keeps every `stride`-th state as a displayed frame, and the last one, while passing the run
/// on to `observer`.
struct Recorder<'a, O> {
    stride: usize,
    frames: Vec<Frame>,
    last: Option<Frame>,
    step: usize,
    observer: &'a mut O,
}

impl<O: RunObserver> RunObserver for Recorder<'_, O> {
    fn state(&mut self, view: &StepView) {
        let frame = Frame {
            t: view.t,
            q: view.q.clone(),
            forces: view
                .contacts
                .iter()
                .filter(|c| c.in_contact && c.normal_force.norm() > 0.0)
                .map(|c| (c.body, c.normal_force))
                .collect(),
        };
        if self.step % self.stride == 0 {
            self.frames.push(frame);
            self.last = None;
        } else {
            self.last = Some(frame);
        }
        self.step += 1;
        self.observer.state(view);
    }

    fn row(&mut self, row: &WholeBodyRow) -> Result<(), String> {
        self.observer.row(row)
    }

    fn stop(&self) -> bool {
        self.observer.stop()
    }
}

fn recording(
    scenario: &WholeBodyScenario,
    setup: &Setup,
    run: &WholeBodyRun,
    frames: &[Frame],
    stride: usize,
    title: &str,
) -> Result<Recording, RunError> {
    let model = &setup.model;
    let options = LinkShapeOptions {
        package_path: scenario.package_path.clone(),
        ..LinkShapeOptions::default()
    };
    let visuals = visual_shapes_from_urdf(&scenario.model, model, &options)?;
    if let Some(first) = visuals.skipped_meshes.first() {
        eprintln!(
            "warning: {}: {} visual mesh(es) not drawn (their links show their collision shapes); first: link '{}': {}",
            scenario.model.display(),
            visuals.skipped_meshes.len(),
            first.link,
            first.why
        );
    }
    let mut bodies: Vec<(usize, Body)> = Vec::new();
    for visual in &visuals.shapes {
        let Some(b) = visual.shape.body else { continue };
        let Some(geometry) = geometry(&visual.shape.shape) else {
            continue;
        };
        let shape = BodyShape {
            pose: pose(
                &visual.shape.placement.rotation,
                &visual.shape.placement.translation,
            ),
            geometry,
            rgba: visual.rgba,
        };
        match bodies.iter_mut().find(|(body, _)| *body == b) {
            Some((_, body)) => body.shapes.push(shape),
            None => bodies.push((
                b,
                Body {
                    name: body_name(model, b),
                    shapes: vec![shape],
                },
            )),
        }
    }
    bodies.sort_by_key(|(b, _)| *b);
    let mut data = Data::new(model);
    let mut poses = Vec::new();
    let mut com = Vec::new();
    let mut contacts = Vec::new();
    let ground_under = |t: f64| match scenario.ground {
        Some((at, drop)) if t >= at => -drop,
        _ => 0.0,
    };
    for frame in frames {
        let c = mb::center_of_mass(model, &mut data, frame.q.as_slice());
        mb::update_frame_placements(model, &mut data);
        for (b, _) in &bodies {
            let placement = &data.o_m_i[*b];
            poses.push(pose(&placement.rotation, &placement.translation));
        }
        com.push(c.map(|x| round(x, 1e-4)).into());
        let arrows = frame.forces.iter().map(|(body, force)| {
            let sole = setup
                .feet
                .iter()
                .find(|&&f| model.frames()[f].body == Some(*body));
            let mut point = match sole {
                Some(&f) => data.o_m_f[f].translation,
                None => data.o_m_i[*body].translation,
            };
            point.z = ground_under(frame.t);
            let mut arrow = [point.x, point.y, point.z, force.x, force.y, force.z];
            for (k, x) in arrow.iter_mut().enumerate() {
                *x = round(*x, if k < 3 { 1e-4 } else { 0.1 });
            }
            arrow
        });
        contacts.push(arrows.collect());
    }
    // Each frame's plotted value is the largest over the steps since the previous frame, so
    // that peaks between frames (the impact) are kept.
    let window = |i: usize, of: &dyn Fn(usize) -> f64| {
        let first = i.saturating_sub(stride - 1);
        (first..=i).map(of).fold(0.0, f64::max)
    };
    let steps: Vec<usize> = frames
        .iter()
        .map(|f| (f.t / scenario.dt).round() as usize)
        .collect();
    let row = |i: usize| run.rows.get(i.min(run.rows.len().saturating_sub(1)));
    let rel_error: Vec<f64> = steps
        .iter()
        .map(|&i| {
            round(
                window(i, &|k| row(k).map_or(0.0, |r| r.rel_error)) * 1e3,
                0.01,
            )
        })
        .collect();
    let tilt: Vec<f64> = steps
        .iter()
        .map(|&i| {
            let tilt = |k| row(k).map_or(0.0, |r| r.base_roll.hypot(r.base_pitch).to_degrees());
            round(window(i, &tilt), 0.01)
        })
        .collect();
    let (poses, position_unit) = pack_poses(&poses);
    Ok(Recording {
        format: FORMAT.into(),
        version: VERSION,
        title: title.into(),
        times: frames.iter().map(|f| round(f.t, 1e-6)).collect(),
        bodies: bodies.into_iter().map(|(_, body)| body).collect(),
        scenery: Vec::new(),
        poses,
        position_unit,
        com,
        contacts,
        ground: GroundInfo {
            breaks_at: scenario.ground.map(|g| g.0),
            drop: scenario.ground.map_or(0.0, |g| g.1),
        },
        landing: run.landing,
        plots: vec![
            Series {
                name: "CoM-to-foot error".into(),
                unit: "mm".into(),
                values: rel_error,
            },
            Series {
                name: "trunk tilt".into(),
                unit: "°".into(),
                values: tilt,
            },
        ],
        weight: model.total_mass() * -model.gravity.z,
        configuration: Some(Configuration {
            names: configuration_names(model),
            q: frames
                .iter()
                .map(|f| f.q.iter().map(|&x| round(x, 1e-6)).collect())
                .collect(),
        }),
        error: run.error.clone(),
    })
}

/// The geometry a replay draws for a shape; convex hulls become triangle meshes.
pub(crate) fn geometry(shape: &Shape) -> Option<Geometry> {
    Some(match shape {
        Shape::Box { half_extents } => Geometry::Box {
            size: (half_extents * 2.0).into(),
        },
        &Shape::Sphere { radius } => Geometry::Sphere { radius },
        &Shape::Cylinder {
            radius,
            half_height,
        } => Geometry::Cylinder {
            radius,
            length: 2.0 * half_height,
        },
        &Shape::Capsule {
            radius,
            half_height,
        } => Geometry::Capsule {
            radius,
            length: 2.0 * half_height,
        },
        Shape::ConvexHull { points } => {
            let glam: Vec<_> = points
                .iter()
                .map(|p| rapier3d_f64::math::Vector::new(p.x, p.y, p.z))
                .collect();
            let (vertices, triangles) = try_convex_hull(&glam).ok()?;
            Geometry::Mesh {
                vertices: vertices
                    .iter()
                    .flat_map(|v| [v.x, v.y, v.z])
                    .map(|x| round(x, 1e-4))
                    .collect(),
                triangles: triangles.into_iter().flatten().collect(),
            }
        }
    })
}

/// The name of body `b`: its first frame's (the URDF link it starts with).
fn body_name(model: &Model, b: usize) -> String {
    model
        .frames()
        .iter()
        .find(|f| f.body == Some(b))
        .map_or_else(|| model.joints()[b].name.clone(), |f| f.name.clone())
}

/// The name of every entry of `q`: `root_joint.x … root_joint.qw` for a free-flyer, then the
/// joint names (a joint with several entries gets `.0`, `.1`, …).
fn configuration_names(model: &Model) -> Vec<String> {
    let mut names = vec![String::new(); model.nq()];
    for joint in model.joints() {
        let nq = joint.nq();
        for k in 0..nq {
            names[joint.idx_q + k] = match (nq, &joint.kind) {
                (1, _) => joint.name.clone(),
                (7, JointKind::FreeFlyer) => {
                    format!(
                        "{}.{}",
                        joint.name,
                        ["x", "y", "z", "qx", "qy", "qz", "qw"][k]
                    )
                }
                _ => format!("{}.{k}", joint.name),
            };
        }
    }
    names
}

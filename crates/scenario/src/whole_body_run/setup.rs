//! A whole-body scenario's setup: its model with the contact frames, its initial state (soles
//! level on the ground, the perturbation applied), its rapier contact shapes, and its
//! controllers built at the nominal state.

use crate::loop_controller::{ControllerKind, LoopController};
use crate::run_error::{ControllerError, RunError, ScenarioModelError};
use crate::whole_body_scenario::WholeBodyScenario;
use nalgebra::{DVector, Matrix3, UnitQuaternion, Vector3};
use saffron_control::task_force::ControlError;
use saffron_control::whole_body::{WholeBodyConfig, WholeBodyController, WholeBodyKind};
use saffron_multibody::{
    self as mb, load_urdf_with, print_warnings, Data, LoadOptions, Model, Root,
};
use saffron_sim::rapier::{
    link_shapes_from_urdf, ContactShape, LinkShapeOptions, RapierError, RapierSim,
};
use saffron_sim::standing::{
    ground_options, lowest_frame_height, place_soles_on_ground, sole_boxes,
};
use std::collections::BTreeMap;

/// The model, its initial state (soles level on z = 0, perturbations applied) and the rapier
/// contact shapes of a scenario.
pub struct Setup {
    pub model: Model,
    /// The contact frames' names (the feet, or their sole centres with `sole_offset`).
    pub contact_frames: Vec<String>,
    /// The unperturbed initial configuration: the controller's references come from it.
    pub q_nominal: DVector<f64>,
    /// The perturbed initial state the simulation starts from.
    pub q: DVector<f64>,
    pub v: DVector<f64>,
    pub shapes: Vec<ContactShape>,
    pub feet: Vec<usize>,
}

/// Adds the angles of a `[table]` (joint name → rad) to `q`.
fn add_joint_angles(
    model: &Model,
    q: &mut DVector<f64>,
    (table, angles): (&str, &BTreeMap<String, f64>),
) -> Result<(), RunError> {
    for (joint, angle) in angles {
        let j = joint_index(model, joint)
            .filter(|&j| model.joints()[j].nq() == 1)
            .ok_or_else(|| ScenarioModelError::NoSuchJoint {
                model: model.name.clone(),
                table: table.to_string(),
                joint: joint.clone(),
            })?;
        q[model.joints()[j].idx_q] += angle;
    }
    Ok(())
}

impl Setup {
    /// The scenario's rapier simulation (step, substeps, factorization, ground, friction, contact
    /// shapes),
    /// at the initial state.
    pub fn simulator(&self, scenario: &WholeBodyScenario) -> Result<RapierSim, RapierError> {
        let options = ground_options(
            scenario.dt,
            scenario.friction,
            scenario.substeps,
            scenario.factorization,
            scenario.ground,
            self.shapes.clone(),
        );
        let mut sim = RapierSim::new(&self.model, &options)?;
        sim.set_state(self.q.as_slice(), self.v.as_slice())?;
        Ok(sim)
    }

    /// The whole-body controller's configuration: the scenario's, on these contact frames.
    pub fn controller_config(&self, scenario: &WholeBodyScenario) -> WholeBodyConfig {
        WholeBodyConfig {
            feet: self.contact_frames.clone(),
            ..scenario.controller_config()
        }
    }

    /// The scenario's task-force controller of kind `kind`, built at the unperturbed state at
    /// rest (its references and gain caps come from there). Absolute references then follow
    /// the stance foot's horizontal displacement in the perturbed initial state (not its lift:
    /// the ground is where it was). Leaves `data` at the nominal state.
    pub fn controller(
        &self,
        scenario: &WholeBodyScenario,
        kind: WholeBodyKind,
        data: &mut Data,
    ) -> Result<WholeBodyController, RunError> {
        let config = self.controller_config(scenario);
        let rest = DVector::zeros(self.model.nv());
        let q = self.q_nominal.as_slice();
        let mut controller =
            WholeBodyController::new(&self.model, data, &config, kind, q, rest.as_slice())
                .map_err(|e| controller_error(scenario, e))?;
        controller.shift_absolute_references(self.stance_displacement(data));
        Ok(controller)
    }

    /// The scenario's loop controller of kind `kind`, built as [`Self::controller`] builds
    /// its task-force controllers.
    pub fn loop_controller(
        &self,
        scenario: &WholeBodyScenario,
        kind: ControllerKind,
        data: &mut Data,
    ) -> Result<LoopController, RunError> {
        let config = self.controller_config(scenario);
        let q = self.q_nominal.as_slice();
        let mut controller = LoopController::new(
            &self.model,
            data,
            &config,
            kind,
            q,
            scenario.detection_delay,
        )
        .map_err(|e| controller_error(scenario, e))?;
        let delta = self.stance_displacement(data);
        controller.shift_absolute_references(&self.model, data, self.q.as_slice(), delta);
        Ok(controller)
    }

    /// Horizontal displacement of the stance foot from the nominal to the perturbed initial
    /// state; `data` is left at the nominal state's frame placements.
    fn stance_displacement(&self, data: &mut Data) -> Vector3<f64> {
        let (model, stance) = (&self.model, self.feet[0]);
        mb::forward_kinematics_positions(model, data, self.q_nominal.as_slice());
        mb::update_frame_placements(model, data);
        let nominal_stance = data.o_m_f[stance].translation;
        let mut perturbed = Data::new(model);
        mb::forward_kinematics_positions(model, &mut perturbed, self.q.as_slice());
        mb::update_frame_placements(model, &mut perturbed);
        let mut displacement = perturbed.o_m_f[stance].translation - nominal_stance;
        displacement.z = 0.0;
        displacement
    }
}

/// A controller that cannot be built; a sampled loop unstable at every gain cap names the
/// period, the scenario key to change.
fn controller_error(scenario: &WholeBodyScenario, e: ControlError) -> RunError {
    match e {
        ControlError::UnstableSampledLoop { .. } => ControllerError::PeriodTooLong {
            dt: scenario.dt,
            source: e,
        }
        .into(),
        e => ControllerError::from(e).into(),
    }
}

fn joint_index(model: &Model, name: &str) -> Option<usize> {
    model
        .joint_id(name)
        .or_else(|| model.joint_id(&format!("{name}_joint")))
}

/// The scenario's [`Setup`]: its URDF loaded on a free-flyer (locked joints welded, load
/// warnings printed on stderr), its feet checked, its nominal posture placed with the stance
/// sole level on the ground, the perturbation applied, and the contact shapes (the URDF's
/// collision shapes but the feet's, then a sole box on each foot).
pub fn setup(scenario: &WholeBodyScenario) -> Result<Setup, RunError> {
    let path = &scenario.model;
    let options = LoadOptions {
        locked_joints: scenario.locked_joints.clone(),
        locked_angles: scenario.locked_angles.clone(),
        ..LoadOptions::new(Root::FreeFlyer)
    };
    let (mut model, warnings) = load_urdf_with(path, &options).map_err(ScenarioModelError::from)?;
    print_warnings(&warnings);
    let named_feet: Vec<usize> = scenario
        .feet
        .iter()
        .map(|f| {
            model
                .frame_id(f)
                .ok_or_else(|| ScenarioModelError::NoSuchFoot {
                    urdf: path.clone(),
                    foot: f.clone(),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    check_feet(&model, scenario, &named_feet).map_err(|why| ScenarioModelError::BadFeet {
        urdf: path.clone(),
        why,
    })?;
    // The contact frames: the feet themselves, or sole centres at the offset below them.
    let offset = Vector3::from(scenario.sole_offset);
    let (feet, contact_frames): (Vec<usize>, Vec<String>) = if offset == Vector3::zeros() {
        (named_feet, scenario.feet.clone())
    } else {
        let placement = saffron_multibody::spatial::Se3::new(Matrix3::identity(), offset);
        named_feet
            .iter()
            .zip(&scenario.feet)
            .map(|(&f, name)| {
                let sole = format!("{name}_sole_centre");
                (model.add_frame(&sole, f, &placement), sole)
            })
            .unzip()
    };
    let mut nominal = model.neutral();
    let posture = ("robot.initial_posture", &scenario.initial_posture);
    add_joint_angles(&model, &mut nominal, posture)?;
    place_soles_on_ground(&model, &mut nominal, feet[0]);
    let mut q = nominal.clone();
    let offsets = (
        "perturbation.joint_offsets",
        &scenario.perturbation.joint_offsets,
    );
    add_joint_angles(&model, &mut q, offsets)?;
    // Perturbed joints must not start inside the ground.
    q[2] -= lowest_frame_height(&model, &q).min(0.0);
    for axis in 0..3 {
        q[axis] += scenario.perturbation.base_offset[axis];
    }
    let mut v = DVector::zeros(model.nv());
    // The free-flyer's linear velocity is in the base frame.
    let rotation = base_rotation(&q);
    let push = rotation.inverse() * Vector3::from(scenario.perturbation.base_velocity);
    v.fixed_rows_mut::<3>(0).copy_from(&push);
    let shape_options = LinkShapeOptions {
        package_path: scenario.package_path.clone(),
        ..LinkShapeOptions::default()
    };
    let link_shapes = link_shapes_from_urdf(path, &model, &shape_options)?;
    if let Some(summary) = link_shapes.skipped_meshes_summary() {
        eprintln!("warning: {}: {summary}", path.display());
    }
    let urdf_shapes = link_shapes.shapes;
    let foot_bodies: Vec<Option<usize>> = feet.iter().map(|&f| model.frames()[f].body).collect();
    let mut shapes: Vec<ContactShape> = urdf_shapes
        .into_iter()
        .filter(|s| !foot_bodies.contains(&s.body))
        .collect();
    shapes.extend(sole_boxes(
        &model,
        &feet,
        (scenario.sole.length, scenario.sole.width),
    ));
    Ok(Setup {
        model,
        contact_frames,
        q_nominal: nominal,
        q,
        v,
        shapes,
        feet,
    })
}

/// Refuses feet that cannot be distinct contacts: a frame named twice, two feet on one body, a
/// foot on the trunk's body or on no moving body at all.
fn check_feet(model: &Model, scenario: &WholeBodyScenario, feet: &[usize]) -> Result<(), String> {
    let names = &scenario.feet;
    let body_name = |body: usize| model.joints()[body].name.clone();
    let trunk = match &scenario.trunk {
        Some(name) => model.frame_id(name).and_then(|f| model.frames()[f].body),
        None => Some(0),
    };
    for (i, &frame) in feet.iter().enumerate() {
        if names[..i].contains(&names[i]) {
            return Err(format!("[robot] feet: '{}' is named twice", names[i]));
        }
        let Some(body) = model.frames()[frame].body else {
            return Err(format!(
                "[robot] feet: '{}' is fixed to the world, not on a moving body",
                names[i]
            ));
        };
        if let Some(j) = (0..i).find(|&j| model.frames()[feet[j]].body == Some(body)) {
            return Err(format!(
                "[robot] feet: '{}' and '{}' are on the same body (after joint '{}'): one contact",
                names[j],
                names[i],
                body_name(body)
            ));
        }
        if trunk == Some(body) {
            let trunk_name = scenario.trunk.as_deref().unwrap_or("the root link");
            return Err(format!(
                "[robot] feet: '{}' is on the trunk's body ({trunk_name}); a foot must move relative to the trunk",
                names[i]
            ));
        }
    }
    Ok(())
}

/// The free-flyer base's orientation in `q = [x, y, z, qx, qy, qz, qw, …]`.
pub fn base_rotation(q: &DVector<f64>) -> UnitQuaternion<f64> {
    saffron_multibody::configuration::free_flyer_rotation(q.as_slice())
}

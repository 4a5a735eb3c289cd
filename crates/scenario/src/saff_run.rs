//! Running a SAFF scenario: the chosen controller of the paper in the loop of the exact
//! simulator or of rapier, one row per step from t = 0.

use crate::run_error::{ControllerError, RunError, ScenarioModelError};
use crate::saff_scenario::{ModelSource, Reference, SaffScenario, Simulator};
use nalgebra::Vector3;
use saffron_control::saff::{SaffController, SaffControllerKind, SaffGains};
use saffron_control::sampled_loop::{self, Plant};
use saffron_multibody::{load_urdf, load_urdf_str, Data, LoadOptions, Model, ModelError, Root};
use saffron_sim::rapier::{ContactShape, GroundSpec, RapierOptions, RapierSim};
use saffron_sim::saff::{ExactSaffSim, Ground, SaffParams, SaffState, StepRecord};
use std::cell::RefCell;
use std::io::Write;
use std::path::Path;

/// The CSV header of a SAFF run.
pub const CSV_HEADER: &str =
    "t,z_trunk,z_foot,z_com,z_r,z_r_ref,vz_trunk,vz_foot,tau,w_foot,contact,lyapunov";

/// One row of the CSV: the state at time `t`, what the controller commands there, the contact
/// force and the controller's own task Lyapunov function (eq. 14).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SaffRow {
    pub t: f64,
    pub z_trunk: f64,
    pub z_foot: f64,
    pub z_com: f64,
    /// Relative coordinate `z_R = z_com − z_foot` (CoM height above the foot, eq. 27).
    pub z_r: f64,
    pub z_r_ref: f64,
    pub vz_trunk: f64,
    pub vz_foot: f64,
    pub tau: f64,
    pub w_foot: f64,
    pub contact: bool,
    pub lyapunov: f64,
}

/// The rows of a run and its contact events.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SaffRun {
    pub rows: Vec<SaffRow>,
    pub break_time: Option<f64>,
    pub landings: Vec<f64>,
    pub lift_offs: Vec<f64>,
    /// Set when the simulation stopped early; `rows` hold everything up to then.
    pub error: Option<String>,
    /// The caller's `stop` ended the run ([`run_saff_observed`]); `rows` hold everything up
    /// to then.
    pub interrupted: bool,
}

impl SaffRun {
    pub fn write_csv(&self, out: &mut impl Write) -> std::io::Result<()> {
        writeln!(out, "{CSV_HEADER}")?;
        self.rows.iter().try_for_each(|r| r.write_csv(out))
    }
}

impl SaffRow {
    /// The row as one CSV line under [`CSV_HEADER`].
    pub fn write_csv(&self, out: &mut impl Write) -> std::io::Result<()> {
        let r = self;
        writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            r.t,
            r.z_trunk,
            r.z_foot,
            r.z_com,
            r.z_r,
            r.z_r_ref,
            r.vz_trunk,
            r.vz_foot,
            r.tau,
            r.w_foot,
            u8::from(r.contact),
            r.lyapunov
        )
    }
}

/// `models/saff.urdf`: the SAFF model (a 40 kg trunk on a vertical prismatic joint on the
/// world, a 10 kg foot on a vertical prismatic joint on the trunk, both point masses).
pub const SAFF_URDF: &str = include_str!("../../../models/saff.urdf");

/// The built-in SAFF model: [`SAFF_URDF`] with the trunk's and the foot's masses replaced.
/// Both are point masses at their joint frames, so the mass is the only inertial term to
/// change.
pub fn builtin_saff_model(m_trunk: f64, m_foot: f64) -> Result<Model, ModelError> {
    let options = LoadOptions::new(Root::Fixed);
    let mut model = load_urdf_str(SAFF_URDF, Path::new("<built-in saff>"), options)?;
    // Bodies in joint order: the trunk (on `trunk_z`), then the foot (on `foot_z`).
    model.inertias_mut()[0].mass = m_trunk;
    model.inertias_mut()[1].mass = m_foot;
    Ok(model)
}

/// The SAFF model of a scenario and its two masses (read back from the model for a URDF).
pub fn scenario_model(scenario: &SaffScenario) -> Result<(Model, SaffParams), RunError> {
    let model = match &scenario.model {
        ModelSource::BuiltinSaff => builtin_saff_model(scenario.m_trunk, scenario.m_foot),
        ModelSource::Urdf(path) => load_urdf(path, Root::Fixed),
    }
    .map_err(ScenarioModelError::from)?;
    let vertical_prismatic = |j: &saffron_multibody::Joint| matches!(j.kind, saffron_multibody::JointKind::Prismatic { axis } if (axis.into_inner() - nalgebra::Vector3::z()).norm() < 1e-12);
    if model.nv() != 2
        || !model.joints().iter().all(vertical_prismatic)
        || model.frame_id("foot").is_none()
    {
        return Err(ScenarioModelError::NotSaff {
            model: model.name.clone(),
        }
        .into());
    }
    let params = SaffParams {
        m_trunk: model.inertias()[0].mass,
        m_foot: model.inertias()[1].mass,
        ..SaffParams::default()
    };
    Ok((model, params))
}

/// Gains of a scenario; damping defaults to critical damping of the controller's nominal
/// error dynamics (two equal eigenvalues): `d = 2 √(k m_task)`, with `m_R = m2 m / m1` for RCF
/// (eq. 62) and `m` for the absolute CoM task (eq. 40), `m2` for the foot task.
pub fn scenario_gains(scenario: &SaffScenario, params: &SaffParams) -> SaffGains {
    let (m1, m2) = (params.m_trunk, params.m_foot);
    let m = m1 + m2;
    let task_mass = match scenario.controller {
        SaffControllerKind::Rcf => m2 * m / m1,
        _ => m,
    };
    let damping = scenario
        .damping
        .unwrap_or(2.0 * (scenario.stiffness * task_mass).sqrt());
    let foot_stiffness = scenario.foot_stiffness.unwrap_or(scenario.stiffness);
    SaffGains {
        stiffness: scenario.stiffness,
        damping,
        foot_stiffness,
        foot_damping: scenario.foot_damping.unwrap_or(damping),
    }
}

/// Runs a scenario to its end (or to the first simulation error, kept in [`SaffRun::error`]).
pub fn run_saff(scenario: &SaffScenario) -> Result<SaffRun, RunError> {
    run_saff_observed(scenario, &|| false, &mut |_| Ok(()))
}

/// [`run_saff`], handing each row to `on_row` as it is computed (e.g. to stream it to a file;
/// an error ends the run, kept in [`SaffRun::error`]) and asking `stop` before every step:
/// `true` ends the run there, marked [`SaffRun::interrupted`].
pub fn run_saff_observed(
    scenario: &SaffScenario,
    stop: &dyn Fn() -> bool,
    on_row: &mut dyn FnMut(&SaffRow) -> Result<(), String>,
) -> Result<SaffRun, RunError> {
    let (model, params) = scenario_model(scenario)?;
    let gains = scenario_gains(scenario, &params);
    let mut controller =
        SaffController::new(&model, scenario.controller, gains).map_err(ControllerError::from)?;
    check_period(scenario, &model, &params, &mut controller)?;
    let mut run = Controlled {
        model,
        params,
        controller,
        data: None,
        reference: scenario.reference,
    };
    match scenario.simulator {
        Simulator::Exact => run.exact(scenario, stop, on_row),
        Simulator::Rapier => run.rapier(scenario, stop, on_row),
    }
}

/// Refuses a period the controller cannot be sampled at: the sampled closed loop at the
/// initial state (foot welded to the ground, and in flight) must keep its fast modes stable
/// ([`sampled_loop::spectrum`]).
fn check_period(
    scenario: &SaffScenario,
    model: &Model,
    params: &SaffParams,
    controller: &mut SaffController,
) -> Result<(), RunError> {
    let initial = standing(params, scenario.initial_z_r);
    let (q, v) = (initial.q(), initial.v());
    let mut data = Data::new(model);
    controller.set_reference(scenario.reference.at(0.0), 0.0);
    let mut policy = |q: &[f64], v: &[f64], tau: &mut [f64]| {
        tau[0] = 0.0;
        tau[1] = controller.torque(model, &mut data, q, v)?;
        Ok(())
    };
    let foot = model.frame_id("foot").expect("checked SAFF model");
    let plants = [
        (
            Plant::Stance {
                contacts: vec![foot],
            },
            "with the foot on the ground",
        ),
        (Plant::Flight, "in flight"),
    ];
    for (plant, name) in plants {
        let spectrum = sampled_loop::spectrum(model, &plant, scenario.dt, &q, &v, &mut policy)
            .map_err(ControllerError::from)?;
        if spectrum.fast_radius > 1.0 + sampled_loop::STABILITY_TOLERANCE {
            return Err(RunError::PeriodTooLong {
                dt: scenario.dt,
                radius: spectrum.fast_radius,
                plant: name,
            });
        }
    }
    Ok(())
}

/// The initial state: at rest, foot on the ground, CoM `z_r` above it
/// (`z_trunk = (m z_com − m2 z_foot) / m1`).
fn standing(params: &SaffParams, z_r: f64) -> SaffState {
    let (m1, m2) = (params.m_trunk, params.m_foot);
    SaffState::standing((m1 + m2) * z_r / m1)
}

/// The model and the controller of a run, shared by both simulators.
struct Controlled {
    model: Model,
    params: SaffParams,
    controller: SaffController,
    data: Option<Data>,
    reference: Reference,
}

impl Controlled {
    /// The joint force at time `t` and state `(q, v)`.
    fn torque(&mut self, t: f64, q: &[f64], v: &[f64]) -> Result<f64, RunError> {
        let data = self.data.get_or_insert_with(|| Data::new(&self.model));
        self.controller.set_reference(self.reference.at(t), 0.0);
        self.controller
            .torque(&self.model, data, q, v)
            .map_err(|e| ControllerError::from(e).into())
    }

    /// A CSV row at a state; the controller is evaluated there for its Lyapunov function.
    fn row(&mut self, t: f64, s: &SaffState, tau: f64, w_foot: f64) -> Result<SaffRow, RunError> {
        self.torque(t, &s.q(), &s.v())?;
        let z_com = s.z_com(&self.params);
        Ok(SaffRow {
            t,
            z_trunk: s.z_trunk,
            z_foot: s.z_foot,
            z_com,
            z_r: z_com - s.z_foot,
            z_r_ref: self.reference.at(t).z,
            vz_trunk: s.vz_trunk,
            vz_foot: s.vz_foot,
            tau,
            w_foot,
            contact: s.contact,
            lyapunov: self.controller.lyapunov(),
        })
    }

    /// The initial state: at rest, foot on the ground, CoM `z_r` above it.
    fn initial(&self, scenario: &SaffScenario) -> SaffState {
        standing(&self.params, scenario.initial_z_r)
    }

    fn exact(
        &mut self,
        scenario: &SaffScenario,
        stop: &dyn Fn() -> bool,
        on_row: &mut dyn FnMut(&SaffRow) -> Result<(), String>,
    ) -> Result<SaffRun, RunError> {
        let ground = match scenario.ground {
            Some((at, drop)) => Ground::breaking(at, drop),
            None => Ground::firm(),
        };
        let mut sim = ExactSaffSim::new(self.params, ground, scenario.dt, self.initial(scenario))?;
        let mut run = SaffRun {
            break_time: scenario.ground.map(|(at, _)| at),
            ..SaffRun::default()
        };
        let failure: RefCell<Option<String>> = RefCell::new(None);
        let steps = (scenario.duration / scenario.dt).round() as usize;
        let first = sim.record(&mut |t: f64, s: &SaffState| self.policy(t, s, &failure))?;
        self.keep(first, &mut run, on_row)?;
        for _ in 0..steps {
            if stop() {
                run.interrupted = true;
                break;
            }
            match sim.step(&mut |t: f64, s: &SaffState| self.policy(t, s, &failure)) {
                Ok(record) => {
                    run.landings.extend(record.landed_at);
                    run.lift_offs.extend(record.lifted_off_at);
                    if !self.keep(record, &mut run, on_row)? {
                        break;
                    }
                }
                Err(e) => {
                    // The simulator names the step and the quantity; a controller failure
                    // on the way (e.g. at a non-finite state) says why.
                    run.error = Some(match failure.borrow_mut().take() {
                        Some(cause) => format!("{e} ({cause})"),
                        None => e.to_string(),
                    });
                    break;
                }
            }
        }
        Ok(run)
    }

    /// The simulator's policy: the joint force at a state, NaN (with the cause kept in
    /// `failure`) when the controller fails there.
    fn policy(&mut self, t: f64, s: &SaffState, failure: &RefCell<Option<String>>) -> f64 {
        self.torque(t, &s.q(), &s.v()).unwrap_or_else(|e| {
            failure.borrow_mut().get_or_insert(e.to_string());
            f64::NAN
        })
    }

    /// Turns a step's record into its row, hands it to `on_row` and keeps it; `false` when
    /// `on_row` failed (its error then ends the run).
    fn keep(
        &mut self,
        record: StepRecord,
        run: &mut SaffRun,
        on_row: &mut dyn FnMut(&SaffRow) -> Result<(), String>,
    ) -> Result<bool, RunError> {
        let row = self.row(record.state.t, &record.state, record.tau, record.w_foot)?;
        run.rows.push(row);
        match on_row(&row) {
            Ok(()) => Ok(true),
            Err(e) => {
                run.error = Some(e);
                Ok(false)
            }
        }
    }

    /// The same scenario in rapier: trunk and foot as bodies on vertical prismatic joints, the
    /// foot a small box on the ground, the torque held over each step (a sampled controller).
    fn rapier(
        &mut self,
        scenario: &SaffScenario,
        stop: &dyn Fn() -> bool,
        on_row: &mut dyn FnMut(&SaffRow) -> Result<(), String>,
    ) -> Result<SaffRun, RunError> {
        let foot = self.model.frames()[self.model.frame_id("foot").expect("checked SAFF model")]
            .body
            .expect("foot moves");
        let half = Vector3::new(FOOT_BOX_HALF_SIZE, FOOT_BOX_HALF_SIZE, FOOT_BOX_HALF_SIZE);
        let options = RapierOptions {
            dt: scenario.dt,
            friction: scenario.friction,
            ground: Some(match scenario.ground {
                Some((at, drop)) => GroundSpec {
                    breaks_at: Some(at),
                    drop,
                },
                None => GroundSpec::default(),
            }),
            // The box's bottom face is the foot point.
            contact_shapes: vec![ContactShape::aligned_box(
                foot,
                Vector3::new(0.0, 0.0, half.z),
                half,
            )],
            substeps: scenario.substeps,
            ..RapierOptions::default()
        };
        let mut sim = RapierSim::new(&self.model, &options)?;
        let initial = self.initial(scenario);
        sim.set_state(&initial.q(), &initial.v())?;
        let mut run = SaffRun {
            break_time: scenario.ground.map(|(at, _)| at),
            ..SaffRun::default()
        };
        let steps = (scenario.duration / scenario.dt).round() as usize;
        let mut contact = true;
        for step in 0..=steps {
            let t = sim.time();
            let (q, v) = sim.state();
            let (q, v) = ([q[0], q[1]], [v[0], v[1]]);
            let tau = self.torque(t, &q, &v)?;
            let w_foot = if step == 0 {
                self.params.m_foot * self.params.gravity - tau
            } else {
                sim.contacts()[0].normal_force.z
            };
            let state = SaffState {
                t,
                z_trunk: q[0],
                z_foot: q[0] + q[1],
                vz_trunk: v[0],
                vz_foot: v[0] + v[1],
                contact,
            };
            let row = self.row(t, &state, tau, w_foot)?;
            run.rows.push(row);
            if let Err(e) = on_row(&row) {
                run.error = Some(e);
                break;
            }
            if step == steps {
                break;
            }
            if stop() {
                run.interrupted = true;
                break;
            }
            if let Err(e) = sim
                .apply_joint_torques(&[0.0, tau])
                .and_then(|()| sim.step())
            {
                run.error = Some(e.to_string());
                break;
            }
            let now = sim.contacts()[0].in_contact;
            if now && !contact && run.break_time.is_some_and(|b| sim.time() > b) {
                run.landings.push(sim.time());
            }
            if !now && contact {
                run.lift_offs.push(sim.time());
            }
            contact = now;
        }
        Ok(run)
    }
}

/// Half size of SAFF's foot box in rapier (m).
pub const FOOT_BOX_HALF_SIZE: f64 = 0.05;

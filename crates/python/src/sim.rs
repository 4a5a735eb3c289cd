//! `saffron.Simulator` (rapier, a ground that can break away), `saffron.run_scenario` and
//! `saffron.robustness_trial`.

use crate::arrays::{vector, vector_out};
use crate::errors::{guard, require_file, value_error};
use crate::model::PyModel;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use saffron_control::task_force::actuated_dofs;
use saffron_multibody::Model;
use saffron_scenario::loop_controller::ControllerKind;
use saffron_scenario::robustness::{perturbation, Trials, CRITERION};
use saffron_scenario::saff_run::run_saff;
use saffron_scenario::whole_body_run::{run_whole_body_with, setup};
use saffron_scenario::whole_body_scenario::WholeBodyScenario;
use saffron_scenario::Scenario;
use saffron_sim::rapier::{link_shapes_from_urdf, LinkShapeOptions, MassFactorization, RapierSim};
use saffron_sim::standing::{stand_on_ground, standing_simulator, StandingOptions};
use std::path::PathBuf;
use std::sync::Arc;

/// A rapier simulation of a robot on its soles over a ground that can break away.
#[pyclass(name = "Simulator", module = "saffron", unsendable)]
pub struct PySimulator {
    model: Arc<Model>,
    path: PathBuf,
    sim: RapierSim,
    /// Bodies of the feet, in `feet` order.
    foot_bodies: Vec<usize>,
    actuated: Vec<usize>,
    /// Generalized forces handed to rapier (nv).
    tau: Vec<f64>,
}

#[pymethods]
impl PySimulator {
    /// The simulation of `model` at `(q, v)` (default: the neutral configuration standing on
    /// the first foot, at rest), with a sole box `(length, width)` × 2 cm under each foot
    /// frame. `ground_breaks_at` (s) and `ground_drop` (m): the ground breaks away then onto
    /// a lower ground; `collision_shapes`: also let the URDF's collision shapes (and meshes
    /// found) touch the ground; `factorization`: how rapier factors the mass matrices,
    /// `"dense"` (its LU) or `"tree"` (along the kinematic tree, a few per cent faster).
    #[new]
    #[pyo3(signature = (model, feet, sole, q = None, v = None, dt = 0.001, friction = 0.8, substeps = 4, ground_breaks_at = None, ground_drop = 0.0, collision_shapes = false, factorization = "dense"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &PyModel,
        feet: Vec<String>,
        sole: (f64, f64),
        q: Option<&Bound<'_, PyAny>>,
        v: Option<&Bound<'_, PyAny>>,
        dt: f64,
        friction: f64,
        substeps: usize,
        ground_breaks_at: Option<f64>,
        ground_drop: f64,
        collision_shapes: bool,
        factorization: &str,
    ) -> PyResult<PySimulator> {
        let shared = Arc::clone(&model.model);
        if feet.is_empty() {
            return Err(model.named("feet: give at least one foot frame"));
        }
        let mut options =
            StandingOptions::new(&feet.iter().map(String::as_str).collect::<Vec<_>>(), sole);
        options.dt = dt;
        options.friction = friction;
        options.substeps = substeps;
        options.factorization = MassFactorization::from_name(factorization).ok_or_else(|| {
            model.named(format!(
                "factorization = '{factorization}': must be 'dense' or 'tree'"
            ))
        })?;
        options.ground = ground_breaks_at.map(|t| (t, ground_drop));
        let foot_bodies = feet
            .iter()
            .map(|f| {
                shared
                    .frame_id(f)
                    .and_then(|id| shared.frames()[id].body)
                    .ok_or_else(|| model.named(format!("feet: no link named '{f}'")))
            })
            .collect::<PyResult<Vec<_>>>()?;
        guard(|| {
            if collision_shapes {
                let shapes =
                    link_shapes_from_urdf(&model.path, &shared, &LinkShapeOptions::default())
                        .map_err(|e| model.named(e))?;
                options.extra_shapes = shapes
                    .shapes
                    .into_iter()
                    .filter(|s| s.body.is_none_or(|b| !foot_bodies.contains(&b)))
                    .collect();
            }
            let q0 = match q {
                Some(q) => model.configuration(q, "q")?.as_slice()?.to_vec(),
                None => stand_on_ground(&shared, shared.neutral().as_slice(), &feet[0])
                    .map_err(|e| model.named(e))?
                    .as_slice()
                    .to_vec(),
            };
            let v0 = match v {
                Some(v) => model.tangent(v, "v")?.as_slice()?.to_vec(),
                None => vec![0.0; shared.nv()],
            };
            let sim =
                standing_simulator(&shared, &options, &q0, &v0).map_err(|e| model.named(e))?;
            Ok(PySimulator {
                actuated: actuated_dofs(&shared),
                tau: vec![0.0; shared.nv()],
                model: Arc::clone(&shared),
                path: model.path.clone(),
                sim,
                foot_bodies,
            })
        })
    }

    /// One step with joint torques `tau`: either nv generalized forces (the free-flyer's
    /// entries must be 0) or one per actuated DoF (as `WholeBodyController.compute` returns).
    #[pyo3(signature = (tau = None))]
    fn step(&mut self, tau: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let named =
            |e: &dyn std::fmt::Display| value_error(format!("{}: {e}", self.path.display()));
        if let Some(tau) = tau {
            let tau = vector(tau, "tau")?;
            let tau = tau.as_slice()?;
            if tau.len() == self.model.nv() {
                self.tau.copy_from_slice(tau);
            } else if tau.len() == self.actuated.len() {
                for (&dof, &t) in self.actuated.iter().zip(tau) {
                    self.tau[dof] = t;
                }
            } else {
                return Err(named(&format!(
                    "tau has {} entries, the model needs {} (nv) or {} (actuated)",
                    tau.len(),
                    self.model.nv(),
                    self.actuated.len()
                )));
            }
        } else {
            self.tau.fill(0.0);
        }
        let Self { sim, tau, .. } = self;
        guard(|| {
            sim.apply_joint_torques(tau)
                .and_then(|()| sim.step())
                .map_err(|e| PyRuntimeError::new_err(e.to_string()))
        })
    }

    /// Sets the state.
    fn set_state(&mut self, q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let (q, v) = (vector(q, "q")?, vector(v, "v")?);
        let path = self.path.display().to_string();
        self.sim
            .set_state(q.as_slice()?, v.as_slice()?)
            .map_err(|e| value_error(format!("{path}: {e}")))
    }

    /// The configuration now.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, self.sim.state().0.as_slice())
    }

    /// The velocity now.
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, self.sim.state().1.as_slice())
    }

    /// Simulated time, s.
    #[getter]
    fn t(&self) -> f64 {
        self.sim.time()
    }

    #[getter]
    fn dt(&self) -> f64 {
        self.sim.dt()
    }

    /// Whether the ground has broken away.
    #[getter]
    fn ground_broken(&self) -> bool {
        self.sim.ground_broken()
    }

    /// Height of the ground now (`None` without a ground).
    #[getter]
    fn ground_height(&self) -> Option<f64> {
        self.sim.ground_height()
    }

    /// Contacts of the last step, one per contact body: `body` (joint index), `in_contact`,
    /// `normal_force` (N, world frame).
    #[getter]
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for c in self.sim.contacts() {
            let item = PyDict::new(py);
            item.set_item("body", c.body)?;
            item.set_item("in_contact", c.in_contact)?;
            item.set_item("normal_force", vector_out(py, c.normal_force.as_slice()))?;
            list.append(item)?;
        }
        Ok(list)
    }

    /// Vertical ground force on each foot, N, in `feet` order.
    #[getter]
    fn foot_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let forces: Vec<f64> = self
            .foot_bodies
            .iter()
            .map(|&b| {
                self.sim
                    .contacts()
                    .iter()
                    .filter(|c| c.body == b)
                    .map(|c| c.normal_force.z)
                    .sum()
            })
            .collect();
        vector_out(py, &forces)
    }
}

/// The columns of a run's CSV: numbers as float64 arrays, `true`/`false` as bool arrays,
/// words (the QP status) as str arrays.
fn columns<'py>(py: Python<'py>, csv: &str) -> PyResult<Bound<'py, PyDict>> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let mut cells: Vec<Vec<&str>> = vec![Vec::new(); header.len()];
    for line in lines.filter(|l| !l.is_empty()) {
        for (column, cell) in cells.iter_mut().zip(line.split(',')) {
            column.push(cell);
        }
    }
    let numpy = py.import("numpy")?;
    let out = PyDict::new(py);
    for (name, column) in header.iter().zip(&cells) {
        let numbers: Result<Vec<f64>, _> = column.iter().map(|c| c.parse::<f64>()).collect();
        if let Ok(numbers) = numbers {
            out.set_item(name, vector_out(py, &numbers))?;
        } else if column.iter().all(|c| *c == "true" || *c == "false") {
            let flags: Vec<bool> = column.iter().map(|c| *c == "true").collect();
            out.set_item(name, numpy.call_method1("array", (flags,))?)?;
        } else {
            out.set_item(name, numpy.call_method1("array", (column.clone(),))?)?;
        }
    }
    Ok(out)
}

/// Why and when a run stopped early.
type Stopped = Option<(String, f64)>;

/// Runs a scenario file (SAFF or whole-body) as `saffron run` does and returns its CSV's
/// columns by name; a whole-body run also returns `q`, its configurations (one row of `nq`
/// per CSV row), to replay or analyse the motion. Releases the GIL while it simulates. A run that stops early raises
/// `RuntimeError` with the CLI's message.
#[pyfunction]
fn run_scenario<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    require_file(&path)?;
    let name = path.display().to_string();
    let result: Result<(Vec<u8>, Stopped, Configurations), String> = guard(|| {
        Ok(py.detach(|| {
            let text = std::fs::read_to_string(&path).map_err(|e| format!("{name}: {e}"))?;
            let mut csv = Vec::new();
            match Scenario::parse(&text, &path).map_err(|e| e.to_string())? {
                Scenario::WholeBody(scenario) => {
                    let setup = setup(&scenario).map_err(|e| format!("{name}: {e}"))?;
                    let mut q = Vec::new();
                    let run = run_whole_body_with(&scenario, &setup, |_, state, _| {
                        q.extend_from_slice(state.as_slice())
                    })
                    .map_err(|e| format!("{name}: {e}"))?;
                    run.write_csv(&mut csv).map_err(|e| e.to_string())?;
                    let last = run.rows.last().map_or(0.0, |r| r.t);
                    // One configuration per CSV row.
                    let nq = setup.model.nq();
                    q.truncate(run.rows.len() * nq);
                    Ok((csv, run.error.map(|e| (e, last)), Some((q, nq))))
                }
                Scenario::Saff(scenario) => {
                    let run = run_saff(&scenario).map_err(|e| format!("{name}: {e}"))?;
                    run.write_csv(&mut csv).map_err(|e| e.to_string())?;
                    let last = run.rows.last().map_or(0.0, |r| r.t);
                    Ok((csv, run.error.map(|e| (e, last)), None))
                }
            }
        }))
    })?;
    let (csv, stopped, configurations) = result.map_err(value_error)?;
    if let Some((e, t)) = stopped {
        return Err(PyRuntimeError::new_err(format!(
            "{name}: simulation stopped at t = {t} s: {e}"
        )));
    }
    let out = columns(py, &String::from_utf8_lossy(&csv))?;
    if let Some((q, nq)) = configurations {
        let rows = q.len() / nq.max(1);
        out.set_item("q", PyArray1::from_slice(py, &q).reshape([rows, nq])?)?;
    }
    Ok(out)
}

/// A whole-body run's configurations `q`, one per CSV row, flattened, and `nq`.
type Configurations = Option<(Vec<f64>, usize)>;

/// The controller kind named `name`, or the list of names in the error.
pub(crate) fn controller_kind(name: &str) -> PyResult<ControllerKind> {
    ControllerKind::parse(name).ok_or_else(|| {
        let all: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        value_error(format!(
            "controller: \"{name}\" is not one of {}",
            all.join(", ")
        ))
    })
}

/// A trial's largest push (`--push`, m/s), refused unless finite and ≥ 0.
pub(crate) fn check_push(push: f64) -> PyResult<()> {
    if !push.is_finite() || push < 0.0 {
        return Err(value_error(format!("push: {push} is not a speed ≥ 0")));
    }
    Ok(())
}

/// One trial of `saffron robustness`: the scenario's fall under `controller` with the
/// ground dropping `drop` m and the random perturbation of trial `trial` from `seed` (the
/// CLI's `--seed`, `--push`, `--duration`), judged by the CLI's criterion. Returns the
/// outcome's fields. Releases the GIL while it simulates.
#[pyfunction]
#[pyo3(signature = (scenario, controller = "rcf", drop = 0.0, seed = 2026, trial = 0, push = 0.1, duration = None))]
#[allow(clippy::too_many_arguments)]
fn robustness_trial<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    controller: &str,
    drop: f64,
    seed: u64,
    trial: usize,
    push: f64,
    duration: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    require_file(&scenario)?;
    let name = scenario.display().to_string();
    let kind = controller_kind(controller)?;
    if !drop.is_finite() || drop < 0.0 {
        return Err(value_error(format!("drop: {drop} is not a height ≥ 0")));
    }
    check_push(push)?;
    let mut base = WholeBodyScenario::load(&scenario).map_err(value_error)?;
    if let (Some(duration), Some((breaks_at, _))) = (duration, base.ground) {
        if !duration.is_finite() || duration <= breaks_at + 1.0 || duration > 3600.0 {
            return Err(value_error(format!(
                "duration {duration}: longer than the break ({breaks_at} s) plus the judged second, at most 3600 s"
            )));
        }
        base.duration = duration;
    }
    let outcome = guard(|| {
        py.detach(|| {
            let trials = Trials::design(&base, &name, &[kind]).map_err(|e| e.to_string())?;
            trials
                .run(0, drop, seed, trial, push)
                .map_err(|e| format!("{name}: {e}"))
        })
        .map_err(value_error)
    })?;
    let out = PyDict::new(py);
    out.set_item("stands_again", outcome.stands_again)?;
    out.set_item("tilt_deg", outcome.tilt_deg)?;
    out.set_item("com_speed", outcome.com_speed)?;
    out.set_item("peak_force_ratio", outcome.peak_force_ratio)?;
    out.set_item("saturated_s", outcome.saturated_s)?;
    out.set_item("lowest_com", outcome.lowest_com)?;
    out.set_item("settling_s", outcome.settling_s)?;
    out.set_item("criterion", CRITERION)?;
    Ok(out)
}

/// The initial state of trial `trial` of `saffron robustness` (``--seed``, ``--push``): the
/// perturbation `robustness_trial` applies and the state it starts from, for running the same
/// trial in another simulator. Keys `q_nominal` (the unperturbed standing configuration the
/// controller's references come from), `q`, `v` (the perturbed initial state), `base_offset`,
/// `base_velocity` (world, m and m/s) and `joint_offsets` (joint name → rad).
#[pyfunction]
#[pyo3(signature = (scenario, seed = 2026, trial = 0, push = 0.1))]
fn trial_initial_state<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    seed: u64,
    trial: usize,
    push: f64,
) -> PyResult<Bound<'py, PyDict>> {
    require_file(&scenario)?;
    let name = scenario.display().to_string();
    check_push(push)?;
    let mut base = WholeBodyScenario::load(&scenario).map_err(value_error)?;
    let (perturbed, state) = guard(|| {
        let nominal = setup(&base).map_err(|e| value_error(format!("{name}: {e}")))?;
        let actuated = actuated_dofs(&nominal.model);
        let joints: Vec<String> = nominal
            .model
            .joints()
            .iter()
            .filter(|j| actuated.contains(&j.idx_v))
            .map(|j| j.name.clone())
            .collect();
        base.perturbation = perturbation(seed, trial, &joints, push);
        let state = setup(&base).map_err(|e| value_error(format!("{name}: {e}")))?;
        Ok((base.perturbation.clone(), state))
    })?;
    let out = PyDict::new(py);
    out.set_item("q_nominal", vector_out(py, state.q_nominal.as_slice()))?;
    out.set_item("q", vector_out(py, state.q.as_slice()))?;
    out.set_item("v", vector_out(py, state.v.as_slice()))?;
    out.set_item("base_offset", vector_out(py, &perturbed.base_offset))?;
    out.set_item("base_velocity", vector_out(py, &perturbed.base_velocity))?;
    let offsets = PyDict::new(py);
    for (joint, angle) in &perturbed.joint_offsets {
        offsets.set_item(joint, angle)?;
    }
    out.set_item("joint_offsets", offsets)?;
    Ok(out)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySimulator>()?;
    m.add_function(wrap_pyfunction!(run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(robustness_trial, m)?)?;
    m.add_function(wrap_pyfunction!(trial_initial_state, m)?)?;
    Ok(())
}

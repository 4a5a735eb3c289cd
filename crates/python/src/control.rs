//! `saffron.WholeBodyController`: the whole-body controller in a user's own loop.

use crate::arrays::{vector, vector_out};
use crate::errors::{guard, value_error};
use crate::model::PyModel;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use saffron_control::reference::{whole_body_tasks, WholeBodyTask};
use saffron_control::whole_body::{
    SamplingDesign, WholeBodyConfig, WholeBodyController, WholeBodyGains, WholeBodyKind,
};
use saffron_control::Saturation;
use saffron_multibody::{Data, Model};
use saffron_qp::QpStatus;
use saffron_sim::standing::stand_on_ground;
use std::path::PathBuf;
use std::sync::Arc;

/// The gain keywords, as in a scenario's `[controller]` table.
pub const GAIN_KEYS: [&str; 13] = [
    "com_stiffness",
    "com_damping_horizontal",
    "com_damping_vertical",
    "foot_stiffness",
    "foot_damping",
    "orientation_stiffness",
    "orientation_damping",
    "posture_stiffness",
    "posture_damping",
    "posture_weight",
    "damping_cap",
    "stiffness_cap",
    "gain_margin",
];

/// The default gains with the keyword overrides (`[controller]` keys and rules).
fn gains(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<WholeBodyGains> {
    let mut g = WholeBodyGains::default();
    let Some(overrides) = overrides else {
        return Ok(g);
    };
    for (key, value) in overrides.iter() {
        let key: String = key.extract()?;
        if key == "saturation" {
            let name: String = value
                .extract()
                .map_err(|_| value_error("saturation: not a string".to_string()))?;
            g.saturation = Saturation::from_name(&name).map_err(value_error)?;
            continue;
        }
        let value: f64 = value
            .extract()
            .map_err(|_| value_error(format!("{key}: not a number")))?;
        if key == "gain_margin" {
            g.sampling = match value {
                0.0 => SamplingDesign::Fixed,
                m if m.is_finite() && m >= 1.0 => SamplingDesign::Analyzed { gain_margin: m },
                m => {
                    return Err(value_error(format!(
                        "gain_margin = {m} must be 0 (the caps as given) or a margin ≥ 1"
                    )))
                }
            };
            continue;
        }
        if !(value.is_finite() && value > 0.0) {
            return Err(value_error(format!(
                "{key} = {value} must be a positive number"
            )));
        }
        let slot = match key.as_str() {
            "com_stiffness" => &mut g.com_stiffness,
            "com_damping_horizontal" => &mut g.com_damping[0],
            "com_damping_vertical" => &mut g.com_damping[1],
            "foot_stiffness" => &mut g.foot_stiffness,
            "foot_damping" => &mut g.foot_damping,
            "orientation_stiffness" => &mut g.orientation_stiffness,
            "orientation_damping" => &mut g.orientation_damping,
            "posture_stiffness" => &mut g.posture_stiffness,
            "posture_damping" => &mut g.posture_damping,
            "posture_weight" => &mut g.posture_weight,
            "damping_cap" => &mut g.damping_cap,
            "stiffness_cap" => &mut g.stiffness_cap,
            _ => {
                return Err(value_error(format!(
                    "unknown gain '{key}' (expected one of {}, saturation)",
                    GAIN_KEYS.join(", ")
                )))
            }
        };
        *slot = value;
    }
    Ok(g)
}

/// Name of a QP status: `closed-form`, `clarabel` or `failed`.
pub fn allocation_path(status: &QpStatus) -> &'static str {
    match status {
        QpStatus::Unconstrained => "closed-form",
        QpStatus::Solved { .. } => "clarabel",
        QpStatus::Failed { .. } => "failed",
    }
}

/// A whole-body controller (RCF, absolute-CoM or joint impedance) for your own loop.
#[pyclass(name = "WholeBodyController", module = "saffron", unsendable)]
pub struct PyController {
    model: Arc<Model>,
    path: PathBuf,
    data: Data,
    controller: WholeBodyController,
    feet: Vec<String>,
    /// Zeros for the velocity and acceleration a reference leaves out.
    zeros: Vec<f64>,
    /// The state the controller was built at.
    q0: Vec<f64>,
}

impl PyController {
    fn named(&self, message: impl std::fmt::Display) -> PyErr {
        value_error(format!("{}: {message}", self.path.display()))
    }

    /// The task named `task` (`com`, `trunk`, `posture`, `foot_position`, `foot_orientation`),
    /// the last two of foot `foot` (an index into the feet or a foot frame's name).
    fn task(&self, task: &str, foot: Option<&Bound<'_, PyAny>>) -> PyResult<WholeBodyTask> {
        let foot_index = || -> PyResult<usize> {
            let Some(foot) = foot else {
                return Err(value_error(format!(
                    "task '{task}' needs foot= (an index into the feet or one of {:?})",
                    self.feet
                )));
            };
            if let Ok(i) = foot.extract::<usize>() {
                return Ok(i);
            }
            let name: String = foot.extract()?;
            self.feet
                .iter()
                .position(|f| *f == name)
                .ok_or_else(|| value_error(format!("foot '{name}' is not one of {:?}", self.feet)))
        };
        match task {
            "com" => Ok(WholeBodyTask::Com),
            "trunk" => Ok(WholeBodyTask::Trunk),
            "posture" => Ok(WholeBodyTask::Posture),
            "foot_position" => Ok(WholeBodyTask::FootPosition(foot_index()?)),
            "foot_orientation" => Ok(WholeBodyTask::FootOrientation(foot_index()?)),
            _ => Err(value_error(format!(
                "task '{task}' is not one of com, foot_position, foot_orientation, trunk, posture"
            ))),
        }
    }
}

#[pymethods]
impl PyController {
    /// Builds the controller at the state `(q, v)` (default: the neutral configuration
    /// standing on the stance foot, at rest); every task's reference starts at its value
    /// there. `feet`: contact frames (the first is the stance foot); `sole`: `(length,
    /// width)` of the sole rectangle centred on each foot frame; `kind`: `"rcf"`,
    /// `"absolute-com"` or `"joint-impedance"`; gains as keywords with the names of a
    /// scenario's `[controller]` table. Releases the GIL while it designs the gains.
    #[new]
    #[pyo3(signature = (model, feet, sole, kind = "rcf", q = None, v = None, trunk = None, friction = 0.8, dt = 0.001, **gains_kw))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        model: &PyModel,
        feet: Vec<String>,
        sole: (f64, f64),
        kind: &str,
        q: Option<&Bound<'_, PyAny>>,
        v: Option<&Bound<'_, PyAny>>,
        trunk: Option<String>,
        friction: f64,
        dt: f64,
        gains_kw: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyController> {
        let kind = WholeBodyKind::parse(kind).ok_or_else(|| {
            value_error(format!(
                "kind '{kind}' is not one of rcf, absolute-com, joint-impedance"
            ))
        })?;
        if feet.is_empty() {
            return Err(model.named("feet: give at least one foot frame"));
        }
        for (what, x) in [
            ("sole length", sole.0),
            ("sole width", sole.1),
            ("friction", friction),
            ("dt", dt),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return Err(value_error(format!(
                    "{what} = {x} must be a positive number"
                )));
            }
        }
        let names: Vec<&str> = feet.iter().map(String::as_str).collect();
        let mut config = WholeBodyConfig::standing(&names, sole);
        config.trunk = trunk;
        config.contact.friction = friction;
        config.dt = dt;
        config.gains = gains(gains_kw)?;
        let shared = Arc::clone(&model.model);
        let q0 = match q {
            Some(q) => model.configuration(q, "q")?.as_slice()?.to_vec(),
            None => {
                let neutral = shared.neutral();
                stand_on_ground(&shared, neutral.as_slice(), &feet[0])
                    .map_err(|e| model.named(e))?
                    .as_slice()
                    .to_vec()
            }
        };
        let v0 = match v {
            Some(v) => model.tangent(v, "v")?.as_slice()?.to_vec(),
            None => vec![0.0; shared.nv()],
        };
        let (data, controller) = guard(|| {
            py.detach(|| {
                let mut data = Data::new(&shared);
                WholeBodyController::new(&shared, &mut data, &config, kind, &q0, &v0)
                    .map(|c| (data, c))
            })
            .map_err(|e| model.named(e))
        })?;
        let longest = (controller.task_force().tasks().iter())
            .map(|(task, _)| task.dim())
            .max()
            .unwrap_or(0);
        Ok(PyController {
            model: shared,
            path: model.path.clone(),
            data,
            controller,
            feet,
            zeros: vec![0.0; longest],
            q0,
        })
    }

    /// Sets a task's reference position, velocity and acceleration (zeros if left out) for
    /// the next cycles. `task`: `"com"`, `"foot_position"`, `"foot_orientation"` (with
    /// `foot=`), `"trunk"` or `"posture"`; coordinates as `saffron.WholeBodyController`'s
    /// documentation gives them.
    #[pyo3(signature = (task, position, velocity = None, acceleration = None, foot = None))]
    fn set_reference(
        &mut self,
        task: &str,
        position: &Bound<'_, PyAny>,
        velocity: Option<&Bound<'_, PyAny>>,
        acceleration: Option<&Bound<'_, PyAny>>,
        foot: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let task = self.task(task, foot)?;
        let n = self.controller.task_dim(task).map_err(value_error)?;
        let position = vector(position, "position")?;
        let velocity = velocity.map(|x| vector(x, "velocity")).transpose()?;
        let acceleration = acceleration
            .map(|x| vector(x, "acceleration"))
            .transpose()?;
        let zeros = &self.zeros[..n];
        let velocity = match &velocity {
            Some(x) => x.as_slice()?,
            None => zeros,
        };
        let acceleration = match &acceleration {
            Some(x) => x.as_slice()?,
            None => zeros,
        };
        self.controller
            .set_reference(task, position.as_slice()?, velocity, acceleration)
            .map_err(value_error)
    }

    /// One control cycle at `(q, v)`: the actuated joint torques, one per entry of
    /// `actuated_dofs`. The GIL is held (a cycle takes tens of microseconds).
    fn compute<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v) = (vector(q, "q")?, vector(v, "v")?);
        let (q, v) = (q.as_slice()?, v.as_slice()?);
        let (nq, nv) = (self.model.nq(), self.model.nv());
        if q.len() != nq || v.len() != nv {
            let (name, got, expected) = if q.len() != nq {
                ("q", q.len(), nq)
            } else {
                ("v", v.len(), nv)
            };
            return Err(self.named(format!(
                "{name} has {got} entries, the model needs {expected}"
            )));
        }
        let Self {
            model,
            path,
            data,
            controller,
            ..
        } = self;
        guard(|| match controller.compute_references(model, data, q, v) {
            Ok(tau) => Ok(vector_out(py, tau.as_slice())),
            Err(e) => Err(value_error(format!("{}: {e}", path.display()))),
        })
    }

    /// Benchmark helper: the wall-clock time (ns) of each of `cycles` control cycles at
    /// `(q, v)` run inside Rust, without crossing the Python boundary (compare with timing
    /// `compute` from Python).
    fn time_rust_cycles(
        &mut self,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        cycles: usize,
    ) -> PyResult<Vec<f64>> {
        let (q, v) = (vector(q, "q")?, vector(v, "v")?);
        let (q, v) = (q.as_slice()?, v.as_slice()?);
        let Self {
            model,
            path,
            data,
            controller,
            ..
        } = self;
        guard(|| {
            let mut times = Vec::with_capacity(cycles);
            for _ in 0..cycles {
                let start = std::time::Instant::now();
                let result = controller.compute_references(model, data, q, v);
                let elapsed = start.elapsed().as_nanos() as f64;
                result.map_err(|e| value_error(format!("{}: {e}", path.display())))?;
                times.push(elapsed);
            }
            Ok(times)
        })
    }

    /// Every reference back to its value at the state the controller was built at, at rest.
    fn reset_references(&mut self) {
        self.controller.reset_references();
    }

    /// The reference position now in force for a task.
    #[pyo3(signature = (task, foot = None))]
    fn reference<'py>(
        &self,
        py: Python<'py>,
        task: &str,
        foot: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let task = self.task(task, foot)?;
        let x = self.controller.reference(task).map_err(value_error)?;
        Ok(vector_out(py, x.as_slice()))
    }

    /// A task's value at the state the controller was built at.
    #[pyo3(signature = (task, foot = None))]
    fn initial_value<'py>(
        &self,
        py: Python<'py>,
        task: &str,
        foot: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let task = self.task(task, foot)?;
        let x = self.controller.initial_value(task).map_err(value_error)?;
        Ok(vector_out(py, x.as_slice()))
    }

    /// A task's error `x_ref − x` at the last cycle's state.
    #[pyo3(signature = (task, foot = None))]
    fn task_error<'py>(
        &self,
        py: Python<'py>,
        task: &str,
        foot: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let task = self.task(task, foot)?;
        let mut out = vec![0.0; self.controller.task_dim(task).map_err(value_error)?];
        self.controller
            .task_error(task, &mut out)
            .map_err(value_error)?;
        Ok(vector_out(py, &out))
    }

    /// The last cycle's status: `allocation` (`closed-form`, `clarabel` or `failed`),
    /// `iterations` (clarabel's, 0 for the closed form), `reduced_accuracy`, and
    /// `task_errors` (task name → `‖x_ref − x‖`).
    #[getter]
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let status = self.controller.cycle_status();
        let out = PyDict::new(py);
        out.set_item("allocation", allocation_path(&status.qp))?;
        let (iterations, reduced) = match status.qp {
            QpStatus::Solved {
                iterations,
                reduced_accuracy,
            } => (iterations, reduced_accuracy),
            _ => (0, false),
        };
        out.set_item("iterations", iterations)?;
        out.set_item("reduced_accuracy", reduced)?;
        if let QpStatus::Failed { .. } = status.qp {
            out.set_item("qp_status", format!("{:?}", status.qp))?;
        }
        let errors = PyDict::new(py);
        for task in whole_body_tasks(self.controller.kind, self.feet.len()) {
            let mut e = vec![0.0; self.controller.task_dim(task).map_err(value_error)?];
            self.controller
                .task_error(task, &mut e)
                .map_err(value_error)?;
            let norm = e.iter().map(|x| x * x).sum::<f64>().sqrt();
            errors.set_item(task.name(), norm)?;
        }
        out.set_item("task_errors", errors)?;
        out.set_item("total_error", status.total_error)?;
        Ok(out)
    }

    /// The tasks that take a reference, by name (`foot_position[i]` is
    /// `set_reference("foot_position", ..., foot=i)`).
    #[getter]
    fn tasks(&self) -> Vec<String> {
        whole_body_tasks(self.controller.kind, self.feet.len())
            .into_iter()
            .map(WholeBodyTask::name)
            .collect()
    }

    /// The DoFs (indices into `v`) the torques of `compute` drive, in their order.
    #[getter]
    fn actuated_dofs(&self) -> Vec<usize> {
        self.controller.actuated_dofs().to_vec()
    }

    /// The controller kind.
    #[getter]
    fn kind(&self) -> &'static str {
        self.controller.kind.name()
    }

    /// The foot frames (the first is the stance foot).
    #[getter]
    fn feet<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, &self.feet)
    }

    /// The configuration the controller was built at.
    #[getter]
    fn q0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.q0)
    }

    /// The sampling caps the gains were built with, and the sampled loop's spectral radii
    /// (flight and stance) with them.
    #[getter]
    fn loop_design<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let design = self.controller.loop_design();
        let out = PyDict::new(py);
        out.set_item("stiffness_cap", design.stiffness_cap)?;
        out.set_item("damping_cap", design.damping_cap)?;
        out.set_item("flight_radius", design.flight.fast_radius)?;
        out.set_item("stance_radius", design.stance.fast_radius)?;
        Ok(out)
    }
}

/// `q` turned and lowered so that the frame `stance` is level and the lowest body frame is
/// on z = 0 (how scenarios place a robot on the ground).
#[pyfunction(name = "stand_on_ground")]
fn stand_on_ground_py<'py>(
    py: Python<'py>,
    m: &PyModel,
    q: &Bound<'py, PyAny>,
    stance: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let q = m.configuration(q, "q")?;
    let placed =
        guard(|| stand_on_ground(&m.model, q.as_slice()?, stance).map_err(|e| m.named(e)))?;
    Ok(vector_out(py, placed.as_slice()))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyController>()?;
    m.add_function(wrap_pyfunction!(stand_on_ground_py, m)?)?;
    Ok(())
}

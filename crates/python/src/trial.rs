//! `saffron.TrialController`: the controller of one `saffron robustness` trial, built as the
//! CLI builds it, for running that trial in another simulator.

use crate::arrays::{vector, vector_out};
use crate::errors::{guard, require_file, value_error};
use crate::model::PyModel;
use crate::sim::{check_push, controller_kind};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyList;
use saffron_multibody::{Data, Model};
use saffron_scenario::loop_controller::LoopController;
use saffron_scenario::robustness::Trials;
use saffron_scenario::whole_body_run::{com_offset, setup};
use saffron_scenario::whole_body_scenario::WholeBodyScenario;
use std::path::PathBuf;
use std::sync::Arc;

/// The controller `saffron robustness` runs in trial `trial` (from `seed`, `push`), with the
/// model, initial state and contact frames of that trial: the same gains, references and, for
/// `rcf-switching` and `inverse-dynamics`, the same force-threshold contact detection.
#[pyclass(name = "TrialController", module = "saffron", unsendable)]
pub struct PyTrialController {
    model: Arc<Model>,
    path: PathBuf,
    scenario: WholeBodyScenario,
    data: Data,
    controller: LoopController,
    contact_frames: Vec<String>,
    q_nominal: Vec<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
}

#[pymethods]
impl PyTrialController {
    /// Builds trial `trial`'s controller of `scenario` (a whole-body scenario whose ground
    /// breaks away) of kind `controller` (one of `saffron robustness --controllers`' names), as
    /// `saffron.robustness_trial` does before it simulates. Releases the GIL while it designs
    /// the gains.
    #[new]
    #[pyo3(signature = (scenario, controller = "rcf", seed = 2026, trial = 0, push = 0.1))]
    fn new(
        py: Python<'_>,
        scenario: PathBuf,
        controller: &str,
        seed: u64,
        trial: usize,
        push: f64,
    ) -> PyResult<PyTrialController> {
        require_file(&scenario)?;
        let kind = controller_kind(controller)?;
        check_push(push)?;
        let name = scenario.display().to_string();
        let base = WholeBodyScenario::load(&scenario).map_err(value_error)?;
        guard(|| {
            py.detach(|| {
                let trials = Trials::design(&base, &name, &[kind]).map_err(|e| e.to_string())?;
                let drop = base.ground.map_or(0.0, |(_, drop)| drop);
                let trial_scenario = trials.scenario(0, drop, seed, trial, push);
                let built = setup(&trial_scenario).map_err(|e| format!("{name}: {e}"))?;
                let mut data = Data::new(&built.model);
                let controller = built
                    .loop_controller(&trial_scenario, kind, &mut data)
                    .map_err(|e| format!("{name}: {e}"))?;
                Ok::<_, String>(PyTrialController {
                    q_nominal: built.q_nominal.as_slice().to_vec(),
                    q: built.q.as_slice().to_vec(),
                    v: built.v.as_slice().to_vec(),
                    contact_frames: built.contact_frames,
                    model: Arc::new(built.model),
                    path: scenario.clone(),
                    scenario: trial_scenario,
                    data,
                    controller,
                })
            })
            .map_err(value_error)
        })
    }

    /// One cycle at time `t` (s, the scenario's clock: the ground breaks at its `breaks_at`)
    /// and state `(q, v)`, with the ground's normal force on each foot (N, in `feet` order;
    /// the contact detectors of `rcf-switching` and `inverse-dynamics` read them). Returns the
    /// actuated joint torques, one per entry of `actuated_dofs`.
    fn compute<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        foot_forces: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v) = (vector(q, "q")?, vector(v, "v")?);
        let (q, v) = (q.as_slice()?, v.as_slice()?);
        let (nq, nv, feet) = (self.model.nq(), self.model.nv(), self.contact_frames.len());
        for (what, got, expected) in [
            ("q", q.len(), nq),
            ("v", v.len(), nv),
            ("foot_forces", foot_forces.len(), feet),
        ] {
            if got != expected {
                return Err(value_error(format!(
                    "{}: {what} has {got} entries, the trial needs {expected}",
                    self.path.display()
                )));
            }
        }
        if !t.is_finite() {
            return Err(value_error(format!("t = {t} is not a time")));
        }
        let offset = com_offset(&self.scenario, t);
        let Self {
            model,
            path,
            data,
            controller,
            ..
        } = self;
        guard(
            || match controller.compute(model, data, t, (q, v), &foot_forces, offset) {
                Ok(tau) => Ok(vector_out(py, tau.as_slice())),
                Err(e) => Err(value_error(format!("{}: {e}", path.display()))),
            },
        )
    }

    /// The trial's model: the scenario's URDF with its locked joints and, with a
    /// `sole_offset`, a frame at each sole centre (`contact_frames`).
    #[getter]
    fn model(&self) -> PyModel {
        PyModel {
            model: Arc::clone(&self.model),
            path: self.scenario.model.clone(),
        }
    }

    /// The frames the controller takes as contacts, one per foot (the stance foot first):
    /// the feet, or their sole centres.
    #[getter]
    fn contact_frames<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, &self.contact_frames)
    }

    /// The unperturbed standing configuration the references come from.
    #[getter]
    fn q_nominal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.q_nominal)
    }

    /// The trial's perturbed initial configuration.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.q)
    }

    /// The trial's initial velocity (the push, in the base frame as Saffron's `v`).
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, &self.v)
    }

    /// The DoFs (indices into `v`) the torques of `compute` drive, in their order.
    #[getter]
    fn actuated_dofs(&self) -> Vec<usize> {
        saffron_control::task_force::actuated_dofs(&self.model)
    }

    /// The controller kind.
    #[getter]
    fn kind(&self) -> &'static str {
        self.scenario.controller.name()
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTrialController>()?;
    Ok(())
}

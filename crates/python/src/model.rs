//! `saffron.Model`, `saffron.Data` and the multibody algorithms as functions returning arrays.

use crate::arrays::{matrix_out, vector, vector_out};
use crate::errors::{guard, model_error, value_error};
use nalgebra::Matrix6xX;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use rand::rngs::StdRng;
use rand::SeedableRng;
use saffron_multibody::state::{check_configuration, check_tangent};
use saffron_multibody::{self as mb, Data, LoadOptions, Model, Root};
use std::collections::BTreeMap;
use std::ffi::CString;
use std::path::PathBuf;
use std::sync::Arc;

/// `fixed`, `free-flyer`, `prismatic-x|y|z`, `revolute-x|y|z`, or `prismatic:X,Y,Z` /
/// `revolute:X,Y,Z` for any axis (the CLI's `--root`).
pub fn parse_root(text: &str) -> Result<Root, String> {
    Root::parse(text, "root")
}

/// One joint of a model: its name, type and where its coordinates sit in `q` and `v`.
#[pyclass(name = "Joint", module = "saffron", frozen, get_all)]
pub struct PyJoint {
    pub name: String,
    #[pyo3(name = "type")]
    pub kind: String,
    pub idx_q: usize,
    pub nq: usize,
    pub idx_v: usize,
    pub nv: usize,
    /// The parent joint's index, `None` for a root joint.
    pub parent: Option<usize>,
}

#[pymethods]
impl PyJoint {
    fn __repr__(&self) -> String {
        format!(
            "Joint(name={:?}, type={:?}, idx_q={}, nq={}, idx_v={}, nv={})",
            self.name, self.kind, self.idx_q, self.nq, self.idx_v, self.nv
        )
    }
}

/// A frame of a model: a link or a point fixed to a body.
#[pyclass(name = "Frame", module = "saffron", frozen, get_all)]
pub struct PyFrame {
    pub name: String,
    /// The body (joint index) it is fixed to, `None` for a frame welded to the world.
    pub body: Option<usize>,
}

#[pymethods]
impl PyFrame {
    fn __repr__(&self) -> String {
        let body = self.body.map_or("None".to_string(), |b| b.to_string());
        format!("Frame(name={:?}, body={body})", self.name)
    }
}

/// An immutable multibody model loaded from a URDF.
#[pyclass(name = "Model", module = "saffron", frozen)]
pub struct PyModel {
    pub model: Arc<Model>,
    pub path: PathBuf,
}

impl PyModel {
    /// `"{file}: {message}"`, as the CLI names errors about a model's input.
    pub fn named(&self, message: impl std::fmt::Display) -> PyErr {
        value_error(format!("{}: {message}", self.path.display()))
    }

    pub fn configuration<'py>(
        &self,
        x: &Bound<'py, PyAny>,
        name: &'static str,
    ) -> PyResult<numpy::PyReadonlyArray1<'py, f64>> {
        let array = vector(x, name)?;
        check_configuration(&self.model, name, array.as_slice()?).map_err(|e| self.named(e))?;
        Ok(array)
    }

    pub fn tangent<'py>(
        &self,
        x: &Bound<'py, PyAny>,
        name: &'static str,
    ) -> PyResult<numpy::PyReadonlyArray1<'py, f64>> {
        let array = vector(x, name)?;
        check_tangent(&self.model, name, array.as_slice()?).map_err(|e| self.named(e))?;
        Ok(array)
    }

    /// The index of a frame given by name or index.
    pub fn frame_index(&self, frame: &Bound<'_, PyAny>) -> PyResult<usize> {
        if let Ok(index) = frame.extract::<usize>() {
            if index < self.model.frames().len() {
                return Ok(index);
            }
            return Err(self.named(format!(
                "frame index {index} out of range (the model has {} frames)",
                self.model.frames().len()
            )));
        }
        let name: String = frame
            .extract()
            .map_err(|_| value_error("frame must be a frame name (str) or index (int)"))?;
        self.model
            .frame_id(&name)
            .ok_or_else(|| self.named(format!("no frame named '{name}'")))
    }
}

#[pymethods]
impl PyModel {
    /// Loads a URDF. `root`: how the root link is attached (`"free-flyer"`, `"fixed"`,
    /// `"prismatic-z"`, `"revolute:X,Y,Z"`, ...); `locked_joints`: joint names or `*`/`?`
    /// patterns welded at `locked_angles` (default 0). Non-physical inertias load as written
    /// with a `UserWarning` unless `strict_inertia`.
    #[staticmethod]
    #[pyo3(signature = (path, root = "free-flyer", locked_joints = None, locked_angles = None, strict_inertia = false))]
    fn from_urdf(
        py: Python<'_>,
        path: PathBuf,
        root: &str,
        locked_joints: Option<Vec<String>>,
        locked_angles: Option<BTreeMap<String, f64>>,
        strict_inertia: bool,
    ) -> PyResult<PyModel> {
        let root = parse_root(root).map_err(value_error)?;
        let options = LoadOptions {
            strict_inertia,
            locked_joints: locked_joints.unwrap_or_default(),
            locked_angles: locked_angles.unwrap_or_default(),
            ..LoadOptions::new(root)
        };
        let (model, warnings) = guard(|| {
            py.detach(|| mb::load_urdf_with(&path, &options))
                .map_err(model_error)
        })?;
        for warning in warnings {
            let text = CString::new(warning.to_string()).unwrap_or_default();
            PyErr::warn(py, &py.get_type::<PyUserWarning>(), &text, 1)?;
        }
        Ok(PyModel {
            model: Arc::new(model),
            path,
        })
    }

    /// The robot's name in the URDF.
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }

    /// The URDF file the model was loaded from.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }

    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }

    /// The joints in depth-first order.
    #[getter]
    fn joints(&self) -> Vec<PyJoint> {
        self.model
            .joints()
            .iter()
            .map(|j| PyJoint {
                name: j.name.clone(),
                kind: j.kind.type_name().to_string(),
                idx_q: j.idx_q,
                nq: j.nq(),
                idx_v: j.idx_v,
                nv: j.nv(),
                parent: j.parent,
            })
            .collect()
    }

    /// The frames (every link, including those merged through fixed joints).
    #[getter]
    fn frames(&self) -> Vec<PyFrame> {
        self.model
            .frames()
            .iter()
            .map(|f| PyFrame {
                name: f.name.clone(),
                body: f.body,
            })
            .collect()
    }

    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }

    /// Gravity, world frame, m/s².
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, self.model.gravity.as_slice())
    }

    /// Index of the frame named `name`, `None` if there is none.
    fn frame_id(&self, name: &str) -> Option<usize> {
        self.model.frame_id(name)
    }

    /// Index of the joint named `name`, `None` if there is none.
    fn joint_id(&self, name: &str) -> Option<usize> {
        self.model.joint_id(name)
    }

    /// The neutral configuration (zero joints, identity base).
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_out(py, self.model.neutral().as_slice())
    }

    /// A random configuration from `seed` (the Rust `random_configuration` with
    /// `StdRng::seed_from_u64(seed)`): joints uniform within their limits, free-flyer position
    /// in [-1, 1]³, a uniformly random unit quaternion.
    fn random_configuration<'py>(&self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray1<f64>> {
        let mut rng = StdRng::seed_from_u64(seed);
        vector_out(
            py,
            mb::random_configuration(&self.model, &mut rng).as_slice(),
        )
    }

    /// `q ⊕ v dt`: the configuration reached moving at `v` for `dt` seconds.
    fn integrate<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v) = (self.configuration(q, "q")?, self.tangent(v, "v")?);
        if !dt.is_finite() {
            return Err(self.named(format!("dt {dt} is not finite")));
        }
        let mut out = vec![0.0; self.model.nq()];
        guard(|| {
            mb::integrate(&self.model, q.as_slice()?, v.as_slice()?, dt, &mut out);
            Ok(())
        })?;
        Ok(vector_out(py, &out))
    }

    /// A new `Data` (the buffers every algorithm writes) for this model.
    fn data(slf: &Bound<'_, Self>) -> PyData {
        let model = &slf.get().model;
        PyData {
            data: Data::new(model),
            model: Arc::clone(model),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(name={:?}, nq={}, nv={}, joints={}, frames={})",
            self.model.name,
            self.model.nq(),
            self.model.nv(),
            self.model.njoints(),
            self.model.frames().len()
        )
    }
}

/// Every buffer the algorithms of one model write (Pinocchio's `Data`): make it with
/// `Model.data()` and pass it with that model.
#[pyclass(name = "Data", module = "saffron")]
pub struct PyData {
    pub data: Data,
    pub model: Arc<Model>,
}

/// The model and its data, checked to belong together.
fn pair<'a>(m: &'a PyModel, d: &PyData) -> PyResult<&'a Model> {
    if Arc::ptr_eq(&m.model, &d.model) {
        Ok(&m.model)
    } else {
        Err(m.named("this Data was made by another Model (use m.data())"))
    }
}

/// Joint-space inertia matrix `M(q)`, nv×nv (CRBA).
#[pyfunction]
fn crba<'py>(
    py: Python<'py>,
    m: &PyModel,
    mut d: PyRefMut<'_, PyData>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let model = pair(m, &d)?;
    let q = m.configuration(q, "q")?;
    guard(|| Ok(matrix_out(py, mb::crba(model, &mut d.data, q.as_slice()?))))
}

/// Inverse dynamics `τ = M(q) a + h(q, v)` (RNEA).
#[pyfunction]
fn rnea<'py>(
    py: Python<'py>,
    m: &PyModel,
    mut d: PyRefMut<'_, PyData>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
    a: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let model = pair(m, &d)?;
    let (q, v, a) = (
        m.configuration(q, "q")?,
        m.tangent(v, "v")?,
        m.tangent(a, "a")?,
    );
    guard(|| {
        let (q, v, a) = (q.as_slice()?, v.as_slice()?, a.as_slice()?);
        Ok(vector_out(
            py,
            mb::rnea(model, &mut d.data, q, v, a).as_slice(),
        ))
    })
}

/// Forward dynamics: the accelerations `a` under joint forces `tau` (ABA).
#[pyfunction]
fn aba<'py>(
    py: Python<'py>,
    m: &PyModel,
    mut d: PyRefMut<'_, PyData>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
    tau: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let model = pair(m, &d)?;
    let (q, v, tau) = (
        m.configuration(q, "q")?,
        m.tangent(v, "v")?,
        m.tangent(tau, "tau")?,
    );
    guard(|| {
        let (q, v, tau) = (q.as_slice()?, v.as_slice()?, tau.as_slice()?);
        Ok(vector_out(
            py,
            mb::aba(model, &mut d.data, q, v, tau).as_slice(),
        ))
    })
}

/// Coriolis, centrifugal and gravity terms `h(q, v)`.
#[pyfunction]
fn nonlinear_effects<'py>(
    py: Python<'py>,
    m: &PyModel,
    mut d: PyRefMut<'_, PyData>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let model = pair(m, &d)?;
    let (q, v) = (m.configuration(q, "q")?, m.tangent(v, "v")?);
    guard(|| {
        let (q, v) = (q.as_slice()?, v.as_slice()?);
        Ok(vector_out(
            py,
            mb::nonlinear_effects(model, &mut d.data, q, v).as_slice(),
        ))
    })
}

/// Gravity torques `g(q)`.
#[pyfunction]
fn gravity_torques<'py>(
    py: Python<'py>,
    m: &PyModel,
    mut d: PyRefMut<'_, PyData>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let model = pair(m, &d)?;
    let q = m.configuration(q, "q")?;
    guard(|| {
        Ok(vector_out(
            py,
            mb::gravity_torques(model, &mut d.data, q.as_slice()?).as_slice(),
        ))
    })
}

/// Centre of mass, world frame, 3 values.
#[pyfunction]
fn center_of_mass<'py>(
    py: Python<'py>,
    m: &PyModel,
    mut d: PyRefMut<'_, PyData>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let model = pair(m, &d)?;
    let q = m.configuration(q, "q")?;
    guard(|| {
        let com = mb::center_of_mass(model, &mut d.data, q.as_slice()?);
        Ok(vector_out(py, com.as_slice()))
    })
}

/// CoM Jacobian, 3×nv, world axes.
#[pyfunction]
fn com_jacobian<'py>(
    py: Python<'py>,
    m: &PyModel,
    mut d: PyRefMut<'_, PyData>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let model = pair(m, &d)?;
    let q = m.configuration(q, "q")?;
    guard(|| {
        Ok(matrix_out(
            py,
            mb::com_jacobian(model, &mut d.data, q.as_slice()?),
        ))
    })
}

/// Placement of a frame (name or index) in the world: `(R, p)`, a 3×3 rotation and a position.
#[pyfunction]
fn frame_placement<'py>(
    py: Python<'py>,
    m: &PyModel,
    mut d: PyRefMut<'_, PyData>,
    q: &Bound<'py, PyAny>,
    frame: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyTuple>> {
    let model = pair(m, &d)?;
    let q = m.configuration(q, "q")?;
    let id = m.frame_index(frame)?;
    let (rotation, translation) = guard(|| {
        mb::forward_kinematics_positions(model, &mut d.data, q.as_slice()?);
        mb::update_frame_placements(model, &mut d.data);
        let placement = &d.data.o_m_f[id];
        Ok((placement.rotation, placement.translation))
    })?;
    PyTuple::new(
        py,
        [
            matrix_out(py, &rotation).into_any(),
            vector_out(py, translation.as_slice()).into_any(),
        ],
    )
}

/// Frame Jacobian, 6×nv, linear rows first, at the frame origin with world-aligned axes
/// (Pinocchio's LOCAL_WORLD_ALIGNED).
#[pyfunction]
fn frame_jacobian<'py>(
    py: Python<'py>,
    m: &PyModel,
    mut d: PyRefMut<'_, PyData>,
    q: &Bound<'py, PyAny>,
    frame: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let model = pair(m, &d)?;
    let q = m.configuration(q, "q")?;
    let id = m.frame_index(frame)?;
    guard(|| {
        let mut jacobian = Matrix6xX::zeros(model.nv());
        mb::compute_frame_jacobian(model, &mut d.data, q.as_slice()?, id, &mut jacobian);
        Ok(matrix_out(py, &jacobian))
    })
}

/// Centroidal momentum matrix `A_G`, 6×nv, linear rows first, about the CoM, world axes.
#[pyfunction]
fn centroidal_momentum_matrix<'py>(
    py: Python<'py>,
    m: &PyModel,
    mut d: PyRefMut<'_, PyData>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let model = pair(m, &d)?;
    let q = m.configuration(q, "q")?;
    guard(|| {
        Ok(matrix_out(
            py,
            mb::centroidal_momentum_matrix(model, &mut d.data, q.as_slice()?),
        ))
    })
}

/// Kinetic energy `½ vᵀ M(q) v`.
#[pyfunction]
fn kinetic_energy(
    m: &PyModel,
    mut d: PyRefMut<'_, PyData>,
    q: &Bound<'_, PyAny>,
    v: &Bound<'_, PyAny>,
) -> PyResult<f64> {
    let model = pair(m, &d)?;
    let (q, v) = (m.configuration(q, "q")?, m.tangent(v, "v")?);
    guard(|| {
        let (q, v) = (q.as_slice()?, v.as_slice()?);
        let zero = vec![0.0; model.nv()];
        mb::forward_kinematics(model, &mut d.data, q, v, &zero);
        Ok(mb::kinetic_energy(model, &d.data))
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    m.add_class::<PyData>()?;
    m.add_class::<PyJoint>()?;
    m.add_class::<PyFrame>()?;
    m.add_function(wrap_pyfunction!(crba, m)?)?;
    m.add_function(wrap_pyfunction!(rnea, m)?)?;
    m.add_function(wrap_pyfunction!(aba, m)?)?;
    m.add_function(wrap_pyfunction!(nonlinear_effects, m)?)?;
    m.add_function(wrap_pyfunction!(gravity_torques, m)?)?;
    m.add_function(wrap_pyfunction!(center_of_mass, m)?)?;
    m.add_function(wrap_pyfunction!(com_jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(frame_placement, m)?)?;
    m.add_function(wrap_pyfunction!(frame_jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(centroidal_momentum_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(kinetic_energy, m)?)?;
    Ok(())
}

//! `saffron inspect`: a URDF's model and its dynamics at one state, as one JSON object.

use crate::input::{load_model, state_vector, LoadArgs};
use clap::Args;
use nalgebra::{DVector, Dim, Matrix, Matrix6xX, RawStorage};
use saffron_multibody::{self as mb, state, Data, Model};
use serde_json::{json, Map, Value};
use std::path::PathBuf;

#[derive(Args)]
pub struct InspectArgs {
    /// The robot's URDF file.
    model: PathBuf,
    /// How the root link is attached: fixed, free-flyer, prismatic-x|y|z, revolute-x|y|z,
    /// prismatic:X,Y,Z, revolute:X,Y,Z.
    #[arg(long, default_value = "fixed")]
    root: String,
    /// Configuration q (comma-separated, nq entries); neutral when omitted.
    #[arg(long, allow_hyphen_values = true)]
    q: Option<String>,
    /// Velocity v (nv entries); zero when omitted.
    #[arg(long, allow_hyphen_values = true)]
    v: Option<String>,
    /// Acceleration for inverse dynamics (nv entries).
    #[arg(long, allow_hyphen_values = true)]
    a: Option<String>,
    /// Joint torques for forward dynamics (nv entries).
    #[arg(long, allow_hyphen_values = true)]
    tau: Option<String>,
    #[command(flatten)]
    load: LoadArgs,
    /// Print every quantity as one JSON object (otherwise a short summary).
    #[arg(long)]
    json: bool,
}

/// `m` as JSON rows; an error naming `what` if an entry is not finite (JSON would print it
/// as `null`).
fn rows<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    what: &str,
    m: &Matrix<f64, R, C, S>,
) -> Result<Value, String> {
    finite(what, m.iter().copied())?;
    Ok(Value::Array(
        (0..m.nrows())
            .map(|i| json!(m.row(i).iter().collect::<Vec<_>>()))
            .collect(),
    ))
}

/// `v` as a JSON array, checked as [`rows`] checks.
fn vector<R: Dim, S: RawStorage<f64, R>>(
    what: &str,
    v: &Matrix<f64, R, nalgebra::U1, S>,
) -> Result<Value, String> {
    finite(what, v.iter().copied())?;
    Ok(json!(v.iter().collect::<Vec<_>>()))
}

/// An error naming `what` and the first entry that is not finite.
fn finite(what: &str, values: impl Iterator<Item = f64>) -> Result<(), String> {
    match values.enumerate().find(|(_, x)| !x.is_finite()) {
        Some((i, x)) => Err(format!(
            "{what} is not finite at this state (entry {i} is {x})"
        )),
        None => Ok(()),
    }
}

fn joints(model: &Model) -> Value {
    Value::Array(
        model
            .joints()
            .iter()
            .map(|j| {
                json!({
                    "name": j.name, "type": j.kind.type_name(),
                    "idx_q": j.idx_q, "nq": j.nq(), "idx_v": j.idx_v, "nv": j.nv(),
                    "mimic": j.mimic.as_ref().map(|m| json!({
                        "joint": m.joint, "multiplier": m.multiplier, "offset": m.offset
                    })),
                })
            })
            .collect(),
    )
}

fn frames(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<Value, String> {
    mb::compute_joint_jacobians(model, data, q);
    mb::update_frame_placements(model, data);
    let mut jacobian = Matrix6xX::zeros(model.nv());
    let mut out = Map::new();
    for (id, frame) in model.frames().iter().enumerate() {
        mb::frame_jacobian(model, data, id, &mut jacobian);
        let placement = data.o_m_f[id];
        let what = |quantity: &str| format!("frame '{}' {quantity}", frame.name);
        out.insert(
            frame.name.clone(),
            json!({
                "translation": vector(&what("translation"), &placement.translation)?,
                "rotation": rows(&what("rotation"), &placement.rotation)?,
                "jacobian": rows(&what("jacobian"), &jacobian)?,
            }),
        );
    }
    mb::forward_kinematics_bias(model, data, q, v);
    for (id, frame) in model.frames().iter().enumerate() {
        let bias = mb::frame_bias_acceleration(model, data, id);
        let what = format!("frame '{}' bias_acceleration", frame.name);
        out[&frame.name]["bias_acceleration"] = vector(&what, &bias)?;
    }
    Ok(Value::Object(out))
}

pub fn run(args: &InspectArgs) -> Result<String, String> {
    let model = load_model(&args.model, &args.root, &args.load)?;
    let file = args.model.display();
    let with_file = |e: String| format!("{file}: {e}");
    let zeros = || DVector::zeros(model.nv());
    let check_q = |n, x: &[f64]| state::check_configuration(&model, n, x);
    let check_t = |n, x: &[f64]| state::check_tangent(&model, n, x);
    let q = state_vector("--q", args.q.as_deref(), model.neutral(), check_q).map_err(with_file)?;
    let v = state_vector("--v", args.v.as_deref(), zeros(), check_t).map_err(with_file)?;
    let a = args
        .a
        .as_deref()
        .map(|a| state_vector("--a", Some(a), zeros(), check_t))
        .transpose()
        .map_err(with_file)?;
    let tau = args
        .tau
        .as_deref()
        .map(|t| state_vector("--tau", Some(t), zeros(), check_t))
        .transpose()
        .map_err(with_file)?;
    let (q, v) = (q.as_slice(), v.as_slice());

    if !args.json {
        return Ok(summary(&model));
    }
    let mut data = Data::new(&model);
    dynamics(&model, &mut data, q, v, a.as_ref(), tau.as_ref()).map_err(with_file)
}

/// The `--json` output: every quantity at the state, each checked finite.
fn dynamics(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: Option<&DVector<f64>>,
    tau: Option<&DVector<f64>>,
) -> Result<String, String> {
    let mut out = Map::new();
    out.insert("robot".into(), json!(model.name));
    out.insert("nq".into(), json!(model.nq()));
    out.insert("nv".into(), json!(model.nv()));
    out.insert("total_mass".into(), json!(model.total_mass()));
    out.insert("joints".into(), joints(model));
    out.insert("q".into(), json!(q));
    out.insert("v".into(), json!(v));
    let m = mb::crba(model, data, q);
    out.insert("mass_matrix".into(), rows("mass_matrix", m)?);
    let h = mb::nonlinear_effects(model, data, q, v);
    out.insert("nonlinear_effects".into(), vector("nonlinear_effects", h)?);
    let g = mb::gravity_torques(model, data, q);
    out.insert("gravity_torques".into(), vector("gravity_torques", g)?);
    if let Some(a) = a {
        let tau = mb::rnea(model, data, q, v, a.as_slice());
        out.insert("inverse_dynamics".into(), vector("inverse_dynamics", tau)?);
    }
    if let Some(tau) = tau {
        let a = mb::aba(model, data, q, v, tau.as_slice());
        out.insert("forward_dynamics".into(), vector("forward_dynamics", a)?);
    }
    mb::forward_kinematics_bias(model, data, q, v);
    let energy = mb::kinetic_energy(model, data);
    finite("kinetic_energy", std::iter::once(energy))?;
    out.insert("kinetic_energy".into(), json!(energy));
    let com = mb::center_of_mass(model, data, q);
    out.insert("com".into(), vector("com", &com)?);
    let jacobian = mb::com_jacobian(model, data, q);
    out.insert("com_jacobian".into(), rows("com_jacobian", jacobian)?);
    let bias = mb::com_bias_acceleration(model, data, q, v);
    out.insert(
        "com_bias_acceleration".into(),
        vector("com_bias_acceleration", &bias)?,
    );
    let centroidal = mb::centroidal_momentum_matrix(model, data, q);
    out.insert(
        "centroidal_momentum_matrix".into(),
        rows("centroidal_momentum_matrix", centroidal)?,
    );
    out.insert("frames".into(), frames(model, data, q, v)?);
    serde_json::to_string(&Value::Object(out)).map_err(|e| e.to_string())
}

/// A human-readable overview: sizes, mass and the joint table.
fn summary(model: &Model) -> String {
    let mut text = format!(
        "{}: nq = {}, nv = {}, total mass = {:.3} kg, {} frames\n{:<32} {:<11} {:>5} {:>5}  mimic\n",
        model.name,
        model.nq(),
        model.nv(),
        model.total_mass(),
        model.frames().len(),
        "joint",
        "type",
        "idx_q",
        "idx_v"
    );
    for j in model.joints() {
        let mimic = j.mimic.as_ref().map_or(String::new(), |m| m.joint.clone());
        text += &format!(
            "{:<32} {:<11} {:>5} {:>5}  {mimic}\n",
            j.name,
            j.kind.type_name(),
            j.idx_q,
            j.idx_v
        );
    }
    text += "(--json prints M, h, gravity, CoM, Jacobians, A_G and every frame)";
    text
}

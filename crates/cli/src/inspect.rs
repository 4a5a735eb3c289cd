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

fn rows<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| json!(m.row(i).iter().collect::<Vec<_>>()))
            .collect(),
    )
}

fn vector<R: Dim, S: RawStorage<f64, R>>(v: &Matrix<f64, R, nalgebra::U1, S>) -> Value {
    json!(v.iter().collect::<Vec<_>>())
}

fn joints(model: &Model) -> Value {
    Value::Array(
        model
            .joints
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

fn frames(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Value {
    mb::compute_joint_jacobians(model, data, q);
    mb::update_frame_placements(model, data);
    let mut jacobian = Matrix6xX::zeros(model.nv);
    let mut out = Map::new();
    for (id, frame) in model.frames.iter().enumerate() {
        mb::frame_jacobian(model, data, id, &mut jacobian);
        let placement = data.o_m_f[id];
        out.insert(
            frame.name.clone(),
            json!({
                "translation": vector(&placement.translation),
                "rotation": rows(&placement.rotation),
                "jacobian": rows(&jacobian),
            }),
        );
    }
    mb::forward_kinematics_bias(model, data, q, v);
    for (id, frame) in model.frames.iter().enumerate() {
        let bias = mb::frame_bias_acceleration(model, data, id);
        out[&frame.name]["bias_acceleration"] = vector(&bias);
    }
    Value::Object(out)
}

pub fn run(args: &InspectArgs) -> Result<String, String> {
    let model = load_model(&args.model, &args.root, &args.load)?;
    let file = args.model.display();
    let with_file = |e: String| format!("{file}: {e}");
    let zeros = || DVector::zeros(model.nv);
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
    let mut out = Map::new();
    out.insert("robot".into(), json!(model.name));
    out.insert("nq".into(), json!(model.nq));
    out.insert("nv".into(), json!(model.nv));
    out.insert("total_mass".into(), json!(model.total_mass()));
    out.insert("joints".into(), joints(&model));
    out.insert("q".into(), json!(q));
    out.insert("v".into(), json!(v));
    out.insert("mass_matrix".into(), rows(mb::crba(&model, &mut data, q)));
    out.insert(
        "nonlinear_effects".into(),
        vector(mb::nonlinear_effects(&model, &mut data, q, v)),
    );
    out.insert(
        "gravity_torques".into(),
        vector(mb::gravity_torques(&model, &mut data, q)),
    );
    if let Some(a) = &a {
        out.insert(
            "inverse_dynamics".into(),
            vector(mb::rnea(&model, &mut data, q, v, a.as_slice())),
        );
    }
    if let Some(tau) = &tau {
        out.insert(
            "forward_dynamics".into(),
            vector(mb::aba(&model, &mut data, q, v, tau.as_slice())),
        );
    }
    mb::forward_kinematics_bias(&model, &mut data, q, v);
    out.insert(
        "kinetic_energy".into(),
        json!(mb::kinetic_energy(&model, &data)),
    );
    out.insert(
        "com".into(),
        vector(&mb::center_of_mass(&model, &mut data, q)),
    );
    out.insert(
        "com_jacobian".into(),
        rows(mb::com_jacobian(&model, &mut data, q)),
    );
    out.insert(
        "com_bias_acceleration".into(),
        vector(&mb::com_bias_acceleration(&model, &mut data, q, v)),
    );
    out.insert(
        "centroidal_momentum_matrix".into(),
        rows(mb::centroidal_momentum_matrix(&model, &mut data, q)),
    );
    out.insert("frames".into(), frames(&model, &mut data, q, v));
    serde_json::to_string(&Value::Object(out)).map_err(|e| e.to_string())
}

/// A human-readable overview: sizes, mass and the joint table.
fn summary(model: &Model) -> String {
    let mut text = format!(
        "{}: nq = {}, nv = {}, total mass = {:.3} kg, {} frames\n{:<32} {:<11} {:>5} {:>5}  mimic\n",
        model.name,
        model.nq,
        model.nv,
        model.total_mass(),
        model.frames.len(),
        "joint",
        "type",
        "idx_q",
        "idx_v"
    );
    for j in &model.joints {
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

//! Prints, as one JSON object, a URDF's dynamics at the neutral configuration with a
//! free-flyer root: `nq`, `nv`, `joints` (name, idx_v, nv), `mass_matrix` (rows),
//! `gravity_torques`, `com`, and the load `warnings`; the keys are those of
//! `saffron inspect --json`. Used by `tools/example_robot_data/check_all.py`.
//!
//! `cargo run -p saffron-multibody --example dump_dynamics -- ROBOT.urdf`

use saffron_multibody::{
    center_of_mass, crba, gravity_torques, load_urdf_with, Data, LoadOptions, Root,
};
use std::process::ExitCode;

/// A JSON array of numbers (`{:?}` of an `f64` is its shortest exact form).
fn numbers<'a>(values: impl IntoIterator<Item = &'a f64>) -> String {
    let items: Vec<String> = values.into_iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(","))
}

/// A JSON string (names and messages: quotes, backslashes and control characters escaped).
fn string(text: &str) -> String {
    let mut out = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn main() -> ExitCode {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: dump_dynamics ROBOT.urdf");
        return ExitCode::from(2);
    };
    let (model, warnings) = match load_urdf_with(&path, &LoadOptions::new(Root::FreeFlyer)) {
        Ok(loaded) => loaded,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let mut data = Data::new(&model);
    let q = model.neutral();
    let q = q.as_slice();
    let mass = crba(&model, &mut data, q).clone();
    let rows: Vec<String> = mass.row_iter().map(|r| numbers(r.iter())).collect();
    let gravity = gravity_torques(&model, &mut data, q).clone();
    let com = center_of_mass(&model, &mut data, q);
    let joints: Vec<String> = model
        .joints()
        .iter()
        .map(|j| {
            let name = string(&j.name);
            format!(r#"{{"name":{name},"idx_v":{},"nv":{}}}"#, j.idx_v, j.nv())
        })
        .collect();
    let warnings: Vec<String> = warnings.iter().map(|w| string(&w.to_string())).collect();
    println!(
        r#"{{"nq":{},"nv":{},"joints":[{}],"mass_matrix":[{}],"gravity_torques":{},"com":{},"warnings":[{}]}}"#,
        model.nq(),
        model.nv(),
        joints.join(","),
        rows.join(","),
        numbers(gravity.iter()),
        numbers(com.iter()),
        warnings.join(",")
    );
    ExitCode::SUCCESS
}

//! Recording a SAFF run: the trunk and the foot as two boxes sliding on a vertical rail.

use crate::recording::{
    pack_poses, round, Body, BodyShape, Configuration, Geometry, GroundInfo, Recording, Series,
    FORMAT, VERSION,
};
use saffron_scenario::run_error::RunError;
use saffron_scenario::saff_run::{scenario_model, SaffRun};
use saffron_scenario::saff_scenario::SaffScenario;

/// Edge of the trunk's box, m (centred on the trunk's point mass).
pub const TRUNK_BOX: f64 = 0.3;
/// Edge of the foot's box, m (its bottom face at the foot's point).
pub const FOOT_BOX: f64 = 0.1;
/// Radius of the rail the two boxes slide on, m.
const RAIL_RADIUS: f64 = 0.01;

/// Records a SAFF run of `scenario` at `fps` frames per second: the frames are the first rows
/// at or after each multiple of `1/fps` and the last row. `title` names the run in the replay.
///
/// # Errors
/// The scenario's model does not load.
pub fn record_saff(
    scenario: &SaffScenario,
    run: &SaffRun,
    title: &str,
    fps: f64,
) -> Result<Recording, RunError> {
    let (_, params) = scenario_model(scenario)?;
    let frame_dt = 1.0 / fps;
    let mut picked = Vec::new();
    let mut next = 0;
    for (i, row) in run.rows.iter().enumerate() {
        if row.t >= next as f64 * frame_dt - 1e-9 {
            picked.push(i);
            next = (row.t / frame_dt + 1e-6).floor() as usize + 1;
        }
    }
    if let Some(last) = run.rows.len().checked_sub(1) {
        if picked
            .last()
            .is_some_and(|&p| p != last && run.rows[p].t < run.rows[last].t)
        {
            picked.push(last);
        }
    }
    let drop = scenario.ground.map_or(0.0, |g| g.1);
    let rail_length =
        2.0 * TRUNK_BOX + drop + run.rows.iter().map(|r| r.z_trunk).fold(0.0, f64::max);
    let identity = |z: f64| [0.0, 0.0, z, 0.0, 0.0, 0.0, 1.0];
    let box_shape = |edge: f64, z: f64, rgba: Option<[f64; 4]>| BodyShape {
        pose: identity(z),
        geometry: Geometry::Box { size: [edge; 3] },
        rgba,
    };
    let rail = BodyShape {
        pose: [
            -TRUNK_BOX,
            0.0,
            rail_length / 2.0 - drop,
            0.0,
            0.0,
            0.0,
            1.0,
        ],
        geometry: Geometry::Cylinder {
            radius: RAIL_RADIUS,
            length: rail_length,
        },
        rgba: None,
    };
    let bodies = vec![
        Body {
            name: "trunk".into(),
            shapes: vec![box_shape(TRUNK_BOX, 0.0, None)],
        },
        Body {
            name: "foot".into(),
            shapes: vec![box_shape(
                FOOT_BOX,
                FOOT_BOX / 2.0,
                Some([0.6, 0.6, 0.6, 1.0]),
            )],
        },
    ];
    let mut poses = Vec::new();
    for &i in &picked {
        let r = &run.rows[i];
        poses.push(identity(r.z_trunk));
        poses.push(identity(r.z_foot));
    }
    let (poses, position_unit) = pack_poses(&poses);
    let rows = || picked.iter().map(|&i| &run.rows[i]);
    Ok(Recording {
        format: FORMAT.into(),
        version: VERSION,
        title: title.into(),
        times: rows().map(|r| round(r.t, 1e-6)).collect(),
        bodies,
        scenery: vec![rail],
        poses,
        position_unit,
        com: rows().map(|r| [0.0, 0.0, round(r.z_com, 1e-4)]).collect(),
        contacts: rows()
            .map(|r| {
                if r.contact && r.w_foot > 0.0 {
                    vec![[
                        0.0,
                        0.0,
                        round(r.z_foot, 1e-4),
                        0.0,
                        0.0,
                        round(r.w_foot, 0.1),
                    ]]
                } else {
                    Vec::new()
                }
            })
            .collect(),
        ground: GroundInfo {
            breaks_at: scenario.ground.map(|g| g.0),
            drop,
        },
        landing: run
            .landings
            .iter()
            .copied()
            .find(|&t| run.break_time.is_some_and(|tb| t > tb)),
        plots: vec![Series {
            name: "z_R − z_R,ref".into(),
            unit: "mm".into(),
            values: rows()
                .map(|r| round((r.z_r - r.z_r_ref) * 1e3, 0.01))
                .collect(),
        }],
        weight: (params.m_trunk + params.m_foot) * params.gravity,
        configuration: Some(Configuration {
            names: vec!["z_trunk".into(), "z_foot".into()],
            q: rows().map(|r| vec![r.z_trunk, r.z_foot]).collect(),
        }),
        error: run.error.clone(),
    })
}

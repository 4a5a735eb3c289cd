//! The figure of a whole-body run: CoM, relative CoM-to-foot error, base tilt, torque use and
//! feet in contact.

use super::axis::pad_range;
use super::figure::{
    airborne_intervals, write, Event, Frame, Panel, Series, BLUE, GREEN, GROUND, ORANGE, PURPLE,
    RED_,
};
use saffron_scenario::whole_body_run::{WholeBodyRow, WholeBodyRun};
use std::path::Path;

/// Writes the figure of a whole-body run: CoM, relative CoM-to-foot error, base tilt, torque
/// use and feet in contact over one time axis, the ground break and the landing marked, the
/// airborne phase shaded. The same conventions as [`plot_saff`](super::plot_saff).
pub fn plot_whole_body(run: &WholeBodyRun, title: &str, path: &Path) -> Result<(), String> {
    let rows: Vec<&WholeBodyRow> = run.rows.iter().filter(|r| r.t.is_finite()).collect();
    let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
        return Err("nothing to plot: the run has no rows".to_string());
    };
    let frame = frame(run, &rows, (first.t, last.t));
    write(&panels(&rows), &frame, title, run.error.as_deref(), path)
}

/// The time range from `first` to `last` (padded if they are equal), the ground break and
/// landing markers, and the intervals with no foot in contact.
fn frame(run: &WholeBodyRun, rows: &[&WholeBodyRow], (first, last): (f64, f64)) -> Frame {
    let t = if last > first {
        (first, last)
    } else {
        pad_range(first, last, 0.05)
    };
    let mut events = Vec::new();
    if let Some(tb) = run.break_time.filter(|x| *x >= t.0 && *x <= t.1) {
        events.push(Event {
            t: tb,
            label: "ground breaks",
        });
    }
    if let Some(tl) = run.landing {
        events.push(Event {
            t: tl,
            label: "landing",
        });
    }
    let airborne = airborne_intervals(rows.iter().map(|r| (r.t, r.feet_in_contact == 0)), t.1);
    Frame {
        t,
        events,
        airborne,
    }
}

fn panels(rows: &[&WholeBodyRow]) -> Vec<Panel> {
    let col = |f: &dyn Fn(&WholeBodyRow) -> f64| rows.iter().map(|r| (r.t, f(r))).collect();
    let line = Series::line;
    let panel = |title: &str, y_desc, series| Panel {
        title: title.into(),
        y_desc,
        series,
        log_if_positive: false,
    };
    vec![
        panel(
            "Centre of mass",
            "[m]",
            vec![
                line("x", BLUE, col(&|r| r.com.x)),
                line("y", ORANGE, col(&|r| r.com.y)),
                line("z", GREEN, col(&|r| r.com.z)),
            ],
        ),
        panel(
            "Relative CoM-to-stance-foot error",
            "[m]",
            vec![line("", PURPLE, col(&|r| r.rel_error))],
        ),
        panel(
            "Base tilt",
            "[deg]",
            vec![
                line("roll", BLUE, col(&|r| r.base_roll.to_degrees())),
                line("pitch", RED_, col(&|r| r.base_pitch.to_degrees())),
            ],
        ),
        panel(
            "Torque use  max |τ_i| / limit_i",
            "[-]",
            vec![line("", GREEN, col(&|r| r.max_tau_ratio))],
        ),
        panel(
            "Feet in contact",
            "[-]",
            vec![line("", GROUND, col(&|r| r.feet_in_contact as f64))],
        ),
    ]
}

//! The figure of a SAFF run, after Fig. 2 and 3 of the paper: the CoM-to-foot height `z_R`
//! and its reference, the absolute CoM and foot heights over the ground, the joint force, the
//! contact force and the controller's Lyapunov function.

use super::axis::pad_range;
use super::figure::{
    airborne_intervals, usable, write, Event, Frame, Panel, Series, BLUE, GREEN, GROUND, ORANGE,
    PURPLE, RED_,
};
use plotters::style::colors::BLACK;
use saffron_scenario::saff_run::{SaffRow, SaffRun};
use std::path::Path;

/// Panel titles, top to bottom (the Lyapunov panel gets its scale appended).
const PANEL_TITLES: [&str; 5] = [
    "CoM height above the foot  z_R = z_com − z_foot",
    "Absolute heights",
    "Joint force",
    "Contact force",
    "Controller Lyapunov function",
];

/// Writes the figure of `run` as an SVG file at `path` (about 1000 × 1100 px). A run stopped by
/// an error is plotted up to where it stopped, with `stopped: <error>` under the title.
/// Non-finite values are left out of the lines and of the axis ranges; constant series get a
/// padded range. Fails only on a run without any row at a finite time, or if the file cannot
/// be written.
pub fn plot_saff(run: &SaffRun, title: &str, path: &Path) -> Result<(), String> {
    let rows: Vec<&SaffRow> = run.rows.iter().filter(|r| r.t.is_finite()).collect();
    if rows.is_empty() {
        return Err(if run.rows.is_empty() {
            "nothing to plot: the run has no rows".to_string()
        } else {
            "nothing to plot: no row has a finite time".to_string()
        });
    }
    let frame = frame(run, &rows);
    let panels = panels(run, &rows, frame.t);
    write(&panels, &frame, title, run.error.as_deref(), path)
}

fn frame(run: &SaffRun, rows: &[&SaffRow]) -> Frame {
    let lo = rows.iter().map(|r| r.t).fold(f64::INFINITY, f64::min);
    let hi = rows.iter().map(|r| r.t).fold(f64::NEG_INFINITY, f64::max);
    let t = if hi - lo > 1e-9 * lo.abs().max(hi.abs()).max(1.0) {
        (lo, hi)
    } else {
        pad_range(lo, hi, 0.05)
    };
    let inside = |x: f64| x.is_finite() && x >= t.0 && x <= t.1;
    let mut events = Vec::new();
    if let Some(tb) = run.break_time.filter(|&x| inside(x)) {
        events.push(Event {
            t: tb,
            label: "ground breaks",
        });
    }
    for &tl in run.landings.iter().filter(|&&x| inside(x)) {
        events.push(Event {
            t: tl,
            label: "landing",
        });
    }
    events.sort_by(|a, b| a.t.total_cmp(&b.t));
    let airborne = airborne_intervals(rows.iter().map(|r| (r.t, !r.contact)), hi);
    Frame {
        t,
        events,
        airborne,
    }
}

/// The ground under the foot: height 0 until the ground breaks, then the foot height at the
/// first landing after the break (nothing drawn after the break if the foot never lands).
fn ground_line(run: &SaffRun, rows: &[&SaffRow], (t0, t1): (f64, f64)) -> Vec<(f64, f64)> {
    let Some(tb) = run.break_time.filter(|x| x.is_finite()) else {
        return vec![(t0, 0.0), (t1, 0.0)];
    };
    let mut line = Vec::new();
    if tb > t0 {
        line.extend([(t0, 0.0), (tb.min(t1), 0.0)]);
    }
    let landing = run
        .landings
        .iter()
        .copied()
        .find(|&t| t.is_finite() && t >= tb);
    let lower = landing.and_then(|tl| {
        let after = rows.iter().filter(|r| r.t >= tl);
        after.map(|r| r.z_foot).find(|&z| usable(z))
    });
    if let (Some(z), true) = (lower, tb < t1) {
        line.extend([(tb, f64::NAN), (tb.max(t0), z), (t1, z)]);
    }
    line
}

fn panels(run: &SaffRun, rows: &[&SaffRow], t: (f64, f64)) -> Vec<Panel> {
    let col = |f: fn(&SaffRow) -> f64| rows.iter().map(|r| (r.t, f(r))).collect::<Vec<_>>();
    let line = Series::line;
    vec![
        Panel {
            title: PANEL_TITLES[0].into(),
            y_desc: "z_R [m]",
            series: vec![
                line("z_R", BLUE, col(|r| r.z_r)),
                Series {
                    dashed: true,
                    width: 2,
                    ..line("z_R,ref", BLACK, col(|r| r.z_r_ref))
                },
            ],
            log_if_positive: false,
        },
        Panel {
            title: PANEL_TITLES[1].into(),
            y_desc: "height [m]",
            series: vec![
                Series {
                    width: 3,
                    ..line("ground", GROUND, ground_line(run, rows, t))
                },
                line("z_com", BLUE, col(|r| r.z_com)),
                line("z_foot", ORANGE, col(|r| r.z_foot)),
            ],
            log_if_positive: false,
        },
        Panel {
            title: PANEL_TITLES[2].into(),
            y_desc: "τ [N]",
            series: vec![line("", GREEN, col(|r| r.tau))],
            log_if_positive: false,
        },
        Panel {
            title: PANEL_TITLES[3].into(),
            y_desc: "w_foot [N]",
            series: vec![line("", RED_, col(|r| r.w_foot))],
            log_if_positive: false,
        },
        Panel {
            title: PANEL_TITLES[4].into(),
            y_desc: "V [J]",
            series: vec![line("", PURPLE, col(|r| r.lyapunov))],
            log_if_positive: true,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.81;

    /// 3 s at 1 ms: z_R converging from 0.9 m to 1 m (critically damped), the ground breaking
    /// at 1 s, a 0.6 s free fall of about 1.8 m, the landing at 1.6 s and a recovery.
    fn synthetic_run() -> SaffRun {
        let (m1, m2) = (40.0, 10.0);
        let m = m1 + m2;
        let (t_break, t_land) = (1.0, 1.6);
        let drop = 0.5 * G * (t_land - t_break) * (t_land - t_break);
        let omega = 12.0;
        let k = m2 * m / m1 * omega * omega;
        // Critically damped approach of `target` from `start`, from time `since`.
        let approach = |t: f64, since: f64, start: f64, target: f64| {
            let s = omega * (t - since);
            target + (start - target) * (1.0 + s) * (-s).exp()
        };
        let over = m2 * G / k; // over-stretching during the fall
        let mut rows = Vec::new();
        for i in 0..=3000 {
            let t = i as f64 * 1e-3;
            let (z_r, z_foot, contact) = if t < t_break {
                (approach(t, 0.0, 0.9, 1.0), 0.0, true)
            } else if t < t_land {
                let tf = t - t_break;
                (
                    approach(t, t_break, approach(t_break, 0.0, 0.9, 1.0), 1.0 + over),
                    -0.5 * G * tf * tf,
                    false,
                )
            } else {
                (approach(t, t_land, 1.0 + over, 1.0), -drop, true)
            };
            let e = z_r - 1.0;
            let impact = if (t_land..t_land + 0.05).contains(&t) {
                4000.0 * (-(t - t_land) / 0.01).exp()
            } else {
                0.0
            };
            let w_foot = if contact { m * G + impact } else { 0.0 };
            rows.push(SaffRow {
                t,
                z_trunk: z_foot + z_r * m / m1,
                z_foot,
                z_com: z_foot + z_r,
                z_r,
                z_r_ref: 1.0,
                vz_trunk: 0.0,
                vz_foot: 0.0,
                tau: m1 * G * if contact { 1.0 } else { 0.2 } + k * e + 0.8 * impact,
                w_foot,
                contact,
                lyapunov: 0.5 * k * e * e + 1e-6,
            });
        }
        SaffRun {
            rows,
            break_time: Some(t_break),
            landings: vec![t_land],
            lift_offs: vec![t_break],
            ..SaffRun::default()
        }
    }

    fn plot_to_string(run: &SaffRun, title: &str, name: &str) -> String {
        let path = std::env::temp_dir().join(name);
        plot_saff(run, title, &path).unwrap();
        std::fs::read_to_string(&path).unwrap()
    }

    #[test]
    fn writes_the_five_panels_with_markers() {
        let svg = plot_to_string(
            &synthetic_run(),
            "SAFF: standing – falling – standing (RCF)",
            "saff_plot_test.svg",
        );
        assert!(svg.starts_with("<svg"));
        for title in PANEL_TITLES {
            assert!(svg.contains(title), "missing panel title {title:?}");
        }
        for label in [
            "ground breaks",
            "landing",
            "time t [s]",
            "z_R,ref",
            "z_foot",
            "ground",
            "(log scale)",
        ] {
            assert!(svg.contains(label), "missing {label:?}");
        }
        // One marker label per panel for each event.
        assert_eq!(svg.matches("ground breaks").count(), 5);
    }

    #[test]
    fn degenerate_runs_do_not_panic() {
        let empty = SaffRun::default();
        let e = plot_saff(
            &empty,
            "empty",
            &std::env::temp_dir().join("saff_plot_empty.svg"),
        )
        .unwrap_err();
        assert!(e.contains("no rows"), "{e}");

        let mut run = synthetic_run();
        run.rows.truncate(1);
        run.break_time = Some(5.0); // beyond the data
        plot_to_string(&run, "single row", "saff_plot_single.svg");

        let mut run = synthetic_run();
        for (i, r) in run.rows.iter_mut().enumerate() {
            r.tau = 7.0; // constant
            r.w_foot = f64::NAN; // nothing finite
            r.z_foot = if i % 100 == 0 {
                f64::INFINITY
            } else {
                r.z_foot
            };
            r.lyapunov = if i == 10 { f64::NAN } else { 0.0 }; // not positive: linear
        }
        run.rows[0].t = f64::NAN;
        run.error = Some("controller: singular <task> mass".into());
        let svg = plot_to_string(&run, "degenerate", "saff_plot_degenerate.svg");
        assert!(svg.contains("stopped: controller: singular &lt;task&gt; mass"));
        assert!(svg.contains("no finite values"));
        assert!(svg.contains("(linear scale)"));

        let mut run = synthetic_run();
        run.rows.iter_mut().for_each(|r| r.t = f64::NAN);
        assert!(plot_saff(&run, "x", &std::env::temp_dir().join("saff_plot_nan.svg")).is_err());
    }

    #[test]
    fn unwritable_path_is_an_error() {
        let run = synthetic_run();
        let e = plot_saff(&run, "x", Path::new("/nonexistent-dir/x/plot.svg")).unwrap_err();
        assert!(e.contains("cannot write the plot"), "{e}");
    }
}

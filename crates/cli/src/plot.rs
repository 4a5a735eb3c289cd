//! The SVG figure of a SAFF run, after Fig. 2 and 3 of the paper: the CoM-to-foot height `z_R`
//! and its reference, the absolute CoM and foot heights over the ground, the joint force, the
//! contact force and the controller's Lyapunov function, stacked over one time axis, with the
//! ground break and every landing marked on each panel and the airborne phases shaded.
//!
//! Labels are written as SVG `<text>` elements and laid out with plotters' built-in size
//! estimate, so no font is needed to build the program or to write the figure: the SVG viewer
//! renders the text with its own sans-serif font.

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use saffron_sim::saff_run::{SaffRow, SaffRun};
use saffron_sim::whole_body_run::{WholeBodyRow, WholeBodyRun};
use std::path::Path;

const WIDTH: u32 = 1000;
const HEIGHT: u32 = 1100;
const FONT: &str = "sans-serif";
/// Room for the y tick labels and the y label, the same on every panel so that they align.
const Y_LABEL_AREA: u32 = 85;
/// Room for the time tick labels and the time label under the bottom panel.
const X_LABEL_AREA: u32 = 58;
const RIGHT_MARGIN: u32 = 28;
/// Values of larger magnitude are left out like NaN (a diverged simulation), so that the axis
/// arithmetic stays finite.
const HUGE: f64 = 1e100;
/// Points kept per line: a long run is reduced to the minimum and maximum of each of this many
/// time buckets, which draws the same picture with a bounded file size.
const BUCKETS: usize = 2000;

/// Panel titles, top to bottom (the Lyapunov panel gets its scale appended).
pub(crate) const PANEL_TITLES: [&str; 5] = [
    "CoM height above the foot  z_R = z_com − z_foot",
    "Absolute heights",
    "Joint force",
    "Contact force",
    "Controller Lyapunov function",
];

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(230, 115, 0);
const GREEN: RGBColor = RGBColor(44, 150, 44);
const RED_: RGBColor = RGBColor(200, 35, 40);
const PURPLE: RGBColor = RGBColor(130, 80, 180);
const GROUND: RGBColor = RGBColor(140, 100, 60);
const EVENT: RGBColor = RGBColor(90, 90, 90);
const AIRBORNE: RGBAColor = RGBAColor(100, 149, 237, 0.13);

/// One line of a panel; a non-finite value breaks the line.
struct Series {
    /// Legend entry; empty for none.
    label: &'static str,
    color: RGBColor,
    width: u32,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

struct Panel {
    title: String,
    y_desc: &'static str,
    series: Vec<Series>,
    /// Use a log scale if every drawn value is positive.
    log_if_positive: bool,
}

/// A vertical marker: the ground break or a landing.
struct Event {
    t: f64,
    label: &'static str,
}

/// What all panels share: the time range, the markers and the airborne intervals.
struct Frame {
    t: (f64, f64),
    events: Vec<Event>,
    airborne: Vec<(f64, f64)>,
}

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
    draw(&panels, &frame, title, run.error.as_deref(), path)
        .map_err(|e| format!("cannot write the plot {}: {e}", path.display()))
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

/// The `(start, end)` intervals of consecutive `(t, airborne)` samples that are airborne; an
/// interval still open at the last sample ends at `end`.
fn airborne_intervals(samples: impl Iterator<Item = (f64, bool)>, end: f64) -> Vec<(f64, f64)> {
    let mut intervals = Vec::new();
    let mut start: Option<f64> = None;
    for (t, airborne) in samples {
        match (airborne, start) {
            (true, None) => start = Some(t),
            (false, Some(s)) => {
                intervals.push((s, t));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        intervals.push((s, end));
    }
    intervals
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
    let line = |label, color, points| Series {
        label,
        color,
        width: 2,
        dashed: false,
        points,
    };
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

/// Writes the figure of a whole-body run: CoM, relative CoM-to-foot error, base tilt, torque
/// use and feet in contact over one time axis, the ground break and the landing marked, the
/// airborne phase shaded. The same conventions as [`plot_saff`].
pub fn plot_whole_body(run: &WholeBodyRun, title: &str, path: &Path) -> Result<(), String> {
    let rows: Vec<&WholeBodyRow> = run.rows.iter().filter(|r| r.t.is_finite()).collect();
    let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
        return Err("nothing to plot: the run has no rows".to_string());
    };
    let t = if last.t > first.t {
        (first.t, last.t)
    } else {
        pad_range(first.t, last.t, 0.05)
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
    let frame = Frame {
        t,
        events,
        airborne,
    };
    let col = |f: &dyn Fn(&WholeBodyRow) -> f64| rows.iter().map(|r| (r.t, f(r))).collect();
    let line = |label, color, points| Series {
        label,
        color,
        width: 2,
        dashed: false,
        points,
    };
    let panel = |title: &str, y_desc, series| Panel {
        title: title.into(),
        y_desc,
        series,
        log_if_positive: false,
    };
    let panels = vec![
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
    ];
    draw(&panels, &frame, title, run.error.as_deref(), path)
        .map_err(|e| format!("cannot write the plot {}: {e}", path.display()))
}

fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() <= HUGE
}

/// A range around `[lo, hi]`: a 5 % margin below and `top` above (room for the marker labels),
/// or a width of 10 % of the value (at least ±1) for a constant.
fn pad_range(lo: f64, hi: f64, top: f64) -> (f64, f64) {
    let mid = 0.5 * (lo + hi);
    if hi - lo <= 1e-9 * mid.abs().max(1.0) {
        let half = (0.1 * mid.abs()).max(1.0);
        (mid - half, mid + half)
    } else {
        (lo - 0.05 * (hi - lo), hi + top * (hi - lo))
    }
}

/// A log range around positive `[lo, hi]`, at least two decades wide, with margins as
/// [`pad_range`]'s.
fn pad_log_range(lo: f64, hi: f64, top: f64) -> (f64, f64) {
    let (lo, hi) = if hi / lo < 100.0 {
        let centre = (lo * hi).sqrt();
        (centre / 10.0, centre * 10.0)
    } else {
        (lo, hi)
    };
    let decades = (hi / lo).ln();
    (lo / (0.05 * decades).exp(), hi * (top * decades).exp())
}

/// The lines of a series: its runs of usable values, each reduced to at most about `2 BUCKETS`
/// points (the extremes of each time bucket, in time order).
fn segments(points: &[(f64, f64)], (t0, t1): (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current = Vec::new();
    for &(t, v) in points {
        if usable(v) {
            current.push((t, v));
        } else if !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    for seg in &mut out {
        if seg.len() > 4 * BUCKETS {
            *seg = decimate(seg, (t0, t1));
        }
    }
    out
}

fn decimate(seg: &[(f64, f64)], (t0, t1): (f64, f64)) -> Vec<(f64, f64)> {
    let bucket = |t: f64| (((t - t0) / (t1 - t0)) * BUCKETS as f64) as i64;
    let mut out = Vec::with_capacity(2 * BUCKETS + 2);
    let mut i = 0;
    while i < seg.len() {
        let b = bucket(seg[i].0);
        let (mut lo, mut hi, mut j) = (i, i, i);
        while j < seg.len() && bucket(seg[j].0) == b {
            if seg[j].1 < seg[lo].1 {
                lo = j;
            }
            if seg[j].1 > seg[hi].1 {
                hi = j;
            }
            j += 1;
        }
        out.push(seg[lo.min(hi)]);
        if hi != lo {
            out.push(seg[lo.max(hi)]);
        }
        i = j;
    }
    // Keep the ends exactly.
    if out.first() != seg.first() {
        out.insert(0, seg[0]);
    }
    if out.last() != seg.last() {
        out.push(seg[seg.len() - 1]);
    }
    out
}

fn draw(
    panels: &[Panel],
    frame: &Frame,
    title: &str,
    error: Option<&str>,
    path: &Path,
) -> Result<(), String> {
    let root = SVGBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE).map_err(text)?;
    let header: u32 = if error.is_some() { 74 } else { 48 };
    let centre_top = Pos::new(HPos::Center, VPos::Top);
    root.draw(&Text::new(
        title.to_string(),
        (WIDTH as i32 / 2, 12),
        (FONT, 29)
            .into_font()
            .style(FontStyle::Bold)
            .color(&BLACK)
            .pos(centre_top),
    ))
    .map_err(text)?;
    if let Some(e) = error {
        let mut line = format!("stopped: {}", e.lines().next().unwrap_or(""));
        if line.chars().count() > 120 {
            line = line.chars().take(119).chain(std::iter::once('…')).collect();
        }
        root.draw(&Text::new(
            line,
            (WIDTH as i32 / 2, 44),
            (FONT, 19).into_font().color(&RED_).pos(centre_top),
        ))
        .map_err(text)?;
    }
    let (_, body) = root.split_vertically(header);
    let n = panels.len() as u32;
    let panel_height = (HEIGHT - header - X_LABEL_AREA) / n;
    let breaks: Vec<i32> = (1..n).map(|i| (i * panel_height) as i32).collect();
    let areas = body.split_by_breakpoints([] as [i32; 0], breaks);
    for (i, (panel, area)) in panels.iter().zip(&areas).enumerate() {
        draw_panel(area, panel, frame, i + 1 == panels.len(), i == 0)?;
    }
    root.present().map_err(text)
}

fn text(e: impl std::fmt::Display) -> String {
    e.to_string()
}

fn draw_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    panel: &Panel,
    frame: &Frame,
    bottom: bool,
    top: bool,
) -> Result<(), String> {
    let lines: Vec<Vec<Vec<(f64, f64)>>> = panel
        .series
        .iter()
        .map(|s| segments(&s.points, frame.t))
        .collect();
    let values = || lines.iter().flatten().flatten().map(|p| p.1);
    let lo = values().fold(f64::INFINITY, f64::min);
    let hi = values().fold(f64::NEG_INFINITY, f64::max);
    let empty = lo > hi;
    let log = panel.log_if_positive && !empty && lo >= 1e-290;
    let mut title = panel.title.clone();
    if panel.log_if_positive {
        title.push_str(if log {
            " (log scale)"
        } else {
            " (linear scale)"
        });
    }
    if empty {
        title.push_str(" — no finite values");
    }
    // Headroom for the marker labels at the top of the plot.
    let headroom = if frame.events.is_empty() { 0.05 } else { 0.16 };
    let y = if log {
        Axis::log(pad_log_range(lo, hi, headroom), 6)
    } else {
        Axis::linear(
            if empty {
                (-1.0, 1.0)
            } else {
                pad_range(lo, hi, headroom)
            },
            6,
        )
    };
    Ctx {
        area,
        panel,
        frame,
        lines: &lines,
        title,
        bottom,
        top,
    }
    .draw(y)
}

/// A linear or log axis with its own ticks: round multiples of the step (plotters' f64 ticks
/// accumulate rounding errors and can drop the last one) or powers of ten, and light lines
/// between them.
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
    /// Tick spacing (linear axes), for the label precision.
    step: f64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Axis {
    /// At most about `max` ticks over `lo < hi`.
    fn linear((lo, hi): (f64, f64), max: usize) -> Self {
        let raw = (hi - lo) / max as f64;
        let magnitude = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * magnitude)
            .find(|&s| s >= raw)
            .unwrap_or(10.0 * magnitude);
        let first = (lo / step - 1e-6).ceil() as i64;
        let last = (hi / step + 1e-6).floor() as i64;
        // (`take` only guards against a degenerate range; spans are ≥ 1e-9 of the values.)
        let bold = (first..=last).take(100).map(|k| k as f64 * step).collect();
        let light = (first.saturating_sub(1)..=last)
            .take(100)
            .map(|k| (k as f64 + 0.5) * step)
            .filter(|&v| v > lo && v < hi)
            .collect();
        Self {
            lo,
            hi,
            log: false,
            step,
            bold,
            light,
        }
    }

    /// Powers of ten over `0 < lo < hi` (every n-th decade if there are more than `max`), the
    /// other decades or 2…9 times each as light lines.
    fn log((lo, hi): (f64, f64), max: usize) -> Self {
        let first = (lo.log10() - 1e-9).ceil() as i32;
        let last = (hi.log10() + 1e-9).floor() as i32;
        let decades = (last - first + 1).max(1);
        let every = (decades as usize).div_ceil(max).max(1) as i32;
        let bold = (first..=last)
            .filter(|e| e.rem_euclid(every) == 0)
            .map(|e| 10f64.powi(e))
            .collect();
        let light = if every > 1 {
            (first..=last)
                .filter(|e| e.rem_euclid(every) != 0)
                .map(|e| 10f64.powi(e))
                .collect()
        } else {
            (first - 1..=last)
                .flat_map(|e| (2..10).map(move |m| f64::from(m) * 10f64.powi(e)))
                .filter(|&v| v > lo && v < hi)
                .collect()
        };
        Self {
            lo,
            hi,
            log: true,
            step: 0.0,
            bold,
            light,
        }
    }

    /// Where `v` is along the axis, 0 at `lo`, 1 at `hi` (clamped far outside).
    fn fraction(&self, v: f64) -> f64 {
        let f = if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        if f.is_nan() {
            0.0
        } else {
            f.clamp(-10.0, 10.0)
        }
    }
}

impl Ranged for Axis {
    type ValueType = f64;
    type FormatOption = NoDefaultFormatting;
    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        limit.0 + (self.fraction(*value) * f64::from(limit.1 - limit.0)).round() as i32
    }
    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for Axis {
    fn format_ext(&self, value: &f64) -> String {
        if self.log {
            format_log(*value)
        } else {
            format_linear(*value, self.step, self.lo.abs().max(self.hi.abs()))
        }
    }
}

/// A tick label of a linear axis: as many decimals as the step needs, in scientific notation
/// for very large or very fine axes.
fn format_linear(v: f64, step: f64, max_abs: f64) -> String {
    if v.abs() < 1e-9 * step {
        return "0".into();
    }
    if max_abs >= 1e6 || step < 1e-4 {
        let digits = (max_abs.log10().floor() - step.log10().floor()).clamp(0.0, 6.0) as usize;
        format!("{v:.digits$e}")
    } else {
        let decimals = (-step.log10() - 1e-9).ceil().clamp(0.0, 12.0) as usize;
        format!("{v:.decimals$}")
    }
}

/// A tick label of a log axis (a power of ten).
fn format_log(v: f64) -> String {
    if (1e-3..1e4).contains(&v) {
        let decimals = (-v.log10() - 1e-9).ceil().max(0.0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.0e}")
    }
}

/// Where the legend covers the fewest points, upper right on a tie.
fn legend_position(lines: &[Vec<Vec<(f64, f64)>>], t: &Axis, y: &Axis) -> SeriesLabelPosition {
    let mut counts = [0usize; 4]; // UR, UL, LR, LL
    for &(tp, v) in lines.iter().flatten().flatten() {
        let (u, w) = (t.fraction(tp), y.fraction(v));
        let (right, left, upper, lower) = (u > 0.78, u < 0.22, w > 0.5, w < 0.5);
        counts[0] += usize::from(right && upper);
        counts[1] += usize::from(left && upper);
        counts[2] += usize::from(right && lower);
        counts[3] += usize::from(left && lower);
    }
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::LowerLeft,
    ][best]
        .clone()
}

struct Ctx<'a, 'b> {
    area: &'a DrawingArea<SVGBackend<'b>, Shift>,
    panel: &'a Panel,
    frame: &'a Frame,
    lines: &'a [Vec<Vec<(f64, f64)>>],
    title: String,
    bottom: bool,
    top: bool,
}

impl Ctx<'_, '_> {
    fn draw(&self, y: Axis) -> Result<(), String> {
        let (y0, y1) = (y.lo, y.hi);
        let legend_at = legend_position(self.lines, &Axis::linear(self.frame.t, 16), &y);
        let mut chart = ChartBuilder::on(self.area)
            .caption(&self.title, (FONT, 21))
            .margin_top(if self.top { 2 } else { 8 })
            .margin_right(RIGHT_MARGIN)
            .margin_bottom(if self.bottom { 0 } else { 4 })
            .x_label_area_size(if self.bottom { X_LABEL_AREA } else { 0 })
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(Axis::linear(self.frame.t, 16), y)
            .map_err(text)?;

        let mut mesh = chart.configure_mesh();
        mesh.x_labels(16)
            .y_labels(6)
            .x_max_light_lines(1)
            .y_max_light_lines(1)
            .bold_line_style(RGBColor(222, 222, 222))
            .light_line_style(RGBColor(244, 244, 244))
            .axis_style(RGBColor(60, 60, 60))
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 19))
            .y_desc(self.panel.y_desc);
        if self.bottom {
            mesh.x_desc("time t [s]");
        }
        mesh.draw().map_err(text)?;

        let airborne_label = self.top && !self.frame.airborne.is_empty();
        let shading = self
            .frame
            .airborne
            .iter()
            .map(|&(a, b)| Rectangle::new([(a, y0), (b, y1)], AIRBORNE.filled()));
        let drawn = chart.draw_series(shading).map_err(text)?;
        if airborne_label {
            drawn
                .label("foot airborne")
                .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 22, y + 6)], AIRBORNE.filled()));
        }

        for (series, segs) in self.panel.series.iter().zip(self.lines) {
            let style = series.color.stroke_width(series.width);
            if !series.label.is_empty() {
                let dashed = series.dashed;
                chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .map_err(text)?
                    .label(series.label)
                    .legend(move |(x, y)| {
                        let gap = if dashed { 5 } else { 0 };
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (11 - gap, 0)], style)
                            + PathElement::new(vec![(11 + gap, 0), (22, 0)], style)
                    });
            }
            for seg in segs {
                if seg.len() == 1 {
                    chart
                        .draw_series(std::iter::once(Circle::new(
                            seg[0],
                            3,
                            series.color.filled(),
                        )))
                        .map_err(text)?;
                } else if series.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(seg.iter().copied(), 9, 6, style))
                        .map_err(text)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(seg.iter().copied(), style))
                        .map_err(text)?;
                }
            }
        }

        // Markers: dashed vertical lines, labelled inside the top of the plot (on a faint
        // backdrop), in a second row where a label would run into the previous one, else not.
        let marker = EVENT.stroke_width(1);
        for event in &self.frame.events {
            chart
                .draw_series(DashedLineSeries::new(
                    [(event.t, y0), (event.t, y1)],
                    6,
                    4,
                    marker,
                ))
                .map_err(text)?;
        }
        let base = self.area.get_base_pixel();
        let label_style = (FONT, 16)
            .into_font()
            .style(FontStyle::Italic)
            .color(&EVENT)
            .pos(Pos::new(HPos::Left, VPos::Top));
        let mut free_from = [i32::MIN; 2];
        for event in &self.frame.events {
            let (x, y) = chart.backend_coord(&(event.t, y1));
            let (x, y) = (x - base.0 + 4, y - base.1 + 3);
            if let Some(row) = (0..2).find(|&row| x >= free_from[row]) {
                // Estimated text width (the SVG viewer picks the font).
                let width = (event.label.chars().count() as f64 * 7.2) as i32;
                let at = (x, y + 18 * row as i32);
                let backdrop = Rectangle::new(
                    [(at.0 - 2, at.1 - 1), (at.0 + width + 2, at.1 + 15)],
                    WHITE.mix(0.6).filled(),
                );
                self.area.draw(&backdrop).map_err(text)?;
                self.area
                    .draw(&Text::new(event.label, at, label_style.clone()))
                    .map_err(text)?;
                free_from[row] = x + width + 8;
            }
        }

        let labels = self
            .panel
            .series
            .iter()
            .filter(|s| !s.label.is_empty())
            .count()
            + usize::from(airborne_label);
        if labels > 1 {
            chart
                .configure_series_labels()
                .position(legend_at)
                .margin(8)
                .legend_area_size(28)
                .label_font((FONT, 16))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(190, 190, 190))
                .draw()
                .map_err(text)?;
        }

        // Box the plotting area.
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let frame_box = Rectangle::new(
            [
                (xr.start - base.0, yr.start - base.1),
                (xr.end - base.0 - 1, yr.end - base.1 - 1),
            ],
            RGBColor(60, 60, 60).stroke_width(1),
        );
        self.area.draw(&frame_box).map_err(text)
    }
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
    fn long_runs_are_decimated() {
        let points: Vec<(f64, f64)> = (0..100_000)
            .map(|i| (i as f64 * 1e-4, (i as f64 * 1e-3).sin()))
            .collect();
        let segs = segments(&points, (0.0, 10.0));
        assert_eq!(segs.len(), 1);
        assert!(segs[0].len() <= 2 * BUCKETS + 2);
        assert_eq!(segs[0].first(), points.first());
        assert_eq!(segs[0].last(), points.last());
        assert!(segs[0].windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn unwritable_path_is_an_error() {
        let run = synthetic_run();
        let e = plot_saff(&run, "x", Path::new("/nonexistent-dir/x/plot.svg")).unwrap_err();
        assert!(e.contains("cannot write the plot"), "{e}");
    }
}

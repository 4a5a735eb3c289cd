//! The figure: a title (and the error that stopped the run), then panels stacked over one time
//! axis. Each panel draws its lines, the airborne shading, the event markers, a legend where it
//! covers the fewest points, and a box around the plotting area.

use super::axis::{pad_log_range, pad_range, Axis};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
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

pub(super) const BLUE: RGBColor = RGBColor(31, 119, 180);
pub(super) const ORANGE: RGBColor = RGBColor(230, 115, 0);
pub(super) const GREEN: RGBColor = RGBColor(44, 150, 44);
pub(super) const RED_: RGBColor = RGBColor(200, 35, 40);
pub(super) const PURPLE: RGBColor = RGBColor(130, 80, 180);
pub(super) const GROUND: RGBColor = RGBColor(140, 100, 60);
const EVENT: RGBColor = RGBColor(90, 90, 90);
const AIRBORNE: RGBAColor = RGBAColor(100, 149, 237, 0.13);

/// One line of a panel; a non-finite value breaks the line.
pub(super) struct Series {
    /// Legend entry; empty for none.
    pub(super) label: &'static str,
    pub(super) color: RGBColor,
    pub(super) width: u32,
    pub(super) dashed: bool,
    pub(super) points: Vec<(f64, f64)>,
}

impl Series {
    /// A solid line 2 px wide.
    pub(super) fn line(label: &'static str, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            label,
            color,
            width: 2,
            dashed: false,
            points,
        }
    }
}

pub(super) struct Panel {
    pub(super) title: String,
    pub(super) y_desc: &'static str,
    pub(super) series: Vec<Series>,
    /// Use a log scale if every drawn value is positive.
    pub(super) log_if_positive: bool,
}

/// A vertical marker: the ground break or a landing.
pub(super) struct Event {
    pub(super) t: f64,
    pub(super) label: &'static str,
}

/// What all panels share: the time range, the markers and the airborne intervals.
pub(super) struct Frame {
    pub(super) t: (f64, f64),
    pub(super) events: Vec<Event>,
    pub(super) airborne: Vec<(f64, f64)>,
}

/// The `(start, end)` intervals of consecutive `(t, airborne)` samples that are airborne; an
/// interval still open at the last sample ends at `end`.
pub(super) fn airborne_intervals(
    samples: impl Iterator<Item = (f64, bool)>,
    end: f64,
) -> Vec<(f64, f64)> {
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

pub(super) fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() <= HUGE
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

/// The drawing area of the whole figure or of one panel.
type Area<'b> = DrawingArea<SVGBackend<'b>, Shift>;

/// Writes the figure of `panels` over `frame` as an SVG file at `path`, with `title` and, for a
/// run stopped by an error, `stopped: <error>` under it.
pub(super) fn write(
    panels: &[Panel],
    frame: &Frame,
    title: &str,
    error: Option<&str>,
    path: &Path,
) -> Result<(), String> {
    let root = SVGBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    draw(&root, panels, frame, title, error)
        .map_err(|e| format!("cannot write the plot {}: {e}", path.display()))
}

/// Draws the header, then the panels under it, and finishes the file.
fn draw(
    root: &Area<'_>,
    panels: &[Panel],
    frame: &Frame,
    title: &str,
    error: Option<&str>,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(text)?;
    let header = draw_header(root, title, error)?;
    let (_, body) = root.split_vertically(header);
    draw_panels(&body, HEIGHT - header, panels, frame)?;
    root.present().map_err(text)
}

/// The title and, under it, the first line of the error that stopped the run (cut at 120
/// characters); returns the height they take.
fn draw_header(root: &Area<'_>, title: &str, error: Option<&str>) -> Result<u32, String> {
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
    Ok(header)
}

/// The panels stacked in `body` (`height` px high) in equal parts, leaving room for the time
/// axis labels under the last one.
fn draw_panels(
    body: &Area<'_>,
    height: u32,
    panels: &[Panel],
    frame: &Frame,
) -> Result<(), String> {
    let n = panels.len() as u32;
    let panel_height = (height - X_LABEL_AREA) / n;
    let breaks: Vec<i32> = (1..n).map(|i| (i * panel_height) as i32).collect();
    let areas = body.split_by_breakpoints([] as [i32; 0], breaks);
    for (i, (panel, area)) in panels.iter().zip(&areas).enumerate() {
        draw_panel(area, panel, frame, i + 1 == panels.len(), i == 0)?;
    }
    Ok(())
}

fn text(e: impl std::fmt::Display) -> String {
    e.to_string()
}

fn draw_panel(
    area: &Area<'_>,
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
    area: &'a Area<'b>,
    panel: &'a Panel,
    frame: &'a Frame,
    lines: &'a [Vec<Vec<(f64, f64)>>],
    title: String,
    bottom: bool,
    top: bool,
}

/// The chart of one panel: time along x, the panel's values along y.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<Axis, Axis>>;

impl<'a, 'b> Ctx<'a, 'b> {
    /// Draws the panel over the value axis `y`: the grid, the airborne shading, the lines, the
    /// event markers, the legend and a box around the plotting area, in this order.
    fn draw(&self, y: Axis) -> Result<(), String> {
        let y_range = (y.lo, y.hi);
        let legend_at = legend_position(self.lines, &Axis::linear(self.frame.t, 16), &y);
        let mut chart = self.chart(y)?;
        self.draw_mesh(&mut chart)?;
        let airborne_label = self.draw_airborne(&mut chart, y_range)?;
        self.draw_lines(&mut chart)?;
        self.draw_markers(&mut chart, y_range)?;
        self.draw_legend(&mut chart, legend_at, airborne_label)?;
        self.draw_box(&chart)
    }

    fn chart(&self, y: Axis) -> Result<Chart<'a, 'b>, String> {
        ChartBuilder::on(self.area)
            .caption(&self.title, (FONT, 21))
            .margin_top(if self.top { 2 } else { 8 })
            .margin_right(RIGHT_MARGIN)
            .margin_bottom(if self.bottom { 0 } else { 4 })
            .x_label_area_size(if self.bottom { X_LABEL_AREA } else { 0 })
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(Axis::linear(self.frame.t, 16), y)
            .map_err(text)
    }

    /// The grid, the axes, their tick labels and descriptions (time only under the bottom panel).
    fn draw_mesh(&self, chart: &mut Chart<'a, 'b>) -> Result<(), String> {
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
        mesh.draw().map_err(text)
    }

    /// Shades the airborne intervals over `(y0, y1)`; on the top panel, with a legend entry.
    /// Returns whether it added the legend entry.
    fn draw_airborne(
        &self,
        chart: &mut Chart<'a, 'b>,
        (y0, y1): (f64, f64),
    ) -> Result<bool, String> {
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
        Ok(airborne_label)
    }

    /// Each series' segments (a lone point as a dot), and its legend entry if it has a label.
    fn draw_lines(&self, chart: &mut Chart<'a, 'b>) -> Result<(), String> {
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
        Ok(())
    }

    /// The events as dashed vertical lines over `(y0, y1)`, labelled inside the top of the plot
    /// (on a faint backdrop), in a second row where a label would run into the previous one,
    /// else not.
    fn draw_markers(&self, chart: &mut Chart<'a, 'b>, (y0, y1): (f64, f64)) -> Result<(), String> {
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
        Ok(())
    }

    /// The legend at `at`, if it has more than one entry.
    fn draw_legend(
        &self,
        chart: &mut Chart<'a, 'b>,
        at: SeriesLabelPosition,
        airborne_label: bool,
    ) -> Result<(), String> {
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
                .position(at)
                .margin(8)
                .legend_area_size(28)
                .label_font((FONT, 16))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(190, 190, 190))
                .draw()
                .map_err(text)?;
        }
        Ok(())
    }

    /// A box around the plotting area.
    fn draw_box(&self, chart: &Chart<'a, 'b>) -> Result<(), String> {
        let base = self.area.get_base_pixel();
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
}

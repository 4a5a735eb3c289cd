//! The axes of a panel: the range around the drawn values (with room for the marker labels),
//! the ticks (round multiples of a step, or powers of ten) and their labels.

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};

/// A range around `[lo, hi]`: a 5 % margin below and `top` above (room for the marker labels),
/// or a width of 10 % of the value (at least ±1) for a constant.
pub(super) fn pad_range(lo: f64, hi: f64, top: f64) -> (f64, f64) {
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
pub(super) fn pad_log_range(lo: f64, hi: f64, top: f64) -> (f64, f64) {
    let (lo, hi) = if hi / lo < 100.0 {
        let centre = (lo * hi).sqrt();
        (centre / 10.0, centre * 10.0)
    } else {
        (lo, hi)
    };
    let decades = (hi / lo).ln();
    (lo / (0.05 * decades).exp(), hi * (top * decades).exp())
}

/// A linear or log axis with its own ticks: round multiples of the step (plotters' f64 ticks
/// accumulate rounding errors and can drop the last one) or powers of ten, and light lines
/// between them.
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    log: bool,
    /// Tick spacing (linear axes), for the label precision.
    step: f64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Axis {
    /// At most about `max` ticks over `lo < hi`.
    pub(super) fn linear((lo, hi): (f64, f64), max: usize) -> Self {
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
    pub(super) fn log((lo, hi): (f64, f64), max: usize) -> Self {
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
    pub(super) fn fraction(&self, v: f64) -> f64 {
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

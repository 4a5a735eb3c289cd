//! Contact detection from measured normal forces, as deployed controllers do it from their
//! force/torque sensors: a force threshold with a confirmation delay.
//!
//! A foot's state flips only after its measured normal force has stayed on the other side of
//! the threshold for `delay` seconds: a dip (or a spike) shorter than the delay changes
//! nothing, so the delay acts as hysteresis. A foot that is active turns inactive at the first
//! update `t` with `t − t₀ ≥ delay`, where `t₀` is the first update whose force was at or
//! below the threshold (and every update since was too); symmetrically for touchdown with
//! forces above it. Times are compared with a slack of [`TIME_SLACK`] so that sample times
//! written as `k · dt` switch on the sample the delay names.

use crate::error::ControlError;

/// Default confirmation delay, s.
pub const DEFAULT_DELAY: f64 = 0.01;

/// Default threshold as a fraction of the robot's weight, per foot.
pub const DEFAULT_WEIGHT_FRACTION: f64 = 0.05;

/// Slack on the delay comparison, s (rounding of sample times).
pub const TIME_SLACK: f64 = 1e-9;

/// Force-threshold contact detector with a confirmation delay, one state per foot.
/// Every foot starts active (a robot standing at the start); allocation-free after
/// [`ContactDetector::new`].
#[derive(Clone, Debug)]
pub struct ContactDetector {
    threshold: f64,
    delay: f64,
    active: Vec<bool>,
    /// When the force first crossed to the other side of the threshold, while it stays there.
    crossed_since: Vec<Option<f64>>,
    touchdown: bool,
    lost: bool,
}

impl ContactDetector {
    /// `feet` detectors with a threshold on the normal force, N (a foot is in contact above
    /// it), and a confirmation delay, s.
    pub fn new(feet: usize, threshold_newtons: f64, delay_s: f64) -> ContactDetector {
        ContactDetector {
            threshold: threshold_newtons,
            delay: delay_s,
            active: vec![true; feet],
            crossed_since: vec![None; feet],
            touchdown: false,
            lost: false,
        }
    }

    /// The default threshold: [`DEFAULT_WEIGHT_FRACTION`] of the weight `m g`, per foot.
    pub fn default_threshold(total_mass: f64, gravity: f64) -> f64 {
        DEFAULT_WEIGHT_FRACTION * total_mass * gravity.abs()
    }

    /// Takes the normal forces measured at time `t` (one per foot, N) and returns which feet
    /// are in contact. Errors if the number of forces is not the number of feet.
    pub fn update(&mut self, t: f64, normal_forces: &[f64]) -> Result<&[bool], ControlError> {
        if normal_forces.len() != self.active.len() {
            return Err(ControlError::WrongLength {
                what: "normal forces",
                expected: self.active.len(),
                got: normal_forces.len(),
            });
        }
        self.touchdown = false;
        self.lost = false;
        for (foot, &force) in normal_forces.iter().enumerate() {
            let loaded = force > self.threshold;
            if loaded == self.active[foot] {
                self.crossed_since[foot] = None;
                continue;
            }
            let since = *self.crossed_since[foot].get_or_insert(t);
            if t - since >= self.delay - TIME_SLACK {
                self.active[foot] = loaded;
                self.crossed_since[foot] = None;
                self.touchdown |= loaded;
                self.lost |= !loaded;
            }
        }
        Ok(&self.active)
    }

    /// Which feet are in contact (as of the last update).
    pub fn active(&self) -> &[bool] {
        &self.active
    }

    /// Whether some foot became active in the last update.
    pub fn touchdown(&self) -> bool {
        self.touchdown
    }

    /// Whether some foot became inactive in the last update.
    pub fn lost(&self) -> bool {
        self.lost
    }

    pub fn threshold(&self) -> f64 {
        self.threshold
    }

    pub fn delay(&self) -> f64 {
        self.delay
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1e-3;

    /// Runs one foot through `forces` sampled every millisecond from t = 0; returns the
    /// sample indices at which it lost and regained contact.
    fn switches(forces: &[f64]) -> (Vec<usize>, Vec<usize>) {
        let mut detector = ContactDetector::new(1, 10.0, DEFAULT_DELAY);
        let (mut lost, mut touchdown) = (Vec::new(), Vec::new());
        for (k, &f) in forces.iter().enumerate() {
            detector.update(k as f64 * DT, &[f]).unwrap();
            if detector.lost() {
                lost.push(k);
            }
            if detector.touchdown() {
                touchdown.push(k);
            }
        }
        (lost, touchdown)
    }

    /// 100 N, then `low` samples of 0 N from sample 20, then 100 N again.
    fn dip(low: usize) -> Vec<f64> {
        (0..100)
            .map(|k| {
                if (20..20 + low).contains(&k) {
                    0.0
                } else {
                    100.0
                }
            })
            .collect()
    }

    #[test]
    fn a_dip_shorter_than_the_delay_does_not_flip() {
        // Zero force on samples 20..=29: the last is 9 ms after the first.
        assert_eq!(switches(&dip(10)), (vec![], vec![]));
    }

    #[test]
    fn a_dip_as_long_as_the_delay_flips_on_the_sample_the_delay_names() {
        // Zero from sample 20 (t = 20 ms): lost at t = 30 ms, sample 30. Loaded again from
        // sample 40: touchdown at sample 50.
        assert_eq!(switches(&dip(20)), (vec![30], vec![50]));
    }

    #[test]
    fn a_spike_during_flight_does_not_touch_down() {
        let forces: Vec<f64> = (0..100)
            .map(|k| match k {
                0..10 => 100.0,
                40..45 => 100.0,
                _ => 0.0,
            })
            .collect();
        // Lost 10 ms after sample 10; the 5 ms spike at 40 never confirms.
        assert_eq!(switches(&forces), (vec![20], vec![]));
    }

    #[test]
    fn the_force_must_stay_across_the_threshold_for_the_whole_delay() {
        // Zero for 8 samples, one loaded sample, zero again: the delay restarts at sample 29.
        let forces: Vec<f64> = (0..100)
            .map(|k| match k {
                20..28 => 0.0,
                28 => 100.0,
                29..60 => 0.0,
                _ => 100.0,
            })
            .collect();
        assert_eq!(switches(&forces), (vec![39], vec![70]));
    }

    #[test]
    fn feet_switch_independently_and_the_threshold_is_strict() {
        let mut detector = ContactDetector::new(2, 10.0, 0.0);
        assert_eq!(detector.update(0.0, &[10.0, 11.0]).unwrap(), &[false, true]);
        assert!(detector.lost() && !detector.touchdown());
        assert_eq!(detector.update(DT, &[10.5, 11.0]).unwrap(), &[true, true]);
        assert!(detector.touchdown() && !detector.lost());
    }

    #[test]
    fn the_wrong_number_of_forces_is_an_error() {
        let mut detector = ContactDetector::new(2, 10.0, DEFAULT_DELAY);
        assert_eq!(
            detector.update(0.0, &[1.0]),
            Err(ControlError::WrongLength {
                what: "normal forces",
                expected: 2,
                got: 1
            })
        );
    }

    #[test]
    fn the_default_threshold_is_five_percent_of_the_weight() {
        assert!((ContactDetector::default_threshold(30.0, -9.81) - 14.715).abs() < 1e-12);
    }
}

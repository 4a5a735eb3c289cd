//! One step of the simulator: the ground break, the torques into rapier, rapier's pipeline, then
//! the state and the contacts read back, with the checks that stop a run whose state broke.

use super::{RapierError, RapierSim};
use nalgebra::DVector;

/// Wall-clock time spent in [`RapierSim::step`] since construction (or the last
/// [`RapierSim::reset_timings`]), split between rapier's `PhysicsPipeline::step` and this
/// backend's own work (ground break, torques into rapier, state and contact readout).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepTimings {
    pub steps: u64,
    pub rapier: std::time::Duration,
    pub backend: std::time::Duration,
}

impl RapierSim {
    /// Takes one step of `dt`.
    ///
    /// # Errors
    /// The state became non-finite (named: `q[7] (joint 'left_knee')`) or holds a velocity whose
    /// square overflows, or rapier quarantined a body for non-finite values. The simulator is then
    /// unusable.
    pub fn step(&mut self) -> Result<(), RapierError> {
        let start = std::time::Instant::now();
        self.maybe_break_ground();
        self.push_torques();
        let before_rapier = std::time::Instant::now();
        self.world.step();
        let after_rapier = std::time::Instant::now();
        self.timings.steps += 1;
        self.timings.rapier += after_rapier - before_rapier;
        self.timings.backend += before_rapier - start;
        let result = self.finish_step();
        self.timings.backend += after_rapier.elapsed();
        result
    }

    /// Where the time of [`RapierSim::step`] went.
    pub fn step_timings(&self) -> StepTimings {
        self.timings
    }

    pub fn reset_timings(&mut self) {
        self.timings = StepTimings::default();
    }

    fn finish_step(&mut self) -> Result<(), RapierError> {
        self.steps += 1;
        let t = self.time();
        if let Some(&h) = self.world.quarantine().bodies().first() {
            let body = match self.bodies.iter().position(|&b| b == h) {
                Some(i) => format!("body {i} (joint '{}')", self.body_names[i]),
                None => "the world".to_string(),
            };
            return Err(RapierError::Quarantined {
                step: self.steps,
                t,
                body,
            });
        }
        self.read_state();
        let non_finite = |names: &[String], x: &DVector<f64>| {
            x.iter()
                .position(|x| !x.is_finite())
                .map(|k| (names[k].clone(), x[k]))
        };
        // Rapier squares velocities (Coriolis, gyroscopic terms) and, when its free accelerations
        // come out non-finite, silently replaces them with zero: a velocity whose square
        // overflows is as broken as a NaN, so it is reported the same way.
        let overflowing = |names: &[String], x: &DVector<f64>| {
            x.iter()
                .position(|x| !(x * x).is_finite())
                .map(|k| (format!("{} (its square overflows)", names[k]), x[k]))
        };
        if let Some((quantity, value)) = non_finite(&self.q_names, &self.q)
            .or_else(|| non_finite(&self.v_names, &self.v))
            .or_else(|| overflowing(&self.v_names, &self.v))
        {
            return Err(RapierError::NonFiniteState {
                step: self.steps,
                t,
                quantity,
                value,
            });
        }
        self.read_contacts();
        Ok(())
    }
}

//! The gains' sampling caps, designed on the sampled closed loop in flight and in stance
//! ([`crate::sampled_loop`]).

use super::{WholeBodyConfig, WholeBodyController, WholeBodyKind};
use crate::sampled_loop::{self, LoopSpectrum, Plant};
use crate::task_force::{actuated_dofs, ControlError};
use nalgebra::Vector3;
use saffron_multibody::{Data, Model};
use saffron_tasks::TaskError;

/// How the sampling caps of the task gains are chosen.
///
/// Each task row's gains are capped by its free-floating task inertia `λ_i` at the initial
/// state, `K_i ≤ λ_i (stiffness_cap/dt)²` and `D_i ≤ damping_cap · λ_i/dt`: one row
/// `λ ẍ = −K x − D ẋ` under a force held over the step and a semi-implicit step is stable for
/// `K dt²/λ + 2 D dt/λ < 4`. Rows that end on the same light links add up, so a level that is
/// right for one row can make the whole loop unstable; the caps' *level* is therefore set by
/// the sampled closed loop itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SamplingDesign {
    /// The caps as given (`stiffness_cap`, `damping_cap`).
    Fixed,
    /// The given caps are upper bounds; they are lowered until the fast modes of the sampled
    /// loop, linearized at the initial state at rest ([`crate::sampled_loop`]), are stable
    /// with every gain multiplied by `gain_margin`: in stance (feet welded) for every
    /// controller, and in flight (free-floating) for all but [`WholeBodyKind::AbsoluteCom`]
    /// (an absolute CoM cannot be held in flight by any gain, so its flight loop is reported,
    /// not designed). The damping cap is lowered first (down to 1/16 of its bound, by
    /// bisection), then the stiffness cap. Standing comes first: if the damping found leaves
    /// a slow stance mode growing, the smallest damping cap that settles it is used instead
    /// and the flight margin is not met ([`LoopDesign`] shows it).
    Analyzed { gain_margin: f64 },
}

/// The sampling caps a controller was built with and its sampled loop's spectra with them
/// (flight: free-floating; stance: feet welded), at the initial state at rest.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoopDesign {
    pub stiffness_cap: f64,
    pub damping_cap: f64,
    pub flight: LoopSpectrum,
    pub stance: LoopSpectrum,
}

/// Diagonal task inertias `λ_i = 1/(Λ⁻¹)_ii` of one task.
pub(super) fn row_inertias(
    inertia: &nalgebra::DMatrix<f64>,
    task: impl FnOnce() -> String,
) -> Result<Vec<f64>, ControlError> {
    let mut inverse = inertia.clone();
    if !saffron_tasks::mptc::invert_spd_in_place(&mut inverse) {
        return Err(ControlError::Task {
            task: task(),
            source: TaskError::SingularTaskInertia,
        });
    }
    Ok((0..inverse.nrows())
        .map(|i| 1.0 / inverse[(i, i)])
        .collect())
}

/// Bisection on `[lo, hi]`, to 1/64 of the interval, for the boundary of a property that
/// holds at one end and is monotone: returns `(lo', hi')` with the property's value changing
/// between them (`holds(lo') != holds(hi')` as at the ends).
pub(super) fn bisect(
    lo: f64,
    hi: f64,
    holds_at_lo: bool,
    mut holds: impl FnMut(f64) -> Result<bool, ControlError>,
) -> Result<(f64, f64), ControlError> {
    let (mut lo, mut hi) = (lo, hi);
    for _ in 0..6 {
        let mid = 0.5 * (lo + hi);
        if holds(mid)? == holds_at_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((lo, hi))
}

/// The largest `x ∈ [lo, hi]` with `stable(x)`, given `stable(lo)`.
pub(super) fn largest_stable(
    lo: f64,
    hi: f64,
    stable: impl FnMut(f64) -> Result<bool, ControlError>,
) -> Result<f64, ControlError> {
    Ok(bisect(lo, hi, true, stable)?.0)
}

/// The smallest `x ∈ [lo, hi]` with `settles(x)`, given `settles(hi)` and not `settles(lo)`.
pub(super) fn smallest_settling(
    lo: f64,
    hi: f64,
    settles: impl FnMut(f64) -> Result<bool, ControlError>,
) -> Result<f64, ControlError> {
    Ok(bisect(lo, hi, false, settles)?.1)
}

impl WholeBodyController {
    /// Sets every task row's gains to `scale · min(desired, cap)`, with the caps
    /// `K_i ≤ λ_i (stiffness_cap/dt)²` and `D_i ≤ damping_cap · λ_i/dt` (λ_i the row's
    /// free-floating task inertia at the initial state).
    pub(super) fn set_caps(&mut self, stiffness_cap: f64, damping_cap: f64, scale: f64) {
        let frequency = stiffness_cap / self.dt;
        let rows = self.desired.iter().zip(&self.row_inertia);
        for (((stiffness, damping), lambdas), (_, gains)) in rows.zip(&mut self.controller.tasks) {
            for (i, &lambda) in lambdas.iter().enumerate() {
                gains.stiffness[i] = scale * stiffness[i].min(lambda * frequency * frequency);
                gains.damping[i] = scale * damping[i].min(damping_cap * lambda / self.dt);
            }
        }
    }

    /// Spectra `(flight, stance)` of the sampled loop at `q` at rest with the current gains
    /// (see [`crate::sampled_loop`]).
    pub(super) fn loop_spectra(
        &mut self,
        model: &Model,
        contacts: &[usize],
        q: &[f64],
    ) -> Result<(LoopSpectrum, LoopSpectrum), ControlError> {
        let dt = self.dt;
        let rest = vec![0.0; model.nv()];
        let mut data = Data::new(model);
        let actuated = actuated_dofs(model);
        let mut policy = |q: &[f64], v: &[f64], tau: &mut [f64]| {
            let torques = self.compute(model, &mut data, q, v, [Vector3::zeros(); 3])?;
            for (&dof, &t) in actuated.iter().zip(torques.iter()) {
                tau[dof] = t;
            }
            Ok(())
        };
        let flight = sampled_loop::spectrum(model, &Plant::Flight, dt, q, &rest, &mut policy)?;
        let stance = Plant::Stance {
            contacts: contacts.to_vec(),
        };
        let stance = sampled_loop::spectrum(model, &stance, dt, q, &rest, &mut policy)?;
        Ok((flight, stance))
    }

    /// Chooses the sampling caps by [`SamplingDesign`] and reports the loop's radii with them.
    pub(super) fn design_sampling(
        &mut self,
        model: &Model,
        config: &WholeBodyConfig,
        contacts: Vec<usize>,
        q: &[f64],
    ) -> Result<LoopDesign, ControlError> {
        let gains = &config.gains;
        let (k_max, d_max) = (gains.stiffness_cap, gains.damping_cap);
        let (stiffness_cap, damping_cap) = match gains.sampling {
            SamplingDesign::Fixed => (k_max, d_max),
            SamplingDesign::Analyzed { gain_margin } => {
                let flight_matters = self.kind != WholeBodyKind::AbsoluteCom;
                let stable = |me: &mut Self, k: f64, d: f64| -> Result<bool, ControlError> {
                    me.set_caps(k, d, gain_margin);
                    let (flight, stance) = me.loop_spectra(model, &contacts, q)?;
                    let limit = 1.0 + sampled_loop::STABILITY_TOLERANCE;
                    Ok(stance.fast_radius <= limit
                        && (!flight_matters || flight.fast_radius <= limit))
                };
                let d_min = d_max / 16.0;
                if stable(self, k_max, d_max)? {
                    (k_max, d_max)
                } else if stable(self, k_max, d_min)? {
                    let d = largest_stable(d_min, d_max, |d| stable(self, k_max, d))?;
                    // Standing comes first: where that damping leaves a slow stance mode
                    // growing (a stiff CoM's circulatory stiffness against too little trunk
                    // damping), the smallest damping that settles it, flight margin or not.
                    let settles = |me: &mut Self, d: f64| -> Result<bool, ControlError> {
                        me.set_caps(k_max, d, 1.0);
                        Ok(me.loop_spectra(model, &contacts, q)?.1.slow_growth <= 0.0)
                    };
                    if settles(self, d)? || !settles(self, d_max)? {
                        (k_max, d)
                    } else {
                        (k_max, smallest_settling(d, d_max, |d| settles(self, d))?)
                    }
                } else {
                    let k_min = k_max / 64.0;
                    if !stable(self, k_min, d_min)? {
                        self.set_caps(k_min, d_min, 1.0);
                        let (flight, stance) = self.loop_spectra(model, &contacts, q)?;
                        return Err(ControlError::UnstableSampledLoop {
                            flight: flight.fast_radius,
                            stance: stance.fast_radius,
                        });
                    }
                    let k = largest_stable(k_min, k_max, |k| stable(self, k, d_min))?;
                    (k, d_min)
                }
            }
        };
        self.set_caps(stiffness_cap, damping_cap, 1.0);
        let (flight, stance) = self.loop_spectra(model, &contacts, q)?;
        Ok(LoopDesign {
            stiffness_cap,
            damping_cap,
            flight,
            stance,
        })
    }
}

//! Exact simulator of the SAFF model (paper Sec. II) on a rigid, unilateral ground.
//!
//! # Model, z up
//! A trunk point mass `m1` at height `z1` and a foot point mass `m2` at height `z2`, joined by one
//! actuated prismatic joint with coordinate `q2 = z2 − z1`. Its generalized force `τ` pushes the
//! foot up and the trunk down; the ground pushes the foot up with `w ≥ 0`:
//!
//! ```text
//! m1 z̈1 = −m1 g − τ,        m2 z̈2 = −m2 g + τ + w.                      eq. (5), z up
//! ```
//!
//! The paper's z points down. With `z = −z_paper`, `τ = −τ_j` and `w = −w_2`, its eq. (5) becomes
//! the line above and its eq. (9) keeps its form `M q̈ + τ_g = Sᵀ τ + J₂ᵀ w`, with
//! `q = [z1, z2 − z1]`, `M = [[m, m2], [m2, m2]]`, `Sᵀ = [0, 1]ᵀ`, `J₂ᵀ = [1, 1]ᵀ` and
//! `τ_g = +J_comᵀ m g = [m g, m2 g]ᵀ` (the sign of `τ_g` flips with the axis). Standing still
//! takes `τ = −m1 g` (the paper's `τ_j = m1 g`).
//!
//! # Contact
//! In contact the foot rests on the ground (`z2` = ground height, `ż2 = 0`) and the ground supplies
//! whatever holds it, `w = m2 g − τ` (eq. 12 with `z̈2 = 0`, see [`contact_force`]). The foot lifts
//! off when holding it would need a pull (`w < 0`); it then flies with `w = 0`. A flying foot that
//! reaches the ground lands in a plastic impact: its velocity drops to zero while the trunk keeps
//! its own (the joint is a force element, so no impulse passes through it), and contact resumes.
//! The ground is at height 0 and may break away at [`Ground::breaks_at`], after which a lower ground
//! waits at `−drop`; a foot standing on the ground when it breaks starts flying.
//!
//! # Integration
//! Classical RK4 with a fixed step on the active mode's ODE (contact: the trunk alone, the foot
//! fixed; flight: trunk and foot). The policy `τ = π(t, state)` is evaluated at every RK4 stage, so
//! the closed loop is integrated as the continuous-time system it is (no zero-order hold) and the
//! error is O(dt⁴). Events inside a step are located, not snapped to step boundaries:
//! - ground break: the step is split at `breaks_at`;
//! - landing: the sub-step length at which `z2 − ground` changes sign is found by bisection,
//!   re-integrating from the sub-step start each time, to [`EVENT_TIME_TOL`];
//! - lift-off: `w` is checked at the start and end of each contact sub-step; if it turns negative
//!   by the end, the time where it does is found the same way.
//!
//! A foot that dips below the ground and comes back up within one step (both step ends above the
//! ground) is caught by the minimum of the cubic Hermite interpolant of the foot height. A holding
//! force that dips below zero and recovers within one step is not looked for.
//!
//! # The policy
//! The policy must behave as a function of `(t, state)`: it is called at the RK4 stages, at the
//! trial points of event location (out of time order, since each trial re-integrates from the
//! sub-step start), and its value at a step's end state is reused as the next step's first stage.
//! The state it receives carries the simulator's contact mode in [`SaffState::contact`].

mod integration;
mod model;

pub use model::{contact_force, Ground, SaffParams, SaffState, StepRecord};

use integration::{bisect_event, eval_policy, hermite_dip, Segment, Trial};
use model::finite;
use thiserror::Error;

/// Default integrator step, 1 ms.
pub const DEFAULT_DT: f64 = 1e-3;

/// Landing and lift-off times are located to a bracket this wide, in seconds.
pub const EVENT_TIME_TOL: f64 = 1e-12;

/// An initial contact state must have its foot this close to the ground (m) and this slow (m/s);
/// it is then put exactly on the ground.
const CONTACT_STATE_TOL: f64 = 1e-9;

/// Mode changes (break, landing, lift-off) allowed inside one step before it is refused as chatter.
const MAX_EVENTS_PER_STEP: usize = 16;

/// Why a simulator could not be built or a step could not be taken.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum SimError {
    #[error("{quantity} must be finite, got {value}")]
    NonFinite { quantity: &'static str, value: f64 },
    #[error("{quantity} must be positive, got {value} kg")]
    NonPositiveMass { quantity: &'static str, value: f64 },
    #[error("time step dt must be positive, got {dt} s")]
    NonPositiveTimeStep { dt: f64 },
    #[error("ground drop must be non-negative, got {drop} m")]
    NegativeDrop { drop: f64 },
    #[error("initial foot height {z_foot} m is below the ground at {ground} m")]
    FootBelowGround { z_foot: f64, ground: f64 },
    #[error(
        "initial state is in contact but the foot does not rest on the ground at {ground} m \
         (z_foot = {z_foot} m, vz_foot = {vz_foot} m/s)"
    )]
    FootNotOnGround {
        z_foot: f64,
        vz_foot: f64,
        ground: f64,
    },
    #[error("policy returned a non-finite joint force tau = {tau} at t = {t} s (step {step})")]
    NonFiniteTorque { step: u64, t: f64, tau: f64 },
    #[error("state became non-finite ({quantity} = {value}) at t = {t} s (step {step})")]
    NonFiniteState {
        step: u64,
        t: f64,
        quantity: &'static str,
        value: f64,
    },
    #[error(
        "more than {max} contact events in step {step} (t = {t} s): \
         the policy chatters between contact and flight"
    )]
    TooManyEvents { step: u64, t: f64, max: usize },
}

/// Exact simulator of the SAFF model on a rigid, unilateral ground (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct ExactSaffSim {
    params: SaffParams,
    ground: Ground,
    dt: f64,
    /// Initial time: step `k` ends at `t_initial + (k + 1) dt`, without accumulated round-off.
    t_initial: f64,
    /// Steps taken.
    steps: u64,
    state: SaffState,
    /// Whether the ground break has taken effect.
    broken: bool,
    /// Policy output at `state`, once evaluated: reused as the next RK4 first stage and the record.
    tau_here: Option<f64>,
}

impl ExactSaffSim {
    /// A simulator from `initial`, stepping by `dt` (typically [`DEFAULT_DT`]).
    ///
    /// An initial state in contact must rest on the ground at its time (within 1e-9 m and 1e-9 m/s;
    /// it is then put exactly there); a flying one must not be below it. A ground that breaks at
    /// exactly the initial time breaks at the start of the first step.
    pub fn new(
        params: SaffParams,
        ground: Ground,
        dt: f64,
        initial: SaffState,
    ) -> Result<Self, SimError> {
        params.validate()?;
        ground.validate()?;
        finite("dt", dt)?;
        if dt <= 0.0 {
            return Err(SimError::NonPositiveTimeStep { dt });
        }
        if let Some((quantity, value)) = initial.non_finite_field() {
            return Err(SimError::NonFinite { quantity, value });
        }
        let broken = ground.breaks_at.is_some_and(|tb| tb < initial.t);
        let level = if broken { -ground.drop } else { 0.0 };
        let state = settled_on(initial, level)?;
        Ok(Self {
            params,
            ground,
            dt,
            t_initial: initial.t,
            steps: 0,
            state,
            broken,
            tau_here: None,
        })
    }

    /// The current state.
    pub fn state(&self) -> &SaffState {
        &self.state
    }

    /// The model parameters.
    pub fn params(&self) -> &SaffParams {
        &self.params
    }

    /// The ground.
    pub fn ground(&self) -> &Ground {
        &self.ground
    }

    /// The integrator step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Number of steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Ground height at time `t`: 0 before the break, `−drop` from `breaks_at` on.
    pub fn ground_height(&self, t: f64) -> f64 {
        self.ground.height(t)
    }

    /// Joint force and ground force at the current state, as a record of no step (for a t = 0 row).
    /// A foot in contact that the policy pulls (`w < 0`) is reported as lifting off now, as
    /// [`Self::step`] would at its start; the simulator itself is not changed.
    pub fn record<P>(&self, policy: &mut P) -> Result<StepRecord, SimError>
    where
        P: FnMut(f64, &SaffState) -> f64,
    {
        let mut state = self.state;
        let mut tau = match self.tau_here {
            Some(tau) => tau,
            None => eval_policy(policy, &state, self.steps)?,
        };
        let mut lifted_off_at = None;
        if contact_force(&self.params, &state, tau) < 0.0 {
            state.contact = false;
            lifted_off_at = Some(state.t);
            tau = eval_policy(policy, &state, self.steps)?;
        }
        Ok(StepRecord {
            state,
            tau,
            w_foot: contact_force(&self.params, &state, tau),
            landed: false,
            lifted_off: lifted_off_at.is_some(),
            landed_at: None,
            lifted_off_at,
        })
    }

    /// Advances one step of `dt` under the joint-force policy `τ = policy(t, state)`, locating the
    /// ground break, landings and lift-offs inside the step.
    pub fn step<P>(&mut self, policy: &mut P) -> Result<StepRecord, SimError>
    where
        P: FnMut(f64, &SaffState) -> f64,
    {
        let t_end = self.t_initial + (self.steps + 1) as f64 * self.dt;
        let mut log = EventLog::default();
        for _ in 0..MAX_EVENTS_PER_STEP {
            self.break_ground_if_due(&mut log);
            if self.state.contact && self.holding_force(policy)? < 0.0 {
                self.lift_off(&mut log);
            }
            if self.state.t >= t_end {
                return self.finish_step(policy, log);
            }
            let segment_end = self.pending_break_before(t_end).unwrap_or(t_end);
            if self.state.contact {
                self.advance_in_contact(segment_end, policy)?;
            } else {
                self.advance_in_flight(segment_end, policy, &mut log)?;
            }
        }
        Err(SimError::TooManyEvents {
            step: self.steps,
            t: self.state.t,
            max: MAX_EVENTS_PER_STEP,
        })
    }

    /// Height of the ground the foot can meet now.
    fn level(&self) -> f64 {
        if self.broken {
            -self.ground.drop
        } else {
            0.0
        }
    }

    fn set_state(&mut self, state: SaffState, tau: Option<f64>) {
        self.state = state;
        self.tau_here = tau;
    }

    /// The policy output at the current state, evaluated once.
    fn tau<P>(&mut self, policy: &mut P) -> Result<f64, SimError>
    where
        P: FnMut(f64, &SaffState) -> f64,
    {
        if let Some(tau) = self.tau_here {
            return Ok(tau);
        }
        let tau = eval_policy(policy, &self.state, self.steps)?;
        self.tau_here = Some(tau);
        Ok(tau)
    }

    /// Force the ground must supply to hold the foot now, `w = m2 g − τ`.
    fn holding_force<P>(&mut self, policy: &mut P) -> Result<f64, SimError>
    where
        P: FnMut(f64, &SaffState) -> f64,
    {
        let tau = self.tau(policy)?;
        Ok(contact_force(&self.params, &self.state, tau))
    }

    /// The break time, if the ground has not broken yet and breaks before `t_end`.
    fn pending_break_before(&self, t_end: f64) -> Option<f64> {
        self.ground
            .breaks_at
            .filter(|&tb| !self.broken && tb > self.state.t && tb < t_end)
    }

    /// Breaks the ground once its time has come; a foot standing on it starts flying (unless the
    /// lower ground is at the same height).
    fn break_ground_if_due(&mut self, log: &mut EventLog) {
        let due = self.ground.breaks_at.is_some_and(|tb| tb <= self.state.t);
        if self.broken || !due {
            return;
        }
        self.broken = true;
        if self.state.contact && self.ground.drop > 0.0 {
            self.lift_off(log);
        }
    }

    /// The foot leaves the ground at rest; the trunk is untouched.
    fn lift_off(&mut self, log: &mut EventLog) {
        let state = SaffState {
            contact: false,
            ..self.state
        };
        log.lifted_off_at = Some(state.t);
        self.set_state(state, None);
    }

    /// Plastic impact at `state`: the foot stops on the ground, the trunk keeps its velocity (the
    /// joint is a force element, no impulse passes through it), contact resumes.
    fn land(&mut self, state: SaffState, log: &mut EventLog) {
        let state = SaffState {
            z_foot: self.level(),
            vz_foot: 0.0,
            contact: true,
            ..state
        };
        log.landed_at = Some(state.t);
        self.set_state(state, None);
    }

    /// Contact mode up to `t_max`, or to the first time the holding force turns negative (the
    /// state is left there, with `w < 0`, for [`Self::step`] to lift the foot off).
    fn advance_in_contact<P>(&mut self, t_max: f64, policy: &mut P) -> Result<(), SimError>
    where
        P: FnMut(f64, &SaffState) -> f64,
    {
        let (p, step) = (self.params, self.steps);
        let start = self.state;
        let tau0 = self.tau(policy)?;
        let seg = Segment::new(p, start, tau0, t_max, step);
        let end = seg.trial(seg.h_max, true, policy)?;
        let pulls = |t: &Trial| {
            t.tau
                .is_some_and(|tau| contact_force(&p, &t.state, tau) < 0.0)
        };
        if !pulls(&end) {
            self.set_state(end.state, end.tau);
            return Ok(());
        }
        let before = Trial {
            h: 0.0,
            state: start,
            tau: Some(tau0),
        };
        let (_, after) = bisect_event(before, end, |h| {
            let t = seg.trial(h, true, policy)?;
            Ok((t, pulls(&t)))
        })?;
        self.set_state(after.state, after.tau);
        Ok(())
    }

    /// Flight mode up to `t_max`, or to a landing, located and applied.
    fn advance_in_flight<P>(
        &mut self,
        t_max: f64,
        policy: &mut P,
        log: &mut EventLog,
    ) -> Result<(), SimError>
    where
        P: FnMut(f64, &SaffState) -> f64,
    {
        let level = self.level();
        let start = self.state;
        let tau0 = self.tau(policy)?;
        let seg = Segment::new(self.params, start, tau0, t_max, self.steps);
        let end = seg.trial(seg.h_max, false, policy)?;
        let below = |t: &Trial| t.state.z_foot < level;
        let crossed = if below(&end) {
            Some(end)
        } else {
            let dip = hermite_dip(
                start.z_foot - level,
                start.vz_foot,
                end.state.z_foot - level,
                end.state.vz_foot,
                seg.h_max,
            );
            match dip {
                Some(h) => Some(seg.trial(h, false, policy)?).filter(below),
                None => None,
            }
        };
        let Some(after) = crossed else {
            self.set_state(end.state, None);
            return Ok(());
        };
        let before = Trial {
            h: 0.0,
            state: start,
            tau: Some(tau0),
        };
        let (before, _) = bisect_event(before, after, |h| {
            let t = seg.trial(h, false, policy)?;
            Ok((t, below(&t)))
        })?;
        self.land(before.state, log);
        Ok(())
    }

    /// The record of a finished step.
    fn finish_step<P>(&mut self, policy: &mut P, log: EventLog) -> Result<StepRecord, SimError>
    where
        P: FnMut(f64, &SaffState) -> f64,
    {
        let tau = self.tau(policy)?;
        self.steps += 1;
        Ok(StepRecord {
            state: self.state,
            tau,
            w_foot: contact_force(&self.params, &self.state, tau),
            landed: log.landed_at.is_some(),
            lifted_off: log.lifted_off_at.is_some(),
            landed_at: log.landed_at,
            lifted_off_at: log.lifted_off_at,
        })
    }
}

/// Events seen during one step.
#[derive(Debug, Default, Clone, Copy)]
struct EventLog {
    landed_at: Option<f64>,
    lifted_off_at: Option<f64>,
}

/// `initial` checked against the ground at `level`: a contact state put exactly on it.
fn settled_on(initial: SaffState, level: f64) -> Result<SaffState, SimError> {
    let gap = initial.z_foot - level;
    if initial.contact {
        if gap.abs() > CONTACT_STATE_TOL || initial.vz_foot.abs() > CONTACT_STATE_TOL {
            return Err(SimError::FootNotOnGround {
                z_foot: initial.z_foot,
                vz_foot: initial.vz_foot,
                ground: level,
            });
        }
        return Ok(SaffState {
            z_foot: level,
            vz_foot: 0.0,
            ..initial
        });
    }
    if gap < 0.0 {
        return Err(SimError::FootBelowGround {
            z_foot: initial.z_foot,
            ground: level,
        });
    }
    Ok(initial)
}

#[cfg(test)]
mod tests;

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

/// Masses and gravity of the SAFF model (paper Fig. 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SaffParams {
    /// Trunk mass `m1`, kg.
    pub m_trunk: f64,
    /// Foot mass `m2`, kg.
    pub m_foot: f64,
    /// Gravity acceleration `g`, m/s², acting along −z.
    pub gravity: f64,
}

impl Default for SaffParams {
    /// `m1 = 40 kg`, `m2 = 10 kg` (as in `models/saff.urdf`), `g = 9.81 m/s²`.
    fn default() -> Self {
        Self {
            m_trunk: 40.0,
            m_foot: 10.0,
            gravity: 9.81,
        }
    }
}

impl SaffParams {
    /// Total mass `m = m1 + m2`.
    pub fn total_mass(&self) -> f64 {
        self.m_trunk + self.m_foot
    }

    fn validate(&self) -> Result<(), SimError> {
        finite("m_trunk", self.m_trunk)?;
        finite("m_foot", self.m_foot)?;
        finite("gravity", self.gravity)?;
        positive_mass("m_trunk", self.m_trunk)?;
        positive_mass("m_foot", self.m_foot)
    }
}

/// The ground: height 0 until it breaks away at `breaks_at` (if ever), then a lower ground at
/// height `−drop`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    /// Time at which the ground breaks away; `None` for a firm ground.
    pub breaks_at: Option<f64>,
    /// Depth of the lower ground below the original one, m (≥ 0).
    pub drop: f64,
}

impl Default for Ground {
    fn default() -> Self {
        Self::firm()
    }
}

impl Ground {
    /// A ground at height 0 that never breaks.
    pub fn firm() -> Self {
        Self {
            breaks_at: None,
            drop: 0.0,
        }
    }

    /// A ground at height 0 that breaks away at time `at`, leaving a lower ground at `−drop`.
    pub fn breaking(at: f64, drop: f64) -> Self {
        Self {
            breaks_at: Some(at),
            drop,
        }
    }

    /// Ground height at time `t`: 0 before the break, `−drop` from `breaks_at` on.
    pub fn height(&self, t: f64) -> f64 {
        match self.breaks_at {
            Some(tb) if t >= tb => -self.drop,
            _ => 0.0,
        }
    }

    fn validate(&self) -> Result<(), SimError> {
        if let Some(tb) = self.breaks_at {
            finite("ground breaks_at", tb)?;
        }
        finite("ground drop", self.drop)?;
        if self.drop < 0.0 {
            return Err(SimError::NegativeDrop { drop: self.drop });
        }
        Ok(())
    }
}

/// State of the SAFF model in absolute coordinates, with the simulator's contact mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SaffState {
    /// Time, s.
    pub t: f64,
    /// Trunk height `z1`, m.
    pub z_trunk: f64,
    /// Foot height `z2`, m.
    pub z_foot: f64,
    /// Trunk velocity `ż1`, m/s.
    pub vz_trunk: f64,
    /// Foot velocity `ż2`, m/s (0 in contact).
    pub vz_foot: f64,
    /// Whether the foot rests on the ground.
    pub contact: bool,
}

impl SaffState {
    /// At rest at time 0 with the foot on the ground at height 0 and the trunk at `z_trunk`.
    pub fn standing(z_trunk: f64) -> Self {
        Self {
            t: 0.0,
            z_trunk,
            z_foot: 0.0,
            vz_trunk: 0.0,
            vz_foot: 0.0,
            contact: true,
        }
    }

    /// At rest at time 0 with the foot in the air at `z_foot` and the trunk at `z_trunk`.
    pub fn flying(z_trunk: f64, z_foot: f64) -> Self {
        Self {
            z_foot,
            contact: false,
            ..Self::standing(z_trunk)
        }
    }

    /// CoM height, eq. (3): `z_com = (m1 z1 + m2 z2) / m`.
    pub fn z_com(&self, p: &SaffParams) -> f64 {
        (p.m_trunk * self.z_trunk + p.m_foot * self.z_foot) / p.total_mass()
    }

    /// CoM velocity, eq. (4): `ż_com = (m1 ż1 + m2 ż2) / m`.
    pub fn vz_com(&self, p: &SaffParams) -> f64 {
        (p.m_trunk * self.vz_trunk + p.m_foot * self.vz_foot) / p.total_mass()
    }

    /// Generalized coordinates `q = [z1, z2 − z1]` (eq. 1 inverted, z up).
    pub fn q(&self) -> [f64; 2] {
        [self.z_trunk, self.z_foot - self.z_trunk]
    }

    /// Generalized velocities `q̇ = [ż1, ż2 − ż1]`.
    pub fn v(&self) -> [f64; 2] {
        [self.vz_trunk, self.vz_foot - self.vz_trunk]
    }

    /// The first non-finite field, if any.
    fn non_finite_field(&self) -> Option<(&'static str, f64)> {
        [
            ("t", self.t),
            ("z_trunk", self.z_trunk),
            ("z_foot", self.z_foot),
            ("vz_trunk", self.vz_trunk),
            ("vz_foot", self.vz_foot),
        ]
        .into_iter()
        .find(|(_, x)| !x.is_finite())
    }

    /// This state moved along `rate` for a time `h`, stamped with time `t`.
    fn advanced(&self, rate: &Rate, h: f64, t: f64) -> Self {
        Self {
            t,
            z_trunk: self.z_trunk + h * rate.dz_trunk,
            z_foot: self.z_foot + h * rate.dz_foot,
            vz_trunk: self.vz_trunk + h * rate.dv_trunk,
            vz_foot: self.vz_foot + h * rate.dv_foot,
            contact: self.contact,
        }
    }
}

/// What happened in one step, and the state it ended in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRecord {
    /// State at the end of the step.
    pub state: SaffState,
    /// Policy output at the end-of-step state, N.
    pub tau: f64,
    /// Ground force on the foot at the end-of-step state, N (0 in flight, never negative).
    pub w_foot: f64,
    /// Whether the foot landed during the step.
    pub landed: bool,
    /// Whether the foot lifted off (or lost the ground) during the step.
    pub lifted_off: bool,
    /// Time of the step's last landing, s.
    pub landed_at: Option<f64>,
    /// Time of the step's last lift-off, s.
    pub lifted_off_at: Option<f64>,
}

/// Ground force on the foot for joint force `tau`: eq. (12) with the foot held (`z̈2 = 0`), which in
/// z up reads `w = m2 g − τ` in contact; 0 in flight. A negative value means holding the foot would
/// take a pull: the foot lifts off.
pub fn contact_force(params: &SaffParams, state: &SaffState, tau: f64) -> f64 {
    if state.contact {
        params.m_foot * params.gravity - tau
    } else {
        0.0
    }
}

/// Accelerations `[z̈1, z̈2]` from eq. (5), z up: the trunk always feels gravity and `−τ`; in contact
/// the foot is held (`z̈2 = 0`), in flight it feels gravity and `+τ`.
fn accelerations(p: &SaffParams, tau: f64, contact: bool) -> [f64; 2] {
    let trunk = -p.gravity - tau / p.m_trunk;
    let foot = if contact {
        0.0
    } else {
        -p.gravity + tau / p.m_foot
    };
    [trunk, foot]
}

/// Time derivative of the state in its mode: `(ż1, ż2, z̈1, z̈2)`.
#[derive(Debug, Clone, Copy)]
struct Rate {
    dz_trunk: f64,
    dz_foot: f64,
    dv_trunk: f64,
    dv_foot: f64,
}

impl Rate {
    /// The rate at `s` under joint force `tau`. In contact `ż2 = 0` and `z̈2 = 0`: RK4 on this is
    /// RK4 on the trunk's 1-DoF ODE with the foot fixed.
    fn at(p: &SaffParams, s: &SaffState, tau: f64) -> Self {
        let [dv_trunk, dv_foot] = accelerations(p, tau, s.contact);
        Self {
            dz_trunk: s.vz_trunk,
            dz_foot: s.vz_foot,
            dv_trunk,
            dv_foot,
        }
    }

    /// RK4's weighted mean `(k1 + 2 k2 + 2 k3 + k4) / 6`.
    fn rk4_mean(k1: &Self, k2: &Self, k3: &Self, k4: &Self) -> Self {
        let mean = |a: f64, b: f64, c: f64, d: f64| (a + 2.0 * b + 2.0 * c + d) / 6.0;
        Self {
            dz_trunk: mean(k1.dz_trunk, k2.dz_trunk, k3.dz_trunk, k4.dz_trunk),
            dz_foot: mean(k1.dz_foot, k2.dz_foot, k3.dz_foot, k4.dz_foot),
            dv_trunk: mean(k1.dv_trunk, k2.dv_trunk, k3.dv_trunk, k4.dv_trunk),
            dv_foot: mean(k1.dv_foot, k2.dv_foot, k3.dv_foot, k4.dv_foot),
        }
    }
}

/// The policy's joint force at `s`, refused if not finite.
fn eval_policy<P>(policy: &mut P, s: &SaffState, step: u64) -> Result<f64, SimError>
where
    P: FnMut(f64, &SaffState) -> f64,
{
    let tau = policy(s.t, s);
    if tau.is_finite() {
        Ok(tau)
    } else {
        Err(SimError::NonFiniteTorque { step, t: s.t, tau })
    }
}

/// One mode's integration from a fixed start: one RK4 step of any length `h ≤ h_max`, so that
/// event location can re-integrate from the start to each trial length.
struct Segment {
    params: SaffParams,
    start: SaffState,
    /// Rate at the start (RK4's first stage), shared by every trial.
    k1: Rate,
    h_max: f64,
    t_max: f64,
    step: u64,
}

impl Segment {
    fn new(params: SaffParams, start: SaffState, tau0: f64, t_max: f64, step: u64) -> Self {
        Self {
            k1: Rate::at(&params, &start, tau0),
            params,
            start,
            h_max: t_max - start.t,
            t_max,
            step,
        }
    }

    /// Time after a length `h`; exactly the segment end for the full length.
    fn time_at(&self, h: f64) -> f64 {
        if h >= self.h_max {
            self.t_max
        } else {
            self.start.t + h
        }
    }

    /// Classical RK4 over length `h` with the policy evaluated at each stage.
    fn integrate<P>(&self, h: f64, policy: &mut P) -> Result<SaffState, SimError>
    where
        P: FnMut(f64, &SaffState) -> f64,
    {
        let (p, s0, k1) = (&self.params, &self.start, &self.k1);
        let t_mid = s0.t + 0.5 * h;
        let t_end = self.time_at(h);
        let s2 = s0.advanced(k1, 0.5 * h, t_mid);
        let k2 = Rate::at(p, &s2, eval_policy(policy, &s2, self.step)?);
        let s3 = s0.advanced(&k2, 0.5 * h, t_mid);
        let k3 = Rate::at(p, &s3, eval_policy(policy, &s3, self.step)?);
        let s4 = s0.advanced(&k3, h, t_end);
        let k4 = Rate::at(p, &s4, eval_policy(policy, &s4, self.step)?);
        let s = s0.advanced(&Rate::rk4_mean(k1, &k2, &k3, &k4), h, t_end);
        match s.non_finite_field() {
            None => Ok(s),
            Some((quantity, value)) => Err(SimError::NonFiniteState {
                step: self.step,
                t: t_end,
                quantity,
                value,
            }),
        }
    }

    /// A trial integration to length `h`, with the policy output at its end when `with_tau`.
    fn trial<P>(&self, h: f64, with_tau: bool, policy: &mut P) -> Result<Trial, SimError>
    where
        P: FnMut(f64, &SaffState) -> f64,
    {
        let state = self.integrate(h, policy)?;
        let tau = if with_tau {
            Some(eval_policy(policy, &state, self.step)?)
        } else {
            None
        };
        Ok(Trial { h, state, tau })
    }
}

/// A trial integration from a segment start: its length, end state, and the policy output there
/// when it was needed.
#[derive(Debug, Clone, Copy)]
struct Trial {
    h: f64,
    state: SaffState,
    tau: Option<f64>,
}

/// Bisection on the sub-step length: `before` has not passed the event, `after` has; `trial(h)`
/// integrates to `h` and says whether the event has passed there. Returns the final bracket, at
/// most [`EVENT_TIME_TOL`] wide.
fn bisect_event<F>(
    mut before: Trial,
    mut after: Trial,
    mut trial: F,
) -> Result<(Trial, Trial), SimError>
where
    F: FnMut(f64) -> Result<(Trial, bool), SimError>,
{
    while after.h - before.h > EVENT_TIME_TOL {
        let mid = 0.5 * (before.h + after.h);
        if mid <= before.h || mid >= after.h {
            break; // no representable midpoint left
        }
        let (t, passed) = trial(mid)?;
        if passed {
            after = t;
        } else {
            before = t;
        }
    }
    Ok((before, after))
}

/// Roots of `a x² + b x + c` (none, one or two), by the cancellation-free formula.
fn quadratic_roots(a: f64, b: f64, c: f64) -> [Option<f64>; 2] {
    if a == 0.0 {
        return [(b != 0.0).then(|| -c / b), None];
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return [None, None];
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return [Some(0.0), None]; // b = c = 0
    }
    [Some(q / a), Some(c / q)]
}

/// Sub-step length of an interior minimum below zero of the cubic Hermite interpolant of the
/// foot's gap to the ground over `[0, h]` (gaps `g0`, `g1` and slopes `v0`, `v1` at the ends), if
/// there is one: a foot that dips below the ground and comes back within one step.
fn hermite_dip(g0: f64, v0: f64, g1: f64, v1: f64, h: f64) -> Option<f64> {
    // p(s) = g0 + c1 s + c2 s² + c3 s³ on s ∈ [0, 1].
    let c1 = h * v0;
    let c2 = 3.0 * (g1 - g0) - h * (2.0 * v0 + v1);
    let c3 = 2.0 * (g0 - g1) + h * (v0 + v1);
    let p = |s: f64| g0 + s * (c1 + s * (c2 + s * c3));
    let is_dip = |s: f64| s > 0.0 && s < 1.0 && 2.0 * c2 + 6.0 * c3 * s > 0.0 && p(s) < 0.0;
    quadratic_roots(3.0 * c3, 2.0 * c2, c1)
        .into_iter()
        .flatten()
        .filter(|&s| is_dip(s))
        .reduce(f64::min)
        .map(|s| s * h)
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

fn finite(quantity: &'static str, value: f64) -> Result<(), SimError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SimError::NonFinite { quantity, value })
    }
}

fn positive_mass(quantity: &'static str, value: f64) -> Result<(), SimError> {
    if value > 0.0 {
        Ok(())
    } else {
        Err(SimError::NonPositiveMass { quantity, value })
    }
}

#[cfg(test)]
mod tests;

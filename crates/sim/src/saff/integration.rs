//! One RK4 segment of a contact mode with the policy in every stage, and the location of
//! the events that end it (lift-off, touchdown) in time.

use super::model::{accelerations, SaffParams, SaffState};
use super::{SimError, EVENT_TIME_TOL};

/// Time derivative of the state in its mode: `(ż1, ż2, z̈1, z̈2)`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rate {
    pub(super) dz_trunk: f64,
    pub(super) dz_foot: f64,
    pub(super) dv_trunk: f64,
    pub(super) dv_foot: f64,
}

impl SaffState {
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

impl Rate {
    /// The rate at `s` under joint force `tau`. In contact `ż2 = 0` and `z̈2 = 0`: RK4 on this is
    /// RK4 on the trunk's 1-DoF ODE with the foot fixed.
    pub(super) fn at(p: &SaffParams, s: &SaffState, tau: f64) -> Self {
        let [dv_trunk, dv_foot] = accelerations(p, tau, s.contact);
        Self {
            dz_trunk: s.vz_trunk,
            dz_foot: s.vz_foot,
            dv_trunk,
            dv_foot,
        }
    }

    /// RK4's weighted mean `(k1 + 2 k2 + 2 k3 + k4) / 6`.
    pub(super) fn rk4_mean(k1: &Self, k2: &Self, k3: &Self, k4: &Self) -> Self {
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
pub(super) fn eval_policy<P>(policy: &mut P, s: &SaffState, step: u64) -> Result<f64, SimError>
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
pub(super) struct Segment {
    pub(super) params: SaffParams,
    pub(super) start: SaffState,
    /// Rate at the start (RK4's first stage), shared by every trial.
    pub(super) k1: Rate,
    pub(super) h_max: f64,
    pub(super) t_max: f64,
    pub(super) step: u64,
}

impl Segment {
    pub(super) fn new(
        params: SaffParams,
        start: SaffState,
        tau0: f64,
        t_max: f64,
        step: u64,
    ) -> Self {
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
    pub(super) fn time_at(&self, h: f64) -> f64 {
        if h >= self.h_max {
            self.t_max
        } else {
            self.start.t + h
        }
    }

    /// Classical RK4 over length `h` with the policy evaluated at each stage.
    pub(super) fn integrate<P>(&self, h: f64, policy: &mut P) -> Result<SaffState, SimError>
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
    pub(super) fn trial<P>(&self, h: f64, with_tau: bool, policy: &mut P) -> Result<Trial, SimError>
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
pub(super) struct Trial {
    pub(super) h: f64,
    pub(super) state: SaffState,
    pub(super) tau: Option<f64>,
}

/// Bisection on the sub-step length: `before` has not passed the event, `after` has; `trial(h)`
/// integrates to `h` and says whether the event has passed there. Returns the final bracket, at
/// most [`EVENT_TIME_TOL`] wide.
pub(super) fn bisect_event<F>(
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
pub(super) fn quadratic_roots(a: f64, b: f64, c: f64) -> [Option<f64>; 2] {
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
pub(super) fn hermite_dip(g0: f64, v0: f64, g1: f64, v1: f64, h: f64) -> Option<f64> {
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

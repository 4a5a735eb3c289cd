//! The SAFF model's parameters, ground, state and equations of motion (eq. 5 and the
//! contact force of eq. 12).

use super::SimError;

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

    pub(super) fn validate(&self) -> Result<(), SimError> {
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

    pub(super) fn validate(&self) -> Result<(), SimError> {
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
    pub(super) fn non_finite_field(&self) -> Option<(&'static str, f64)> {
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
pub(super) fn accelerations(p: &SaffParams, tau: f64, contact: bool) -> [f64; 2] {
    let trunk = -p.gravity - tau / p.m_trunk;
    let foot = if contact {
        0.0
    } else {
        -p.gravity + tau / p.m_foot
    };
    [trunk, foot]
}

pub(super) fn finite(quantity: &'static str, value: f64) -> Result<(), SimError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SimError::NonFinite { quantity, value })
    }
}

pub(super) fn positive_mass(quantity: &'static str, value: f64) -> Result<(), SimError> {
    if value > 0.0 {
        Ok(())
    } else {
        Err(SimError::NonPositiveMass { quantity, value })
    }
}

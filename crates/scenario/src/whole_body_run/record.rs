//! What a whole-body run records: one row per step, the run's events, and their CSV.

use nalgebra::Vector3;
use saffron_control::whole_body::LoopDesign;
use saffron_qp::QpStatus;
use std::io::Write;

/// The CSV header of a whole-body run.
pub const CSV_HEADER: &str = "t,com_x,com_y,com_z,base_roll,base_pitch,rel_error,max_tau_ratio,feet_in_contact,qp_status,qp_path,cycle_us,com_vx,com_vy,com_vz,ground_force,com_over_support,other_contacts";

/// Which path the allocation took in one cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpPath {
    /// The closed-form optimum satisfied every constraint (exact).
    ClosedForm,
    /// Clarabel solved the constrained QP.
    Clarabel,
    /// No solution; the documented fallback was applied.
    Failed,
}

impl QpPath {
    pub(crate) fn of(status: &QpStatus) -> QpPath {
        match status {
            QpStatus::Unconstrained => QpPath::ClosedForm,
            QpStatus::Solved { .. } => QpPath::Clarabel,
            QpStatus::Failed { .. } => QpPath::Failed,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            QpPath::ClosedForm => "closed-form",
            QpPath::Clarabel => "clarabel",
            QpPath::Failed => "failed",
        }
    }
}

/// One row of the CSV.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WholeBodyRow {
    pub t: f64,
    pub com: Vector3<f64>,
    /// `J_com v`, m/s.
    pub com_velocity: Vector3<f64>,
    pub base_roll: f64,
    pub base_pitch: f64,
    /// `‖(p_com − p_stance) − (its initial value + the CoM reference offset)‖`, m.
    pub rel_error: f64,
    /// `max_i |τ_i| / limit_i`.
    pub max_tau_ratio: f64,
    pub feet_in_contact: usize,
    /// Bodies other than the feet touching the ground.
    pub other_contacts: usize,
    /// Vertical ground force on the whole robot, N.
    pub ground_force: f64,
    /// The CoM's ground projection lies inside the convex hull of the soles that carry load.
    pub com_over_support: bool,
    pub qp_path: QpPath,
    /// Controller compute time of this step, µs.
    pub cycle_us: f64,
    /// Wall time of the simulator's step from this state (torques in, rapier's step, state
    /// out), µs; not in the CSV.
    pub sim_us: f64,
}

impl WholeBodyRow {
    /// The row as one CSV line under [`CSV_HEADER`].
    pub fn write_csv(&self, out: &mut impl Write) -> std::io::Result<()> {
        let r = self;
        let status = if r.qp_path == QpPath::Failed {
            "failed"
        } else {
            "ok"
        };
        writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{status},{},{:.2},{},{},{},{},{},{}",
            r.t,
            r.com.x,
            r.com.y,
            r.com.z,
            r.base_roll,
            r.base_pitch,
            r.rel_error,
            r.max_tau_ratio,
            r.feet_in_contact,
            r.qp_path.name(),
            r.cycle_us,
            r.com_velocity.x,
            r.com_velocity.y,
            r.com_velocity.z,
            r.ground_force,
            u8::from(r.com_over_support),
            r.other_contacts
        )
    }
}

/// The rows of a run and its events.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WholeBodyRun {
    pub rows: Vec<WholeBodyRow>,
    pub break_time: Option<f64>,
    /// First step with a foot on the ground after the robot was airborne after the break.
    pub landing: Option<f64>,
    /// Set when the run stopped early; `rows` hold everything up to then.
    pub error: Option<String>,
    /// The observer stopped the run ([`super::RunObserver::stop`]); `rows` hold everything up to then.
    pub interrupted: bool,
    /// The controller's sampling caps and its sampled loop's spectral radii.
    pub loop_design: Option<LoopDesign>,
}

impl WholeBodyRun {
    /// Simulated time over the wall time of its controller cycles and simulator steps: the
    /// closed loop's real-time factor.
    pub fn real_time_factor(&self, dt: f64) -> f64 {
        let wall_us: f64 = self.rows.iter().map(|r| r.cycle_us + r.sim_us).sum();
        self.rows.len() as f64 * dt * 1e6 / wall_us
    }

    pub fn write_csv(&self, out: &mut impl Write) -> std::io::Result<()> {
        writeln!(out, "{CSV_HEADER}")?;
        self.rows.iter().try_for_each(|r| r.write_csv(out))
    }

    /// How many cycles took each allocation path: (closed form, clarabel, failed).
    pub fn path_counts(&self) -> (usize, usize, usize) {
        let count = |p| self.rows.iter().filter(|r| r.qp_path == p).count();
        (
            count(QpPath::ClosedForm),
            count(QpPath::Clarabel),
            count(QpPath::Failed),
        )
    }
}

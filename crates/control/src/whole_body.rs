//! Whole-body controllers for floating-base robots standing on their feet (the paper's
//! Sec. VI outlook, made concrete): relative CoM-to-foot (RCF) in 3D, and the absolute-CoM
//! baseline of today's whole-body controllers, through the same torque-allocation QP.
//!
//! Tasks (first foot = the *stance foot* the relative tasks refer to):
//!
//! | controller | CoM | other feet | trunk | posture |
//! |---|---|---|---|---|
//! | [`WholeBodyKind::Rcf`] | CoM relative to the stance foot | position and orientation relative to the stance foot | orientation relative to the stance foot | joint angles, low weight |
//! | [`WholeBodyKind::AbsoluteCom`] | absolute CoM | absolute positions of *every* foot | orientation relative to the stance foot | joint angles, low weight |
//!
//! Both keep the contact estimate of all feet (never switched) and use
//! [`Feedback::Passive`]: the estimated allocation carries gravity, friction cones, CoP and
//! torque limits; the impedance enters as `S Jᵀ (D x̃̇ + K x̃)`. RCF's coordinates do not
//! depend on where the floating base is, so it holds its shape whether or not the feet touch
//! the ground; the absolute CoM of a falling robot runs away from its reference and drags the
//! posture with it (the paper's eqs. 53–55, in 3D). The relative positions are in world
//! axes, though: turning the whole robot turns them, `S` drops the moment `d × f` they leave
//! on the base, and their stiffness has a circulatory part (≈ `K |d|²`) in stance — see
//! [`Feedback::Passive`] and below.
//!
//! Gains are capped per task row by the free-floating task inertia at the initial state: in
//! flight a relative task moves only the light limb at its end, and a stiffness or damping that
//! is fine for the whole robot in stance would make the sampled loop unstable there. The caps'
//! level comes from the sampled closed loop itself, in flight and in stance
//! ([`SamplingDesign`], [`crate::sampled_loop`]); [`WholeBodyController::loop_design`] reports
//! the caps and the loop's spectral radii. Measurements behind this design are in
//! `docs/flight-stability.md`.

use crate::checks::{check_gain, check_period};
use crate::sampled_loop::{self, LoopSpectrum, Plant};
use crate::saturation::Saturation;
use crate::task_force::{
    actuated_dofs, effort_limits, Allocation, AllocationSettings, ContactConstraints, ControlError,
    Feedback, TaskForceController,
};
use nalgebra::{DVector, Vector3};
use saffron_multibody::{Data, Model};
use saffron_tasks::{Task, TaskError, TaskGains, TaskKind, TaskReference, TaskState};

/// Which whole-body controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WholeBodyKind {
    /// Relative CoM-to-foot: every task relative to the stance foot.
    Rcf,
    /// Absolute CoM and absolute feet, same contact estimate and QP: the paper's naive
    /// absolute-CoM case (Sec. V-A) in 3D.
    AbsoluteCom,
    /// A joint PD on every actuated joint plus the contact estimate's gravity torques (the
    /// static torques that hold the nominal stance on the planned contacts). Its joint gains
    /// are the diagonal of the joint-space stiffness and damping that RCF's tasks give at the
    /// initial state, `K_q,ii = Σ_k (J_kᵀ K_k J_k)_ii`, plus RCF's posture gains: each joint
    /// alone as stiff as RCF makes it, without RCF's coupling between joints.
    JointImpedance,
}

impl WholeBodyKind {
    pub fn parse(name: &str) -> Option<WholeBodyKind> {
        match name {
            "rcf" => Some(WholeBodyKind::Rcf),
            "absolute-com" => Some(WholeBodyKind::AbsoluteCom),
            "joint-impedance" => Some(WholeBodyKind::JointImpedance),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            WholeBodyKind::Rcf => "rcf",
            WholeBodyKind::AbsoluteCom => "absolute-com",
            WholeBodyKind::JointImpedance => "joint-impedance",
        }
    }
}

/// Desired impedances (before the sampling caps) and task weights.
#[derive(Clone, Debug, PartialEq)]
pub struct WholeBodyGains {
    /// CoM stiffness, N/m (relative or absolute).
    pub com_stiffness: f64,
    /// CoM damping, N·s/m, horizontal and vertical.
    pub com_damping: [f64; 2],
    /// Foot position stiffness (N/m) and damping (N·s/m).
    pub foot_stiffness: f64,
    pub foot_damping: f64,
    /// Orientation stiffness (N·m/rad) and damping (N·m·s/rad), trunk and feet.
    pub orientation_stiffness: f64,
    pub orientation_damping: f64,
    /// Joint posture stiffness (N·m/rad) and damping (N·m·s/rad), the same on every joint
    /// before the caps.
    pub posture_stiffness: f64,
    pub posture_damping: f64,
    /// Weight of the posture task in the allocation (the others weigh 1).
    pub posture_weight: f64,
    /// Damping cap `D_i ≤ damping_cap · λ_i / dt` per task row (1: the limit of one row is
    /// `2 λ/dt`). Robots with chains of very light links, whose rows couple strongly (the G1's
    /// fingers on its wrists), need less: at 1 the G1's hand chatters, at 0.3 it does not.
    pub damping_cap: f64,
    /// Stiffness cap `K_i ≤ λ_i (stiffness_cap / dt)²` per task row: the row's natural
    /// frequency times `dt` (see the module documentation for the stability bound).
    pub stiffness_cap: f64,
    /// How the caps' level is chosen.
    pub sampling: SamplingDesign,
    /// How the impedance reaches the joints: [`Feedback::Passive`], or
    /// [`Feedback::Consistent`] for the CoM and trunk tasks of RCF, whose CoM is then kept in
    /// the stance sole's axes (a function of the joints alone, as the consistent law needs
    /// for a positive flight gain; the CoM offset of [`WholeBodyController::compute`] is then
    /// in those axes). The other tasks stay passive: the planned contacts fix the feet
    /// relative to each other, and the posture is the redundancy.
    pub feedback: Feedback,
    /// The bound `G_max` on the consistent feedback's flight gain
    /// ([`crate::consistent_feedback`]).
    pub max_flight_gain: f64,
    /// How the passive feedback meets the torque limits ([`Saturation`]).
    pub saturation: Saturation,
}

impl Default for WholeBodyGains {
    fn default() -> Self {
        WholeBodyGains {
            com_stiffness: 5000.0,
            com_damping: [800.0, 2000.0],
            foot_stiffness: 20000.0,
            foot_damping: 400.0,
            orientation_stiffness: 2000.0,
            orientation_damping: 100.0,
            posture_stiffness: 200.0,
            posture_damping: 20.0,
            posture_weight: 1e-2,
            damping_cap: 1.0,
            stiffness_cap: 0.6,
            sampling: SamplingDesign::Analyzed { gain_margin: 1.5 },
            feedback: Feedback::Passive,
            max_flight_gain: 10.0,
            saturation: Saturation::PerJoint,
        }
    }
}

impl WholeBodyGains {
    /// Every impedance, weight and cap is finite (the sampling design's gain margin too), and
    /// the flight gain bound is not NaN (it may be infinite: the unblended consistent law), or
    /// [`ControlError::NonFiniteGain`] names the first that is not.
    pub fn check(&self) -> Result<(), ControlError> {
        let margin = match self.sampling {
            SamplingDesign::Analyzed { gain_margin } => gain_margin,
            SamplingDesign::Fixed => 1.0,
        };
        let gains = [
            ("com_stiffness", self.com_stiffness),
            ("com_damping[0]", self.com_damping[0]),
            ("com_damping[1]", self.com_damping[1]),
            ("foot_stiffness", self.foot_stiffness),
            ("foot_damping", self.foot_damping),
            ("orientation_stiffness", self.orientation_stiffness),
            ("orientation_damping", self.orientation_damping),
            ("posture_stiffness", self.posture_stiffness),
            ("posture_damping", self.posture_damping),
            ("posture_weight", self.posture_weight),
            ("damping_cap", self.damping_cap),
            ("stiffness_cap", self.stiffness_cap),
            ("sampling.gain_margin", margin),
        ];
        gains
            .into_iter()
            .try_for_each(|(name, value)| check_gain(name, value))?;
        if self.max_flight_gain.is_nan() {
            return Err(ControlError::NonFiniteGain {
                name: "max_flight_gain".into(),
                value: self.max_flight_gain,
            });
        }
        Ok(())
    }
}

/// The robot's feet and contacts.
#[derive(Clone, Debug, PartialEq)]
pub struct WholeBodyConfig {
    /// Contact frames of the feet (soles); the first is the stance foot of relative tasks.
    pub feet: Vec<String>,
    /// The trunk frame (default: the root body's frame).
    pub trunk: Option<String>,
    /// Coulomb friction and the sole rectangle centred on each foot frame.
    pub contact: ContactConstraints,
    /// Control period, s (caps the gains, see the module documentation).
    pub dt: f64,
    pub gains: WholeBodyGains,
}

/// A whole-body controller with its references (the initial task values, plus a CoM offset).
pub struct WholeBodyController {
    pub kind: WholeBodyKind,
    pub(crate) controller: TaskForceController,
    pub(crate) initial: Vec<DVector<f64>>,
    pub(crate) references: Vec<TaskReference>,
    /// Desired `(stiffness, damping)` per task row, before the sampling caps.
    desired: Vec<(Vec<f64>, Vec<f64>)>,
    /// Free-floating task inertia `λ_i = 1/(J M⁻¹ Jᵀ)_ii` per task row at the initial state.
    row_inertia: Vec<Vec<f64>>,
    dt: f64,
    design: LoopDesign,
}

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

/// Moves every task's impedance onto the joints: the posture task (last) gets
/// `K_q,ii += Σ_k Σ_r K_k,r J_k[r, i]²` (and the damping likewise) over the other tasks, whose
/// gains become zero ([`WholeBodyKind::JointImpedance`]).
fn joint_impedance_gains(plans: &mut [Planned], states: &[TaskState], actuated: &[usize]) {
    let Some((posture, others)) = plans.split_last_mut() else {
        return;
    };
    for (plan, state) in others.iter_mut().zip(states) {
        for r in 0..plan.task.dim() {
            for (i, &dof) in actuated.iter().enumerate() {
                let j2 = state.jacobian[(r, dof)].powi(2);
                posture.stiffness[i] += plan.stiffness[r] * j2;
                posture.damping[i] += plan.damping[r] * j2;
            }
        }
        plan.stiffness.fill(0.0);
        plan.damping.fill(0.0);
    }
}

/// A singular task inertia on a robot with joints that move no mass (massless finger links):
/// the error names those joints. Other errors pass through.
fn name_massless_joints(model: &Model, data: &Data, error: ControlError) -> ControlError {
    let (ControlError::Task {
        source: TaskError::SingularTaskInertia,
        ..
    }
    | ControlError::Contact {
        source: TaskError::SingularTaskInertia,
        ..
    }) = error
    else {
        return error;
    };
    let m = &data.mass_matrix;
    let largest = (0..model.nv).map(|k| m[(k, k)]).fold(0.0, f64::max);
    let joints: Vec<String> = actuated_dofs(model)
        .into_iter()
        .filter(|&k| m[(k, k)] <= 1e-9 * largest)
        .map(|k| model.joints[model.dof_joint[k]].name.clone())
        .collect();
    if joints.is_empty() {
        error
    } else {
        ControlError::MasslessJoints { joints }
    }
}

/// The tasks [`Feedback::Consistent`] applies to among the `n` tasks [`plan`] makes: the CoM
/// (first) and the trunk orientation (before the posture, which is last).
fn consistent_tasks(n: usize) -> [usize; 2] {
    [0, n - 2]
}

/// Diagonal task inertias `λ_i = 1/(Λ⁻¹)_ii` of one task.
fn row_inertias(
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
fn bisect(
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
fn largest_stable(
    lo: f64,
    hi: f64,
    stable: impl FnMut(f64) -> Result<bool, ControlError>,
) -> Result<f64, ControlError> {
    Ok(bisect(lo, hi, true, stable)?.0)
}

/// The smallest `x ∈ [lo, hi]` with `settles(x)`, given `settles(hi)` and not `settles(lo)`.
fn smallest_settling(
    lo: f64,
    hi: f64,
    settles: impl FnMut(f64) -> Result<bool, ControlError>,
) -> Result<f64, ControlError> {
    Ok(bisect(lo, hi, false, settles)?.1)
}

/// One task with its desired gains per row.
struct Planned {
    task: Task,
    stiffness: Vec<f64>,
    damping: Vec<f64>,
    weight: f64,
}

fn planned(task: Task, stiffness: f64, damping: &[f64], weight: f64) -> Planned {
    let n = task.dim();
    let damping = (0..n).map(|i| damping[i.min(damping.len() - 1)]).collect();
    Planned {
        task,
        stiffness: vec![stiffness; n],
        damping,
        weight,
    }
}

/// `[horizontal, horizontal, vertical]` damping of a 3D CoM task.
fn com_damping(gains: &WholeBodyGains) -> [f64; 3] {
    [
        gains.com_damping[0],
        gains.com_damping[0],
        gains.com_damping[1],
    ]
}

/// The trunk frame of `config`: the named one, or the root body's frame.
pub(crate) fn trunk_frame(model: &Model, config: &WholeBodyConfig) -> Result<String, TaskError> {
    match &config.trunk {
        Some(name) => Ok(name.clone()),
        None => model
            .frames
            .iter()
            .find(|f| f.body == Some(0))
            .map(|f| f.name.clone())
            .ok_or_else(|| TaskError::UnknownFrame("root body".into())),
    }
}

/// Names of the actuated joints, in DoF order: the joints of a posture task over the robot.
pub(crate) fn actuated_joint_names(model: &Model) -> Vec<&str> {
    let actuated = actuated_dofs(model);
    model
        .joints
        .iter()
        .filter(|j| actuated.contains(&j.idx_v))
        .map(|j| j.name.as_str())
        .collect()
}

fn plan(
    model: &Model,
    config: &WholeBodyConfig,
    kind: WholeBodyKind,
) -> Result<Vec<Planned>, TaskError> {
    let g = &config.gains;
    let stance = config.feet[0].as_str();
    let trunk = trunk_frame(model, config)?;
    let xyz = [0, 1, 2];
    let mut tasks = Vec::new();
    match kind {
        WholeBodyKind::Rcf | WholeBodyKind::JointImpedance => {
            // The consistent feedback needs coordinates of the joints alone: the CoM in the
            // stance sole's axes (world axes turn with the whole robot).
            let com = if kind == WholeBodyKind::Rcf && g.feedback == Feedback::Consistent {
                Task::relative_com_in_frame(model, stance, &xyz)?
            } else {
                Task::relative_com_to_frame(model, stance, &xyz)?
            };
            tasks.push(planned(com, g.com_stiffness, &com_damping(g), 1.0));
            for foot in &config.feet[1..] {
                let position = Task::relative_frame_position(model, foot, stance, &xyz)?;
                tasks.push(planned(position, g.foot_stiffness, &[g.foot_damping], 1.0));
            }
        }
        WholeBodyKind::AbsoluteCom => {
            let com = Task::center_of_mass(&xyz)?;
            tasks.push(planned(com, g.com_stiffness, &com_damping(g), 1.0));
            for foot in &config.feet {
                let position = Task::frame_position(model, foot, &xyz)?;
                tasks.push(planned(position, g.foot_stiffness, &[g.foot_damping], 1.0));
            }
        }
    }
    for foot in &config.feet[1..] {
        let orientation = Task::relative_orientation(model, foot, stance)?;
        tasks.push(planned(
            orientation,
            g.orientation_stiffness,
            &[g.orientation_damping],
            1.0,
        ));
    }
    let trunk = Task::relative_orientation(model, &trunk, stance)?;
    tasks.push(planned(
        trunk,
        g.orientation_stiffness,
        &[g.orientation_damping],
        1.0,
    ));
    let posture = Task::joint_posture(model, &actuated_joint_names(model))?;
    tasks.push(planned(
        posture,
        g.posture_stiffness,
        &[g.posture_damping],
        g.posture_weight,
    ));
    Ok(tasks)
}

impl WholeBodyController {
    /// Builds the controller at the initial state `(q, v)`: the references are the task
    /// values there; the gains are the desired ones under the sampling caps that
    /// [`WholeBodyGains::sampling`] chooses (see [`SamplingDesign`]).
    ///
    /// # Errors
    /// [`ControlError::BadPeriod`] unless `config.dt` is finite and positive;
    /// [`ControlError::NonFiniteGain`] for a non-finite gain ([`WholeBodyGains::check`]); the
    /// state errors of [`TaskForceController::compute`] for `data`, `q` and `v`; task errors
    /// for feet or a trunk the model does not have; [`ControlError::UnstableSampledLoop`].
    pub fn new(
        model: &Model,
        data: &mut Data,
        config: &WholeBodyConfig,
        kind: WholeBodyKind,
        q: &[f64],
        v: &[f64],
    ) -> Result<WholeBodyController, ControlError> {
        let every_foot = vec![true; config.feet.len()];
        Self::with_planned_contacts(model, data, config, kind, q, v, &every_foot)
    }

    /// [`Self::new`] with the contact estimate over the feet flagged in `planned` only (one
    /// flag per foot; none: the allocation of a free-floating robot, `w = 0`). The tasks stay
    /// those of all feet. Errors as [`Self::new`].
    pub fn with_planned_contacts(
        model: &Model,
        data: &mut Data,
        config: &WholeBodyConfig,
        kind: WholeBodyKind,
        q: &[f64],
        v: &[f64],
        planned: &[bool],
    ) -> Result<WholeBodyController, ControlError> {
        check_period(config.dt)?;
        config.gains.check()?;
        if config.feet.is_empty() {
            return Err(ControlError::NoFeet);
        }
        let plans = plan(model, config, kind).map_err(ControlError::UnknownName)?;
        let feet: Vec<&str> = config
            .feet
            .iter()
            .zip(planned.iter().chain(std::iter::repeat(&false)))
            .filter(|(_, &on)| on)
            .map(|(name, _)| name.as_str())
            .collect();
        let contacts = if feet.is_empty() {
            Vec::new()
        } else {
            vec![Task::contact_frames(model, &feet).map_err(ControlError::UnknownName)?]
        };
        let weights = plans.iter().map(|p| p.weight).collect();
        let tasks = plans
            .iter()
            .map(|p| (p.task.clone(), TaskGains::uniform(p.task.dim(), 0.0, 0.0)))
            .collect();
        let settings = AllocationSettings {
            weights,
            regularization: 1e-6,
            torque_limits: Some(effort_limits(model)),
            contact: Some(config.contact),
            feedback: config.gains.feedback,
            consistent_tasks: consistent_tasks(plans.len()).to_vec(),
            max_flight_gain: config.gains.max_flight_gain,
            saturation: config.gains.saturation,
        };
        let mut controller = TaskForceController::with_settings(
            model,
            tasks,
            contacts,
            Allocation::ContactEstimate,
            settings,
        );
        let zero: Vec<TaskReference> = plans
            .iter()
            .map(|p| TaskReference::constant(DVector::zeros(p.task.dim())))
            .collect();
        controller
            .compute(model, data, q, v, &zero)
            .map_err(|e| name_massless_joints(model, data, e))?;
        let states = controller.task_states().to_vec();
        let mut row_inertia = states
            .iter()
            .zip(&plans)
            .map(|(state, plan)| row_inertias(&state.inertia, || plan.task.describe(model)))
            .collect::<Result<Vec<_>, _>>()?;
        if config.gains.feedback == Feedback::Consistent {
            // In flight the consistent law's rows act as if up to G_max times lighter.
            for k in consistent_tasks(row_inertia.len()) {
                for lambda in &mut row_inertia[k] {
                    *lambda /= config.gains.max_flight_gain.max(1.0);
                }
            }
        }
        let initial: Vec<DVector<f64>> = states.iter().map(|s| s.x.clone()).collect();
        let references = initial
            .iter()
            .map(|x| TaskReference::constant(x.clone()))
            .collect();
        let mut plans = plans;
        if kind == WholeBodyKind::JointImpedance {
            joint_impedance_gains(&mut plans, &states, &actuated_dofs(model));
        }
        let mut controller = WholeBodyController {
            kind,
            controller,
            initial,
            references,
            desired: plans
                .into_iter()
                .map(|p| (p.stiffness, p.damping))
                .collect(),
            row_inertia,
            dt: config.dt,
            design: LoopDesign::default(),
        };
        let contact_frames = feet
            .iter()
            .filter_map(|name| model.frame_id(name))
            .collect();
        controller.design = controller.design_sampling(model, config, contact_frames, q)?;
        controller.compute(model, data, q, v, [Vector3::zeros(); 3])?;
        Ok(controller)
    }

    /// The sampling caps in force and the sampled loop's spectral radii with them.
    pub fn loop_design(&self) -> &LoopDesign {
        &self.design
    }

    /// Sets every task row's gains to `scale · min(desired, cap)`, with the caps
    /// `K_i ≤ λ_i (stiffness_cap/dt)²` and `D_i ≤ damping_cap · λ_i/dt` (λ_i the row's
    /// free-floating task inertia at the initial state).
    fn set_caps(&mut self, stiffness_cap: f64, damping_cap: f64, scale: f64) {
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
    fn loop_spectra(
        &mut self,
        model: &Model,
        contacts: &[usize],
        q: &[f64],
    ) -> Result<(LoopSpectrum, LoopSpectrum), ControlError> {
        let dt = self.dt;
        let rest = vec![0.0; model.nv];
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
    fn design_sampling(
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

    /// Moves the world-frame references of the absolute tasks (CoM, feet) by `delta`: where a
    /// robot starts displaced as a whole, an absolute controller is told where its feet are, as
    /// one would set a TSID controller's contact references. Relative tasks are unaffected.
    pub fn shift_absolute_references(&mut self, delta: Vector3<f64>) {
        for (k, (task, _)) in self.controller.tasks.iter().enumerate() {
            if matches!(
                task.kind,
                TaskKind::CenterOfMass | TaskKind::FramePosition { .. }
            ) {
                for (row, &axis) in task.axes.iter().enumerate() {
                    self.initial[k][row] += delta[axis];
                    self.references[k].x[row] += delta[axis];
                }
            }
        }
    }

    /// One control cycle; `com_offset` (with its first two derivatives) shifts the CoM
    /// reference from its initial value. Returns the actuated joint torques.
    ///
    /// # Errors
    /// Those of [`TaskForceController::compute`]: wrong sizes of `q`, `v` or `data`, a
    /// non-finite state or offset, non-finite gains, and the cycle's own.
    pub fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
        com_offset: [Vector3<f64>; 3],
    ) -> Result<&DVector<f64>, ControlError> {
        let com = &mut self.references[0];
        let [offset, rate, acceleration] = com_offset;
        com.x.copy_from(&self.initial[0]);
        com.x += offset;
        com.xdot.copy_from(&rate);
        com.xddot.copy_from(&acceleration);
        self.controller.compute(model, data, q, v, &self.references)
    }
}

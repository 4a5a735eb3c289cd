//! Helpers shared by the rapier backend tests: the humanoid fixture, deterministic pseudo-random
//! states, and Saffron's own dynamics written in rapier's velocity coordinates.
#![allow(dead_code)]

use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3};
use saffron_multibody::spatial::skew;
use saffron_multibody::{aba, Data, JointKind, Model, Root};

pub const HUMANOID: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/fixtures/robots/humanoid/g1_29dof_with_hand_rev_1_0.urdf"
);

pub fn humanoid() -> Model {
    saffron_multibody::load_urdf(HUMANOID, Root::FreeFlyer).expect("humanoid fixture loads")
}

/// A small deterministic generator (xorshift64*): the tests need "random-ish", reproducible
/// states without a dev-dependency.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.max(1))
    }

    /// Uniform in `[-1, 1)`.
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// A state away from every special configuration: base at 1 m with a generic orientation and
/// twist, joints at ±`joint_range` within their limits, joint rates within ±`rate`.
pub fn random_state(
    model: &Model,
    seed: u64,
    joint_range: f64,
    rate: f64,
) -> (DVector<f64>, DVector<f64>) {
    let mut rng = Rng::new(seed);
    let mut q = model.neutral();
    let mut v = DVector::zeros(model.nv());
    for joint in model.joints() {
        let (iq, iv) = (joint.idx_q, joint.idx_v);
        if joint.kind == JointKind::FreeFlyer {
            q[iq] = 0.1 * rng.next();
            q[iq + 1] = 0.1 * rng.next();
            q[iq + 2] = 1.0 + 0.1 * rng.next();
            let axis = Vector3::new(rng.next(), rng.next(), rng.next());
            let r = UnitQuaternion::from_scaled_axis(axis * 0.8);
            let c = r.as_ref().coords;
            q.as_mut_slice()[iq + 3..iq + 7].copy_from_slice(c.as_slice());
            for k in 0..3 {
                v[iv + k] = 0.5 * rng.next();
                v[iv + 3 + k] = 1.0 * rng.next();
            }
        } else {
            let (lo, hi) = (joint.limits.lower, joint.limits.upper);
            let x = joint_range * rng.next();
            q[iq] = if lo < hi { x.clamp(lo, hi) } else { x };
            v[iv] = rate * rng.next();
        }
    }
    (q, v)
}

/// Rotation of the base of a free-flyer configuration.
pub fn base_rotation(q: &[f64]) -> Matrix3<f64> {
    saffron_multibody::configuration::free_flyer_rotation(q)
        .to_rotation_matrix()
        .into_inner()
}

/// `X` with `v_saffron = X v_rapier` for a floating root whose centre of mass is at `c` in the
/// base frame; rapier's root coordinates are `[v_com, ω]` in world axes:
/// `v_base = Rᵀ v_com + [c]× Rᵀ ω`, `ω_base = Rᵀ ω`; joint rates are shared.
pub fn velocity_map(nv: usize, r: &Matrix3<f64>, c: &Vector3<f64>) -> DMatrix<f64> {
    let mut x = DMatrix::identity(nv, nv);
    let rt = r.transpose();
    x.view_mut((0, 0), (3, 3)).copy_from(&rt);
    x.view_mut((0, 3), (3, 3)).copy_from(&(skew(c) * rt));
    x.view_mut((3, 3), (3, 3)).copy_from(&rt);
    x
}

/// Rapier-coordinate velocity `[v_com, ω, q̇]` (world axes) of a Saffron free-flyer state.
pub fn rapier_velocity(q: &[f64], v: &[f64], c: &Vector3<f64>) -> DVector<f64> {
    let r = base_rotation(q);
    let vb = Vector3::new(v[0], v[1], v[2]);
    let wb = Vector3::new(v[3], v[4], v[5]);
    let mut out = DVector::from_column_slice(v);
    let v_com = r * (vb + wb.cross(c));
    let w = r * wb;
    out.as_mut_slice()[..3].copy_from_slice(v_com.as_slice());
    out.as_mut_slice()[3..6].copy_from_slice(w.as_slice());
    out
}

/// Time derivative of [`rapier_velocity`] given Saffron's `v̇` (ABA's `ddq`):
/// `d/dt ω = R ω̇_b`, `d/dt v_com = R (ω_b × (v_b + ω_b × c) + v̇_b + ω̇_b × c)`.
pub fn rapier_acceleration(q: &[f64], v: &[f64], a: &[f64], c: &Vector3<f64>) -> DVector<f64> {
    let r = base_rotation(q);
    let vb = Vector3::new(v[0], v[1], v[2]);
    let wb = Vector3::new(v[3], v[4], v[5]);
    let ab = Vector3::new(a[0], a[1], a[2]);
    let alpha = Vector3::new(a[3], a[4], a[5]);
    let mut out = DVector::from_column_slice(a);
    let lin = r * (wb.cross(&(vb + wb.cross(c))) + ab + alpha.cross(c));
    let ang = r * alpha;
    out.as_mut_slice()[..3].copy_from_slice(lin.as_slice());
    out.as_mut_slice()[3..6].copy_from_slice(ang.as_slice());
    out
}

/// Saffron's forward dynamics integrated with rapier's scheme: semi-implicit Euler in rapier's
/// coordinates (root centre of mass `p_c`, root rotation `R`, joint angles; velocities
/// `[v_com, ω, q̇]`): `u ← u + h a(q, u)`, then `p_c ← p_c + h v_com`, `R ← exp(h ω) R`,
/// `θ ← θ + h θ̇`. Velocity-dependent terms are explicit here (rapier makes them linearly implicit).
pub struct RapierSchemeReference<'m> {
    pub model: &'m Model,
    data: Data,
    pub c: Vector3<f64>,
    pub com: Vector3<f64>,
    pub rot: UnitQuaternion<f64>,
    pub joints: DVector<f64>,
    pub u: DVector<f64>,
    tau: DVector<f64>,
}

impl<'m> RapierSchemeReference<'m> {
    pub fn new(model: &'m Model, q: &[f64], v: &[f64]) -> Self {
        let c = model.inertias()[0].lever;
        let r = saffron_multibody::configuration::free_flyer_rotation(q);
        let com = Vector3::new(q[0], q[1], q[2]) + r * c;
        RapierSchemeReference {
            model,
            data: Data::new(model),
            c,
            com,
            rot: r,
            joints: DVector::from_column_slice(&q[7..]),
            u: rapier_velocity(q, v, &c),
            tau: DVector::zeros(model.nv()),
        }
    }

    /// The Saffron state `(q, v)`.
    pub fn saffron_state(&self) -> (DVector<f64>, DVector<f64>) {
        let mut q = DVector::zeros(self.model.nq());
        let p = self.com - self.rot * self.c;
        q.as_mut_slice()[..3].copy_from_slice(p.as_slice());
        let coords = self.rot.as_ref().coords;
        q.as_mut_slice()[3..7].copy_from_slice(coords.as_slice());
        q.as_mut_slice()[7..].copy_from_slice(self.joints.as_slice());
        let r = self.rot.to_rotation_matrix().into_inner();
        let v = velocity_map(self.model.nv(), &r, &self.c) * &self.u;
        (q, v)
    }

    pub fn step(&mut self, h: f64) {
        let (q, v) = self.saffron_state();
        let a = aba(
            self.model,
            &mut self.data,
            q.as_slice(),
            v.as_slice(),
            self.tau.as_slice(),
        )
        .clone();
        let ar = rapier_acceleration(q.as_slice(), v.as_slice(), a.as_slice(), &self.c);
        self.u += ar * h;
        self.com += Vector3::new(self.u[0], self.u[1], self.u[2]) * h;
        let w = Vector3::new(self.u[3], self.u[4], self.u[5]);
        self.rot = UnitQuaternion::from_scaled_axis(w * h) * self.rot;
        for k in 0..self.joints.len() {
            self.joints[k] += self.u[6 + k] * h;
        }
    }
}

/// Distance between two free-flyer states, split as (base position m, base rotation rad,
/// max joint angle rad, max velocity entry).
pub fn state_distance(q1: &[f64], v1: &[f64], q2: &[f64], v2: &[f64]) -> (f64, f64, f64, f64) {
    let dp = (Vector3::new(q1[0], q1[1], q1[2]) - Vector3::new(q2[0], q2[1], q2[2])).norm();
    let r1 = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q1[6], q1[3], q1[4], q1[5]));
    let r2 = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q2[6], q2[3], q2[4], q2[5]));
    let dr = r1.angle_to(&r2);
    let dj = q1[7..]
        .iter()
        .zip(&q2[7..])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let dv = v1
        .iter()
        .zip(v2)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    (dp, dr, dj, dv)
}

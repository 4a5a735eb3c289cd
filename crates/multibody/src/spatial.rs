//! Spatial algebra on fixed-size types (Featherstone, *Rigid Body Dynamics Algorithms*, ch. 2).
//!
//! Conventions (as in Pinocchio): a [`Motion`] is `[linear; angular]`, a [`Force`] is
//! `[force; torque]`, both expressed in some frame and taken at that frame's origin.
//! An [`Se3`] `aMb` maps coordinates of frame `b` into frame `a`.

use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};

/// Skew-symmetric matrix `[v]×` such that `[v]× w = v × w`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation vector `θ u` of a rotation matrix, the logarithm map (Pinocchio's `log3`), for
/// `θ ∈ [0, π]`. Robust where `acos((tr R − 1)/2)` is not: a product `R Rᵀ` rounded to a trace
/// just above 3 gives NaN there (nalgebra's `Rotation3::scaled_axis`), here about zero.
pub fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    // R − Rᵀ = 2 sin θ [u]×, tr R = 1 + 2 cos θ.
    let w = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let sin = 0.5 * w.norm();
    let cos = (0.5 * (r.trace() - 1.0)).clamp(-1.0, 1.0);
    let theta = sin.atan2(cos);
    if cos > 0.0 {
        // θ < π/2: θ/sin θ is smooth (→ 1 at the identity).
        let ratio = if sin < 1e-12 { 1.0 } else { theta / sin };
        return 0.5 * ratio * w;
    }
    // Near π, sin θ loses the axis: take it from R + Rᵀ = 2 cos θ I + 2 (1 − cos θ) u uᵀ,
    // along its largest diagonal entry, signed as the skew part (u · w ≥ 0).
    let symmetric = (r + r.transpose() - 2.0 * cos * Matrix3::identity()) / (2.0 * (1.0 - cos));
    let k = symmetric.diagonal().imax();
    let mut axis: Vector3<f64> = symmetric.column(k).into();
    axis /= symmetric[(k, k)].sqrt();
    if axis.dot(&w) < 0.0 {
        axis = -axis;
    }
    theta * axis
}

/// A rigid transform `aMb`: rotation and translation of frame `b` in frame `a`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3 {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// URDF `<origin xyz rpy>`: rotation `Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let rotation = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner();
        Self {
            rotation,
            translation: Vector3::from(xyz),
        }
    }

    pub fn from_quaternion(q: &UnitQuaternion<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation: q.to_rotation_matrix().into_inner(),
            translation,
        }
    }

    /// Composition `aMc = aMb * bMc`.
    #[inline]
    pub fn compose(&self, other: &Se3) -> Se3 {
        Se3 {
            rotation: self.rotation * other.rotation,
            translation: self.translation + self.rotation * other.translation,
        }
    }

    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rotation.transpose();
        Se3 {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// Point of frame `b` expressed in frame `a`.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.translation + self.rotation * p
    }

    /// Motion of frame `b` expressed in frame `a`.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let ang = self.rotation * m.angular;
        Motion {
            linear: self.rotation * m.linear + self.translation.cross(&ang),
            angular: ang,
        }
    }

    /// Motion of frame `a` expressed in frame `b` (the inverse action).
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        let rt = self.rotation.transpose();
        Motion {
            linear: rt * (m.linear - self.translation.cross(&m.angular)),
            angular: rt * m.angular,
        }
    }

    /// Force of frame `b` expressed in frame `a`.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rotation * f.linear;
        Force {
            linear: lin,
            angular: self.rotation * f.angular + self.translation.cross(&lin),
        }
    }

    /// Force of frame `a` expressed in frame `b` (the inverse action).
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        let rt = self.rotation.transpose();
        Force {
            linear: rt * f.linear,
            angular: rt * (f.angular - self.translation.cross(&f.linear)),
        }
    }

    /// A 6×6 articulated inertia (motion → force, frame `b`) seen from frame `a`:
    /// `X* I Xᵀ*` with `X*` the force action of `aMb`, computed by blocks — rotate each 3×3
    /// block, then shift by `P = [p]×`:
    /// `[[A, B − A P], [(B − A P)ᵀ, D + P B + (P B)ᵀ − P A P]]`.
    pub fn congruence_force(&self, inertia: &Matrix6<f64>) -> Matrix6<f64> {
        let r = self.rotation;
        let block = |i: usize, j: usize| -> Matrix3<f64> {
            r * inertia.fixed_view::<3, 3>(i, j) * r.transpose()
        };
        let (a, b, d) = (block(0, 0), block(0, 3), block(3, 3));
        let p = skew(&self.translation);
        let ap = a * p;
        let top_right = b - ap;
        let pb = p * b;
        let bottom_right = d + pb + pb.transpose() - p * ap;
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&top_right);
        out.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&top_right.transpose());
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&bottom_right);
        out
    }

    /// The 6×6 matrix of [`Se3::act_force`] on `[force; torque]`.
    pub fn force_action_matrix(&self) -> Matrix6<f64> {
        let r = self.rotation;
        let pr = skew(&self.translation) * r;
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&pr);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
        x
    }
}

/// A spatial motion vector (twist or spatial acceleration), `[linear; angular]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    pub linear: Vector3<f64>,
    pub angular: Vector3<f64>,
}

impl Motion {
    pub fn zero() -> Self {
        Self::default()
    }

    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }

    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self {
            linear: v.fixed_rows::<3>(0).into(),
            angular: v.fixed_rows::<3>(3).into(),
        }
    }

    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }

    /// Motion cross product `self ×m other` (Featherstone's `crm`).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            linear: self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
            angular: self.angular.cross(&m.angular),
        }
    }

    /// Force cross product `self ×f f` (Featherstone's `crf`).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            linear: self.angular.cross(&f.linear),
            angular: self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
        }
    }

    /// Power pairing `selfᵀ f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.linear.dot(&f.linear) + self.angular.dot(&f.angular)
    }

    /// Velocity of the point `p` (coordinates in this motion's frame).
    #[inline]
    pub fn point_velocity(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.linear + self.angular.cross(p)
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion {
            linear: self.linear + o.linear,
            angular: self.angular + o.angular,
        }
    }
}

impl std::ops::Mul<f64> for Motion {
    type Output = Motion;
    #[inline]
    fn mul(self, s: f64) -> Motion {
        Motion {
            linear: self.linear * s,
            angular: self.angular * s,
        }
    }
}

/// A spatial force vector (wrench or momentum), `[force; torque]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    pub linear: Vector3<f64>,
    pub angular: Vector3<f64>,
}

impl Force {
    pub fn zero() -> Self {
        Self::default()
    }

    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }

    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self {
            linear: v.fixed_rows::<3>(0).into(),
            angular: v.fixed_rows::<3>(3).into(),
        }
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force {
            linear: self.linear + o.linear,
            angular: self.angular + o.angular,
        }
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.linear += o.linear;
        self.angular += o.angular;
    }
}

/// A rigid-body spatial inertia: mass, centre of mass `lever` and rotational inertia about the
/// centre of mass, all in the body's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    pub mass: f64,
    pub lever: Vector3<f64>,
    pub rotational: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            lever: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }

    pub fn new(mass: f64, lever: Vector3<f64>, rotational: Matrix3<f64>) -> Self {
        Self {
            mass,
            lever,
            rotational,
        }
    }

    /// Momentum `I v` of this body moving with twist `v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        let linear = self.mass * (v.linear - self.lever.cross(&v.angular));
        Force {
            linear,
            angular: self.rotational * v.angular + self.lever.cross(&linear),
        }
    }

    /// The same body seen from frame `a`, given `aMb` (this inertia is in frame `b`).
    #[inline]
    pub fn transformed(&self, a_m_b: &Se3) -> Inertia {
        let r = a_m_b.rotation;
        Inertia {
            mass: self.mass,
            lever: a_m_b.act_point(&self.lever),
            rotational: r * self.rotational * r.transpose(),
        }
    }

    /// Two bodies in the same frame, rigidly joined (parallel-axis theorem).
    pub fn merged(&self, other: &Inertia) -> Inertia {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Inertia {
                rotational: self.rotational + other.rotational,
                ..Inertia::zero()
            };
        }
        let lever = (self.lever * self.mass + other.lever * other.mass) / mass;
        let shift = |i: &Inertia| {
            let d = i.lever - lever;
            i.rotational + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * i.mass
        };
        Inertia {
            mass,
            lever,
            rotational: shift(self) + shift(other),
        }
    }

    /// The 6×6 matrix mapping `[linear; angular]` motion to `[force; torque]` about the frame
    /// origin: `[[m I, -m [c]×], [m [c]×, I_c - m [c]×[c]×]]`.
    #[inline]
    pub fn matrix(&self) -> Matrix6<f64> {
        let mc = skew(&self.lever) * self.mass;
        let mut y = Matrix6::zeros();
        y[(0, 0)] = self.mass;
        y[(1, 1)] = self.mass;
        y[(2, 2)] = self.mass;
        y.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-mc));
        y.fixed_view_mut::<3, 3>(3, 0).copy_from(&mc);
        y.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(self.rotational - mc * skew(&self.lever)));
        y
    }

    /// Kinetic energy `½ vᵀ I v`.
    #[inline]
    pub fn kinetic_energy(&self, v: &Motion) -> f64 {
        0.5 * v.dot(&self.mul_motion(v))
    }
}

/// A spatial inertia about its frame's origin: mass, first moment `h = m c` and rotational
/// inertia about the origin `Ī = I_c + m (|c|² I − c cᵀ)`. In this form rigidly joined bodies
/// add parameter by parameter, which makes composite inertias cheap (as in Pinocchio).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OriginInertia {
    pub mass: f64,
    pub moment: Vector3<f64>,
    pub rotational: Matrix3<f64>,
}

impl Default for OriginInertia {
    fn default() -> Self {
        Self {
            mass: 0.0,
            moment: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }
}

impl OriginInertia {
    /// The body `inertia` (in frame `b`) seen from frame `a`, about `a`'s origin, given `aMb`.
    #[inline]
    pub fn from_body(inertia: &Inertia, a_m_b: &Se3) -> Self {
        let c = a_m_b.act_point(&inertia.lever);
        let r = a_m_b.rotation;
        let shift = (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * inertia.mass;
        OriginInertia {
            mass: inertia.mass,
            moment: c * inertia.mass,
            rotational: r * inertia.rotational * r.transpose() + shift,
        }
    }

    /// Momentum `Y v`: `[m v − h × ω; Ī ω + h × v]`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force {
            linear: v.linear * self.mass - self.moment.cross(&v.angular),
            angular: self.rotational * v.angular + self.moment.cross(&v.linear),
        }
    }
}

impl std::ops::AddAssign for OriginInertia {
    #[inline]
    fn add_assign(&mut self, o: OriginInertia) {
        self.mass += o.mass;
        self.moment += o.moment;
        self.rotational += o.rotational;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn log3_inverts_the_exponential_from_zero_to_pi() {
        let axis = Vector3::new(0.3, -0.8, 0.5).normalize();
        for angle in [0.0, 1e-12, 1e-7, 0.3, 1.5, 2.9, PI - 1e-6, PI - 1e-10, PI] {
            let r = Rotation3::from_scaled_axis(axis * angle);
            let log = log3(r.matrix());
            assert!((log - axis * angle).norm() < 1e-9, "angle {angle}: {log}");
        }
    }

    #[test]
    fn log3_of_a_nearly_identical_pair_is_small_not_nan() {
        // `R_a R_bᵀ` of two frames 1e-9 rad apart, rounded: its trace can exceed 3 while its
        // skew part is not zero, and nalgebra's `acos` then gives NaN.
        let small = Rotation3::from_scaled_axis(Vector3::new(1e-9, -2e-9, 0.5e-9));
        let mut nan_in_nalgebra = 0;
        for i in 0..200 {
            let angle = 0.05 * f64::from(i);
            let base = Rotation3::from_scaled_axis(Vector3::new(0.6, 0.0, 0.8) * angle);
            let relative = (base * small).matrix() * base.matrix().transpose();
            let nalgebra = Rotation3::from_matrix_unchecked(relative).scaled_axis();
            nan_in_nalgebra += usize::from(nalgebra.iter().any(|x| x.is_nan()));
            assert!(log3(&relative).norm() < 1e-8);
        }
        assert!(
            nan_in_nalgebra > 0,
            "the rounding case this guards against did not occur"
        );
    }

    fn sample_se3() -> Se3 {
        Se3::from_xyz_rpy([0.3, -0.2, 1.1], [0.4, -0.7, 1.9])
    }

    #[test]
    fn motion_action_and_inverse_roundtrip() {
        let x = sample_se3();
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.5, 0.2, 0.9));
        let back = x.act_inv_motion(&x.act_motion(&m));
        assert!((back.to_vector() - m.to_vector()).norm() < 1e-14);
    }

    #[test]
    fn power_is_frame_invariant() {
        let x = sample_se3();
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.5, 0.2, 0.9));
        let f = Force {
            linear: Vector3::new(0.1, -4.0, 2.0),
            angular: Vector3::new(3.0, 1.0, -1.0),
        };
        assert!((x.act_motion(&m).dot(&x.act_force(&f)) - m.dot(&f)).abs() < 1e-12);
    }

    #[test]
    fn inertia_matrix_matches_action() {
        let i = Inertia::new(
            2.5,
            Vector3::new(0.1, 0.2, -0.3),
            Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.4, 0.03, 0.02, 0.03, 0.5),
        );
        let v = Motion::new(Vector3::new(1.0, -2.0, 0.5), Vector3::new(0.3, 0.7, -1.1));
        let a = i.mul_motion(&v).to_vector();
        let b = i.matrix() * v.to_vector();
        assert!((a - b).norm() < 1e-13);
        let x = sample_se3();
        let world = i.transformed(&x).mul_motion(&x.act_motion(&v));
        assert!((world.to_vector() - x.act_force(&i.mul_motion(&v)).to_vector()).norm() < 1e-12);
        let origin = OriginInertia::from_body(&i, &x);
        assert!(
            (origin.mul_motion(&x.act_motion(&v)).to_vector() - world.to_vector()).norm() < 1e-12
        );
        let xf = x.force_action_matrix();
        let y_world = xf * i.matrix() * xf.transpose();
        assert!((y_world - i.transformed(&x).matrix()).norm() < 1e-12);
        // An articulated inertia is a general symmetric 6×6: check the block congruence too.
        let mut ia = i.matrix();
        ia[(0, 4)] += 0.3;
        ia[(4, 0)] += 0.3;
        ia[(2, 2)] -= 0.7;
        assert!((x.congruence_force(&ia) - xf * ia * xf.transpose()).norm() < 1e-12);
    }
}

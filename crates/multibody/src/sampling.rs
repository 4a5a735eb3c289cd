//! Random states for tests and benchmarks.

use crate::joint::JointKind;
use crate::model::Model;
use nalgebra::DVector;
use rand::Rng;

/// Range for joints without finite limits, and half-width of the free-flyer position box.
const UNBOUNDED_RANGE: f64 = std::f64::consts::PI;

/// A random configuration: joints uniform within their limits (within ±π where unbounded),
/// free-flyer position in [-1, 1]³ and a uniformly random unit quaternion.
pub fn random_configuration(model: &Model, rng: &mut impl Rng) -> DVector<f64> {
    let mut q = DVector::zeros(model.nq);
    for joint in &model.joints {
        let iq = joint.idx_q;
        if joint.kind == JointKind::FreeFlyer {
            for k in 0..3 {
                q[iq + k] = rng.random_range(-1.0..1.0);
            }
            let quat = loop {
                let c: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                let norm = c.iter().map(|x| x * x).sum::<f64>().sqrt();
                if (1e-3..=1.0).contains(&norm) {
                    break c.map(|x| x / norm);
                }
            };
            q.as_mut_slice()[iq + 3..iq + 7].copy_from_slice(&quat);
        } else {
            let lo = joint.limits.lower.max(-UNBOUNDED_RANGE);
            let hi = joint.limits.upper.min(UNBOUNDED_RANGE);
            q[iq] = if lo < hi {
                rng.random_range(lo..hi)
            } else {
                lo.min(hi)
            };
        }
    }
    q
}

/// A random tangent vector (velocity, acceleration, torque) uniform in `[-scale, scale]`.
pub fn random_tangent(model: &Model, rng: &mut impl Rng, scale: f64) -> DVector<f64> {
    DVector::from_fn(model.nv, |_, _| rng.random_range(-scale..scale))
}

/// A random state for benchmarks: configuration, velocity and acceleration in ±2, torques in ±20.
#[derive(Clone, Debug)]
pub struct RandomState {
    pub q: DVector<f64>,
    pub v: DVector<f64>,
    pub a: DVector<f64>,
    pub tau: DVector<f64>,
}

impl RandomState {
    pub fn new(model: &Model, rng: &mut impl Rng) -> RandomState {
        RandomState {
            q: random_configuration(model, rng),
            v: random_tangent(model, rng, 2.0),
            a: random_tangent(model, rng, 2.0),
            tau: random_tangent(model, rng, 20.0),
        }
    }
}

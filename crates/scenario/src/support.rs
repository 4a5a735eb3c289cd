//! The support polygon: the convex hull of the sole rectangles that carry load, on the ground
//! plane, and whether a point (the CoM's ground projection) lies inside it.

use crate::whole_body_scenario::Sole;
use nalgebra::Vector3;
use saffron_multibody::Data;

/// The sole rectangle's corners, as signs of its half length and half width, in turn.
const SOLE_CORNERS: [(f64, f64); 4] = [(1.0, 1.0), (1.0, -1.0), (-1.0, -1.0), (-1.0, 1.0)];

/// Reusable buffers for the support polygon of up to `feet` soles (no allocation per step).
#[derive(Clone, Debug)]
pub struct SupportPolygon {
    half_length: f64,
    half_width: f64,
    corners: Vec<(f64, f64)>,
    hull: Vec<(f64, f64)>,
}

impl SupportPolygon {
    pub fn new(sole: &Sole, feet: usize) -> SupportPolygon {
        SupportPolygon {
            half_length: sole.length / 2.0,
            half_width: sole.width / 2.0,
            corners: Vec::with_capacity(4 * feet),
            hull: Vec::with_capacity(4 * feet + 1),
        }
    }

    /// The polygon of the feet (contact frames `feet`, placements in `data.o_m_f`) for which
    /// `loaded(i)` holds.
    pub fn set(&mut self, data: &Data, feet: &[usize], loaded: impl Fn(usize) -> bool) {
        self.corners.clear();
        for (i, &frame) in feet.iter().enumerate() {
            if !loaded(i) {
                continue;
            }
            let placement = &data.o_m_f[frame];
            for (sx, sy) in SOLE_CORNERS {
                let corner = placement.act_point(&Vector3::new(
                    sx * self.half_length,
                    sy * self.half_width,
                    0.0,
                ));
                self.corners.push((corner.x, corner.y));
            }
        }
        convex_hull(&mut self.corners, &mut self.hull);
    }

    /// Height of the lowest corner of the sole of contact frame `frame` (placement in
    /// `data.o_m_f`).
    pub fn lowest_corner(&self, data: &Data, frame: usize) -> f64 {
        let placement = &data.o_m_f[frame];
        SOLE_CORNERS
            .iter()
            .map(|&(sx, sy)| {
                placement
                    .act_point(&Vector3::new(
                        sx * self.half_length,
                        sy * self.half_width,
                        0.0,
                    ))
                    .z
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether `(x, y)` lies inside the polygon (on its boundary counts); false when no foot
    /// carries load.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let n = self.hull.len();
        if n < 3 {
            return false;
        }
        (0..n).all(|i| {
            let (ax, ay) = self.hull[i];
            let (bx, by) = self.hull[(i + 1) % n];
            (bx - ax) * (y - ay) - (by - ay) * (x - ax) >= 0.0
        })
    }
}

/// Andrew's monotone chain: the convex hull of `points` counter-clockwise into `hull`
/// (`points` is sorted in place).
fn convex_hull(points: &mut [(f64, f64)], hull: &mut Vec<(f64, f64)>) {
    hull.clear();
    points.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    for pass in 0..2 {
        let start = hull.len();
        let ordered: &mut dyn Iterator<Item = &(f64, f64)> = if pass == 0 {
            &mut points.iter()
        } else {
            &mut points.iter().rev()
        };
        for &p in ordered {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hull_of(points: &[(f64, f64)]) -> SupportPolygon {
        let mut polygon = SupportPolygon {
            half_length: 0.0,
            half_width: 0.0,
            corners: points.to_vec(),
            hull: Vec::new(),
        };
        convex_hull(&mut polygon.corners, &mut polygon.hull);
        polygon
    }

    #[test]
    fn two_soles_side_by_side_span_the_gap_between_them() {
        // Two 0.2 × 0.1 soles at y = ±0.1: the hull is the 0.2 × 0.3 rectangle.
        let mut corners = Vec::new();
        for y0 in [-0.1, 0.1] {
            for (x, y) in [(0.1, 0.05), (0.1, -0.05), (-0.1, -0.05), (-0.1, 0.05)] {
                corners.push((x, y0 + y));
            }
        }
        let polygon = hull_of(&corners);
        assert_eq!(polygon.hull.len(), 4, "{:?}", polygon.hull);
        assert!(polygon.contains(0.0, 0.0), "between the feet");
        assert!(polygon.contains(0.09, 0.14));
        assert!(!polygon.contains(0.11, 0.0), "ahead of the toes");
        assert!(!polygon.contains(0.0, 0.16), "outside the left sole");
    }

    #[test]
    fn no_loaded_sole_supports_nothing() {
        let polygon = hull_of(&[]);
        assert!(!polygon.contains(0.0, 0.0));
    }
}

//! One triangle's geometry: the closest point to a sphere centre and which feature it lies on,
//! segment crossings and solid angles (for inside tests).

use crate::Vec3;

/// Where on a triangle its closest point to a centre lies. Edge k joins corners k and k+1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feature {
    Face,
    Edge(u8),
    Vertex(u8),
}

/// The point of triangle (a, b, c) closest to `p`, and its feature: the Voronoi regions of the
/// corners, then of the edges, then the face (Ericson, Real-Time Collision Detection 5.1.5).
#[inline]
pub fn closest_point(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> (Vec3, Feature) {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (*a, Feature::Vertex(0));
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (*b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (a + ab * (d1 / (d1 - d3)), Feature::Edge(0));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (*c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (a + ac * (d2 / (d2 - d6)), Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, Feature::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    (a + ab * (vb * denom) + ac * (vc * denom), Feature::Face)
}

/// Whether the segment p..q crosses triangle (a, b, c) (Moller-Trumbore, ends excluded).
#[inline] // the engine's wall stage calls it per contact, from another crate
pub fn segment_crosses(p: &Vec3, q: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> bool {
    let dir = q - p;
    let (e1, e2) = (b - a, c - a);
    let h = dir.cross(&e2);
    let det = e1.dot(&h);
    if det.abs() < 1e-300 {
        return false;
    }
    let inv = 1.0 / det;
    let s = p - a;
    let u = s.dot(&h) * inv;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let qv = s.cross(&e1);
    let v = dir.dot(&qv) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = e2.dot(&qv) * inv;
    t > 0.0 && t < 1.0
}

/// Whether the segment p..q crosses triangle (a, b, c): None when it passes within rounding of
/// the triangle's rim or an end lies on its plane (the answer would be a coin toss).
#[inline] // the engine's wall stage calls it per contact, from another crate
pub fn crossing(p: &Vec3, q: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> Option<bool> {
    const EPS: f64 = 1e-9;
    let dir = q - p;
    let (e1, e2) = (b - a, c - a);
    let h = dir.cross(&e2);
    let det = e1.dot(&h);
    let scale = dir.norm() * e1.norm() * e2.norm();
    if det.abs() <= 1e-12 * scale {
        // parallel: it crosses nothing unless it lies in the plane
        let n = e1.cross(&e2);
        return if (p - a).dot(&n).abs() <= EPS * n.norm() * (1e-3 + dir.norm()) {
            None
        } else {
            Some(false)
        };
    }
    let inv = 1.0 / det;
    let s = p - a;
    let u = s.dot(&h) * inv;
    let qv = s.cross(&e1);
    let v = dir.dot(&qv) * inv;
    let t = e2.dot(&qv) * inv;
    let near = |x: f64| x.abs() <= EPS;
    let on_rim = near(u) || near(v) || near(1.0 - u - v);
    if on_rim && ((0.0..=1.0).contains(&t) || near(t) || near(1.0 - t)) {
        return None;
    }
    let end_on_plane = near(t) || near(1.0 - t);
    if end_on_plane && u >= -EPS && v >= -EPS && u + v <= 1.0 + EPS {
        return None;
    }
    Some(u > 0.0 && v > 0.0 && u + v < 1.0 && t > 0.0 && t < 1.0)
}

/// Signed solid angle of triangle (a, b, c) seen from `p` (Van Oosterom and Strackee): summed
/// over a closed surface it is +-4 pi inside and 0 outside.
#[inline] // the engine's wall stage calls it per contact, from another crate
pub fn solid_angle(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> f64 {
    let (x, y, z) = (a - p, b - p, c - p);
    let (lx, ly, lz) = (x.norm(), y.norm(), z.norm());
    let numerator = x.dot(&y.cross(&z));
    let denominator = lx * ly * lz + x.dot(&y) * lz + x.dot(&z) * ly + y.dot(&z) * lx;
    2.0 * numerator.atan2(denominator)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> [Vec3; 3] {
        [
            Vec3::zeros(),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ]
    }

    #[test]
    fn each_region_of_the_plane_maps_to_its_feature() {
        let [a, b, c] = tri();
        let at = |x: f64, y: f64| closest_point(&Vec3::new(x, y, 0.5), &a, &b, &c);
        let (q, f) = at(0.2, 0.2);
        assert!((q - Vec3::new(0.2, 0.2, 0.0)).norm() < 1e-15 && f == Feature::Face);
        assert_eq!(at(-1.0, -1.0), (a, Feature::Vertex(0)));
        assert_eq!(at(2.0, -0.5), (b, Feature::Vertex(1)));
        assert_eq!(at(-0.5, 2.0), (c, Feature::Vertex(2)));
        assert_eq!(at(0.5, -1.0), (Vec3::new(0.5, 0.0, 0.0), Feature::Edge(0)));
        assert_eq!(at(1.0, 1.0), (Vec3::new(0.5, 0.5, 0.0), Feature::Edge(1)));
        assert_eq!(
            at(-1.0, 0.25),
            (Vec3::new(0.0, 0.25, 0.0), Feature::Edge(2))
        );
    }

    #[test]
    fn segments_cross_only_through_the_inside() {
        let [a, b, c] = tri();
        let down = |x: f64, y: f64| {
            segment_crosses(&Vec3::new(x, y, 1.0), &Vec3::new(x, y, -1.0), &a, &b, &c)
        };
        assert!(down(0.2, 0.2));
        assert!(!down(0.8, 0.8));
        assert!(!segment_crosses(
            &Vec3::new(0.2, 0.2, 1.0),
            &Vec3::new(0.2, 0.2, 0.5),
            &a,
            &b,
            &c
        ));
    }

    #[test]
    fn a_triangle_seen_from_its_corner_region_covers_an_eighth_of_the_sky() {
        // the octant triangle (1,0,0), (0,1,0), (0,0,1) seen from the origin: 4 pi / 8
        let (a, b, c) = (Vec3::x(), Vec3::y(), Vec3::z());
        let omega = solid_angle(&Vec3::zeros(), &a, &b, &c);
        assert!(
            (omega - std::f64::consts::PI / 2.0).abs() < 1e-12,
            "{omega}"
        );
    }
}

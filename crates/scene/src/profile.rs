//! How a cavity's free volume lies along the drive axis: the volume, its first moment and the
//! cross-section on the near side of any plane across the axis, for boxes and for meshes with
//! obstacles (docs/model.md 2). The effective-gap model reads a cavity's ends through it; a
//! mesh run's log carries it, so the analysis needs no mesh file.

use serde::{Deserialize, Serialize};

use crate::geometry::Geometry;
use crate::surface::Side as Facing;
use crate::Vec3;

/// Planes a profile is tabulated at, evenly from one end of the free volume to the other.
pub const PROFILE_PLANES: usize = 129;

/// The free volume of one cavity along an axis, tabulated exactly at [`PROFILE_PLANES`] planes
/// and read between them by cubic Hermite interpolation (the cross-section is the volume's
/// derivative): exact for prisms and boxes, whose cross-section is linear between planes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxialProfile {
    /// Where the free volume begins and ends along the axis, m.
    pub lo: f64,
    pub hi: f64,
    /// At each plane s: the volume (m^3) and its first moment (m^4) with axis coordinate at
    /// most s, and the cross-section at s (m^2).
    pub planes: Vec<[f64; 3]>,
}

/// Which end of a cavity along the axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    Low,
    High,
}

impl AxialProfile {
    /// A box cavity `size` centred on the origin.
    pub fn of_box(axis: usize, size: [f64; 3]) -> AxialProfile {
        Walls::new(axis, size, None).tabulate()
    }

    /// The free volume of a scene's meshes: the cavity mesh (or the box `box_size` when there is
    /// none) less its closed obstacles; open sheets take no volume.
    pub fn of_geometry(geometry: &Geometry, axis: usize, box_size: [f64; 3]) -> AxialProfile {
        Walls::new(axis, box_size, Some(geometry)).tabulate()
    }

    /// Where the free volume begins and ends along the axis, m.
    pub fn extent(&self) -> (f64, f64) {
        (self.lo, self.hi)
    }

    /// The free volume (m^3) and its first moment along the axis (m^4).
    pub fn total(&self) -> (f64, f64) {
        let last = self.planes.last().copied().unwrap_or([0.0; 3]);
        (last[0], last[1])
    }

    /// Volume and first moment of the free volume with axis coordinate at most `s`.
    pub fn below(&self, s: f64) -> (f64, f64) {
        let n = self.planes.len();
        if n < 2 || s <= self.lo {
            return (0.0, 0.0);
        }
        if s >= self.hi {
            return self.total();
        }
        let h = (self.hi - self.lo) / (n - 1) as f64;
        let k = (((s - self.lo) / h) as usize).min(n - 2);
        let (a, b) = (self.planes[k], self.planes[k + 1]);
        let (s0, s1) = (self.lo + k as f64 * h, self.lo + (k + 1) as f64 * h);
        let t = (s - s0) / h;
        // dV/ds = area, dM/ds = s area
        let volume = hermite(t, h, a[0], b[0], a[2], b[2]);
        let moment = hermite(t, h, a[1], b[1], s0 * a[2], s1 * b[2]);
        (volume, moment)
    }

    /// The plane that cuts off free volume `v` at `end` (bisection: the volume is monotone).
    pub fn cut(&self, v: f64, end: End) -> f64 {
        let total = self.total().0;
        bisect(self.lo, self.hi, |mid| {
            let below = self.below(mid).0;
            match end {
                End::Low => below < v,
                End::High => total - below > v,
            }
        })
    }

    /// Centre (along the axis) of the free volume `v` nearest `end`, m.
    pub fn end_centroid(&self, v: f64, end: End) -> f64 {
        let (volume, moment) = self.below(self.cut(v, end));
        let (all, all_moment) = self.total();
        match end {
            End::Low => moment / volume,
            End::High => (all_moment - moment) / (all - volume),
        }
    }
}

/// The plane between `lo` and `hi` where `up` (the plane must move up) turns false, by bisection
/// until the midpoint can move no further; `up` must be true below that plane and false above.
pub(crate) fn bisect(mut lo: f64, mut hi: f64, up: impl Fn(f64) -> bool) -> f64 {
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if up(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The cubic through (0, f0) and (1, f1) with slopes d0, d1 per unit of s over a step h.
fn hermite(t: f64, h: f64, f0: f64, f1: f64, d0: f64, d1: f64) -> f64 {
    let (t2, t3) = (t * t, t * t * t);
    (2.0 * t3 - 3.0 * t2 + 1.0) * f0
        + (t3 - 2.0 * t2 + t) * h * d0
        + (-2.0 * t3 + 3.0 * t2) * f1
        + (t3 - t2) * h * d1
}

/// Which one-sided limit of the cross-section a plane gives (it jumps at a wall across the axis).
#[derive(Clone, Copy)]
enum Side {
    Above,
    Below,
}

/// A cavity's walls as the exact evaluation needs them.
struct Walls {
    axis: usize,
    lo: f64,
    hi: f64,
    /// A box of the container's size, centred on the origin (no cavity mesh): (lo, hi, area).
    shell: Option<(f64, f64, f64)>,
    /// Every closed wall's facets, with the axis component of their unit normal out of the free
    /// volume.
    facets: Vec<([Vec3; 3], f64)>,
}

impl Walls {
    fn new(axis: usize, size: [f64; 3], geometry: Option<&Geometry>) -> Walls {
        let mut facets = Vec::new();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut shell = None;
        if geometry.is_none_or(|g| g.cavity.is_none()) {
            let area = size.iter().product::<f64>() / size[axis];
            let (a, b) = (-0.5 * size[axis], 0.5 * size[axis]);
            shell = Some((a, b, area));
            (lo, hi) = (a, b);
        }
        for s in geometry.into_iter().flat_map(Geometry::closed) {
            for f in &s.facets {
                // normals point at the grains: out of the free volume is the other way
                facets.push((f.corners, -f.normal[axis]));
                if s.side == Facing::Inside {
                    for p in f.corners {
                        lo = lo.min(p[axis]);
                        hi = hi.max(p[axis]);
                    }
                }
            }
        }
        Walls {
            axis,
            lo,
            hi,
            shell,
            facets,
        }
    }

    fn tabulate(&self) -> AxialProfile {
        let n = PROFILE_PLANES;
        let planes = (0..n)
            .map(|k| {
                let s = if k + 1 == n {
                    self.hi
                } else {
                    self.lo + (self.hi - self.lo) * k as f64 / (n - 1) as f64
                };
                // each interval's cubic starts with the section just above its first plane;
                // the last plane's is the one just below it
                let side = if k + 1 == n { Side::Below } else { Side::Above };
                self.below(s, side)
            })
            .collect();
        AxialProfile {
            lo: self.lo,
            hi: self.hi,
            planes,
        }
    }

    /// Volume, first moment and cross-section of the free volume at axis coordinate up to `s`.
    ///
    /// Divergence theorem on the region the plane cuts off: with F = (x - s) e_axis (div 1) and
    /// F = (x^2 - s^2)/2 e_axis (div x), both zero on the cut, only the walls below the plane
    /// count, each facet clipped to it; the cross-section is -d/ds of the first, the walls'
    /// projected area below the plane.
    fn below(&self, s: f64, side: Side) -> [f64; 3] {
        let (mut volume, mut moment, mut section) = (0.0, 0.0, 0.0);
        if let Some((a, b, area)) = self.shell {
            let x = s.clamp(a, b);
            volume += area * (x - a);
            moment += area * (x * x - a * a) / 2.0;
            let inside = match side {
                Side::Above => s >= a && s < b,
                Side::Below => s > a && s <= b,
            };
            if inside {
                section += area;
            }
        }
        let k = self.axis;
        for (corners, out) in &self.facets {
            // a facet in the plane adds nothing to the volume and its area to the section
            // just above the plane (and not just below it)
            let beyond = match side {
                Side::Above => corners.iter().all(|p| p[k] > s),
                Side::Below => corners.iter().all(|p| p[k] >= s),
            };
            if beyond {
                continue;
            }
            // the facet's part below the plane: a triangle or a quadrilateral, as a fan
            for tri in clipped_fan(corners, k, s).iter().flatten() {
                let w = out * 0.5 * (tri[1] - tri[0]).cross(&(tri[2] - tri[0])).norm();
                let [x1, x2, x3] = tri.map(|p| p[k]);
                let mean = (x1 + x2 + x3) / 3.0;
                let square = (x1 * x1 + x2 * x2 + x3 * x3 + x1 * x2 + x2 * x3 + x1 * x3) / 6.0;
                volume += w * (mean - s);
                moment += w * (square - s * s) / 2.0;
                section -= w;
            }
        }
        [volume, moment, section]
    }
}

/// The part of a triangle with axis coordinate at most `s`: none, one triangle, or two.
fn clipped_fan(t: &[Vec3; 3], axis: usize, s: f64) -> [Option<[Vec3; 3]>; 2] {
    let mut poly: [Vec3; 4] = [Vec3::zeros(); 4];
    let mut n = 0;
    for i in 0..3 {
        let (a, b) = (t[i], t[(i + 1) % 3]);
        if a[axis] <= s {
            poly[n] = a;
            n += 1;
        }
        if (a[axis] <= s) != (b[axis] <= s) {
            let u = (s - a[axis]) / (b[axis] - a[axis]);
            let mut p = a + (b - a) * u;
            p[axis] = s;
            poly[n] = p;
            n += 1;
        }
    }
    match n {
        3 => [Some([poly[0], poly[1], poly[2]]), None],
        4 => [
            Some([poly[0], poly[1], poly[2]]),
            Some([poly[0], poly[2], poly[3]]),
        ],
        _ => [None, None],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::NamedSurface;
    use crate::shapes;
    use crate::surface::Surface;

    fn profile(tris: Vec<shapes::Triangle>) -> AxialProfile {
        let points: Vec<[Vec3; 3]> = tris
            .iter()
            .map(|t| t.map(|p| Vec3::new(p[0], p[1], p[2])))
            .collect();
        let surface = Surface::new(&points, Facing::Inside, 1.0).unwrap();
        let g = Geometry {
            cavity: Some(NamedSurface {
                name: "test".into(),
                surface,
            }),
            obstacles: vec![],
            sources: vec![],
        };
        AxialProfile::of_geometry(&g, 0, [1.0; 3])
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1e-30)
    }

    #[test]
    fn a_box_mesh_gives_the_box() {
        let mesh = profile(shapes::cube());
        let plain = AxialProfile::of_box(0, [0.05; 3]);
        for s in [-0.03, -0.025, -0.01, 0.0, 0.007, 0.025, 0.04] {
            let (v, m) = mesh.below(s);
            let (pv, pm) = plain.below(s);
            assert!(
                (v - pv).abs() < 1e-15 && (m - pm).abs() < 1e-16,
                "{s}: {v} {pv} {m} {pm}"
            );
        }
        assert!(close(plain.total().0, 1.25e-4, 1e-12));
        // a layer of 10 mm at each end: centres 5 mm from the walls, 40 mm apart
        let v = 0.01 * 0.0025;
        let gap = mesh.end_centroid(v, End::High) - mesh.end_centroid(v, End::Low);
        assert!(close(gap, 0.04, 1e-9), "{gap}");
    }

    #[test]
    fn the_table_reads_back_the_exact_profile() {
        // the sphere's section is not linear between planes: Hermite is close, not exact
        for (tris, tol) in [
            (shapes::cube(), 1e-12),
            (shapes::wedge(), 1e-12),
            (shapes::sphere(3).unwrap(), 2e-5),
        ] {
            let p = profile(tris.clone());
            let points: Vec<[Vec3; 3]> = tris
                .iter()
                .map(|t| t.map(|q| Vec3::new(q[0], q[1], q[2])))
                .collect();
            let walls = Walls {
                axis: 0,
                lo: p.lo,
                hi: p.hi,
                shell: None,
                facets: Surface::new(&points, Facing::Inside, 1.0)
                    .unwrap()
                    .facets
                    .iter()
                    .map(|f| (f.corners, -f.normal[0]))
                    .collect(),
            };
            let (v, _) = p.total();
            // the first and the last interval too, where a wall across the axis ends the section
            let ends = [0.3 / 128.0, 1.0 - 0.3 / 128.0];
            for f in (0..=40).map(|k| (k as f64 + 0.37) / 41.0).chain(ends) {
                let s = p.lo + (p.hi - p.lo) * f;
                let (tv, tm) = p.below(s);
                let [ev, em, _] = walls.below(s, Side::Above);
                assert!((tv - ev).abs() <= tol * v, "{s}: {tv} {ev}");
                assert!((tm - em).abs() <= tol * v * (p.hi - p.lo), "{s}: {tm} {em}");
            }
        }
    }

    #[test]
    fn a_wedge_is_wider_at_its_high_end() {
        // width 25 mm at -x to 75 mm at +x: w(x) = 50 mm + x, area (50 mm + x) * 50 mm
        let p = profile(shapes::wedge());
        let exact = |s: f64| {
            let a: f64 = -0.025;
            0.05 * (0.05 * (s - a) + (s * s - a * a) / 2.0)
        };
        for s in [-0.02, 0.0, 0.013] {
            assert!(close(p.below(s).0, exact(s), 1e-9), "{s}");
        }
        // the same volume sits in a thinner slab at the wide end
        let v = 1e-5;
        let low = p.cut(v, End::Low) - p.extent().0;
        let high = p.extent().1 - p.cut(v, End::High);
        assert!(high < low, "{low} {high}");
    }

    #[test]
    fn a_sphere_keeps_its_volume_and_its_centre() {
        let p = profile(shapes::sphere(3).unwrap());
        let (v, m) = p.total();
        assert!(close(v, shapes::VOLUME, 1e-9) && m.abs() < 1e-12, "{v} {m}");
        let half = p.below(0.0).0;
        assert!(close(half, shapes::VOLUME / 2.0, 1e-6), "{half}");
        assert!(close(p.cut(half, End::Low), 0.0, 1e-6) || p.cut(half, End::Low).abs() < 1e-9);
    }
}

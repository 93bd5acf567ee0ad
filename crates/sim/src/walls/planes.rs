//! The box: six analytic planes, ids 0..6 in the order -x, +x, -y, +y, -z, +z.

use super::{Outline, Touch, WallId, WallInfo, Walls};
use crate::Vec3;

const FACES: usize = 6;
const NAMES: [&str; FACES] = ["-x", "+x", "-y", "+y", "-z", "+z"];

/// An axis-aligned box centred on the container's origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxPlanes {
    /// Half the inner size.
    pub half: Vec3,
}

impl BoxPlanes {
    pub fn new(size: [f64; 3]) -> BoxPlanes {
        BoxPlanes {
            half: Vec3::new(size[0], size[1], size[2]) * 0.5,
        }
    }

    /// Distance from a centre at `x` to face `face`'s plane.
    #[inline(always)]
    fn gap(&self, face: usize, x: &Vec3) -> f64 {
        let axis = face / 2;
        if face.is_multiple_of(2) {
            x[axis] + self.half[axis]
        } else {
            self.half[axis] - x[axis]
        }
    }
}

/// Inward normal of a face.
#[inline(always)]
fn normal(face: usize) -> Vec3 {
    let mut n = Vec3::zeros();
    n[face / 2] = if face.is_multiple_of(2) { 1.0 } else { -1.0 };
    n
}

impl Walls for BoxPlanes {
    fn count(&self) -> usize {
        FACES
    }

    fn info(&self, wall: WallId) -> WallInfo {
        let n = normal(wall as usize);
        WallInfo {
            id: wall,
            name: NAMES[wall as usize].to_string(),
            normal: [n[0], n[1], n[2]],
        }
    }

    #[inline]
    fn near(&self, x: &Vec3, reach: f64) -> bool {
        (0..3).any(|k| x[k].abs() > self.half[k] - reach)
    }

    #[inline(always)]
    fn within(&self, x: &Vec3, reach: f64, mut visit: impl FnMut(Touch)) {
        for face in 0..FACES {
            let gap = self.gap(face, x);
            if gap < reach {
                visit(Touch {
                    wall: face as WallId,
                    normal: normal(face),
                    gap,
                });
            }
        }
    }

    fn contains(&self, x: &Vec3) -> bool {
        (0..3).all(|k| x[k].abs() <= self.half[k])
    }

    fn bounds(&self) -> (Vec3, Vec3) {
        (-self.half, self.half)
    }

    fn outline(&self) -> Outline {
        Outline::Cuboid {
            size: self.half * 2.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_centre_sees_the_faces_it_is_near_in_id_order() {
        let walls = BoxPlanes::new([0.1, 0.2, 0.3]);
        let mut seen = Vec::new();
        walls.within(&Vec3::new(-0.048, 0.099, 0.0), 0.003, |t| seen.push(t));
        assert_eq!(seen.len(), 2);
        assert_eq!((seen[0].wall, seen[1].wall), (0, 3));
        assert!((seen[0].gap - 0.002).abs() < 1e-15 && (seen[1].gap - 0.001).abs() < 1e-15);
        assert_eq!(seen[0].normal, Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(seen[1].normal, Vec3::new(0.0, -1.0, 0.0));
        assert!(walls.near(&Vec3::new(0.0, 0.0, 0.148), 0.003));
        assert!(!walls.near(&Vec3::new(0.0, 0.0, 0.1), 0.003));
        assert!(walls.contains(&Vec3::new(0.05, -0.1, 0.15)));
        assert!(!walls.contains(&Vec3::new(0.0, 0.0, 0.151)));
        assert_eq!(walls.info(5).name, "+z");
        assert_eq!(walls.info(5).normal, [0.0, 0.0, -1.0]);
    }
}

//! The box: six analytic planes, faces 0..6 in the order -x, +x, -y, +y, -z, +z.

use super::Touch;
use crate::Vec3;

pub(crate) const FACES: usize = 6;
pub(crate) const NAMES: [&str; FACES] = ["-x", "+x", "-y", "+y", "-z", "+z"];

/// An axis-aligned box centred on `centre`; its walls are numbered from `first_wall`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxPlanes {
    pub centre: Vec3,
    /// Half the inner size.
    pub half: Vec3,
    pub first_wall: u32,
}

impl BoxPlanes {
    pub fn new(centre: [f64; 3], size: [f64; 3], first_wall: u32) -> BoxPlanes {
        BoxPlanes {
            centre: Vec3::from(centre),
            half: Vec3::new(size[0], size[1], size[2]) * 0.5,
            first_wall,
        }
    }

    /// Distance from a centre at `x` (relative to the box centre) to face `face`'s plane.
    #[inline(always)]
    fn gap(&self, face: usize, x: &Vec3) -> f64 {
        let axis = face / 2;
        if face.is_multiple_of(2) {
            x[axis] + self.half[axis]
        } else {
            self.half[axis] - x[axis]
        }
    }

    #[inline(always)]
    pub fn near(&self, x: &Vec3, reach: f64) -> bool {
        let x = x - self.centre;
        (0..3).any(|k| x[k].abs() > self.half[k] - reach)
    }

    /// Calls `visit` for each face closer than `reach`, in face order.
    #[inline(always)]
    pub fn within(&self, x: &Vec3, reach: f64, visit: impl FnMut(Touch)) {
        self.within_clear(x, reach, visit);
    }

    /// As `within`, and returns the distance to the nearest face (NaN for a NaN centre).
    #[inline(always)]
    pub fn within_clear(&self, x: &Vec3, reach: f64, mut visit: impl FnMut(Touch)) -> f64 {
        let x = x - self.centre;
        let mut clear = f64::INFINITY;
        for face in 0..FACES {
            let gap = self.gap(face, &x);
            clear = super::nearer(clear, gap);
            if gap < reach {
                let wall = self.first_wall + face as u32;
                visit(Touch {
                    wall,
                    key: wall,
                    normal: normal(face),
                    gap,
                });
            }
        }
        clear
    }

    pub fn contains(&self, x: &Vec3) -> bool {
        let x = x - self.centre;
        (0..3).all(|k| x[k].abs() <= self.half[k])
    }
}

/// Inward normal of a face.
#[inline(always)]
pub(crate) fn normal(face: usize) -> Vec3 {
    let mut n = Vec3::zeros();
    n[face / 2] = if face.is_multiple_of(2) { 1.0 } else { -1.0 };
    n
}

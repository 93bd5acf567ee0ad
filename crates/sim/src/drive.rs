//! The box and its drive: six analytic planes moving as x(t) = A sin(w t) along one axis.

use crate::scene::Scene;
use crate::Vec3;

/// Faces in a fixed order: -x, +x, -y, +y, -z, +z.
pub const FACES: usize = 6;

#[derive(Clone, Copy, Debug)]
pub struct Drive {
    pub axis: usize,
    pub amplitude: f64,
    pub omega: f64,
    /// Half the inner size of the box.
    pub half: Vec3,
}

impl Drive {
    pub fn of(scene: &Scene) -> Drive {
        let s = scene.container.size;
        Drive {
            axis: scene.drive.axis.index(),
            amplitude: scene.drive.amplitude,
            omega: scene.omega(),
            half: Vec3::new(s[0], s[1], s[2]) * 0.5,
        }
    }

    /// Displacement of the box centre along the drive axis at time t.
    #[inline]
    pub fn position(&self, t: f64) -> f64 {
        self.amplitude * (self.omega * t).sin()
    }

    #[inline]
    pub fn velocity(&self, t: f64) -> f64 {
        self.amplitude * self.omega * (self.omega * t).cos()
    }

    /// Box centre (world frame) at time t; the box is centred on the origin at rest.
    #[inline]
    pub fn centre(&self, t: f64) -> Vec3 {
        let mut c = Vec3::zeros();
        c[self.axis] = self.position(t);
        c
    }

    #[inline]
    pub fn velocity_vector(&self, t: f64) -> Vec3 {
        let mut v = Vec3::zeros();
        v[self.axis] = self.velocity(t);
        v
    }
}

/// Inward normal of a face.
#[inline]
pub fn face_normal(face: usize) -> Vec3 {
    let mut n = Vec3::zeros();
    n[face / 2] = if face.is_multiple_of(2) { 1.0 } else { -1.0 };
    n
}

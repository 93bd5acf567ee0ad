//! The drive: the container moves rigidly as x(t) = A sin(w t) along one axis.

use crate::scene::Scene;
use crate::Vec3;

#[derive(Clone, Copy, Debug)]
pub struct Drive {
    pub axis: usize,
    pub amplitude: f64,
    pub omega: f64,
}

impl Drive {
    pub fn of(scene: &Scene) -> Drive {
        Drive {
            axis: scene.drive.axis.index(),
            amplitude: scene.drive.amplitude,
            omega: scene.omega(),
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

    /// The container's origin (world frame) at time t; at rest it is the world's origin.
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

//! Mindlin spring with history, viscous damping and a Coulomb cap (LIGGGHTS `tangential history`):
//! k_t = 8 G* sqrt(R* xi), gamma_t = -2 sqrt(5/6) b sqrt(k_t m*), |F_t| <= mu F_n.

use super::{History, TangentialLaw};
use crate::material::PairConstants;
use crate::Vec3;

#[derive(Clone, Copy, Debug)]
pub struct TangentialHistory {
    /// k_t = stiffness sqrt(xi).
    stiffness: f64,
    /// gamma_t = damping xi^(1/4).
    damping: f64,
    friction: f64,
}

/// Tangential force on body i and where the energy it took went this step.
#[derive(Clone, Copy, Debug, Default)]
pub struct TangentialOutcome {
    pub force: Vec3,
    /// Energy dissipated this step by viscous damping (not sliding), J.
    pub damped: f64,
    /// Energy dissipated this step by Coulomb sliding, J.
    pub slid: f64,
}

impl TangentialLaw for TangentialHistory {
    const ENABLED: bool = true;

    fn new(pair: &PairConstants) -> Self {
        let st_over_root_xi = 8.0 * pair.shear * pair.radius.sqrt();
        TangentialHistory {
            stiffness: st_over_root_xi,
            damping: -2.0 * (5.0_f64 / 6.0).sqrt() * pair.damping_ratio * (st_over_root_xi * pair.mass).sqrt(),
            friction: pair.friction,
        }
    }

    #[inline]
    fn force(&self, xi: f64, normal: f64, n: &Vec3, v_t: &Vec3, dt: f64, h: &mut History) -> TangentialOutcome {
        let root = xi.sqrt();
        let k = self.stiffness * root;
        let gamma = self.damping * root.sqrt();
        // keep the spring in the current tangent plane, at its length (the contact rotated)
        let len = h.spring.norm();
        let mut s = h.spring - n * n.dot(&h.spring);
        let plane_len = s.norm();
        if plane_len > 0.0 {
            s *= len / plane_len;
        }
        s += v_t * dt;
        let mut force = -k * s - gamma * v_t;
        let cap = self.friction * normal;
        let magnitude = force.norm();
        let sliding = magnitude > cap;
        if sliding {
            force *= if magnitude > 0.0 { cap / magnitude } else { 0.0 };
            // the spring keeps only what the capped force allows
            s = if k > 0.0 { -(force + gamma * v_t) / k } else { Vec3::zeros() };
        }
        let energy = 0.5 * k * s.norm_squared();
        // energy taken from the relative motion minus the change of what the spring stores
        let lost = -force.dot(v_t) * dt - (energy - h.energy);
        h.spring = s;
        h.energy = energy;
        if sliding {
            TangentialOutcome { force, damped: 0.0, slid: lost }
        } else {
            TangentialOutcome { force, damped: lost, slid: 0.0 }
        }
    }
}

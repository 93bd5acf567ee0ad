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

/// Tangential force on body i this step.
#[derive(Clone, Copy, Debug, Default)]
pub struct TangentialOutcome {
    pub force: Vec3,
    /// Change of the energy the spring stores, J (the engine books work minus this as dissipated).
    pub stored_change: f64,
    /// The Coulomb cap is active.
    pub sliding: bool,
}

impl TangentialLaw for TangentialHistory {
    const ENABLED: bool = true;

    fn new(pair: &PairConstants) -> Self {
        let st_over_root_xi = 8.0 * pair.shear * pair.radius.sqrt();
        TangentialHistory {
            stiffness: st_over_root_xi,
            damping: -2.0
                * (5.0_f64 / 6.0).sqrt()
                * pair.damping_ratio
                * (st_over_root_xi * pair.mass).sqrt(),
            friction: pair.friction,
        }
    }

    #[inline]
    fn force(
        &self,
        xi: f64,
        normal: f64,
        n: &Vec3,
        v_t: &Vec3,
        dt: f64,
        h: &mut History,
    ) -> TangentialOutcome {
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
            force *= if magnitude > 0.0 {
                cap / magnitude
            } else {
                0.0
            };
            // the spring keeps only what the capped force allows
            s = if k > 0.0 {
                -(force + gamma * v_t) / k
            } else {
                Vec3::zeros()
            };
        }
        let energy = 0.5 * k * s.norm_squared();
        let stored_change = energy - h.energy;
        h.spring = s;
        h.energy = energy;
        TangentialOutcome {
            force,
            stored_change,
            sliding,
        }
    }
}

//! LIGGGHTS `model hertz`: k_n = (4/3) E* sqrt(R* xi), gamma_n = -2 sqrt(5/6) b sqrt(S_n m*),
//! S_n = 2 E* sqrt(R* xi); the damping scales so restitution is the same at every impact speed.

use super::{NormalForce, NormalLaw};
use crate::material::PairConstants;

#[derive(Clone, Copy, Debug)]
pub struct Hertz {
    /// (4/3) E* sqrt(R*): k_n = stiffness sqrt(xi).
    stiffness: f64,
    /// gamma_n = damping xi^(1/4).
    damping: f64,
}

impl NormalLaw for Hertz {
    const NAME: &'static str = "hertz";

    fn new(pair: &PairConstants) -> Self {
        let sn_over_root_xi = 2.0 * pair.youngs * pair.radius.sqrt();
        Hertz {
            stiffness: 4.0 / 3.0 * pair.youngs * pair.radius.sqrt(),
            damping: -2.0
                * (5.0_f64 / 6.0).sqrt()
                * pair.damping_ratio
                * (sn_over_root_xi * pair.mass).sqrt(),
        }
    }

    #[inline(always)]
    fn force(&self, xi: f64, xi_dot: f64) -> NormalForce {
        let root = xi.sqrt();
        let elastic = self.stiffness * root * xi;
        NormalForce {
            total: (elastic + self.damping * root.sqrt() * xi_dot).max(0.0),
            elastic,
        }
    }

    #[inline(always)]
    fn energy(&self, xi: f64) -> f64 {
        0.4 * self.stiffness * xi * xi * xi.sqrt()
    }
}

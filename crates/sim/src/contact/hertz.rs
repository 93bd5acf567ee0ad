//! LIGGGHTS `model hertz`: k_n = (4/3) E* sqrt(R* xi), gamma_n = -2 sqrt(5/6) b sqrt(S_n m*),
//! S_n = 2 E* sqrt(R* xi); the damping scales so restitution is the same at every impact speed.
//! Tangential damping as LIGGGHTS's: gamma_t = -2 sqrt(5/6) b sqrt(S_t m*), S_t = 8 G* sqrt(R* xi).

use super::{NormalForce, NormalLaw};
use crate::material::PairConstants;

#[derive(Clone, Copy, Debug)]
pub struct Hertz {
    /// (4/3) E* sqrt(R*): k_n = stiffness sqrt(xi).
    stiffness: f64,
    /// gamma_n = damping xi^(1/4).
    damping: f64,
    /// gamma_t = tangential_damping xi^(1/4).
    tangential_damping: f64,
}

impl NormalLaw for Hertz {
    const NAME: &'static str = "hertz";

    fn new(pair: &PairConstants) -> Self {
        let sn_over_root_xi = 2.0 * pair.youngs * pair.radius.sqrt();
        let st_over_root_xi = 8.0 * pair.shear * pair.radius.sqrt();
        let tsuji = |s_over_root_xi: f64| {
            -2.0 * (5.0_f64 / 6.0).sqrt() * pair.damping_ratio * (s_over_root_xi * pair.mass).sqrt()
        };
        Hertz {
            stiffness: 4.0 / 3.0 * pair.youngs * pair.radius.sqrt(),
            damping: tsuji(sn_over_root_xi),
            tangential_damping: tsuji(st_over_root_xi),
        }
    }

    #[inline(always)]
    fn force(&self, xi: f64, xi_dot: f64) -> NormalForce {
        let root = xi.sqrt();
        let quarter = root.sqrt();
        let elastic = self.stiffness * root * xi;
        NormalForce {
            total: (elastic + self.damping * quarter * xi_dot).max(0.0),
            elastic,
            tangential_damping: self.tangential_damping * quarter,
        }
    }

    #[inline(always)]
    fn energy(&self, xi: f64) -> f64 {
        0.4 * self.stiffness * xi * xi * xi.sqrt()
    }

    #[inline(always)]
    fn elastic(&self, xi: f64) -> f64 {
        self.stiffness * xi.sqrt() * xi
    }

    // xi^(1/4) (stiffness xi^(5/4) + damping xi') = 0
    #[inline]
    fn released(&self, xi_dot: f64) -> f64 {
        (-self.damping * xi_dot / self.stiffness).max(0.0).powf(0.8)
    }

    // int stiffness xi^(3/2) dt = stiffness [xi^(5/2)] / (5/2 xi'); int damping xi^(1/4) xi' dt = damping [xi^(5/4)] / (5/4)
    #[inline]
    fn impulse(&self, from: f64, to: f64, xi_dot: f64) -> (f64, f64) {
        let quarter = |x: f64| x * x.sqrt().sqrt();
        (
            self.stiffness * (to * to * to.sqrt() - from * from * from.sqrt()) / (2.5 * xi_dot),
            self.damping * (quarter(to) - quarter(from)) / 1.25,
        )
    }
}

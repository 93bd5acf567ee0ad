//! Viscoelastic Hertz (Brilliantov et al. 1996): F = rho_h xi^(3/2) + (3/2) A rho_h sqrt(xi) xi'.
//! Tangential damping as the thesis takes it (its 2.4 and appendix A: gammat = gamman): the same
//! coefficient, gamma_t = (3/2) A rho_h sqrt(xi).

use super::{NormalForce, NormalLaw};
use crate::material::PairConstants;

#[derive(Clone, Copy, Debug)]
pub struct Viscoelastic {
    rho_h: f64,
    /// (3/2) A rho_h: the factor of sqrt(xi) xi' in the force.
    damping: f64,
}

impl NormalLaw for Viscoelastic {
    const NAME: &'static str = "viscoelastic";

    fn new(pair: &PairConstants) -> Self {
        Viscoelastic {
            rho_h: pair.rho_h,
            damping: 1.5 * pair.dissipative_constant * pair.rho_h,
        }
    }

    #[inline(always)]
    fn force(&self, xi: f64, xi_dot: f64) -> NormalForce {
        let root = xi.sqrt();
        let elastic = self.rho_h * xi * root;
        let damping = self.damping * root;
        NormalForce {
            total: (elastic + damping * xi_dot).max(0.0),
            elastic,
            tangential_damping: damping,
        }
    }

    #[inline(always)]
    fn energy(&self, xi: f64) -> f64 {
        0.4 * self.rho_h * xi * xi * xi.sqrt()
    }

    #[inline(always)]
    fn elastic(&self, xi: f64) -> f64 {
        self.rho_h * xi * xi.sqrt()
    }

    // sqrt(xi) (rho_h xi + damping xi') = 0
    #[inline]
    fn released(&self, xi_dot: f64) -> f64 {
        (-self.damping * xi_dot / self.rho_h).max(0.0)
    }

    // int rho_h xi^(3/2) dt = rho_h [xi^(5/2)] / (5/2 xi'); int damping sqrt(xi) xi' dt = damping [xi^(3/2)] / (3/2)
    #[inline]
    fn impulse(&self, from: f64, to: f64, xi_dot: f64) -> (f64, f64) {
        let (a, b) = (from * from.sqrt(), to * to.sqrt());
        (
            self.rho_h * (b * to - a * from) / (2.5 * xi_dot),
            self.damping * (b - a) / 1.5,
        )
    }
}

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
}

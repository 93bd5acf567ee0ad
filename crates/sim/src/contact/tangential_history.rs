//! Mindlin spring with history and a Coulomb cap on the spring force (LIGGGHTS 3.8
//! `tangential history`): k_t = 8 G* sqrt(R* xi); damping, at the coefficient the normal law
//! gives, only while the contact sticks.

use super::{History, NormalForce, Slip, TangentialLaw};
use crate::material::PairConstants;
use crate::Vec3;

#[derive(Clone, Copy, Debug)]
pub struct TangentialHistory {
    /// k_t = stiffness sqrt(xi).
    stiffness: f64,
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
        TangentialHistory {
            stiffness: 8.0 * pair.shear * pair.radius.sqrt(),
            friction: pair.friction,
        }
    }

    /// docs/physics.md section 2, step by step: grow the spring by the step's slip, keep it in the
    /// tangent plane, cap the spring force (not spring plus damping) at mu F_n.
    #[inline(always)]
    fn force(
        &self,
        xi: f64,
        normal: &NormalForce,
        n: &Vec3,
        slip: &Slip,
        h: &mut History,
    ) -> TangentialOutcome {
        let k = self.stiffness * xi.sqrt();
        let mut s = h.spring + slip.step;
        s -= n * n.dot(&s);
        let spring_force = -k * s;
        let cap = self.friction * normal.total;
        let magnitude = spring_force.norm();
        let excess = magnitude - cap;
        // with no normal force (a clipped contact) there is no friction either
        let sliding = excess > 0.0 || cap <= 0.0;
        let damping = -slip.velocity * normal.tangential_damping;
        let mut force = if sliding {
            // the spring keeps only what the cap allows; damping is not added while sliding
            let capped = if magnitude > 0.0 {
                spring_force * (cap.max(0.0) / magnitude)
            } else {
                Vec3::zeros()
            };
            s = -capped / k;
            capped
        } else {
            spring_force + damping
        };
        // The damping term appears or vanishes where the contact switches between sticking and
        // sliding: a jump in force. Placed at the step it is seen, its timing is off by up to a
        // step, an error of first order in dt. Place the switch where the excess crossed zero
        // (linearly between the steps) and give this step's force the share of the jump that
        // falls on the wrong side of its half steps.
        if h.excess * excess < 0.0 {
            let switch = h.excess / (h.excess - excess);
            let jump = if sliding { -damping } else { damping };
            force -= jump * (switch - 0.5);
        }
        let energy = 0.5 * k * s.norm_squared();
        let stored_change = energy - h.energy;
        h.spring = s;
        h.energy = energy;
        // a first step stood for only part of itself: no switch is placed against it
        h.excess = if slip.first { 0.0 } else { excess };
        TangentialOutcome {
            force,
            stored_change,
            sliding,
        }
    }
}

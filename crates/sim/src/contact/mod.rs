//! Contact laws, one file each, composed at compile time: an engine is generic over its normal
//! law and its tangential law, so a scene pays only for the laws it uses.

mod frictionless;
mod hertz;
mod tangential_history;
mod viscoelastic;

pub use frictionless::Frictionless;
pub use hertz::Hertz;
pub use tangential_history::{TangentialHistory, TangentialOutcome};

pub use viscoelastic::Viscoelastic;

use crate::material::PairConstants;
use crate::Vec3;

/// Normal force of one contact, split so dissipation can be booked exactly.
#[derive(Clone, Copy, Debug, Default)]
pub struct NormalForce {
    /// Repulsive force along n after the no-attraction clip, N (>= 0).
    pub total: f64,
    /// Conservative part rho_h xi^(3/2) (or k_n xi), N.
    pub elastic: f64,
    /// The tangential damping coefficient gamma_t at this overlap, kg/s: the normal law sets it,
    /// as LIGGGHTS's normal models set `gammat`, because it derives from the same constants.
    pub tangential_damping: f64,
}

/// A normal contact law: force from overlap xi > 0 and its rate xi_dot (> 0 while approaching).
pub trait NormalLaw: Copy + Send + Sync + 'static {
    const NAME: &'static str;
    fn new(pair: &PairConstants) -> Self;
    fn force(&self, xi: f64, xi_dot: f64) -> NormalForce;
    /// Elastic energy stored at overlap xi, J.
    fn energy(&self, xi: f64) -> f64;
}

/// Tangential history of one contact: spring elongation, the energy it stores, and how far its
/// force was past the Coulomb cap at the last step (> 0 sliding, <= 0 sticking). The default is
/// no contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct History {
    pub spring: Vec3,
    pub energy: f64,
    /// |k_t s| - mu F_n at the last step, N: where its sign changes, the switch between
    /// sticking and sliding is placed within the step.
    pub excess: f64,
}

/// How the contact point of body i moved against body j, in the tangent plane.
#[derive(Clone, Copy, Debug, Default)]
pub struct Slip {
    /// Tangential displacement over the step just taken, v_t(n-1/2) dt, m: the spring's increment
    /// (the exact relative motion of the two surfaces, so the spring is second order in dt).
    pub step: Vec3,
    /// Tangential velocity now, m/s: what damping acts on.
    pub velocity: Vec3,
    /// The contact began within the step just taken.
    pub first: bool,
}

/// A tangential law. `ENABLED = false` compiles friction and rotation out of the engine.
pub trait TangentialLaw: Copy + Send + Sync + 'static {
    const ENABLED: bool;
    fn new(pair: &PairConstants) -> Self;
    /// Updates `history` for one step and returns the tangential force on body i.
    fn force(
        &self,
        xi: f64,
        normal: &NormalForce,
        n: &Vec3,
        slip: &Slip,
        history: &mut History,
    ) -> TangentialOutcome;
}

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
    /// The elastic force at overlap xi > 0, N.
    fn elastic(&self, xi: f64) -> f64;
    /// The overlap at which the force vanishes at rate `xi_dot` (receding: the damping cancels
    /// the elastic force there; 0 while approaching).
    fn released(&self, xi_dot: f64) -> f64;
    /// The elastic and the damping impulse, N s, of a contact whose overlap runs linearly from
    /// `from` to `to` (both >= 0) at rate `xi_dot` (nonzero, of the sign of `to - from`).
    fn impulse(&self, from: f64, to: f64, xi_dot: f64) -> (f64, f64);
}

/// Contacts whose surfaces met within this fraction of a step of a step's end are taken to
/// have met at it: the steps either side compute the overlap with different roundings, and
/// must agree on which of them begins the contact.
const MET_AT_A_STEP: f64 = 1e-9;

/// The normal force a step gives a contact: the law at (xi, xi_dot), except where velocity
/// Verlet's step makes the answer depend on where in a step the contact begins or ends.
///
/// Each step's force acts for a whole step around it, so a contact that began `f` of a step
/// before it got a share of impulse that depends on f (and one that ends, the same): this is
/// what made head-on restitution depend on the entry phase. In the step where a contact begins
/// (its surfaces met within the step just taken: `approach`, the overlap it gained over that
/// step, exceeds `xi`) the force is instead the impulse the contact delivers, over one step,
/// along the overlap's linear path from the surfaces' meeting to the coming half step; in the
/// step it ends (the next step would find its force gone) from the last half step to the
/// force's end. And the overlap rate the damping sees is predicted with the change of this
/// contact's own elastic force since the last step (`dt_over_mass` = dt / m*), which the
/// predicted velocities (the last step's forces) lag by half a step: without it damping is
/// seen late, and restitution is low by a share of order (dt/tau)^2. `dt` is 0 at a run's first
/// evaluation, whose contacts predate it: there the law alone.
#[inline(always)]
pub fn step_normal_force<N: NormalLaw>(
    law: &N,
    xi: f64,
    xi_dot: f64,
    approach: f64,
    dt: f64,
    dt_over_mass: f64,
) -> NormalForce {
    if dt <= 0.0 {
        return law.force(xi, xi_dot);
    }
    let (normal, xi_dot) = step_normal_law(law, xi, xi_dot, approach, dt_over_mass);
    if may_begin_or_end(&normal, xi_dot) {
        step_normal_edge(law, xi, xi_dot, approach, dt, dt_over_mass, normal)
    } else {
        normal
    }
}

/// The part of `step_normal_force` (at dt > 0) every contact takes, without a branch: the law
/// at the overlap rate predicted with the change of the contact's own elastic force since the
/// last step. Returns the force and that rate.
#[inline(always)]
pub fn step_normal_law<N: NormalLaw>(
    law: &N,
    xi: f64,
    xi_dot: f64,
    approach: f64,
    dt_over_mass: f64,
) -> (NormalForce, f64) {
    let before = xi - approach;
    let own_change = law.elastic(xi)
        - if before > 0.0 {
            law.elastic(before)
        } else {
            0.0
        };
    let xi_dot = xi_dot - 0.5 * own_change * dt_over_mass;
    (law.force(xi, xi_dot), xi_dot)
}

/// Whether `step_normal_edge` changes the law's force `normal` (at the predicted rate
/// `xi_dot`, from `step_normal_law`): the contact begins or ends within the step. Its tests,
/// without a branch, so a batch of contacts can take them side by side.
#[inline(always)]
pub fn begins_or_ends<N: NormalLaw>(
    law: &N,
    xi: f64,
    xi_dot: f64,
    approach: f64,
    dt: f64,
    dt_over_mass: f64,
    normal: &NormalForce,
) -> bool {
    let met = approach * MET_AT_A_STEP;
    let begins = (xi_dot > 0.0) & (xi > met) & (xi < approach + met);
    let push = normal.total * dt_over_mass;
    let next = xi + (xi_dot - 0.5 * push) * dt;
    let ends = (xi_dot < 0.0)
        & (normal.total > 0.0)
        & (next <= law.released(xi_dot - push))
        & (xi - 0.5 * xi_dot * dt > law.released(xi_dot));
    begins | ends
}

/// Whether a contact with the law's force `normal` at the predicted rate `xi_dot` may begin
/// or end within the step: approaching, or receding with a force.
#[inline(always)]
fn may_begin_or_end(normal: &NormalForce, xi_dot: f64) -> bool {
    xi_dot > 0.0 || (xi_dot < 0.0 && normal.total > 0.0)
}

/// The rest of `step_normal_force` for a contact that may begin or end within the step
/// (`normal` and `xi_dot` from `step_normal_law`): the impulse over the part of the step the
/// contact lasts where it begins or ends, `normal` otherwise.
#[inline(always)]
pub fn step_normal_edge<N: NormalLaw>(
    law: &N,
    xi: f64,
    xi_dot: f64,
    approach: f64,
    dt: f64,
    dt_over_mass: f64,
    normal: NormalForce,
) -> NormalForce {
    // surfaces that met at this step's end (the law's force is ~1e-13 of the next step's):
    // the next step begins the contact
    let met = approach * MET_AT_A_STEP;
    if xi_dot > 0.0 && xi > met && xi < approach + met {
        let (elastic, damping) = law.impulse(0.0, xi + 0.5 * xi_dot * dt, xi_dot);
        return NormalForce {
            total: ((elastic + damping) / dt).max(0.0),
            elastic: elastic / dt,
            tangential_damping: normal.tangential_damping,
        };
    }
    if xi_dot < 0.0 && normal.total > 0.0 {
        // the next step's overlap and the overlap its force would end at, the separation
        // sped up by this step's force
        let push = normal.total * dt_over_mass;
        let next = xi + (xi_dot - 0.5 * push) * dt;
        let released = law.released(xi_dot);
        if next <= law.released(xi_dot - push) && xi - 0.5 * xi_dot * dt > released {
            let (elastic, damping) = law.impulse(xi - 0.5 * xi_dot * dt, released, xi_dot);
            return NormalForce {
                total: ((elastic + damping) / dt).max(0.0),
                elastic: elastic / dt,
                tangential_damping: normal.tangential_damping,
            };
        }
    }
    normal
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

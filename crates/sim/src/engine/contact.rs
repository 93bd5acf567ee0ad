//! One contact's force from the contact laws: a particle pair, or a particle and a wall.

use super::sizes::Sizes;
use super::state::Kinematics;
use crate::contact::{
    step_normal_force, History, NormalForce, NormalLaw, Slip, TangentialLaw, TangentialOutcome,
};
use crate::walls::Touch;
use crate::Vec3;

/// Marks a wall as the second body of a contact.
pub(crate) const WALL: u32 = u32::MAX;

/// One contact of the current step and the dissipative forces it puts on body i.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Dissipative {
    pub i: u32,
    pub j: u32,
    pub n: Vec3,
    /// Lever arm from a centre to the contact point (half the centre distance for pairs, so
    /// friction conserves angular momentum exactly).
    pub arm: f64,
    /// Normal force beyond the elastic one (damping, or minus the elastic force when clipped), N.
    pub normal: f64,
    pub tangential: Vec3,
    pub sliding: bool,
}

/// Counts and energy a force evaluation books besides the forces.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Tally {
    pub contacts: u32,
    /// Contacts whose Coulomb cap held this step.
    pub sliding_contacts: u32,
    pub max_overlap: f64,
    /// Energy booked as dissipated by tangential damping and by sliding (spring energy lost on
    /// release, minus energy the springs took in).
    pub tangential: f64,
    pub sliding: f64,
    /// With `Kernel::book_before`: the work of this evaluation's dissipative forces over the
    /// half step before it, by class (normal, tangential sticking, sliding), summed in the
    /// books' order (the pairs', then the walls'), so the books need not revisit it.
    pub before: [f64; 3],
}

impl Tally {
    /// Books a contact's dissipative work over the half step before this evaluation, `dr` the
    /// contact point's relative displacement over the step just taken (the books' expression).
    #[inline(always)]
    fn book_before(&mut self, c: &Dissipative, dr: &Vec3, tangential: bool) {
        self.before[0] -= 0.5 * c.normal * c.n.dot(dr);
        if tangential {
            let class = if c.sliding { 2 } else { 1 };
            self.before[class] -= 0.5 * c.tangential.dot(dr);
        }
    }

    pub fn absorb(&mut self, o: &Tally) {
        self.contacts += o.contacts;
        self.sliding_contacts += o.sliding_contacts;
        self.max_overlap = self.max_overlap.max(o.max_overlap);
        self.tangential += o.tangential;
        self.sliding += o.sliding;
        for (a, b) in self.before.iter_mut().zip(o.before) {
            *a += b;
        }
    }

    /// Energy a tangential spring takes in is not dissipated: book it out of the class it would land in.
    #[inline(always)]
    pub(super) fn stored(&mut self, out: &TangentialOutcome) {
        if out.sliding {
            self.sliding -= out.stored_change;
        } else {
            self.tangential -= out.stored_change;
        }
    }
}

/// Where the walls are at one step and how they move, evaluated once per step.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct WallMotion {
    /// The container's origin in the world frame.
    pub centre: Vec3,
    pub velocity: Vec3,
    /// Its displacement over the step just taken (zero before the first step)...
    pub step: Vec3,
    /// ...and over the coming one.
    pub next_step: Vec3,
}

impl WallMotion {
    /// At time t, after a step of `taken` (0 at the start), before a step of `dt`.
    pub fn of(drive: &crate::drive::Drive, t: f64, taken: f64, dt: f64) -> WallMotion {
        let centre = drive.centre(t);
        WallMotion {
            centre,
            velocity: drive.velocity_vector(t),
            step: centre - drive.centre(t - taken),
            next_step: drive.centre(t + dt) - centre,
        }
    }
}

/// One contact's force on body i (minus on j), the torque on each, and its dissipative record.
pub(crate) struct ContactForce {
    pub force: Vec3,
    pub torque: Vec3,
    /// Where grains differ, the torque on j (their arms differ); alike grains: `torque` on each.
    pub torque_j: Vec3,
    pub contact: Dissipative,
}

/// The contact laws and constants of a step: what the per-contact functions need, by value.
#[derive(Clone, Copy)]
pub(crate) struct Kernel<N: NormalLaw, T: TangentialLaw> {
    pub normal_pair: N,
    pub normal_wall: N,
    pub tangential_pair: T,
    pub tangential_wall: T,
    pub radius: f64,
    /// Length of the step just taken, s (0 at the first evaluation: no step before it).
    pub dt: f64,
    pub kick: f64,
    pub spin: f64,
    /// Book each contact's dissipative work over the half step before into the tally (the
    /// serial stages, which visit contacts in the books' order).
    pub book_before: bool,
}

impl<N: NormalLaw, T: TangentialLaw> Kernel<N, T> {
    /// Adds a contact's tangential force `out`, its torque, and its books.
    #[inline(always)]
    fn add_tangential(out: &TangentialOutcome, c: &mut ContactForce, tally: &mut Tally) {
        tally.stored(out);
        tally.sliding_contacts += out.sliding as u32;
        c.contact.tangential = out.force;
        c.contact.sliding = out.sliding;
        c.force += out.force;
        c.torque = c.contact.n.cross(&out.force) * (-c.contact.arm);
    }

    /// The contact of particle i with the wall it sees as `touch`, given how the walls move.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn wall<'g, G: Sizes<'g>>(
        &self,
        sizes: G,
        i: usize,
        touch: &Touch,
        motion: &WallMotion,
        s: &Kinematics,
        history: Option<&mut History>,
        tally: &mut Tally,
    ) -> ContactForce {
        // where grains differ, grain i's own radius, kicks and wall constants
        let (radius, kick, spin) = match sizes.grains() {
            None => (self.radius, self.kick, self.spin),
            Some(g) => (g.radius[i], 0.5 * g.kick[i], 0.5 * g.spin[i]),
        };
        let laws = sizes.grains().map(|g| {
            let c = g.wall(i);
            (N::new(&c), T::new(&c))
        });
        let (normal_law, tangential_law) = match &laws {
            None => (&self.normal_wall, &self.tangential_wall),
            Some((n, t)) => (n, t),
        };
        let gap = touch.gap;
        let xi = radius - gap;
        tally.max_overlap = tally.max_overlap.max(xi);
        let n = touch.normal;
        // velocity predicted at this force evaluation, v(n-1/2) + F(n-1) dt/2m: damping then
        // sees v(t), not v(t - dt/2), which cuts the restitution error four- to fivefold
        let v_rel = (s.velocities[i] + s.forces[i] * kick) - motion.velocity;
        let xi_dot = -v_rel.dot(&n);
        let approach = -(s.velocities[i] * self.dt - motion.step).dot(&n);
        let normal = step_normal_force(normal_law, xi, xi_dot, approach, self.dt, 2.0 * kick);
        let contact = Dissipative {
            i: i as u32,
            j: WALL,
            n,
            normal: normal.total - normal.elastic,
            arm: gap,
            ..Dissipative::default()
        };
        let mut c = ContactForce {
            force: n * normal.total,
            torque: Vec3::zeros(),
            torque_j: Vec3::zeros(),
            contact,
        };
        if let (true, Some(h)) = (T::ENABLED, history) {
            let v_c = v_rel - (s.spins[i] + s.torques[i] * spin).cross(&n) * gap;
            let moved =
                s.velocities[i] * self.dt - motion.step - s.spins[i].cross(&n) * (gap * self.dt);
            let out = tangential(tangential_law, xi, approach, &normal, &n, &v_c, &moved, h);
            Self::add_tangential(&out, &mut c, tally);
        }
        if self.book_before {
            // the books' expression of the contact point's displacement against the wall
            let v = if T::ENABLED {
                s.velocities[i] - s.spins[i].cross(&n) * gap
            } else {
                s.velocities[i]
            };
            tally.book_before(&c.contact, &(v * self.dt - motion.step), T::ENABLED);
        }
        c
    }
}

/// The tangential force of a contact whose contact point moves at `v_c` now and moved by
/// `moved` over the step just taken (its overlap growing by `approach`), its history updated.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn tangential<T: TangentialLaw>(
    law: &T,
    xi: f64,
    approach: f64,
    normal: &NormalForce,
    n: &Vec3,
    v_c: &Vec3,
    moved: &Vec3,
    history: &mut History,
) -> TangentialOutcome {
    // a contact that began within this step slipped only since its surfaces met, a fraction
    // xi / (its approach over the step) of the step: without this the spring starts with an
    // error of order v_t dt that depends on where in a step the contact began
    let first = *history == History::default();
    let began = if first && approach > xi {
        xi / approach
    } else {
        1.0
    };
    let slip = Slip {
        step: (moved + n * approach) * began,
        velocity: v_c - n * v_c.dot(n),
        first,
    };
    law.force(xi, normal, n, &slip, history)
}

//! One contact's force from the contact laws: a particle pair, or a particle and a wall.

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
    }

    /// Energy a tangential spring takes in is not dissipated: book it out of the class it would land in.
    #[inline(always)]
    fn stored(&mut self, out: &TangentialOutcome) {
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
    // velocity predicted at this force evaluation, v(n-1/2) + F(n-1) dt/2m: damping then sees
    // v(t), not v(t - dt/2), which cuts the restitution error four- to fivefold
    #[inline(always)]
    fn predict(&self, s: &Kinematics, i: usize) -> Vec3 {
        s.velocities[i] + s.forces[i] * self.kick
    }

    #[inline(always)]
    fn predict_spin(&self, s: &Kinematics, i: usize) -> Vec3 {
        s.spins[i] + s.torques[i] * self.spin
    }

    /// The contact of listed pair (i, j), or None (its history released) when apart.
    #[inline(always)]
    pub fn pair(
        &self,
        i: u32,
        j: u32,
        s: &Kinematics,
        history: &mut History,
        live: &mut bool,
        tally: &mut Tally,
    ) -> Option<ContactForce> {
        let (iu, ju) = (i as usize, j as usize);
        let r = self.radius;
        let d = s.positions[iu] - s.positions[ju];
        let dist2 = d.norm_squared();
        if dist2 >= 4.0 * r * r {
            if T::ENABLED && *live {
                if *history != History::default() {
                    // the spring's energy is lost when the contact opens
                    tally.tangential += history.energy;
                    *history = History::default();
                }
                *live = false;
            }
            return None;
        }
        let dist = dist2.sqrt();
        let n = d / dist;
        let xi = 2.0 * r - dist;
        tally.max_overlap = tally.max_overlap.max(xi);
        tally.contacts += 1;
        let v_rel = self.predict(s, iu) - self.predict(s, ju);
        let xi_dot = -v_rel.dot(&n);
        // the overlap gained over the step just taken (the half-step velocities moved the bodies)
        let dv = s.velocities[iu] - s.velocities[ju];
        let approach = -dv.dot(&n) * self.dt;
        // dt / m* = 2 dt / m
        let normal = step_normal_force(
            &self.normal_pair,
            xi,
            xi_dot,
            approach,
            self.dt,
            4.0 * self.kick,
        );
        let contact = Dissipative {
            i,
            j,
            n,
            normal: normal.total - normal.elastic,
            arm: 0.5 * dist,
            ..Dissipative::default()
        };
        let mut c = ContactForce {
            force: n * normal.total,
            torque: Vec3::zeros(),
            contact,
        };
        if T::ENABLED {
            *live = true;
            // contact-point velocity: v_i - v_j - (a_i w_i + a_j w_j) x n, now (predicted) and
            // over the step just taken (the half-step values moved the bodies)
            let arm = c.contact.arm;
            let v_c = v_rel - (self.predict_spin(s, iu) + self.predict_spin(s, ju)).cross(&n) * arm;
            let moved = (dv - (s.spins[iu] + s.spins[ju]).cross(&n) * arm) * self.dt;
            Self::add_tangential(
                &self.tangential_pair,
                xi,
                approach,
                &normal,
                &v_c,
                &moved,
                history,
                &mut c,
                tally,
            );
            if self.book_before {
                tally.book_before(&c.contact, &moved, true);
            }
        } else if self.book_before {
            tally.book_before(&c.contact, &(dv * self.dt), false);
        }
        Some(c)
    }

    /// Adds the tangential force of a contact whose contact point moves at `v_c` now and moved
    /// by `moved` over the step just taken (its overlap growing by `approach`), and its torque.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn add_tangential(
        law: &T,
        xi: f64,
        approach: f64,
        normal: &NormalForce,
        v_c: &Vec3,
        moved: &Vec3,
        history: &mut History,
        c: &mut ContactForce,
        tally: &mut Tally,
    ) {
        let n = c.contact.n;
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
            velocity: v_c - n * v_c.dot(&n),
            first,
        };
        let out = law.force(xi, normal, &n, &slip, history);
        tally.stored(&out);
        tally.sliding_contacts += out.sliding as u32;
        c.contact.tangential = out.force;
        c.contact.sliding = out.sliding;
        c.force += out.force;
        c.torque = n.cross(&out.force) * (-c.contact.arm);
    }

    /// The contact of particle i with the wall it sees as `touch`, given how the walls move.
    #[inline(always)]
    pub fn wall(
        &self,
        i: usize,
        touch: &Touch,
        motion: &WallMotion,
        s: &Kinematics,
        history: Option<&mut History>,
        tally: &mut Tally,
    ) -> ContactForce {
        let gap = touch.gap;
        let xi = self.radius - gap;
        tally.max_overlap = tally.max_overlap.max(xi);
        let n = touch.normal;
        let v_rel = self.predict(s, i) - motion.velocity;
        let xi_dot = -v_rel.dot(&n);
        let approach = -(s.velocities[i] * self.dt - motion.step).dot(&n);
        let normal = step_normal_force(
            &self.normal_wall,
            xi,
            xi_dot,
            approach,
            self.dt,
            2.0 * self.kick,
        );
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
            contact,
        };
        if let (true, Some(h)) = (T::ENABLED, history) {
            let v_c = v_rel - self.predict_spin(s, i).cross(&n) * gap;
            let moved =
                s.velocities[i] * self.dt - motion.step - s.spins[i].cross(&n) * (gap * self.dt);
            Self::add_tangential(
                &self.tangential_wall,
                xi,
                approach,
                &normal,
                &v_c,
                &moved,
                h,
                &mut c,
                tally,
            );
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

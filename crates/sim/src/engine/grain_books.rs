//! The books where grains differ: each record's work over the half steps either side of the
//! evaluation, once, summed into the classes' totals and by contact type (each pair of species,
//! each species with the walls), the two in the same order so the parts sum to the whole.

use super::books::{subtract, wall_velocity, work_terms};
use super::contact::{Dissipative, WALL};
use super::grains::PerGrain;
use super::Engine;
use crate::contact::{NormalLaw, TangentialLaw};
use crate::walls::Walls;
use crate::Vec3;

impl<N: NormalLaw, T: TangentialLaw, W: Walls> Engine<N, T, W> {
    /// `book_dissipation` where grains differ: each body's own kicks, and the same work again
    /// by contact type.
    pub(super) fn book_dissipation_of_grains(&mut self, g: &PerGrain, first: bool) {
        #[cfg(target_arch = "x86_64")]
        if super::pair_batch::avx2() {
            // SAFETY: the CPU supports AVX2 (checked by `avx2`).
            return unsafe { self.book_dissipation_of_grains_avx2(g, first) };
        }
        self.book_grains(g, first)
    }

    /// `book_grains` compiled for AVX2 (without FMA: the same bits as the baseline build).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn book_dissipation_of_grains_avx2(&mut self, g: &PerGrain, first: bool) {
        self.book_grains(g, first)
    }

    #[inline(always)]
    fn book_grains(&mut self, g: &PerGrain, first: bool) {
        let dt = self.constants.dt;
        let p = &self.particles;
        let (v, f, w, tq) = (&p.velocities, &p.forces, &p.spins, &p.torques);
        let (wall_before, wall_after) = (self.motion.step, self.motion.next_step);
        let types = g.contact_types();
        let b = &mut self.books;
        let (before_by, after_by) = (&mut b.before_by_contact, &mut b.after_by_contact);
        before_by.clear();
        before_by.resize(types, 0.0);
        after_by.clear();
        after_by.resize(types, 0.0);
        let mut sums = Sums {
            before: [0.0; 3],
            after: [0.0; 3],
            before_by,
            after_by,
        };
        // the half step before takes the stored half-step velocities (`share` 0), the half
        // step after each body's own kick (`share` 1); the pairs' records come first
        let walls = b.active.partition_point(|c| c.j != WALL);
        for c in &b.active[..walls] {
            let dr_before = pair_velocity_of_grains::<T>(g, c, [v, f, w, tq], 0.0) * dt;
            let dr_after = pair_velocity_of_grains::<T>(g, c, [v, f, w, tq], 1.0) * dt;
            sums.book::<T>(g, c, &dr_before, &dr_after);
        }
        for c in &b.active[walls..] {
            let i = c.i as usize;
            let velocity = wall_velocity::<T>(c, &v[i], &f[i], &w[i], &tq[i], 0.0, 0.0);
            let dr_before = velocity * dt - wall_before;
            let (kick, spin) = (g.kick[i], g.spin[i]);
            let velocity = wall_velocity::<T>(c, &v[i], &f[i], &w[i], &tq[i], kick, spin);
            sums.book::<T>(g, c, &dr_before, &(velocity * dt - wall_after));
        }
        let (before, after) = (sums.before, sums.after);
        let (before_by, after_by) = (sums.before_by, sums.after_by);
        b.acc.close_half_steps(&before, &after, first);
        b.by_contact.resize(types, 0.0);
        b.pending_by_contact.resize(types, 0.0);
        if !first {
            let pending = b.pending_by_contact.iter().zip(before_by.iter());
            for (sum, (p, q)) in b.by_contact.iter_mut().zip(pending) {
                *sum += p + q;
            }
        }
        std::mem::swap(&mut b.pending_by_contact, after_by);
    }
}

/// A pair record's contact-point velocity where grains differ: v_i - v_j - (a_i w_i + a_j w_j)
/// x n, velocities and spins advanced by `share` of each grain's own kick.
#[inline(always)]
fn pair_velocity_of_grains<T: TangentialLaw>(
    g: &PerGrain,
    c: &Dissipative,
    [v, f, w, t]: [&[Vec3]; 4],
    share: f64,
) -> Vec3 {
    let (i, j) = (c.i as usize, c.j as usize);
    let vi = v[i] + f[i] * (share * g.kick[i]);
    let vj = v[j] + f[j] * (share * g.kick[j]);
    if !T::ENABLED {
        return vi - vj;
    }
    let aj = c.arm * (g.radius[j] / g.radius[i]);
    let wi = w[i] + t[i] * (share * g.spin[i]);
    let wj = w[j] + t[j] * (share * g.spin[j]);
    vi - vj - (wi * c.arm + wj * aj).cross(&c.n)
}

/// The records' work over the half steps before and after, by class and by contact type.
struct Sums<'a> {
    before: [f64; 3],
    after: [f64; 3],
    before_by: &'a mut Vec<f64>,
    after_by: &'a mut Vec<f64>,
}

impl Sums<'_> {
    /// Books record `c`, whose contact point moved by `dr_before` over the half step before and
    /// by `dr_after` over the half step after, into the totals and its contact type's.
    #[inline(always)]
    fn book<T: TangentialLaw>(
        &mut self,
        g: &PerGrain,
        c: &Dissipative,
        dr_before: &Vec3,
        dr_after: &Vec3,
    ) {
        // each half step's terms once, booked into the totals and into the type's share
        let (before, after) = (work_terms::<T>(c, dr_before), work_terms::<T>(c, dr_after));
        subtract::<T>(&mut self.before, &before);
        subtract::<T>(&mut self.after, &after);
        let t = g.contact_type(c.i, c.j);
        let (mut sums_before, mut sums_after) = ([0.0; 3], [0.0; 3]);
        subtract::<T>(&mut sums_before, &before);
        subtract::<T>(&mut sums_after, &after);
        self.before_by[t] += sums_before.iter().sum::<f64>();
        self.after_by[t] += sums_after.iter().sum::<f64>();
    }
}

//! Bookkeeping: the exact work of the dissipative forces and of the walls, and the energy the
//! granulate holds, so that the balance closes and eta is measured, not inferred.

use super::contact::{Dissipative, WALL};
use super::Engine;
use crate::contact::{NormalLaw, TangentialLaw};
use crate::energy::{Accumulators, EnergySample};
use crate::walls::Walls;
use crate::Vec3;

/// What the books hold besides the particles.
#[derive(Clone, Debug, Default)]
pub(crate) struct Books {
    pub acc: Accumulators,
    /// This evaluation's contacts and the dissipative forces they put on body i, from the
    /// serial stages: a parallel stage keeps its records in its blocks or runs (`records`).
    pub active: Vec<Dissipative>,
    /// Whether this evaluation's pair and wall stages ran on the pool.
    pub pairs_in_blocks: bool,
    pub walls_in_runs: bool,
    /// This evaluation's force of each wall on the granulate, by wall id, and the last one's.
    pub wall_force: Vec<Vec3>,
    pub wall_force_before: Vec<Vec3>,
    /// Each wall's exact work and impulse on the granulate since t = 0 (their sums are the
    /// totals in `acc` up to rounding), and its contacts this evaluation.
    pub wall_work: Vec<f64>,
    pub wall_impulse: Vec<Vec3>,
    pub per_wall_contacts: Vec<u32>,
    /// This evaluation's dissipative work over the half step before it, as the force stages
    /// booked it (`Kernel::book_before`; where grains differ it stays zero: `grain_books`
    /// books that half step from the records).
    pub before: [f64; 3],
    pub contacts: u32,
    pub wall_contacts: u32,
    /// Contacts whose Coulomb cap held at the last evaluation.
    pub sliding_contacts: u32,
    /// Largest overlap since the last energy sample.
    pub max_overlap: f64,
    /// Where grains differ: the dissipated energy by contact type (`PerGrain::contact_type`)
    /// since t = 0, its part over the coming half step, and the tangential springs' energy by
    /// type at the last evaluation (their change is the springs' share of the dissipation).
    pub by_contact: Vec<f64>,
    pub pending_by_contact: Vec<f64>,
    pub springs_by_contact: Vec<f64>,
    /// Scratch kept so the step allocates nothing: the springs' energy by type at this
    /// evaluation, and the records' work by type over the half steps before and after.
    pub springs_now: Vec<f64>,
    pub before_by_contact: Vec<f64>,
    pub after_by_contact: Vec<f64>,
    /// Scratch of the parallel pass: each record's work terms over the half step after.
    pub terms: Vec<[f64; 3]>,
}

impl Accumulators {
    /// Books the half step before this evaluation (`before`, by class) with the last one's
    /// half step after, and holds this one's (`after`) for the next (none before at `first`).
    pub(super) fn close_half_steps(&mut self, before: &[f64; 3], after: &[f64; 3], first: bool) {
        if !first {
            self.dissipated_normal += self.pending_normal + before[0];
            self.dissipated_tangential += self.pending_tangential + before[1];
            self.dissipated_sliding += self.pending_sliding + before[2];
        }
        self.pending_normal = after[0];
        self.pending_tangential = after[1];
        self.pending_sliding = after[2];
    }
}

impl Books {
    pub fn for_walls(walls: usize) -> Books {
        Books {
            wall_force: vec![Vec3::zeros(); walls],
            wall_force_before: vec![Vec3::zeros(); walls],
            wall_work: vec![0.0; walls],
            wall_impulse: vec![Vec3::zeros(); walls],
            per_wall_contacts: vec![0; walls],
            ..Books::default()
        }
    }
}

impl<N: NormalLaw, T: TangentialLaw, W: Walls> Engine<N, T, W> {
    /// Books the step just taken: the walls' work and impulse over their exact displacement,
    /// and the dissipative forces' work.
    pub(super) fn book_step(&mut self, wall_force: &Vec3) {
        let dt = self.constants.dt;
        self.books
            .acc
            .advance_wall(dt, wall_force, &self.motion.step);
        let b = &mut self.books;
        for w in 0..b.wall_force.len() {
            let mean = (b.wall_force_before[w] + b.wall_force[w]) * 0.5;
            b.wall_work[w] += mean.dot(&self.motion.step);
            b.wall_impulse[w] += mean * dt;
        }
        self.book_dissipation(false);
    }

    /// Books the work of this step's dissipative forces over the half steps either side of it.
    /// At `first` there is no half step before.
    pub(super) fn book_dissipation(&mut self, first: bool) {
        // lent as in `compute_forces`
        let grains = self.particles.grains.take();
        match grains.as_deref() {
            None => self.book_dissipation_of_identical_grains(first),
            Some(g) => self.book_dissipation_of_grains(g, first),
        }
        self.particles.grains = grains;
    }

    /// `book_dissipation` where every grain is the same.
    fn book_dissipation_of_identical_grains(&mut self, first: bool) {
        let dt = self.constants.dt;
        let p = &self.particles;
        // the stored velocities are the half step before (v_n = v + F dt/2m): a whole kick on
        // is the half step after
        let (kick, spin) = (dt / p.mass, dt / p.inertia);
        let wall_after = self.motion.next_step;
        let (v, f, w, tq) = (&p.velocities, &p.forces, &p.spins, &p.torques);
        // the half step before was booked by the force stages as they went
        let (before, mut after) = (self.books.before, [0.0; 3]);
        let (active, terms) = (&self.books.active, &mut self.books.terms);
        #[cfg(test)]
        let serial = SERIAL_BOOKS.load(std::sync::atomic::Ordering::Relaxed);
        #[cfg(not(test))]
        let serial = false;
        // the contact point's displacement over the half step after (as the serial pass below)
        let dr_after = |c: &Dissipative| -> Vec3 {
            let i = c.i as usize;
            if c.j == WALL {
                wall_velocity::<T>(c, &v[i], &f[i], &w[i], &tq[i], kick, spin) * dt - wall_after
            } else {
                let j = c.j as usize;
                let (vi, vj) = (v[i] + f[i] * kick, v[j] + f[j] * kick);
                pair_velocity::<T>(c, &vi, &vj, [&w[i], &w[j], &tq[i], &tq[j]], spin) * dt
            }
        };
        // the records, the pairs' (which come first) apart from the walls': a stage that ran on
        // the pool keeps its own (its blocks', its runs'), a serial one's are in `active`
        let walls = active.partition_point(|c| c.j != WALL);
        let (in_blocks, in_runs) = (self.books.pairs_in_blocks, self.books.walls_in_runs);
        let pair_records = || {
            let blocks = in_blocks.then(|| self.pair_blocks.records());
            blocks.into_iter().flatten().chain([&active[..walls]])
        };
        let wall_records = || {
            let runs = in_runs.then(|| self.wall_runs.records());
            [&active[walls..]]
                .into_iter()
                .chain(runs.into_iter().flatten())
        };
        if p.parallel_pairs && !serial {
            // large scenes: each record's terms on the pool, then summed in order
            terms_in_parallel::<T>(terms, pair_records().chain(wall_records()), dr_after);
            for a in terms.iter() {
                subtract::<T>(&mut after, a);
            }
            self.books.acc.close_half_steps(&before, &after, first);
            return;
        }
        // the half step after, list by list
        for records in pair_records() {
            for c in records {
                let (i, j) = (c.i as usize, c.j as usize);
                let (vi, vj) = (v[i] + f[i] * kick, v[j] + f[j] * kick);
                let velocity =
                    pair_velocity::<T>(c, &vi, &vj, [&w[i], &w[j], &tq[i], &tq[j]], spin);
                work::<T>(&mut after, c, &(velocity * dt));
            }
        }
        for records in wall_records() {
            for c in records {
                let i = c.i as usize;
                let velocity = wall_velocity::<T>(c, &v[i], &f[i], &w[i], &tq[i], kick, spin);
                work::<T>(&mut after, c, &(velocity * dt - wall_after));
            }
        }
        self.books.acc.close_half_steps(&before, &after, first);
    }

    pub(super) fn energy(&self) -> EnergySample {
        let p = &self.particles;
        let dt = self.constants.dt;
        let (kt, kr, correction, elastic_normal, potential_gravity) = match p.grains.as_deref() {
            None => self.stored_of_identical_grains(),
            Some(g) => self.stored_of_grains(g),
        };
        let t = self.time();
        let elastic_tangential: f64 = self
            .lists
            .pairs
            .history
            .iter()
            .chain(self.wall_contacts.history.iter())
            .map(|h| h.energy)
            .sum();
        EnergySample {
            time: t,
            step: self.step,
            kinetic_translational: kt,
            kinetic_rotational: kr,
            kinetic_verlet_correction: correction,
            elastic_normal,
            elastic_tangential,
            potential_gravity,
            dissipated_normal: self.books.acc.dissipated_normal,
            dissipated_tangential: self.books.acc.dissipated_tangential,
            dissipated_sliding: self.books.acc.dissipated_sliding,
            wall_work: self.books.acc.wall_work,
            initial_energy: self.books.acc.initial_energy,
            contacts: self.books.contacts,
            wall_contacts: self.books.wall_contacts,
            max_overlap: self.books.max_overlap,
            container: self.container.energy(dt),
        }
    }

    /// Kinetic energy (translational, rotational, Verlet's correction), the contacts' elastic
    /// energy and gravity's potential, of identical grains.
    fn stored_of_identical_grains(&self) -> (f64, f64, f64, f64, f64) {
        let p = &self.particles;
        let r = p.radius;
        let dt = self.constants.dt;
        let kt: f64 = p
            .full_velocities(dt)
            .iter()
            .map(|v| v.norm_squared())
            .sum::<f64>()
            * 0.5
            * p.mass;
        let kr: f64 = p
            .full_spins(dt)
            .iter()
            .map(|w| w.norm_squared())
            .sum::<f64>()
            * 0.5
            * p.inertia;
        let correction = -dt * dt / 8.0
            * (p.forces.iter().map(|f| f.norm_squared()).sum::<f64>() / p.mass
                + p.torques.iter().map(|t| t.norm_squared()).sum::<f64>() / p.inertia);
        let mut elastic_normal = 0.0;
        for &[i, j] in &self.lists.pairs.pairs {
            let xi = 2.0 * r - (p.positions[i as usize] - p.positions[j as usize]).norm();
            if xi > 0.0 {
                elastic_normal += self.normal_pair.energy(xi);
            }
        }
        let centre = self.motion.centre;
        for (x, &region) in p.positions.iter().zip(&p.region) {
            self.walls.within(region, &(x - centre), r, |touch| {
                elastic_normal += self.normal_wall.energy(r - touch.gap);
            });
        }
        let potential_gravity = -p.mass * p.positions.iter().map(|x| p.gravity.dot(x)).sum::<f64>();
        (kt, kr, correction, elastic_normal, potential_gravity)
    }

    /// As `stored_of_identical_grains`, each grain with its own mass, radius and constants.
    fn stored_of_grains(&self, g: &super::grains::PerGrain) -> (f64, f64, f64, f64, f64) {
        let p = &self.particles;
        let dt = self.constants.dt;
        let weighted = |v: &[Vec3], w: &[f64]| -> f64 {
            v.iter().zip(w).map(|(v, w)| v.norm_squared() * w).sum()
        };
        let kt = 0.5 * weighted(&p.full_velocities(dt), &g.mass);
        let kr = 0.5 * weighted(&p.full_spins(dt), &g.inertia);
        let inverse = |m: &[f64]| -> Vec<f64> { m.iter().map(|m| 1.0 / m).collect() };
        let correction = -dt * dt / 8.0
            * (weighted(&p.forces, &inverse(&g.mass)) + weighted(&p.torques, &inverse(&g.inertia)));
        let mut elastic_normal =
            super::grains::pair_elastic_energy::<N>(g, &self.lists.pairs.pairs, &p.positions);
        let centre = self.motion.centre;
        for (i, (x, &region)) in p.positions.iter().zip(&p.region).enumerate() {
            let r = g.radius[i];
            let law = N::new(&g.wall(i));
            self.walls.within(region, &(x - centre), r, |touch| {
                elastic_normal += law.energy(r - touch.gap);
            });
        }
        let potential_gravity = -p
            .positions
            .iter()
            .zip(&g.mass)
            .map(|(x, m)| m * p.gravity.dot(x))
            .sum::<f64>();
        (kt, kr, correction, elastic_normal, potential_gravity)
    }
}

/// The contact point's velocity of a pair's record, from the bodies' velocities `vi`, `vj` and
/// their spins and torques `[w_i, w_j, t_i, t_j]`, the spins advanced by `spin` times the torques.
#[inline(always)]
pub(super) fn pair_velocity<T: TangentialLaw>(
    c: &Dissipative,
    vi: &Vec3,
    vj: &Vec3,
    [wi, wj, ti, tj]: [&Vec3; 4],
    spin: f64,
) -> Vec3 {
    if T::ENABLED {
        let spins = wi + wj + (ti + tj) * spin;
        vi - vj - spins.cross(&c.n) * c.arm
    } else {
        vi - vj
    }
}

/// The contact point's velocity of a wall contact's record (the wall's own velocity aside),
/// the body's velocity and spin advanced by `kick` times its force and `spin` times its torque.
#[inline(always)]
pub(super) fn wall_velocity<T: TangentialLaw>(
    c: &Dissipative,
    v: &Vec3,
    f: &Vec3,
    w: &Vec3,
    t: &Vec3,
    kick: f64,
    spin: f64,
) -> Vec3 {
    let vi = v + f * kick;
    if T::ENABLED {
        vi - (w + t * spin).cross(&c.n) * c.arm
    } else {
        vi
    }
}

/// A record's dissipative work over a half step in which its contact point moved by `dr`, by
/// class (normal, tangential sticking, sliding), as the books subtract it (`work`). The class
/// a tangential term does not go to gets zero: no branch on whether the contact slides.
#[inline(always)]
pub(super) fn work_terms<T: TangentialLaw>(c: &Dissipative, dr: &Vec3) -> [f64; 3] {
    let normal = 0.5 * c.normal * c.n.dot(dr);
    if !T::ENABLED {
        return [normal, 0.0, 0.0];
    }
    let tangential = 0.5 * c.tangential.dot(dr);
    if c.sliding {
        [normal, 0.0, tangential]
    } else {
        [normal, tangential, 0.0]
    }
}

/// Books a record's work terms (`work_terms`) into `sums`: the class a term does not go to
/// gets zero subtracted, which leaves it as it is, to the bit.
#[inline(always)]
pub(super) fn subtract<T: TangentialLaw>(sums: &mut [f64; 3], terms: &[f64; 3]) {
    sums[0] -= terms[0];
    if T::ENABLED {
        sums[1] -= terms[1];
        sums[2] -= terms[2];
    }
}

/// Books a record's dissipative work over a half step in which its contact point moved by `dr`,
/// by class (normal, tangential sticking, sliding).
#[inline(always)]
pub(super) fn work<T: TangentialLaw>(sums: &mut [f64; 3], c: &Dissipative, dr: &Vec3) {
    subtract::<T>(sums, &work_terms::<T>(c, dr));
}

/// Set by a test to make large scenes book their records in the serial pass.
#[cfg(test)]
static SERIAL_BOOKS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Records per work item of the books' parallel pass.
const RECORD_CHUNK: usize = 2048;

/// Each record's work terms over the half step after (`dr`: its contact point's displacement
/// over it) into `terms`, in chunks on the pool: the books then sum them in the records' order
/// (`records`, list by list), as a pass over the records would (the same bits).
fn terms_in_parallel<'a, T: TangentialLaw>(
    terms: &mut Vec<[f64; 3]>,
    records: impl Iterator<Item = &'a [Dissipative]>,
    dr: impl Fn(&Dissipative) -> Vec3 + Sync,
) {
    use rayon::prelude::*;
    let chunks: Vec<&[Dissipative]> = records.flat_map(|r| r.chunks(RECORD_CHUNK)).collect();
    terms.resize(chunks.iter().map(|c| c.len()).sum(), [0.0; 3]);
    let mut rest = &mut terms[..];
    let mut work = Vec::with_capacity(chunks.len());
    for c in chunks {
        let (mine, others) = std::mem::take(&mut rest).split_at_mut(c.len());
        rest = others;
        work.push((mine, c));
    }
    work.into_par_iter().for_each(|(terms, records)| {
        for (t, c) in terms.iter_mut().zip(records) {
            *t = work_terms::<T>(c, &dr(c));
        }
    });
}

#[cfg(test)]
mod tests {

    fn books(serial: bool) -> String {
        super::SERIAL_BOOKS.store(serial, std::sync::atomic::Ordering::Relaxed);
        let (_, mut sim) = crate::engine::pressed::pressed_bed();
        sim.steps(10).unwrap();
        super::SERIAL_BOOKS.store(false, std::sync::atomic::Ordering::Relaxed);
        format!("{:?}", sim.energy())
    }

    #[test]
    fn large_scenes_book_on_the_pool_what_the_serial_pass_books() {
        let (pool, serial) = (books(false), books(true));
        assert!(!pool.contains("contacts: 0,"), "no contacts: {pool}");
        assert!(pool == serial, "the books differ:\n{pool}\n{serial}");
    }
}

//! The pair stage: every listed pair's contact force, serially or, for large scenes, in
//! fixed-size blocks of grains on the thread pool.

use std::marker::PhantomData;

use super::contact::{ContactForce, Dissipative, Kernel, Tally};
use super::pair_batch::Sink;
use super::sizes::{Alike, Sizes};
use super::state::{Accumulation, Kinematics};
use crate::contact::{History, NormalLaw, TangentialLaw};
use crate::neighbor::PairList;
use crate::Vec3;

/// Grains per block of the parallel pair stage (`pair_forces_parallel`): a 32nd of the scene's
/// grains, at least `MIN_PAIR_BLOCK`. Blocks set by the grains' count alone keep the results
/// independent of the thread count; 32 of them share the threads evenly (a 10^4-grain damper in
/// blocks of 4096 had three, at best 1.76x on two threads), and blocks as large as this keep most
/// pairs within one (a formed 10^5 layer's pairs cross to a later block: 14% at 4096 grains, 52%
/// at 1024, each one more write and read).
fn pair_block(grains: usize) -> usize {
    grains.div_ceil(32).max(MIN_PAIR_BLOCK)
}
const MIN_PAIR_BLOCK: usize = 1024;

/// Adds every listed pair's contact force to `acc` and its record to `active`.
pub(crate) fn pair_forces<'g, N: NormalLaw, T: TangentialLaw, G: Sizes<'g>>(
    kernel: &Kernel<N, T>,
    sizes: G,
    list: &mut PairList,
    s: &Kinematics,
    acc: &mut Accumulation,
    active: &mut Vec<Dissipative>,
    tally: &mut Tally,
) {
    struct Serial<'a, 'b, T, G> {
        acc: &'a mut Accumulation<'b>,
        active: &'a mut Vec<Dissipative>,
        sizes: G,
        tangential: PhantomData<T>,
    }
    impl<'g, T: TangentialLaw, G: Sizes<'g>> Sink for Serial<'_, '_, T, G> {
        #[inline(always)]
        fn contact(&mut self, _: usize, c: ContactForce) {
            let (iu, ju) = (c.contact.i as usize, c.contact.j as usize);
            let acc = &mut *self.acc;
            acc.forces[iu] += c.force;
            acc.forces[ju] -= c.force;
            if T::ENABLED {
                acc.torques[iu] += c.torque;
                acc.torques[ju] += match self.sizes.grains() {
                    None => c.torque,
                    Some(_) => c.torque_j,
                };
            }
            acc.mark(iu);
            acc.mark(ju);
            self.active.push(c.contact);
        }
    }
    let mut sink = Serial::<T, G> {
        acc,
        active,
        sizes,
        tangential: PhantomData,
    };
    kernel.pairs(
        sizes,
        &list.pairs,
        &mut list.history,
        &mut list.live,
        (&mut list.due, list.clock),
        s,
        tally,
        &mut sink,
    );
}

/// The parallel stage's scratch, kept from step to step so that a step allocates nothing (a
/// large scene's blocks hold hundreds of kilobytes of records each).
#[derive(Default)]
pub(crate) struct Blocks {
    /// Each block's contact records, in pair order: the books read them there.
    records: Vec<Vec<Dissipative>>,
    /// Each block's forces and torques on grains of later blocks, by block, in pair order.
    deferred: Vec<Vec<(u32, Vec3, Vec3)>>,
}

impl Blocks {
    /// The last parallel evaluation's contact records, block by block: in pair order.
    pub fn records(&self) -> impl Iterator<Item = &[Dissipative]> {
        self.records.iter().map(|r| &r[..])
    }
}

/// A block's pairs: each contact's force added to its grains where the block owns them (its
/// range of grains, `lo` on), deferred where it does not.
struct Owned<'a, T> {
    lo: usize,
    forces: &'a mut [Vec3],
    torques: &'a mut [Vec3],
    deferred: &'a mut Vec<(u32, Vec3, Vec3)>,
    active: &'a mut Vec<Dissipative>,
    tangential: PhantomData<T>,
}

impl<T: TangentialLaw> Sink for Owned<'_, T> {
    #[inline(always)]
    fn contact(&mut self, _: usize, c: ContactForce) {
        // the list's pairs are (i, j) with i < j, i in the block
        let (iu, ju) = (
            c.contact.i as usize - self.lo,
            c.contact.j as usize - self.lo,
        );
        self.forces[iu] += c.force;
        if T::ENABLED {
            self.torques[iu] += c.torque;
        }
        if ju < self.forces.len() {
            self.forces[ju] -= c.force;
            if T::ENABLED {
                self.torques[ju] += c.torque;
            }
        } else {
            self.deferred.push((c.contact.j, -c.force, c.torque));
        }
        self.active.push(c.contact);
    }
}

/// The pair stage for large scenes: the grains in blocks of `pair_block` (fixed by their count,
/// so partial sums are always formed the same way, whatever the thread count), each block's
/// pairs (those whose first grain is in it: the list is sorted) on the pool, adding to the
/// accumulators of the block's own grains as the serial stage does and keeping its forces on
/// later blocks' grains, which each later block then adds, block by block, also on the pool.
/// Insertion numbers large scenes' grains in cell order (`insert::in_box`), so most pairs stay
/// within a block or reach only the next few.
#[allow(clippy::too_many_arguments)]
pub(crate) fn pair_forces_parallel<N: NormalLaw, T: TangentialLaw>(
    kernel: &Kernel<N, T>,
    list: &mut PairList,
    blocks: &mut Blocks,
    s: &Kinematics,
    acc: &mut Accumulation,
    tally: &mut Tally,
) {
    use rayon::prelude::*;
    let n = acc.forces.len();
    let block = pair_block(n);
    let count = n.div_ceil(block);
    blocks.records.resize_with(count, Vec::new);
    blocks.deferred.resize_with(count, Vec::new);
    let clock = list.clock;
    // each block's share of every per-pair and per-grain array, split off in turn
    struct Work<'a> {
        lo: usize,
        pairs: &'a [[u32; 2]],
        history: &'a mut [History],
        live: &'a mut [bool],
        due: &'a mut [f64],
        forces: &'a mut [Vec3],
        torques: &'a mut [Vec3],
        records: &'a mut Vec<Dissipative>,
        deferred: &'a mut Vec<(u32, Vec3, Vec3)>,
    }
    let mut work = Vec::with_capacity(count);
    let (mut pairs, mut history, mut live, mut due) = (
        &list.pairs[..],
        &mut list.history[..],
        &mut list.live[..],
        &mut list.due[..],
    );
    let (mut forces, mut torques) = (&mut acc.forces[..], &mut acc.torques[..]);
    for (b, (records, deferred)) in blocks
        .records
        .iter_mut()
        .zip(blocks.deferred.iter_mut())
        .enumerate()
    {
        let hi = ((b + 1) * block).min(n);
        let m = pairs.partition_point(|p| (p[0] as usize) < hi);
        let grains = hi - b * block;
        let (p, rest) = pairs.split_at(m);
        pairs = rest;
        let (h, rest) = std::mem::take(&mut history).split_at_mut(m);
        history = rest;
        let (l, rest) = std::mem::take(&mut live).split_at_mut(m);
        live = rest;
        let (d, rest) = std::mem::take(&mut due).split_at_mut(m);
        due = rest;
        let (f, rest) = std::mem::take(&mut forces).split_at_mut(grains);
        forces = rest;
        let (t, rest) = std::mem::take(&mut torques).split_at_mut(grains);
        torques = rest;
        work.push(Work {
            lo: b * block,
            pairs: p,
            history: h,
            live: l,
            due: d,
            forces: f,
            torques: t,
            records,
            deferred,
        });
    }
    let parts: Vec<Tally> = work
        .into_par_iter()
        .map(|w| {
            let mut part = Tally::default();
            w.records.clear();
            w.deferred.clear();
            let mut sink = Owned::<T> {
                lo: w.lo,
                forces: w.forces,
                torques: w.torques,
                deferred: w.deferred,
                active: w.records,
                tangential: PhantomData,
            };
            kernel.pairs(
                Alike,
                w.pairs,
                w.history,
                w.live,
                (w.due, clock),
                s,
                &mut part,
                &mut sink,
            );
            // by the block they go to, each block's in pair order
            w.deferred.sort_by_key(|d| d.0 as usize / block);
            part
        })
        .collect();
    // each block's grains take what earlier blocks kept for them, block by block
    let deferred = &blocks.deferred;
    acc.forces
        .par_chunks_mut(block)
        .zip(acc.torques.par_chunks_mut(block))
        .enumerate()
        .for_each(|(b, (forces, torques))| {
            let lo = b * block;
            for from in &deferred[..b] {
                let start = from.partition_point(|d| (d.0 as usize) < lo);
                let end = from.partition_point(|d| (d.0 as usize) < lo + block);
                for &(j, f, t) in &from[start..end] {
                    forces[j as usize - lo] += f;
                    if T::ENABLED {
                        torques[j as usize - lo] += t;
                    }
                }
            }
        });
    for (part, records) in parts.iter().zip(&blocks.records) {
        tally.absorb(part);
        if acc.tracks() {
            for c in records {
                acc.mark(c.i as usize);
                acc.mark(c.j as usize);
            }
        }
    }
}

#[cfg(test)]
thread_local! {
    /// Set by a test to make large scenes take the serial pair stage (on its own thread).
    pub(crate) static SERIAL_PAIRS: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

#[cfg(test)]
mod tests {
    use crate::engine::State;
    use crate::{Scene, Simulation, Vec3};

    /// The grains' forces and torques after one evaluation from `state`, with the parallel or
    /// the serial pair stage, and the evaluation's books.
    fn evaluated(scene: &Scene, state: &State, serial: bool) -> (Vec<Vec3>, Vec<Vec3>, String) {
        super::SERIAL_PAIRS.set(serial);
        let mut sim = Simulation::with_state(scene, state.clone()).unwrap();
        sim.steps(2).unwrap();
        super::SERIAL_PAIRS.set(false);
        let s = sim.snapshot();
        let v = |a: &[[f64; 3]]| a.iter().map(|x| Vec3::from(*x)).collect();
        let e = sim.energy();
        (
            v(&s.forces),
            v(&s.torques),
            format!("{} {}", e.contacts, e.wall_contacts),
        )
    }

    #[test]
    fn the_parallel_pair_stage_adds_what_the_serial_stage_adds() {
        let (scene, sim) = crate::engine::pressed::pressed_bed();
        let poured = State {
            positions: sim.positions().to_vec(),
            velocities: sim.velocities(),
            angular_velocities: sim.angular_velocities(),
        };
        // and the same grains numbered at random: most pairs then cross blocks
        let mut order: Vec<usize> = (0..poured.positions.len()).collect();
        let mut x = 0x9e3779b97f4a7c15u64;
        for k in (1..order.len()).rev() {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            order.swap(k, (x % (k as u64 + 1)) as usize);
        }
        let pick = |v: &[Vec3]| order.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let shuffled = State {
            positions: pick(&poured.positions),
            velocities: pick(&poured.velocities),
            angular_velocities: pick(&poured.angular_velocities),
        };
        for state in [&poured, &shuffled] {
            let (f, t, books) = evaluated(&scene, state, false);
            let (sf, st, serial_books) = evaluated(&scene, state, true);
            assert_eq!(books, serial_books);
            let contacts: usize = books.split(' ').next().unwrap().parse().unwrap();
            assert!(
                contacts > state.positions.len(),
                "too few contacts: {books}"
            );
            let largest = sf.iter().map(|v| v.norm()).fold(0.0, f64::max);
            let worst = |a: &[Vec3], b: &[Vec3]| {
                a.iter()
                    .zip(b)
                    .map(|(x, y)| (x - y).norm())
                    .fold(0.0, f64::max)
            };
            // the same terms summed in another order: they differ by rounding only
            assert!(
                worst(&f, &sf) <= 1e-12 * largest,
                "forces {} of {largest}",
                worst(&f, &sf)
            );
            let largest = st.iter().map(|v| v.norm()).fold(0.0, f64::max);
            assert!(
                worst(&t, &st) <= 1e-12 * largest,
                "torques {} of {largest}",
                worst(&t, &st)
            );
        }
    }
}

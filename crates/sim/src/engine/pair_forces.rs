//! The pair stage: every listed pair's contact force, serially or, for large scenes, in
//! fixed-size chunks on the thread pool.

use std::marker::PhantomData;

use super::contact::{ContactForce, Dissipative, Kernel, Tally};
use super::pair_batch::Sink;
use super::sizes::{Alike, Sizes};
use super::state::{Accumulation, Kinematics};
use crate::contact::{NormalLaw, TangentialLaw};
use crate::neighbor::PairList;
use crate::Vec3;

/// Pairs per parallel work item: fixed, so partial sums are always formed the same way.
const PAIR_CHUNK: usize = 4096;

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

/// The parallel stage's chunk: each pair's force and torque in its slot.
struct Slots<'a> {
    slots: &'a mut [(Vec3, Vec3)],
    active: &'a mut Vec<Dissipative>,
}

impl Sink for Slots<'_> {
    #[inline(always)]
    fn contact(&mut self, m: usize, c: ContactForce) {
        self.slots[m] = (c.force, c.torque);
        self.active.push(c.contact);
    }
}

/// The pair stage for large scenes: fixed-size chunks of pairs in parallel, each writing its
/// own force slots (`slots`) and tally, then every particle gathers its pairs in pair order.
/// The chunking does not depend on the thread count, so neither do the results. With
/// `sparse`, only touched particles are written (their accumulators start at zero); otherwise
/// every accumulator is set to `weight` plus its pair forces.
#[allow(clippy::too_many_arguments)]
pub(crate) fn pair_forces_parallel<N: NormalLaw, T: TangentialLaw>(
    kernel: &Kernel<N, T>,
    list: &mut PairList,
    slots: &mut Vec<(Vec3, Vec3)>,
    records: &mut Vec<Vec<Dissipative>>,
    s: &Kinematics,
    acc: &mut Accumulation,
    active: &mut Vec<Dissipative>,
    tally: &mut Tally,
    sparse: bool,
    weight: Vec3,
) {
    use rayon::prelude::*;
    let (pairs, clock) = (&list.pairs, list.clock);
    slots.resize(pairs.len(), (Vec3::zeros(), Vec3::zeros()));
    records.resize_with(pairs.len().div_ceil(PAIR_CHUNK), Vec::new);
    let parts: Vec<Tally> = pairs
        .par_chunks(PAIR_CHUNK)
        .zip(list.history.par_chunks_mut(PAIR_CHUNK))
        .zip(list.live.par_chunks_mut(PAIR_CHUNK))
        .zip(list.due.par_chunks_mut(PAIR_CHUNK))
        .zip(slots.par_chunks_mut(PAIR_CHUNK))
        .zip(records.par_iter_mut())
        .map(|(((((pairs, history), live), due), slots), records)| {
            let mut part = Tally::default();
            slots.fill((Vec3::zeros(), Vec3::zeros()));
            records.clear();
            let mut sink = Slots {
                slots,
                active: records,
            };
            kernel.pairs(
                Alike,
                pairs,
                history,
                live,
                (due, clock),
                s,
                &mut part,
                &mut sink,
            );
            part
        })
        .collect();
    active.reserve(records.iter().map(Vec::len).sum());
    for (part, chunk_active) in parts.iter().zip(records.iter()) {
        tally.absorb(part);
        active.extend_from_slice(chunk_active);
    }
    let (start, incident, slots) = (&list.incident_start, &list.incident, &*slots);
    // the sum of particle i's pair forces and torques, in pair order
    let gather = |i: usize| {
        let (mut f, mut t) = (Vec3::zeros(), Vec3::zeros());
        for &e in &incident[start[i] as usize..start[i + 1] as usize] {
            let (force, torque) = slots[(e >> 1) as usize];
            if e & 1 == 0 {
                f += force;
            } else {
                f -= force;
            }
            if T::ENABLED {
                t += torque;
            }
        }
        (f, t)
    };
    if sparse {
        for c in active.iter() {
            acc.mark(c.i as usize);
            acc.mark(c.j as usize);
        }
        let sums: Vec<(Vec3, Vec3)> = acc
            .touched
            .par_iter()
            .map(|&i| gather(i as usize))
            .collect();
        for (k, (f, t)) in sums.into_iter().enumerate() {
            let i = acc.touched[k] as usize;
            acc.forces[i] += f;
            acc.torques[i] += t;
        }
    } else {
        acc.forces
            .par_iter_mut()
            .zip(acc.torques.par_iter_mut())
            .enumerate()
            .for_each(|(i, (f, t))| {
                let (pf, pt) = gather(i);
                *f = weight + pf;
                *t = pt;
            });
    }
}

//! The wall stage: each particle near a wall against the walls it overlaps, and the tangential
//! histories of particle-wall contacts, kept by (particle, wall id).

use super::contact::{ContactForce, Dissipative, Kernel, Tally, WallMotion};
use super::sizes::Sizes;
use super::state::{Accumulation, Kinematics};
use crate::contact::{History, NormalLaw, TangentialLaw};
use crate::walls::{Touch, Walls};
use crate::Vec3;

/// Live particle-wall contacts of the last evaluation, sorted by (particle, contact key).
#[derive(Clone, Debug, Default)]
pub(crate) struct WallContacts {
    pub ids: Vec<(u32, u32)>,
    pub history: Vec<History>,
    next_ids: Vec<(u32, u32)>,
    next_history: Vec<History>,
    touches: Vec<Touch>,
}

impl WallContacts {
    /// From (particle, key) ids and their histories, in any order.
    pub fn from_entries(mut entries: Vec<((u32, u32), History)>) -> WallContacts {
        entries.sort_by_key(|e| e.0);
        let (ids, history) = entries.into_iter().unzip();
        WallContacts {
            ids,
            history,
            ..WallContacts::default()
        }
    }
}

/// This evaluation's wall forces and contacts, per wall id.
pub(crate) struct WallOutcome<'a> {
    pub per_wall: &'a mut [Vec3],
    /// Contacts per wall id.
    pub per_wall_contacts: &'a mut [u32],
}

/// Adds the force of every wall contact of the particles in `near` (ascending) to `acc`, its
/// record to `active`, and its force to `out.per_wall`; releases the histories of contacts
/// that opened.
#[allow(clippy::too_many_arguments)]
pub(crate) fn wall_forces<'g, N: NormalLaw, T: TangentialLaw, W: Walls, G: Sizes<'g>>(
    kernel: &Kernel<N, T>,
    sizes: G,
    walls: &W,
    near: &[u32],
    due: (&mut [f64], f64, f64),
    listed: (&[u32], &[u32]),
    motion: &WallMotion,
    s: &Kinematics,
    acc: &mut Accumulation,
    store: &mut WallContacts,
    active: &mut Vec<Dissipative>,
    tally: &mut Tally,
    out: &mut WallOutcome,
) {
    out.per_wall.fill(Vec3::zeros());
    out.per_wall_contacts.fill(0);
    let WallContacts {
        ids,
        history,
        next_ids,
        next_history,
        touches,
    } = store;
    next_ids.clear();
    next_history.clear();
    let mut old = 0;
    // the spring's energy is lost when a contact opens
    let release = |old: &mut usize, tally: &mut Tally| {
        tally.tangential += history[*old].energy;
        *old += 1;
    };
    let carries = T::ENABLED && walls.carries_history();
    let (mut taken, mut found): (Vec<bool>, Vec<Option<usize>>) = (Vec::new(), Vec::new());
    let (listed, starts) = listed;
    let (due, clock, cap) = due;
    debug_assert_eq!(due.len(), near.len());
    #[cfg(test)]
    let clock = match super::pair_batch::EVERY_ONE_DUE.get() {
        true => f64::INFINITY,
        false => clock,
    };
    for (k, &i) in near.iter().enumerate() {
        // a particle that cannot have reached a wall since it was last looked at is passed
        // over (`Lists::wall_due`): it holds no wall contact (one that touches is due at once)
        if clock < due[k] {
            continue;
        }
        while old < ids.len() && ids[old].0 < i {
            release(&mut old, tally);
        }
        let iu = i as usize;
        let rel = s.positions[iu] - motion.centre;
        touches.clear();
        let mine = &listed[starts[k] as usize..starts[k + 1] as usize];
        let radius = sizes.grains().map_or(kernel.radius, |g| g.radius[iu]);
        let clear = walls.within_listed(s.region[iu], &rel, radius, mine, |t| touches.push(t));
        // it cannot touch a wall before it moves from where it is to a radius of the nearest
        // one (nor one not listed before the cap; a NaN left as it is), a little less for the
        // rounding; one touching gets a time already passed
        let until = clock + (clear - radius);
        let until = if until > cap { cap } else { until };
        due[k] = until - 1e-9 * radius;
        if carries {
            // a particle's old contacts are ids[lo..hi]; a new contact takes its own history,
            // else that of an old one it has slid over from (a neighbouring feature)
            let lo = old;
            while old < ids.len() && ids[old].0 == i {
                old += 1;
            }
            let hi = old;
            taken.clear();
            taken.resize(hi - lo, false);
            found.clear();
            found.extend(touches.iter().map(|t| {
                let k = (lo..hi).find(|&k| ids[k].1 == t.key)?;
                taken[k - lo] = true;
                Some(k)
            }));
            for (n, t) in touches.iter().enumerate() {
                if found[n].is_none() {
                    found[n] =
                        (lo..hi).find(|&k| !taken[k - lo] && walls.adjacent(ids[k].1, t.key));
                    if let Some(k) = found[n] {
                        taken[k - lo] = true;
                    }
                }
            }
            for k in lo..hi {
                if !taken[k - lo] {
                    tally.tangential += history[k].energy;
                }
            }
            for (n, t) in touches.iter().enumerate() {
                let mut h = found[n].map(|k| history[k]).unwrap_or_default();
                let c = kernel.wall(sizes, iu, t, motion, s, Some(&mut h), tally);
                next_ids.push((i, t.key));
                next_history.push(h);
                book(&c, iu, t, true, acc, out, active);
            }
            continue;
        }
        for t in touches.iter() {
            let mut h = History::default();
            if T::ENABLED {
                while old < ids.len() && ids[old].0 == i && ids[old].1 < t.key {
                    release(&mut old, tally);
                }
                if old < ids.len() && ids[old] == (i, t.key) {
                    h = history[old];
                    old += 1;
                }
            }
            let c = kernel.wall(sizes, iu, t, motion, s, T::ENABLED.then_some(&mut h), tally);
            if T::ENABLED {
                next_ids.push((i, t.key));
                next_history.push(h);
            }
            book(&c, iu, t, T::ENABLED, acc, out, active);
        }
        while old < ids.len() && ids[old].0 == i {
            release(&mut old, tally);
        }
    }
    while old < ids.len() {
        release(&mut old, tally);
    }
    std::mem::swap(ids, next_ids);
    std::mem::swap(history, next_history);
}

/// Adds one wall contact's force (and torque, with friction) to particle `iu`, its wall's books
/// and the step's dissipative records.
#[inline(always)]
fn book(
    c: &ContactForce,
    iu: usize,
    t: &Touch,
    torque: bool,
    acc: &mut Accumulation,
    out: &mut WallOutcome,
    active: &mut Vec<Dissipative>,
) {
    if torque {
        acc.torques[iu] += c.torque;
    }
    acc.mark(iu);
    acc.forces[iu] += c.force;
    out.per_wall[t.wall as usize] += c.force;
    out.per_wall_contacts[t.wall as usize] += 1;
    active.push(c.contact);
}

//! The wall stage: each particle near a wall against the walls it overlaps, and the tangential
//! histories of particle-wall contacts, kept by (particle, wall id).

use super::contact::{Dissipative, Kernel, Tally, WallMotion};
use super::state::{Accumulation, Kinematics};
use crate::contact::{History, NormalLaw, TangentialLaw};
use crate::walls::{Touch, WallId, Walls};
use crate::Vec3;

/// Live particle-wall contacts of the last evaluation, sorted by (particle, wall).
#[derive(Clone, Debug, Default)]
pub(crate) struct WallContacts {
    pub ids: Vec<(u32, WallId)>,
    pub history: Vec<History>,
    next_ids: Vec<(u32, WallId)>,
    next_history: Vec<History>,
    touches: Vec<Touch>,
}

impl WallContacts {
    /// From (particle, wall) ids and their histories, in any order.
    pub fn from_entries(mut entries: Vec<((u32, WallId), History)>) -> WallContacts {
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
pub(crate) fn wall_forces<N: NormalLaw, T: TangentialLaw, W: Walls>(
    kernel: &Kernel<N, T>,
    walls: &W,
    near: &[u32],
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
    for &i in near {
        while old < ids.len() && ids[old].0 < i {
            release(&mut old, tally);
        }
        let iu = i as usize;
        let rel = s.positions[iu] - motion.centre;
        touches.clear();
        walls.within(s.region[iu], &rel, kernel.radius, |t| touches.push(t));
        for t in touches.iter() {
            let mut h = History::default();
            if T::ENABLED {
                while old < ids.len() && ids[old].0 == i && ids[old].1 < t.wall {
                    release(&mut old, tally);
                }
                if old < ids.len() && ids[old] == (i, t.wall) {
                    h = history[old];
                    old += 1;
                }
            }
            let c = kernel.wall(iu, t, motion, s, T::ENABLED.then_some(&mut h), tally);
            if T::ENABLED {
                next_ids.push((i, t.wall));
                next_history.push(h);
                acc.torques[iu] += c.torque;
            }
            acc.mark(iu);
            acc.forces[iu] += c.force;
            out.per_wall[t.wall as usize] += c.force;
            out.per_wall_contacts[t.wall as usize] += 1;
            active.push(c.contact);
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

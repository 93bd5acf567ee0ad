//! Snapshots: the engine's whole f64 state out, and back in, so a run resumes bit-identically.

use super::wall_forces::WallContacts;
use super::Engine;
use crate::contact::{NormalLaw, TangentialLaw};
use crate::snapshot::{pack, pack_history, unpack, unpack_history, Snapshot};
use crate::walls::Walls;
use crate::Vec3;

impl<N: NormalLaw, T: TangentialLaw, W: Walls> Engine<N, T, W> {
    pub(super) fn snapshot(&self) -> Snapshot {
        let (p, dt) = (&self.particles, self.constants.dt);
        let lists = &self.lists;
        Snapshot {
            step: self.step,
            time: self.time(),
            dt,
            positions: pack(&p.positions),
            velocities: pack(&p.full_velocities(dt)),
            angular_velocities: pack(&p.full_spins(dt)),
            half_step_velocities: pack(&p.velocities),
            half_step_angular_velocities: pack(&p.spins),
            forces: pack(&p.forces),
            torques: pack(&p.torques),
            reference: pack(&lists.pairs.reference),
            pairs: lists.pairs.pairs.clone(),
            pair_history: pack_history(&lists.pairs.history),
            wall_contact_ids: self
                .wall_contacts
                .ids
                .iter()
                .map(|&(i, w)| [i, w])
                .collect(),
            wall_history: pack_history(&self.wall_contacts.history),
            accumulators: self.books.acc,
            list_builds: lists.pairs.builds,
            displacement_bound: lists.displacement_bound,
            box_reference: lists.box_reference.into(),
            wall_force: pack(&self.books.wall_force),
            wall_work: self.books.wall_work.clone(),
            wall_impulse: pack(&self.books.wall_impulse),
            contacts: self.books.contacts,
            wall_contacts: self.books.wall_contacts,
            max_overlap: self.books.max_overlap,
            container: self.container.state(),
            dissipated_by_contact: self.books.by_contact.clone(),
            pending_by_contact: self.books.pending_by_contact.clone(),
        }
    }

    /// Takes the state of a snapshot of the same scene, or says why it does not fit.
    pub(super) fn restore(&mut self, s: &Snapshot) -> Result<(), String> {
        let n = self.particles.len();
        let walls = self.walls.count();
        if s.pair_history.len() != s.pairs.len()
            || s.wall_contact_ids.len() != s.wall_history.len()
            || (!T::ENABLED && !s.wall_history.is_empty())
        {
            return Err("its contact histories do not fit the scene's friction setting".into());
        }
        if s.wall_force.len() != walls
            || s.wall_work.len() != walls
            || s.wall_impulse.len() != walls
        {
            return Err(format!(
                "it holds forces of {} walls but the scene's container has {walls}",
                s.wall_force.len()
            ));
        }
        if let Some(bad) = s
            .wall_contact_ids
            .iter()
            .find(|[i, w]| *i as usize >= n || *w as usize >= walls)
        {
            return Err(format!(
                "it names a contact of particle {} with wall {}, outside the scene's {n} particles and {walls} walls",
                bad[0], bad[1]
            ));
        }
        // the pair stages read the list as the engine builds it: (i, j), i < j, sorted (the
        // parallel stage splits it by first grain)
        let ordered = s.pairs.iter().all(|&[i, j]| i < j && (j as usize) < n)
            && s.pairs.windows(2).all(|w| w[0] < w[1]);
        if !ordered {
            return Err(format!(
                "its pair list is not one the engine builds: each pair (i, j) must have i < j < {n} \
                 and the pairs must be sorted"
            ));
        }
        let dt = self.constants.dt;
        let taken = if s.step == 0 { 0.0 } else { dt };
        let t = s.step as f64 * dt;
        self.motion = self.container.restore(s.container.as_ref(), t, taken, dt)?;
        self.step = s.step;
        let p = &mut self.particles;
        p.positions = unpack(&s.positions);
        p.velocities = unpack(&s.half_step_velocities);
        p.spins = unpack(&s.half_step_angular_velocities);
        p.forces = unpack(&s.forces);
        p.torques = unpack(&s.torques);
        // the particles that felt a force at the snapshot's step; fresh accumulators
        p.touched = (0..n as u32)
            .filter(|&i| {
                p.forces[i as usize] != Vec3::zeros() || p.torques[i as usize] != Vec3::zeros()
            })
            .collect();
        p.stale_touched.clear();
        p.next_forces.fill(Vec3::zeros());
        p.next_torques.fill(Vec3::zeros());
        let lists = &mut self.lists;
        lists.pairs.reference = unpack(&s.reference);
        lists.pairs.pairs = s.pairs.clone();
        lists.pairs.history = unpack_history(&s.pair_history);
        lists.pairs.mark_live();
        lists.pairs.restart_clock();
        lists.pairs.builds = s.list_builds;
        lists.displacement_bound = s.displacement_bound;
        lists.box_reference = Vec3::from(s.box_reference);
        lists.find_near_wall(&self.particles, &self.walls);
        // the list was made at the last build, and the grains have moved since by this much
        lists.wall_clock = lists.displacement_bound;
        lists.last_centre = self.motion.centre;
        self.wall_contacts = WallContacts::from_entries(
            s.wall_contact_ids
                .iter()
                .map(|&[i, w]| (i, w))
                .zip(unpack_history(&s.wall_history))
                .collect(),
        );
        self.books.acc = s.accumulators;
        self.books.wall_force = unpack(&s.wall_force);
        self.books.wall_work.clone_from(&s.wall_work);
        self.books.wall_impulse = unpack(&s.wall_impulse);
        self.books.contacts = s.contacts;
        self.books.wall_contacts = s.wall_contacts;
        self.books.max_overlap = s.max_overlap;
        self.books.by_contact.clone_from(&s.dissipated_by_contact);
        self.books
            .pending_by_contact
            .clone_from(&s.pending_by_contact);
        if let Some(g) = &self.particles.grains {
            let list = &self.lists.pairs;
            let (ids, history) = (&self.wall_contacts.ids, &self.wall_contacts.history);
            let springs = &mut self.books.springs_by_contact;
            g.springs_by_type(
                springs,
                (&list.pairs, &list.history, &list.live),
                ids,
                history,
            );
        }
        super::integrate::refresh_velocity_range(&mut self.particles);
        Ok(())
    }
}

//! The engine: a step is named stages (integrate, neighbour lists, forces of pairs then walls,
//! books, checks), each in its own module. `Engine<N, T, W>` is monomorphised per contact-law
//! pair and wall kind; `Simulation` picks one from the scene.

mod books;
mod checks;
mod constants;
mod contact;
mod container;
mod grain_books;
mod grains;
mod integrate;
mod lists;
mod pair_batch;
mod pair_forces;
mod resume;
mod schedule;
mod simulation;
mod sizes;
mod state;
mod structure;
mod wall_forces;

#[cfg(test)]
pub(crate) mod pressed;

pub use constants::Constants;
pub use simulation::Simulation;
pub use state::State;

use books::Books;
use contact::WallMotion;
use contact::{Kernel, Tally};
use container::Container;
use lists::Lists;
use sizes::{Alike, Sizes};
use state::Particles;
use wall_forces::{WallContacts, WallOutcome};

use crate::contact::{NormalLaw, TangentialLaw};
use crate::energy::Accumulators;
use crate::error::SimError;
use crate::scene::Scene;
use crate::walls::{Outline, Walls};
use crate::Vec3;

/// Scenes with at least this many particles take the parallel paths (chosen by size only,
/// so a scene's results never depend on the machine's thread count).
pub const PARALLEL_PARTICLES: usize = 8192;

struct Engine<N: NormalLaw, T: TangentialLaw, W: Walls> {
    scene: Scene,
    constants: Constants,
    /// How the container moves: prescribed, or a body on a spring.
    container: Container,
    walls: W,
    outline: Outline,
    normal_pair: N,
    normal_wall: N,
    tangential_pair: T,
    tangential_wall: T,
    step: u64,
    particles: Particles,
    lists: Lists,
    wall_contacts: WallContacts,
    /// The walls' motion at the current step.
    motion: WallMotion,
    /// The parallel pair stage's scratch.
    pair_blocks: pair_forces::Blocks,
    /// The parallel wall stage's scratch.
    wall_runs: wall_forces::WallRuns,
    books: Books,
}

impl<N: NormalLaw, T: TangentialLaw, W: Walls> Engine<N, T, W> {
    fn new(
        scene: Scene,
        constants: Constants,
        walls: W,
        state: State,
        region: Vec<u32>,
    ) -> Engine<N, T, W> {
        let c = &constants.contacts;
        let radius = scene.particles.radius;
        let g = scene.time.gravity;
        let mut particles = Particles::new(
            state,
            region,
            radius,
            scene.particle_mass(),
            Vec3::new(g[0], g[1], g[2]),
        );
        // grains of different regions never meet, so a region's size decides the pair path
        let largest = particles
            .region
            .chunk_by(|a, b| a == b)
            .map(<[u32]>::len)
            .max();
        particles.grains = grains::PerGrain::of(&scene, constants.dt).map(Box::new);
        // grains that differ take the serial pair stage (its batches gather each pair's own
        // constants)
        particles.parallel_pairs =
            particles.grains.is_none() && largest.unwrap_or(0) >= PARALLEL_PARTICLES;
        let container = Container::of(&scene);
        let motion = container.start(constants.dt);
        let mut engine = Engine {
            container,
            outline: walls.outline(),
            normal_pair: N::new(&c.particle),
            normal_wall: N::new(&c.wall),
            tangential_pair: T::new(&c.particle),
            tangential_wall: T::new(&c.wall),
            step: 0,
            lists: Lists::new(2.0 * radius, scene.contact.skin * radius),
            wall_contacts: WallContacts::default(),
            pair_blocks: pair_forces::Blocks::default(),
            wall_runs: wall_forces::WallRuns::default(),
            motion,
            books: Books::for_walls(walls.count()),
            particles,
            walls,
            scene,
            constants,
        };
        engine
            .lists
            .rebuild(&engine.particles, &engine.walls, engine.motion.centre);
        let weight = engine.particles.weight;
        engine.particles.next_forces.fill(weight);
        if let Some(g) = &engine.particles.grains {
            let gravity = engine.particles.gravity;
            for (f, m) in engine.particles.next_forces.iter_mut().zip(&g.mass) {
                *f = gravity * *m;
            }
        }
        let wall_force = engine.compute_forces();
        let dt = engine.constants.dt;
        engine
            .container
            .push(&mut engine.motion, &wall_force, 0.0, dt, true);
        // from full-step to half-step velocities
        let p = &mut engine.particles;
        for i in 0..p.len() {
            let (kick, spin) = p.kicks(i, engine.constants.dt, 0.5);
            p.velocities[i] -= p.forces[i] * kick;
            p.spins[i] -= p.torques[i] * spin;
        }
        engine.books.acc = Accumulators {
            wall_force: wall_force.into(),
            ..Accumulators::default()
        };
        engine.book_dissipation(true);
        engine.books.acc.initial_energy = engine.energy().stored();
        integrate::refresh_velocity_range(&mut engine.particles);
        engine
    }

    fn time(&self) -> f64 {
        self.step as f64 * self.constants.dt
    }

    /// One velocity-Verlet step, in leapfrog form.
    fn step(&mut self) -> Result<(), SimError> {
        let dt = self.constants.dt;
        integrate::kick_drift(&mut self.particles, dt, T::ENABLED);
        self.step += 1;
        self.motion = self.container.advance(self.time(), dt);
        if self
            .lists
            .update(&self.particles, &self.walls, self.motion.centre, dt)
        {
            integrate::refresh_velocity_range(&mut self.particles);
        }
        let wall_force = self.compute_forces();
        let t = self.time();
        self.container
            .push(&mut self.motion, &wall_force, t, dt, false);
        self.book_step(&wall_force);
        self.check_overlap()
    }

    /// Forces and torques at the current step, pairs then walls, from positions and predicted velocities,
    /// accumulated onto the particles' next accumulators (which hold the weight) and then made
    /// current; `books.active` gets this evaluation's contacts. Returns the total force of the
    /// walls on the granulate.
    fn compute_forces(&mut self) -> Vec3 {
        // grains that differ are lent to the stages for the evaluation, so that the stages
        // know at compile time which kind of grains they see (`Sizes`)
        let grains = self.particles.grains.take();
        let wall_force = match grains.as_deref() {
            None => self.forces_of(Alike),
            Some(g) => self.forces_of(g),
        };
        self.particles.grains = grains;
        wall_force
    }

    /// `compute_forces` for grains `sizes`.
    fn forces_of<'g, G: Sizes<'g>>(&mut self, sizes: G) -> Vec3 {
        self.books.active.clear();
        let kernel = self.kernel(sizes.grains().is_some());
        let mut tally = Tally {
            max_overlap: self.books.max_overlap,
            ..Tally::default()
        };
        // grains that differ never take the parallel path (`Engine::new`)
        let parallel = self.particles.parallel_pairs;
        #[cfg(test)]
        let parallel = parallel && !pair_forces::SERIAL_PAIRS.get();
        let (state, mut acc) = self.particles.split(self.step);
        if parallel {
            pair_forces::pair_forces_parallel(
                &kernel,
                &mut self.lists.pairs,
                &mut self.pair_blocks,
                &state,
                &mut acc,
                &mut tally,
            );
        } else {
            pair_forces::pair_forces(
                &kernel,
                sizes,
                &mut self.lists.pairs,
                &state,
                &mut acc,
                &mut self.books.active,
                &mut tally,
            );
        }
        std::mem::swap(
            &mut self.books.wall_force,
            &mut self.books.wall_force_before,
        );
        let mut outcome = WallOutcome {
            per_wall: &mut self.books.wall_force,
            per_wall_contacts: &mut self.books.per_wall_contacts,
        };
        let due = (
            &mut self.lists.wall_due[..],
            self.lists.wall_clock,
            self.lists.wall_cap,
        );
        let listed = (&self.lists.listed[..], &self.lists.listed_starts[..]);
        self.books.pairs_in_blocks = parallel;
        #[cfg(test)]
        let parallel = parallel && !wall_forces::SERIAL_WALLS.get();
        self.books.walls_in_runs = parallel;
        wall_forces::wall_forces(
            &kernel,
            sizes,
            &self.walls,
            &self.lists.near_wall,
            due,
            listed,
            &self.motion,
            &state,
            &mut acc,
            &mut self.wall_contacts,
            parallel.then_some(&mut self.wall_runs),
            &mut self.books.active,
            &mut tally,
            &mut outcome,
        );
        let books = &mut self.books;
        let wall_contacts = books.per_wall_contacts.iter().sum();
        books.acc.dissipated_tangential += tally.tangential;
        books.acc.dissipated_sliding += tally.sliding;
        books.contacts = tally.contacts;
        books.sliding_contacts = tally.sliding_contacts;
        books.wall_contacts = wall_contacts;
        books.max_overlap = tally.max_overlap;
        books.before = tally.before;
        if let Some(g) = sizes.grains() {
            // the springs' share of this evaluation, by contact type: what they held before
            // less what they hold now (released springs hold nothing)
            let list = &self.lists.pairs;
            let (ids, history) = (&self.wall_contacts.ids, &self.wall_contacts.history);
            let now = &mut books.springs_now;
            g.springs_by_type(now, (&list.pairs, &list.history, &list.live), ids, history);
            books.by_contact.resize(now.len(), 0.0);
            books.springs_by_contact.resize(now.len(), 0.0);
            for (t, e) in now.iter().enumerate() {
                books.by_contact[t] += books.springs_by_contact[t] - e;
            }
            std::mem::swap(&mut books.springs_by_contact, &mut books.springs_now);
        }
        self.particles.finish_evaluation();
        self.books.wall_force.iter().sum()
    }

    /// The step's contact laws and constants (`differ`: grains that differ, whose kicks are
    /// their own).
    fn kernel(&self, differ: bool) -> Kernel<N, T> {
        let (dt, p) = (self.constants.dt, &self.particles);
        Kernel {
            normal_pair: self.normal_pair,
            normal_wall: self.normal_wall,
            tangential_pair: self.tangential_pair,
            tangential_wall: self.tangential_wall,
            radius: p.radius,
            dt: if self.step == 0 { 0.0 } else { dt },
            kick: 0.5 * dt / p.mass,
            spin: 0.5 * dt / p.inertia,
            // grains that differ have kicks of their own: the books then take the half step
            // before from the records
            book_before: !differ,
        }
    }
}

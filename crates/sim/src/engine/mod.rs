//! The engine: a step is named stages (integrate, neighbour lists, forces of pairs then walls,
//! books, checks), each in its own module. `Engine<N, T, W>` is monomorphised per contact-law
//! pair and wall kind; `Simulation` picks one from the scene.

mod books;
mod checks;
mod constants;
mod contact;
mod integrate;
mod lists;
mod pair_forces;
mod resume;
mod schedule;
mod state;
mod wall_forces;

pub use constants::Constants;
pub use state::State;

use books::Books;
use contact::WallMotion;
use contact::{Kernel, Tally};
use lists::Lists;
use state::Particles;
use wall_forces::{WallContacts, WallOutcome};

use crate::contact::{
    Frictionless, Hertz, NormalLaw, TangentialHistory, TangentialLaw, Viscoelastic,
};
use crate::drive::Drive;
use crate::energy::{Accumulators, EnergySample};
use crate::error::{SceneError, SimError};
use crate::observer::{Observer, Sampling, WallSample};
use crate::scene::{ContactModel, Scene};
use crate::snapshot::Snapshot;
use crate::walls::{BoxPlanes, Outline, WallInfo, Walls};
use crate::Vec3;

/// Scenes with at least this many particles take the parallel paths (chosen by size only,
/// so a scene's results never depend on the machine's thread count).
pub const PARALLEL_PARTICLES: usize = 8192;

struct Engine<N: NormalLaw, T: TangentialLaw, W: Walls> {
    scene: Scene,
    constants: Constants,
    drive: Drive,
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
    /// Per-pair force and torque of the parallel pair stage.
    pair_slots: Vec<(Vec3, Vec3)>,
    books: Books,
}

impl<N: NormalLaw, T: TangentialLaw, W: Walls> Engine<N, T, W> {
    fn new(scene: Scene, constants: Constants, walls: W, state: State) -> Engine<N, T, W> {
        let c = &constants.contacts;
        let radius = scene.particles.radius;
        let g = scene.time.gravity;
        let particles = Particles::new(
            state,
            radius,
            scene.particle_mass(),
            Vec3::new(g[0], g[1], g[2]),
        );
        let mut engine = Engine {
            drive: Drive::of(&scene),
            outline: walls.outline(),
            normal_pair: N::new(&c.particle),
            normal_wall: N::new(&c.wall),
            tangential_pair: T::new(&c.particle),
            tangential_wall: T::new(&c.wall),
            step: 0,
            lists: Lists::new(2.0 * radius, scene.contact.skin * radius),
            wall_contacts: WallContacts::default(),
            pair_slots: Vec::new(),
            motion: WallMotion::default(),
            books: Books {
                wall_force: vec![Vec3::zeros(); walls.count()],
                ..Books::default()
            },
            particles,
            walls,
            scene,
            constants,
        };
        engine.motion = WallMotion::of(&engine.drive, 0.0, 0.0, engine.constants.dt);
        engine
            .lists
            .rebuild(&engine.particles, &engine.walls, engine.motion.centre);
        let weight = engine.particles.weight;
        engine.particles.next_forces.fill(weight);
        let wall_force = engine.compute_forces();
        // from full-step to half-step velocities
        let p = &mut engine.particles;
        let (kick, spin) = (
            0.5 * engine.constants.dt / p.mass,
            0.5 * engine.constants.dt / p.inertia,
        );
        for i in 0..p.len() {
            p.velocities[i] -= p.forces[i] * kick;
            p.spins[i] -= p.torques[i] * spin;
        }
        engine.books.acc = Accumulators {
            wall_force: wall_force.into(),
            ..Accumulators::default()
        };
        engine.book_dissipation(true);
        engine.books.acc.initial_energy = engine.energy().stored();
        integrate::refresh_speed_bound(&mut engine.particles);
        engine
    }

    fn time(&self) -> f64 {
        self.step as f64 * self.constants.dt
    }

    /// One velocity-Verlet step, in leapfrog form.
    fn step(&mut self) -> Result<(), SimError> {
        let dt = self.constants.dt;
        let top_component = integrate::kick_drift(&mut self.particles, dt, T::ENABLED);
        self.step += 1;
        self.motion = WallMotion::of(&self.drive, self.time(), dt, dt);
        if self.lists.update(
            &self.particles,
            &self.walls,
            self.motion.centre,
            self.motion.velocity,
            top_component,
            dt,
        ) {
            integrate::refresh_speed_bound(&mut self.particles);
        }
        let wall_force = self.compute_forces();
        self.book_step(&wall_force);
        self.check_overlap()
    }

    /// Forces and torques at the current step, pairs then walls, from positions and predicted velocities,
    /// accumulated onto the particles' next accumulators (which hold the weight) and then made
    /// current; `books.active` gets this evaluation's contacts. Returns the total force of the
    /// walls on the granulate.
    fn compute_forces(&mut self) -> Vec3 {
        self.books.active.clear();
        let kernel = self.kernel();
        let mut tally = Tally {
            max_overlap: self.books.max_overlap,
            ..Tally::default()
        };
        let (sparse, weight) = (self.particles.sparse(), self.particles.weight);
        let parallel = self.particles.len() >= PARALLEL_PARTICLES;
        let (state, mut acc) = self.particles.split(self.step);
        if parallel {
            pair_forces::pair_forces_parallel(
                &kernel,
                &mut self.lists.pairs,
                &mut self.pair_slots,
                &state,
                &mut acc,
                &mut self.books.active,
                &mut tally,
                sparse,
                weight,
            );
        } else {
            pair_forces::pair_forces(
                &kernel,
                &mut self.lists.pairs,
                &state,
                &mut acc,
                &mut self.books.active,
                &mut tally,
            );
        }
        let mut outcome = WallOutcome {
            per_wall: &mut self.books.wall_force,
            contacts: 0,
        };
        wall_forces::wall_forces(
            &kernel,
            &self.walls,
            &self.lists.near_wall,
            &self.motion,
            &state,
            &mut acc,
            &mut self.wall_contacts,
            &mut self.books.active,
            &mut tally,
            &mut outcome,
        );
        let wall_contacts = outcome.contacts;
        let books = &mut self.books;
        books.acc.dissipated_tangential += tally.tangential;
        books.acc.dissipated_sliding += tally.sliding;
        books.contacts = tally.contacts;
        books.sliding_contacts = tally.sliding_contacts;
        books.wall_contacts = wall_contacts;
        books.max_overlap = tally.max_overlap;
        self.particles.finish_evaluation();
        self.books.wall_force.iter().sum()
    }

    fn kernel(&self) -> Kernel<N, T> {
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
        }
    }
}

/// What `Simulation` needs of an engine, whatever its contact laws.
trait Stepper: Send {
    fn step(&mut self) -> Result<(), SimError>;
    fn run_periods(
        &mut self,
        periods: u64,
        sampling: &Sampling,
        observer: &mut dyn Observer,
    ) -> Result<(), SimError>;
    fn check_health(&self) -> Result<(), SimError>;
    fn energy(&self) -> EnergySample;
    fn wall_sample(&self) -> WallSample;
    fn snapshot(&self) -> Snapshot;
    fn restore(&mut self, s: &Snapshot) -> Result<(), String>;
    fn step_index(&self) -> u64;
    fn positions(&self) -> &[Vec3];
    fn velocities(&self) -> Vec<Vec3>;
    fn angular_velocities(&self) -> Vec<Vec3>;
    fn forces(&self) -> &[Vec3];
    fn pairs(&self) -> &[[u32; 2]];
    fn list_builds(&self) -> u64;
    fn periods_done(&self) -> u64;
    fn sliding_contacts(&self) -> u32;
    fn walls(&self) -> Vec<WallInfo>;
}

impl<N: NormalLaw, T: TangentialLaw, W: Walls> Stepper for Engine<N, T, W> {
    fn step(&mut self) -> Result<(), SimError> {
        Engine::step(self)
    }
    fn run_periods(
        &mut self,
        periods: u64,
        sampling: &Sampling,
        observer: &mut dyn Observer,
    ) -> Result<(), SimError> {
        Engine::run_periods(self, periods, sampling, observer)
    }
    fn check_health(&self) -> Result<(), SimError> {
        Engine::check_health(self)
    }
    fn energy(&self) -> EnergySample {
        Engine::energy(self)
    }
    fn wall_sample(&self) -> WallSample {
        Engine::wall_sample(self)
    }
    fn snapshot(&self) -> Snapshot {
        Engine::snapshot(self)
    }
    fn restore(&mut self, s: &Snapshot) -> Result<(), String> {
        Engine::restore(self, s)
    }
    fn step_index(&self) -> u64 {
        self.step
    }
    fn positions(&self) -> &[Vec3] {
        &self.particles.positions
    }
    fn velocities(&self) -> Vec<Vec3> {
        self.particles.full_velocities(self.constants.dt)
    }
    fn angular_velocities(&self) -> Vec<Vec3> {
        self.particles.full_spins(self.constants.dt)
    }
    fn forces(&self) -> &[Vec3] {
        &self.particles.forces
    }
    fn pairs(&self) -> &[[u32; 2]] {
        &self.lists.pairs.pairs
    }
    fn list_builds(&self) -> u64 {
        self.lists.pairs.builds
    }
    fn periods_done(&self) -> u64 {
        Engine::periods_done(self)
    }
    fn sliding_contacts(&self) -> u32 {
        self.books.sliding_contacts
    }
    fn walls(&self) -> Vec<WallInfo> {
        (0..self.walls.count() as u32)
            .map(|w| self.walls.info(w))
            .collect()
    }
}

/// A running damper simulation with the contact laws its scene asks for.
pub struct Simulation {
    scene: Scene,
    constants: Constants,
    engine: Box<dyn Stepper>,
}

impl Simulation {
    /// The scene run at step `dt`, with particles placed by the caller: the engine's own
    /// constructor. `Simulation::new` and `with_state` (in `setup`) choose the step first.
    pub fn start(scene: &Scene, dt: f64, state: State) -> Result<Simulation, SceneError> {
        let n = state.positions.len();
        for (name, len) in [
            ("velocities", state.velocities.len()),
            ("angular velocities", state.angular_velocities.len()),
        ] {
            if len != 0 && len != n {
                return Err(SceneError::Invalid {
                    key: "state".into(),
                    why: format!("{len} {name} for {n} particles"),
                });
            }
        }
        // the state's particles are the run's: E_max (so eta) counts them, not the scene's count
        let mut scene = scene.clone();
        scene.particles.count = n;
        let constants = Constants::of(&scene, dt);
        let walls = BoxPlanes::new(scene.container.size);
        let frictional = scene.material.friction > 0.0;
        let s = scene.clone();
        let engine: Box<dyn Stepper> = match (scene.contact.model, frictional) {
            (ContactModel::Viscoelastic, true) => {
                Box::new(Engine::<Viscoelastic, TangentialHistory, _>::new(
                    s, constants, walls, state,
                ))
            }
            (ContactModel::Viscoelastic, false) => Box::new(
                Engine::<Viscoelastic, Frictionless, _>::new(s, constants, walls, state),
            ),
            (ContactModel::Hertz, true) => Box::new(Engine::<Hertz, TangentialHistory, _>::new(
                s, constants, walls, state,
            )),
            (ContactModel::Hertz, false) => Box::new(Engine::<Hertz, Frictionless, _>::new(
                s, constants, walls, state,
            )),
        };
        Ok(Simulation {
            scene,
            constants,
            engine,
        })
    }

    /// Continues at step `dt` from a snapshot of a run of the same scene.
    pub fn resume_at(
        scene: &Scene,
        dt: f64,
        snapshot: &Snapshot,
    ) -> Result<Simulation, SceneError> {
        let mismatch = |why: String| SceneError::Invalid {
            key: "snapshot".into(),
            why,
        };
        if snapshot.dt != dt {
            return Err(mismatch(format!(
                "taken at dt = {} but the scene gives dt = {dt}",
                snapshot.dt
            )));
        }
        if snapshot.positions.len() != scene.particles.count {
            return Err(mismatch(format!(
                "holds {} particles but the scene has {}",
                snapshot.positions.len(),
                scene.particles.count
            )));
        }
        let state = State {
            positions: crate::snapshot::unpack(&snapshot.positions),
            ..State::default()
        };
        let mut sim = Simulation::start(scene, dt, state)?;
        sim.engine.restore(snapshot).map_err(mismatch)?;
        Ok(sim)
    }

    /// The recording schedule the scene's `[output]` asks for.
    pub fn sampling(&self) -> Sampling {
        let spp = self.constants.steps_per_period;
        let every = |per_period: u32| {
            if per_period == 0 {
                0
            } else {
                ((spp / per_period as f64).round() as u64).max(1)
            }
        };
        let o = &self.scene.output;
        Sampling {
            wall_every: every(o.wall_per_period),
            frame_every: every(o.frames_per_period),
            energy_every: every(o.energy_per_period),
            snapshot_every_periods: if o.snapshots_per_period == 0 { 0 } else { 1 },
        }
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    pub fn constants(&self) -> &Constants {
        &self.constants
    }
    pub fn dt(&self) -> f64 {
        self.constants.dt
    }
    pub fn step_index(&self) -> u64 {
        self.engine.step_index()
    }
    pub fn time(&self) -> f64 {
        self.engine.step_index() as f64 * self.constants.dt
    }
    pub fn periods_done(&self) -> u64 {
        self.engine.periods_done()
    }

    /// Advances one step.
    pub fn step(&mut self) -> Result<(), SimError> {
        self.engine.step()
    }

    /// Advances `n` steps with health checks at the scene's interval.
    pub fn steps(&mut self, n: u64) -> Result<(), SimError> {
        let every = self.scene.limits.check_every;
        for _ in 0..n {
            self.engine.step()?;
            if self.engine.step_index().is_multiple_of(every) {
                self.engine.check_health()?;
            }
        }
        Ok(())
    }

    /// Runs `periods` more drive periods, reporting to `observer` on `sampling`'s grid.
    pub fn run_periods(
        &mut self,
        periods: u64,
        sampling: &Sampling,
        observer: &mut dyn Observer,
    ) -> Result<(), SimError> {
        self.engine.run_periods(periods, sampling, observer)
    }

    pub fn check_health(&self) -> Result<(), SimError> {
        self.engine.check_health()
    }
    pub fn energy(&self) -> EnergySample {
        self.engine.energy()
    }
    pub fn wall_sample(&self) -> WallSample {
        self.engine.wall_sample()
    }
    pub fn snapshot(&self) -> Snapshot {
        self.engine.snapshot()
    }
    pub fn positions(&self) -> &[Vec3] {
        self.engine.positions()
    }
    /// Velocities at the current step.
    pub fn velocities(&self) -> Vec<Vec3> {
        self.engine.velocities()
    }
    pub fn angular_velocities(&self) -> Vec<Vec3> {
        self.engine.angular_velocities()
    }
    pub fn forces(&self) -> &[Vec3] {
        self.engine.forces()
    }
    /// Candidate pairs of the current neighbour list.
    pub fn neighbour_pairs(&self) -> &[[u32; 2]] {
        self.engine.pairs()
    }
    pub fn list_builds(&self) -> u64 {
        self.engine.list_builds()
    }
    /// Contacts (pair and wall) whose Coulomb cap held at the last step.
    pub fn sliding_contacts(&self) -> u32 {
        self.engine.sliding_contacts()
    }
    /// The container's walls, by id.
    pub fn walls(&self) -> Vec<WallInfo> {
        self.engine.walls()
    }
}

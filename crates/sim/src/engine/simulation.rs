//! The public face of a run: `Simulation` picks the engine its scene's contact laws and walls
//! need and forwards to it.

use super::{Constants, Engine, State};
use crate::contact::{
    Frictionless, Hertz, NormalLaw, TangentialHistory, TangentialLaw, Viscoelastic,
};
use crate::energy::EnergySample;
use crate::error::{SceneError, SimError};
use crate::observer::{Observer, Sampling, WallSample};
use crate::scene::{CavityLayout, ContactModel, Scene};
use crate::snapshot::Snapshot;
use crate::walls::{SceneWalls, WallInfo, Walls};
use crate::Vec3;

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
    fn dissipated_by_contact(&self) -> Option<Vec<(String, f64)>>;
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
    fn dissipated_by_contact(&self) -> Option<Vec<(String, f64)>> {
        let g = self.particles.grains.as_ref()?;
        let kinds = self.scene.grains()?.kinds;
        let names: Vec<String> = kinds.into_iter().map(|k| k.name).collect();
        let by = &self.books.by_contact;
        Some(
            g.contact_names(&names)
                .into_iter()
                .enumerate()
                .filter_map(|(t, name)| Some((name?, by.get(t).copied().unwrap_or(0.0))))
                .collect(),
        )
    }
}

/// A running damper simulation with the contact laws its scene asks for.
pub struct Simulation {
    scene: Scene,
    constants: Constants,
    cavities: Vec<CavityLayout>,
    engine: Box<dyn Stepper>,
}

/// Each particle's cavity: the one holding it (one cavity: all). A state for several cavities
/// lists their grains cavity by cavity, as insertion does, so each cavity's are a range.
fn regions_of(
    walls: &SceneWalls,
    positions: &[Vec3],
    origin: Vec3,
) -> Result<Vec<u32>, SceneError> {
    if walls.regions() == 1 {
        return Ok(vec![0; positions.len()]);
    }
    let mut region = Vec::with_capacity(positions.len());
    for (i, x) in positions.iter().enumerate() {
        let Some(r) = (0..walls.regions() as u32).find(|&r| walls.contains(r, &(x - origin)))
        else {
            return Err(SceneError::Invalid {
                key: "state".into(),
                why: format!("particle {i} at {x:?} m lies in no cavity"),
            });
        };
        if region.last().is_some_and(|&last| last > r) {
            return Err(SceneError::Invalid {
                key: "state".into(),
                why: format!(
                    "particle {i} is in cavity {r} after one in cavity {}: list the grains cavity by cavity",
                    region.last().unwrap_or(&0)
                ),
            });
        }
        region.push(r);
    }
    Ok(region)
}

/// The engine for the scene's contact laws on walls `walls`.
fn engine_for<W: Walls>(
    s: Scene,
    constants: Constants,
    walls: W,
    state: State,
    region: Vec<u32>,
    frictional: bool,
) -> Box<dyn Stepper> {
    match (s.contact.model, frictional) {
        (ContactModel::Viscoelastic, true) => Box::new(
            Engine::<Viscoelastic, TangentialHistory, W>::new(s, constants, walls, state, region),
        ),
        (ContactModel::Viscoelastic, false) => Box::new(
            Engine::<Viscoelastic, Frictionless, W>::new(s, constants, walls, state, region),
        ),
        (ContactModel::Hertz, true) => Box::new(Engine::<Hertz, TangentialHistory, W>::new(
            s, constants, walls, state, region,
        )),
        (ContactModel::Hertz, false) => Box::new(Engine::<Hertz, Frictionless, W>::new(
            s, constants, walls, state, region,
        )),
    }
}

/// The scene's cavities with the grains they hold.
fn cavities_of(scene: &Scene, region: &[u32]) -> Vec<CavityLayout> {
    let mut layout = scene.cavity_layout();
    for c in &mut layout {
        c.first = region.partition_point(|&r| (r as usize) < c.index);
        c.count = region.partition_point(|&r| (r as usize) <= c.index) - c.first;
    }
    layout
}

impl Simulation {
    /// The scene run at step `dt`, with particles placed by the caller: the engine's own
    /// constructor. `Simulation::new` and `with_state` (in `setup`) choose the step first.
    pub fn start(scene: &Scene, dt: f64, state: State) -> Result<Simulation, SceneError> {
        Simulation::start_with(scene, dt, state, Vec3::from(scene.initial_centre()))
    }

    /// As `start`, for a state whose container origin is at `origin` (a resumed run's).
    fn start_with(
        scene: &Scene,
        dt: f64,
        state: State,
        origin: Vec3,
    ) -> Result<Simulation, SceneError> {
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
        let walls = SceneWalls::of(&scene)?;
        let region = regions_of(&walls, &state.positions, origin)?;
        let cavities = cavities_of(&scene, &region);
        let frictional = scene.material.friction > 0.0;
        let s = scene.clone();
        // one engine per contact-law pair and wall kind: the box's planes stay as cheap as
        // before meshes existed
        let engine: Box<dyn Stepper> = match walls {
            SceneWalls::Boxes(w) => engine_for(s, constants, w, state, region, frictional),
            SceneWalls::Meshes(w) => engine_for(s, constants, *w, state, region, frictional),
        };
        Ok(Simulation {
            scene,
            constants,
            cavities,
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
        let mut sim = Simulation::start_with(
            scene,
            dt,
            state,
            crate::drive::centre_at(scene, snapshot.step, dt, snapshot.container.as_ref()),
        )?;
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

    /// Where grains differ: the energy dissipated since t = 0 by contact type, each pair of
    /// species ("a-b") and each species with the walls ("a-wall"), J; their sum is the
    /// energy books' dissipated total. None where every grain is the same.
    pub fn dissipated_by_contact(&self) -> Option<Vec<(String, f64)>> {
        self.engine.dissipated_by_contact()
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
    /// The cavities and the grains in each.
    pub fn cavities(&self) -> &[CavityLayout] {
        &self.cavities
    }
    /// The container's walls, by id.
    pub fn walls(&self) -> Vec<WallInfo> {
        self.engine.walls()
    }
}

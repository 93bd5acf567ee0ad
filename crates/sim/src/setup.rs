//! Starting a run from a scene: its time step chosen (the scene's, or the default calibrated
//! on single collisions), then the engine. Sits above the engine and the calibration, so
//! neither depends on the other.

use crate::engine::{Constants, Simulation, State};
use crate::error::SceneError;
use crate::insert::random_positions;
use crate::material::{time_step, Contacts};
use crate::scene::Scene;
use crate::snapshot::Snapshot;
use crate::timestep::default_time_step;

/// The step the scene runs at: `time.dt`, `time.dt_fraction` of the Hertz time, or the default.
pub fn time_step_of(scene: &Scene) -> f64 {
    let contacts = Contacts::of(scene);
    time_step(scene, &contacts).unwrap_or_else(|| default_time_step(scene, &contacts))
}

impl Simulation {
    /// The scene's particles inserted at random, at rest, in the container where it starts.
    pub fn new(scene: &Scene) -> Result<Simulation, SceneError> {
        let mut positions = random_positions(scene)?;
        if scene.spring().is_some() {
            let origin = crate::Vec3::from(scene.initial_centre());
            positions.iter_mut().for_each(|x| *x += origin);
        }
        Simulation::with_state(
            scene,
            State {
                positions,
                ..State::default()
            },
        )
    }

    /// The scene with particles placed by the caller.
    pub fn with_state(scene: &Scene, state: State) -> Result<Simulation, SceneError> {
        Simulation::start(scene, time_step_of(scene), state)
    }

    /// Continues from a snapshot of a run of the same scene.
    pub fn resume(scene: &Scene, snapshot: &Snapshot) -> Result<Simulation, SceneError> {
        Simulation::resume_at(scene, time_step_of(scene), snapshot)
    }

    /// The scene's constants at the step it runs at.
    pub fn constants_of(scene: &Scene) -> Constants {
        Constants::of(scene, time_step_of(scene))
    }
}

//! Starting a run from a scene: its time step chosen (the scene's, or the default calibrated
//! on single collisions), then the engine. Sits above the engine and the calibration, so
//! neither depends on the other.

use crate::engine::{Constants, Simulation, State};
use crate::error::SceneError;
use crate::insert::random_positions;
use crate::material::{check_impacts, time_step, Contacts};
use crate::scene::{Scene, Start};
use crate::snapshot::Snapshot;
use crate::timestep::default_time_step;

/// The step the scene runs at: `time.dt`, `time.dt_fraction` of the Hertz time, or the default.
pub fn time_step_of(scene: &Scene) -> f64 {
    // where grains differ: the step each species' smallest grains need, the finest of them
    if let Some(proxies) = scene.proxies() {
        return proxies
            .iter()
            .map(time_step_of)
            .fold(f64::INFINITY, f64::min);
    }
    let contacts = Contacts::of(scene);
    time_step(scene, &contacts).unwrap_or_else(|| remembered_default_step(scene, &contacts))
}

/// `default_time_step`, each scene's found once in a process: a sweep's preflight and then its
/// run ask for the same scene's step, and each search runs dozens of single collisions. Kept by
/// the whole scene, so that no value the step depends on can be missed.
fn remembered_default_step(scene: &Scene, contacts: &Contacts) -> f64 {
    use std::sync::Mutex;
    static FOUND: Mutex<Vec<(Scene, f64)>> = Mutex::new(Vec::new());
    const KEPT: usize = 256;
    let kept = |f: &'static Mutex<Vec<(Scene, f64)>>| f.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(&(_, dt)) = kept(&FOUND).iter().find(|(s, _)| s == scene) {
        return dt;
    }
    let dt = default_time_step(scene, contacts);
    let mut found = kept(&FOUND);
    if found.len() >= KEPT {
        found.remove(0);
    }
    found.push((scene.clone(), dt));
    dt
}

/// A settled start is reached when the grains' mean speed is below this fraction of the speed
/// of a fall through one diameter, sqrt(2 g 2r).
pub const SETTLED_SPEED: f64 = 0.01;
/// Longest a settled start may take to settle, in falls across the box.
pub const MAX_SETTLING_FALLS: f64 = 50.0;

/// The time a grain takes to fall across the container's tallest side under its gravity, s.
pub fn fall_time(scene: &Scene) -> f64 {
    let g = crate::Vec3::from(scene.time.gravity).norm();
    let tallest = scene.container.size.iter().copied().fold(0.0, f64::max);
    (2.0 * tallest / g).sqrt()
}

/// The grains placed at `positions`, fallen under gravity in the still box until they rest
/// (mean speed below `SETTLED_SPEED` of a one-diameter fall's), at the scene's step `dt`.
fn settled(
    scene: &Scene,
    dt: f64,
    positions: Vec<crate::Vec3>,
) -> Result<Vec<crate::Vec3>, SceneError> {
    let mut still = scene.clone();
    still.drive.amplitude = 0.0;
    still.contact.reference_velocity = Some(scene.reference_velocity());
    still.time.dt = Some(dt);
    still.time.dt_fraction = None;
    let mut sim = Simulation::start(
        &still,
        dt,
        State {
            positions,
            ..State::default()
        },
    )?;
    let g = crate::Vec3::from(scene.time.gravity).norm();
    let resting = SETTLED_SPEED * (4.0 * g * scene.particles.radius).sqrt();
    let n = scene.particles.count as f64;
    let chunk = ((0.01 * (2.0 * scene.particles.radius / g).sqrt()) / dt)
        .ceil()
        .max(100.0) as u64;
    let fall = fall_time(scene);
    let limit = MAX_SETTLING_FALLS * fall;
    let unsettled = |why: String| SceneError::Invalid {
        key: "particles.start".into(),
        why,
    };
    loop {
        sim.steps(chunk)
            .map_err(|e| unsettled(format!("settling stopped: {e}")))?;
        let mean_speed = sim.velocities().iter().map(|v| v.norm()).sum::<f64>() / n;
        // not before the highest grain could have reached the floor and rebounded: at first
        // all are slow
        if sim.time() > 2.0 * fall && mean_speed < resting {
            return Ok(sim.positions().to_vec());
        }
        if sim.time() > limit {
            return Err(unsettled(format!(
                "the grains still move at {mean_speed:.3e} m/s on average after {limit:.2} s of settling \
                 (at rest is below {resting:.3e} m/s): they are too elastic to settle (material.restitution), \
                 or start them at rest"
            )));
        }
    }
}

/// Fewest steps a drive period is resolved with.
pub const MIN_STEPS_PER_PERIOD: f64 = 20.0;

/// The step the scene runs at, once its impacts are known to be ones a contact law holds
/// (`check_impacts`) and the step to resolve the drive (`check_step`): what every run checks
/// before anything is allocated.
pub fn checked_time_step(scene: &Scene) -> Result<f64, SceneError> {
    check_impacts(scene)?;
    let dt = time_step_of(scene);
    check_step(scene, dt)?;
    Ok(dt)
}

/// Refuses a step that does not resolve the drive: fewer than `MIN_STEPS_PER_PERIOD` a period.
pub fn check_step(scene: &Scene, dt: f64) -> Result<(), SceneError> {
    let steps = scene.period() / dt;
    if steps >= MIN_STEPS_PER_PERIOD {
        return Ok(());
    }
    let (key, why) = match (scene.time.dt, scene.time.dt_fraction) {
        (Some(_), _) => ("time.dt", "give a shorter step".to_string()),
        (None, Some(_)) => ("time.dt_fraction", "give a smaller fraction of the contact time".to_string()),
        (None, None) => (
            if scene.contact.reference_velocity.is_some() { "contact.reference_velocity" } else { "drive.amplitude" },
            "the default step follows the Hertz contact time at the impact speed, and impacts this slow \
             last longer than the drive's period: raise the speed (drive.amplitude, contact.reference_velocity) \
             or give time.dt"
                .to_string(),
        ),
    };
    Err(SceneError::Invalid {
        key: key.into(),
        why: format!(
            "the step {dt:.3e} s gives {steps:.3e} steps per drive period ({:.3e} s), fewer than \
             {MIN_STEPS_PER_PERIOD}: the drive is not resolved; {why}",
            scene.period()
        ),
    })
}

impl Simulation {
    /// The scene's particles inserted at random, at rest, in the container where it starts.
    pub fn new(scene: &Scene) -> Result<Simulation, SceneError> {
        let dt = checked_time_step(scene)?;
        let mut positions = random_positions(scene)?;
        if scene.particles.start == Start::Settled {
            positions = settled(scene, dt, positions)?;
        }
        if scene.structure().is_some() {
            let origin = crate::Vec3::from(scene.initial_centre());
            positions.iter_mut().for_each(|x| *x += origin);
        }
        Simulation::start(
            scene,
            dt,
            State {
                positions,
                ..State::default()
            },
        )
    }

    /// The scene with particles placed by the caller.
    pub fn with_state(scene: &Scene, state: State) -> Result<Simulation, SceneError> {
        Simulation::start(scene, checked_time_step(scene)?, state)
    }

    /// Continues from a snapshot of a run of the same scene.
    pub fn resume(scene: &Scene, snapshot: &Snapshot) -> Result<Simulation, SceneError> {
        Simulation::resume_at(scene, checked_time_step(scene)?, snapshot)
    }

    /// The scene's constants at the step it runs at.
    pub fn constants_of(scene: &Scene) -> Constants {
        Constants::of(scene, time_step_of(scene))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // a step found once is given again only to the same scene: a scene that differs in any
    // value the search reads gets its own
    #[test]
    fn each_scene_gets_its_own_default_step_however_often_asked() {
        let scene = |keys: &[&str]| {
            let keys: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
            Scene::seed_with(&keys).unwrap()
        };
        let scenes = [
            scene(&[]),
            scene(&["material.friction=0.4"]),
            scene(&["drive.amplitude=0.05"]),
            scene(&["material.restitution=0.9"]),
        ];
        let searched: Vec<f64> = scenes
            .iter()
            .map(|s| default_time_step(s, &Contacts::of(s)))
            .collect();
        for _ in 0..2 {
            for (s, dt) in scenes.iter().zip(&searched) {
                assert_eq!(time_step_of(s), *dt);
            }
        }
        assert!(searched.windows(2).all(|w| w[0] != w[1]), "{searched:?}");
    }
}

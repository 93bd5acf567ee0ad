//! A run's derived constants at a given time step.

use crate::material::Contacts;
use crate::scene::Scene;

/// Derived constants of a run, for logs and reports.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Constants {
    pub contacts: Contacts,
    pub dt: f64,
    /// Hertz contact time of a particle pair at the reference speed.
    pub hertz_time: f64,
    pub dt_over_hertz_time: f64,
    /// Steps in one drive period (the period grid is round(k T / dt)).
    pub steps_per_period: f64,
    pub particle_mass: f64,
    pub e_max: f64,
}

impl Constants {
    /// The scene's constants when it runs at step `dt`.
    pub fn of(scene: &Scene, dt: f64) -> Constants {
        let contacts = Contacts::of(scene);
        let hertz_time = contacts.particle.hertz_time(contacts.reference_velocity);
        Constants {
            contacts,
            dt,
            hertz_time,
            dt_over_hertz_time: dt / hertz_time,
            steps_per_period: scene.period() / dt,
            particle_mass: scene.particle_mass(),
            e_max: scene.e_max(),
        }
    }
}

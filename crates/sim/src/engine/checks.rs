//! Health checks: overlaps, NaN, escapes and the energy balance, each failing with what to change.

use super::Engine;
use crate::contact::{NormalLaw, TangentialLaw};
use crate::error::SimError;
use crate::scene::DEFAULT_DT_FRACTION;
use crate::walls::Walls;

impl<N: NormalLaw, T: TangentialLaw, W: Walls> Engine<N, T, W> {
    /// Fails when this step's largest overlap passed the scene's limit.
    pub(super) fn check_overlap(&self) -> Result<(), SimError> {
        // where grains differ, the overlap is held to the smallest grain's share
        let radius = self
            .particles
            .grains
            .as_ref()
            .map_or(self.particles.radius, |g| g.smallest_radius);
        if self.books.max_overlap > self.scene.limits.max_overlap * radius {
            return Err(SimError::Overlap {
                time: self.time(),
                step: self.step,
                overlap: self.books.max_overlap,
                radius,
                // a step that already resolves the fastest contact did not cause the overlap
                resolved: self.resolves_contacts(),
                suggested_dt: self.suggest_dt(),
            });
        }
        Ok(())
    }

    /// The fastest speed relative to the container now, at least the reference speed.
    fn fastest_speed(&self) -> f64 {
        let box_v = self.motion.velocity;
        self.particles
            .velocities
            .iter()
            .map(|v| (v - box_v).norm())
            .filter(|v| v.is_finite())
            .fold(self.constants.contacts.reference_velocity, f64::max)
    }

    /// Whether the step resolves a contact at the fastest speed now as finely as the default.
    fn resolves_contacts(&self) -> bool {
        let tau = self
            .constants
            .contacts
            .shortest_hertz_time(self.fastest_speed());
        self.constants.dt <= DEFAULT_DT_FRACTION * tau * (1.0 + 1e-9)
    }

    /// A time step to try after a failure: the default fraction of the Hertz time at twice the
    /// fastest speed now, at most half the step.
    fn suggest_dt(&self) -> f64 {
        let tau = self
            .constants
            .contacts
            .shortest_hertz_time(2.0 * self.fastest_speed());
        (DEFAULT_DT_FRACTION * tau).min(0.5 * self.constants.dt)
    }

    /// NaN, escapes and the energy balance, every `limits.check_every` steps.
    pub(super) fn check_health(&self) -> Result<(), SimError> {
        let t = self.time();
        let centre = self.motion.centre;
        let p = &self.particles;
        for (i, (x, v)) in p.positions.iter().zip(&p.velocities).enumerate() {
            if !(x.iter().all(|x| x.is_finite()) && v.iter().all(|x| x.is_finite())) {
                return Err(SimError::NotFinite {
                    time: t,
                    step: self.step,
                    particle: i,
                    suggested_dt: self.suggest_dt(),
                });
            }
            let rel = x - centre;
            if !self.walls.contains(p.region[i], &rel) {
                return Err(SimError::Escaped {
                    time: t,
                    step: self.step,
                    particle: i,
                    position: [rel[0], rel[1], rel[2]],
                    suggested_dt: self.suggest_dt(),
                });
            }
        }
        let e = self.energy();
        let error = e.balance_error();
        let scale = e.scale();
        // a NaN error fails too
        let within = error.abs() <= self.scene.limits.energy_tolerance * scale;
        if !within {
            return Err(SimError::EnergyBalance {
                time: t,
                step: self.step,
                error,
                scale,
                suggested_dt: self.suggest_dt(),
            });
        }
        Ok(())
    }
}

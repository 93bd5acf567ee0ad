//! The container's motion, once per step: prescribed by the sine drive, or carried by a spring
//! or a structure of several modes that the grains' wall forces push (`structure.rs`: velocity
//! Verlet in the engine's leapfrog form, on the same step grid as the grains).
//!
//! Staggering, step n: the container drifts with its half-step velocity V(n-1/2) to X(n); the
//! walls move in the contact law with V(n-1/2) + a(n-1) dt/2, the same prediction the grains'
//! velocities get; once the grains' wall force W(n) is known, a(n) = (-W(n) - k X(n) - c V +
//! F sin(w_f t)) / M and V(n+1/2) = V(n-1/2) + a(n) dt, which fixes the displacement over the
//! coming step that the dissipation books need. Every force on the container is booked by the
//! trapezoid over its exact displacement, as the wall work is, so with Verlet's kinetic energy
//! M V(n-1/2) V(n+1/2) / 2 and the spring's k X^2 / 2 the books close to rounding.

use super::contact::WallMotion;
use super::structure::Carried;
use crate::drive::{Drive, StructureState};
use crate::energy::ContainerEnergy;
use crate::scene::Scene;
use crate::Vec3;

pub(crate) enum Container {
    Prescribed(Drive),
    Carried(Carried),
}

impl Container {
    pub fn of(scene: &Scene) -> Container {
        match scene.structure() {
            None => Container::Prescribed(Drive::of(scene)),
            Some(drive) => Container::Carried(Carried::new(
                scene.drive.axis.index(),
                drive,
                scene.drive.amplitude,
            )),
        }
    }

    /// The walls' motion at step 0, before the first force evaluation (the structure's coming
    /// step is set by `push`).
    pub fn start(&self, dt: f64) -> WallMotion {
        match self {
            Container::Prescribed(drive) => WallMotion::of(drive, 0.0, 0.0, dt),
            Container::Carried(s) => s.motion(0.0, 0.0),
        }
    }

    /// Moves the container over the step that ends at time t: its motion at t.
    #[inline]
    pub fn advance(&mut self, t: f64, dt: f64) -> WallMotion {
        match self {
            Container::Prescribed(drive) => WallMotion::of(drive, t, dt, dt),
            Container::Carried(s) => s.advance(t, dt),
        }
    }

    /// Applies the grains' force at time t (`wall_force`: the walls' force on the grains, whose
    /// opposite acts on the container), books the step, and sets the motion's coming step.
    /// At `first` (step 0) it turns the velocity at rest into the half step before.
    #[inline]
    pub fn push(
        &mut self,
        motion: &mut WallMotion,
        wall_force: &Vec3,
        t: f64,
        dt: f64,
        first: bool,
    ) {
        if let Container::Carried(s) = self {
            s.push(motion, wall_force, t, dt, first);
        }
    }

    /// Position and velocity along the drive axis at time t (a carried container's velocity
    /// at the full step, V(n-1/2) + a(n) dt/2).
    pub fn position_velocity(&self, t: f64, dt: f64) -> (f64, f64) {
        match self {
            Container::Prescribed(drive) => (drive.position(t), drive.velocity(t)),
            Container::Carried(s) => s.position_velocity(t, dt),
        }
    }

    pub fn energy(&self, dt: f64) -> Option<ContainerEnergy> {
        match self {
            Container::Prescribed(_) => None,
            Container::Carried(s) => Some(s.energy(dt)),
        }
    }

    /// The carried container's state, for snapshots (None for the prescribed drive: time alone
    /// fixes it).
    pub fn state(&self) -> Option<StructureState> {
        match self {
            Container::Prescribed(_) => None,
            Container::Carried(s) => Some(s.state().clone()),
        }
    }

    /// Takes a snapshot's state; the motion at its step.
    pub fn restore(
        &mut self,
        state: Option<&StructureState>,
        t: f64,
        taken: f64,
        dt: f64,
    ) -> Result<WallMotion, String> {
        match (self, state) {
            (Container::Prescribed(drive), None) => Ok(WallMotion::of(drive, t, taken, dt)),
            (Container::Carried(s), Some(state)) => s.restore(state, t, dt),
            (Container::Prescribed(_), Some(_)) => Err(
                "it holds a container on a spring or a structure but the scene's drive is prescribed (drive.kind = \"sine\")".into(),
            ),
            (Container::Carried(_), None) => Err(
                "it holds no container state but the scene's drive is a spring or a structure (drive.kind = \"spring\" or \"structure\")".into(),
            ),
        }
    }
}

//! The container's motion, once per step: prescribed by the sine drive, or integrated as a
//! rigid body of its own mass on a spring that the grains' wall forces push (velocity Verlet in
//! the engine's leapfrog form, on the same step grid as the grains).
//!
//! Staggering, step n: the container drifts with its half-step velocity V(n-1/2) to X(n); the
//! walls move in the contact law with V(n-1/2) + a(n-1) dt/2, the same prediction the grains'
//! velocities get; once the grains' wall force W(n) is known, a(n) = (-W(n) - k X(n) - c V +
//! F sin(w_f t)) / M and V(n+1/2) = V(n-1/2) + a(n) dt, which fixes the displacement over the
//! coming step that the dissipation books need. Every force on the container is booked by the
//! trapezoid over its exact displacement, as the wall work is, so with Verlet's kinetic energy
//! M V(n-1/2) V(n+1/2) / 2 and the spring's k X^2 / 2 the books close to rounding.

use super::contact::WallMotion;
use crate::drive::{ContainerState, Drive};
use crate::energy::ContainerEnergy;
use crate::scene::{Scene, SpringDrive};
use crate::Vec3;

pub(crate) enum Container {
    Prescribed(Drive),
    Spring(Spring),
}

pub(crate) struct Spring {
    axis: usize,
    drive: SpringDrive,
    state: ContainerState,
}

impl Container {
    pub fn of(scene: &Scene) -> Container {
        match scene.spring() {
            None => Container::Prescribed(Drive::of(scene)),
            Some(drive) => Container::Spring(Spring {
                axis: scene.drive.axis.index(),
                drive,
                state: ContainerState {
                    position: scene.drive.amplitude,
                    ..ContainerState::default()
                },
            }),
        }
    }

    /// The walls' motion at step 0, before the first force evaluation (the spring's coming
    /// step is set by `push`).
    pub fn start(&self, dt: f64) -> WallMotion {
        match self {
            Container::Prescribed(drive) => WallMotion::of(drive, 0.0, 0.0, dt),
            Container::Spring(s) => s.motion(0.0),
        }
    }

    /// Moves the container over the step that ends at time t: its motion at t.
    #[inline]
    pub fn advance(&mut self, t: f64, dt: f64) -> WallMotion {
        match self {
            Container::Prescribed(drive) => WallMotion::of(drive, t, dt, dt),
            Container::Spring(s) => {
                let c = &mut s.state;
                c.half_velocity += c.acceleration * dt;
                c.step = c.half_velocity * dt;
                c.position += c.step;
                c.predicted_velocity = c.half_velocity + c.acceleration * (0.5 * dt);
                let step = c.step;
                s.motion(step)
            }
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
        let Container::Spring(s) = self else {
            return;
        };
        let (d, c) = (s.drive, &mut s.state);
        let viscous = -d.damping * c.predicted_velocity;
        let forcing = d.force * (d.forcing_omega * t).sin();
        let total = -wall_force[s.axis] - d.stiffness * c.position + viscous + forcing;
        c.acceleration = total / d.mass;
        if first {
            c.half_velocity -= c.acceleration * (0.5 * dt);
        } else {
            c.forcing_work += 0.5 * (c.forcing_force + forcing) * c.step;
            c.dissipated_viscous -= 0.5 * (c.viscous_force + viscous) * c.step;
        }
        if first {
            s.state.initial_energy = 0.0;
            s.state.initial_energy = s.energy_of(dt).stored();
        }
        let c = &mut s.state;
        c.viscous_force = viscous;
        c.forcing_force = forcing;
        motion.next_step[s.axis] = (c.half_velocity + c.acceleration * dt) * dt;
    }

    /// Position and velocity along the drive axis at time t (the spring's velocity at the full
    /// step, V(n-1/2) + a(n) dt/2).
    pub fn position_velocity(&self, t: f64, dt: f64) -> (f64, f64) {
        match self {
            Container::Prescribed(drive) => (drive.position(t), drive.velocity(t)),
            Container::Spring(s) => (
                s.state.position,
                s.state.half_velocity + s.state.acceleration * (0.5 * dt),
            ),
        }
    }

    pub fn energy(&self, dt: f64) -> Option<ContainerEnergy> {
        match self {
            Container::Prescribed(_) => None,
            Container::Spring(s) => Some(s.energy_of(dt)),
        }
    }

    /// The spring's state, for snapshots (None for the prescribed drive: time alone fixes it).
    pub fn state(&self) -> Option<ContainerState> {
        match self {
            Container::Prescribed(_) => None,
            Container::Spring(s) => Some(s.state),
        }
    }

    /// Takes a snapshot's state; the motion at its step.
    pub fn restore(
        &mut self,
        state: Option<&ContainerState>,
        t: f64,
        taken: f64,
        dt: f64,
    ) -> Result<WallMotion, String> {
        match (self, state) {
            (Container::Prescribed(drive), None) => Ok(WallMotion::of(drive, t, taken, dt)),
            (Container::Spring(s), Some(state)) => {
                s.state = *state;
                let c = &s.state;
                let mut motion = s.motion(c.step);
                motion.next_step[s.axis] = (c.half_velocity + c.acceleration * dt) * dt;
                Ok(motion)
            }
            (Container::Prescribed(_), Some(_)) => Err(
                "it holds a container on a spring but the scene's drive is prescribed (drive.kind = \"sine\")".into(),
            ),
            (Container::Spring(_), None) => Err(
                "it holds no container state but the scene's drive is a spring (drive.kind = \"spring\")".into(),
            ),
        }
    }
}

impl Spring {
    fn along(&self, x: f64) -> Vec3 {
        let mut v = Vec3::zeros();
        v[self.axis] = x;
        v
    }

    /// The motion at the current state after a step of displacement `step` (the coming step unset).
    fn motion(&self, step: f64) -> WallMotion {
        WallMotion {
            centre: self.along(self.state.position),
            velocity: self.along(self.state.predicted_velocity),
            step: self.along(step),
            next_step: Vec3::zeros(),
        }
    }

    fn energy_of(&self, dt: f64) -> ContainerEnergy {
        let (d, c) = (&self.drive, &self.state);
        let ahead = c.half_velocity + c.acceleration * dt;
        ContainerEnergy {
            kinetic: 0.5 * d.mass * c.half_velocity * ahead,
            spring: 0.5 * d.stiffness * c.position * c.position,
            forcing_work: c.forcing_work,
            dissipated_viscous: c.dissipated_viscous,
            initial_energy: c.initial_energy,
        }
    }
}

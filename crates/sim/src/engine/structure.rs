//! A container carried by a structure of several modes (a spring is its one mode): each mode's
//! coordinate integrated in the engine's leapfrog form on the grains' step grid, the container
//! where the modes and the ground put it (docs/physics.md 10).
//!
//! Mode k, relative to the ground: m_k q_k'' = phi_k (F sin(w t) - W) - k_k q_k - c_k q_k' +
//! Gamma_k m_k A_b w^2 sin(w t), W the walls' force on the grains; the container is at
//! x_b(t) + sum_k phi_k q_k. The expressions are ordered so that one mode with phi = 1 and a
//! fixed ground computes the spring's operations exactly (multiplying by 1 is exact).
//! Books: each mode's forcing (the applied force and the ground's inertial load) and viscous
//! work by the trapezoid over its exact displacement; with base excitation also the walls'
//! work over the ground's displacement, which enters the system from outside.

use super::contact::WallMotion;
use crate::drive::{ground, mounted, BaseBooks, ContainerState, StructureState};
use crate::energy::ContainerEnergy;
use crate::structure::StructureDrive;
use crate::Vec3;

pub(crate) struct Carried {
    axis: usize,
    drive: StructureDrive,
    state: StructureState,
}

/// Sums from the first term, so that one term keeps its bits.
fn total(mut terms: impl Iterator<Item = f64>) -> f64 {
    let first = terms.next().unwrap_or(0.0);
    terms.fold(first, |sum, x| sum + x)
}

impl Carried {
    /// Released at rest with the container `release` from its rest position, in the first mode.
    pub fn new(axis: usize, drive: StructureDrive, release: f64) -> Carried {
        let mut modes = vec![ContainerState::default(); drive.modes.len()];
        if release != 0.0 {
            modes[0].position = release / drive.modes[0].mounting;
        }
        let base = (drive.base_amplitude != 0.0).then(BaseBooks::default);
        Carried {
            axis,
            drive,
            state: StructureState { modes, base },
        }
    }

    fn along(&self, x: f64) -> Vec3 {
        let mut v = Vec3::zeros();
        v[self.axis] = x;
        v
    }

    fn based(&self) -> bool {
        self.drive.base_amplitude != 0.0
    }

    /// The container's displacement at time t.
    fn position(&self, t: f64) -> f64 {
        let x = mounted(&self.drive.modes, &self.state.modes, |c| c.position);
        if self.based() {
            x + ground(&self.drive, t)
        } else {
            x
        }
    }

    /// The ground's velocity at t.
    fn ground_velocity(&self, t: f64) -> f64 {
        let d = &self.drive;
        d.base_amplitude * d.forcing_omega * (d.forcing_omega * t).cos()
    }

    /// The velocity the walls move with in the contact law at t.
    fn predicted_velocity(&self, t: f64) -> f64 {
        let v = mounted(&self.drive.modes, &self.state.modes, |c| {
            c.predicted_velocity
        });
        if self.based() {
            v + self.ground_velocity(t)
        } else {
            v
        }
    }

    /// The motion at time t after a step of displacement `step` (the coming step unset).
    pub fn motion(&self, t: f64, step: f64) -> WallMotion {
        WallMotion {
            centre: self.along(self.position(t)),
            velocity: self.along(self.predicted_velocity(t)),
            step: self.along(step),
            next_step: Vec3::zeros(),
        }
    }

    /// The container's displacement over the coming step from t.
    fn next_step(&self, t: f64, dt: f64) -> f64 {
        let x = mounted(&self.drive.modes, &self.state.modes, |c| {
            (c.half_velocity + c.acceleration * dt) * dt
        });
        if self.based() {
            x + (ground(&self.drive, t + dt) - ground(&self.drive, t))
        } else {
            x
        }
    }

    /// Moves every mode over the step that ends at time t: the container's motion at t.
    pub fn advance(&mut self, t: f64, dt: f64) -> WallMotion {
        for c in &mut self.state.modes {
            c.half_velocity += c.acceleration * dt;
            c.step = c.half_velocity * dt;
            c.position += c.step;
            c.predicted_velocity = c.half_velocity + c.acceleration * (0.5 * dt);
        }
        let mut step = mounted(&self.drive.modes, &self.state.modes, |c| c.step);
        if self.based() {
            step += ground(&self.drive, t) - ground(&self.drive, t - dt);
        }
        self.motion(t, step)
    }

    /// Applies the grains' force at time t, books the step, sets the motion's coming step.
    pub fn push(
        &mut self,
        motion: &mut WallMotion,
        wall_force: &Vec3,
        t: f64,
        dt: f64,
        first: bool,
    ) {
        let d = &self.drive;
        let w = wall_force[self.axis];
        let forcing = d.force * (d.forcing_omega * t).sin();
        // the ground's acceleration as a load on each mode: -Gamma m x_b''
        let inertial =
            d.base_amplitude * d.forcing_omega * d.forcing_omega * (d.forcing_omega * t).sin();
        for (m, c) in d.modes.iter().zip(&mut self.state.modes) {
            let viscous = -m.damping * c.predicted_velocity;
            let mut load = m.mounting * forcing;
            if d.base_amplitude != 0.0 {
                load += m.participation * m.mass * inertial;
            }
            let sum = m.mounting * -w - m.stiffness * c.position + viscous + load;
            c.acceleration = sum / m.mass;
            if first {
                c.half_velocity -= c.acceleration * (0.5 * dt);
            } else {
                c.forcing_work += 0.5 * (c.forcing_force + load) * c.step;
                c.dissipated_viscous -= 0.5 * (c.viscous_force + viscous) * c.step;
            }
            c.viscous_force = viscous;
            c.forcing_force = load;
            if first {
                c.initial_energy = 0.0;
                c.initial_energy = mode_energy(m, c, dt).stored();
            }
        }
        if let Some(b) = &mut self.state.base {
            if !first {
                b.wall_work += 0.5 * (b.wall_force + w) * (ground(d, t) - ground(d, t - dt));
            }
            b.wall_force = w;
        }
        motion.next_step[self.axis] = self.next_step(t, dt);
    }

    /// The container's position and velocity at the full step t.
    pub fn position_velocity(&self, t: f64, dt: f64) -> (f64, f64) {
        let mut v = mounted(&self.drive.modes, &self.state.modes, |c| {
            c.half_velocity + c.acceleration * (0.5 * dt)
        });
        if self.based() {
            v += self.ground_velocity(t);
        }
        (self.position(t), v)
    }

    pub fn energy(&self, dt: f64) -> ContainerEnergy {
        let each: Vec<ContainerEnergy> = self
            .drive
            .modes
            .iter()
            .zip(&self.state.modes)
            .map(|(m, c)| mode_energy(m, c, dt))
            .collect();
        let mut e = ContainerEnergy {
            kinetic: total(each.iter().map(|e| e.kinetic)),
            spring: total(each.iter().map(|e| e.spring)),
            forcing_work: total(each.iter().map(|e| e.forcing_work)),
            dissipated_viscous: total(each.iter().map(|e| e.dissipated_viscous)),
            initial_energy: total(each.iter().map(|e| e.initial_energy)),
        };
        if let Some(b) = &self.state.base {
            e.forcing_work += b.wall_work;
        }
        e
    }

    pub fn state(&self) -> &StructureState {
        &self.state
    }

    /// Takes a snapshot's state: the motion at its step t (after a step of `taken`).
    pub fn restore(
        &mut self,
        state: &StructureState,
        t: f64,
        dt: f64,
    ) -> Result<WallMotion, String> {
        if state.modes.len() != self.drive.modes.len() {
            return Err(format!(
                "it holds {} modes of the container's structure but the scene has {}",
                state.modes.len(),
                self.drive.modes.len()
            ));
        }
        if state.base.is_some() != self.based() {
            return Err(
                "its base excitation books do not fit the scene's structure.base_amplitude".into(),
            );
        }
        self.state = state.clone();
        let step = mounted(&self.drive.modes, &self.state.modes, |c| c.step);
        let step = if self.based() && t > 0.0 {
            step + (ground(&self.drive, t) - ground(&self.drive, t - dt))
        } else {
            step
        };
        let mut motion = self.motion(t, step);
        motion.next_step[self.axis] = self.next_step(t, dt);
        Ok(motion)
    }
}

/// One mode's energy and books (Verlet's kinetic energy m q'(n-1/2) q'(n+1/2) / 2).
fn mode_energy(m: &crate::structure::Mode, c: &ContainerState, dt: f64) -> ContainerEnergy {
    let ahead = c.half_velocity + c.acceleration * dt;
    ContainerEnergy {
        kinetic: 0.5 * m.mass * c.half_velocity * ahead,
        spring: 0.5 * m.stiffness * c.position * c.position,
        forcing_work: c.forcing_work,
        dissipated_viscous: c.dissipated_viscous,
        initial_energy: c.initial_energy,
    }
}

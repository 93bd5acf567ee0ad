//! Energy bookkeeping: what the granulate holds, what it lost and how, and what the walls put in.
//! It must balance: kinetic + elastic + potential - initial = wall work - dissipated.

use serde::{Deserialize, Serialize};

use crate::Vec3;

/// Running integrals, accumulated in f64 every step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Accumulators {
    /// Work done by the walls on the granulate since t = 0 (trapezoid over steps), J.
    pub wall_work: f64,
    /// Impulse of the walls on the granulate since t = 0, N s.
    pub impulse: [f64; 3],
    pub dissipated_normal: f64,
    pub dissipated_tangential: f64,
    pub dissipated_sliding: f64,
    /// Wall power and normal damping power at the last step (trapezoid state).
    pub wall_power: f64,
    pub damping_power: f64,
    /// Total wall force at the last step (trapezoid state for the impulse).
    pub wall_force: [f64; 3],
    /// Total energy at t = 0.
    pub initial_energy: f64,
}

impl Accumulators {
    pub fn dissipated(&self) -> f64 {
        self.dissipated_normal + self.dissipated_tangential + self.dissipated_sliding
    }

    /// Folds one step's wall force and powers in (trapezoid rule).
    pub fn advance(&mut self, dt: f64, wall_force: &Vec3, wall_power: f64, damping_power: f64) {
        self.wall_work += 0.5 * dt * (self.wall_power + wall_power);
        self.dissipated_normal += 0.5 * dt * (self.damping_power + damping_power);
        for k in 0..3 {
            self.impulse[k] += 0.5 * dt * (self.wall_force[k] + wall_force[k]);
        }
        self.wall_power = wall_power;
        self.damping_power = damping_power;
        self.wall_force = [wall_force[0], wall_force[1], wall_force[2]];
    }
}

/// The energy content and history of the granulate at one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct EnergySample {
    pub time: f64,
    pub step: u64,
    pub kinetic_translational: f64,
    pub kinetic_rotational: f64,
    pub elastic_normal: f64,
    pub elastic_tangential: f64,
    /// -sum m g.x (zero without gravity).
    pub potential_gravity: f64,
    pub dissipated_normal: f64,
    pub dissipated_tangential: f64,
    pub dissipated_sliding: f64,
    pub wall_work: f64,
    pub initial_energy: f64,
    pub contacts: u32,
    pub wall_contacts: u32,
    /// Largest overlap since the previous sample, m.
    pub max_overlap: f64,
}

impl EnergySample {
    pub fn stored(&self) -> f64 {
        self.kinetic_translational
            + self.kinetic_rotational
            + self.elastic_normal
            + self.elastic_tangential
            + self.potential_gravity
    }

    pub fn dissipated(&self) -> f64 {
        self.dissipated_normal + self.dissipated_tangential + self.dissipated_sliding
    }

    /// stored - initial - (work in - dissipated): zero for exact bookkeeping.
    pub fn balance_error(&self) -> f64 {
        self.stored() - self.initial_energy - (self.wall_work - self.dissipated())
    }

    /// The energy that flowed through the system: what the error is measured against.
    pub fn scale(&self) -> f64 {
        self.stored().abs() + self.initial_energy.abs() + self.wall_work.abs() + self.dissipated()
    }
}

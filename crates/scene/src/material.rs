//! The `[material]` and `[contact]` tables: one material for grains and walls, and the contact
//! law with its reference speed and skin.

use serde::{Deserialize, Serialize};

/// One material for particles and walls.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Material {
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    pub restitution: f64,
    pub friction: f64,
    /// Restitution of grain-wall contacts when it differs from grain pairs' (absent:
    /// `restitution`): LIGGGHTS's `hertz/stiffness` damps a wall contact with the grain's mass,
    /// a pair with half of it, so one gamman gives two restitutions (`gdamp import`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wall_restitution: Option<f64>,
}

impl Material {
    /// Restitution of grain-wall contacts.
    pub fn wall_restitution(&self) -> f64 {
        self.wall_restitution.unwrap_or(self.restitution)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactModel {
    /// Brilliantov's viscoelastic Hertz (the seed's model): restitution depends on impact speed.
    Viscoelastic,
    /// LIGGGHTS `model hertz`: damping chosen so restitution is the same at every speed.
    Hertz,
}

impl ContactModel {
    pub fn name(self) -> &'static str {
        match self {
            ContactModel::Viscoelastic => "viscoelastic",
            ContactModel::Hertz => "hertz",
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Contact {
    pub model: ContactModel,
    /// Impact speed (m/s) at which the viscoelastic model gives exactly `material.restitution`.
    /// Absent: the largest relative wall speed of the scene, 2 * amplitude * omega.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference_velocity: Option<f64>,
    /// Verlet-list skin as a fraction of the particle radius.
    pub skin: f64,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            youngs_modulus: 203e9,
            poisson_ratio: 0.3,
            restitution: 0.9,
            friction: 0.1,
            wall_restitution: None,
        }
    }
}

impl Default for Contact {
    fn default() -> Self {
        Contact {
            model: ContactModel::Viscoelastic,
            reference_velocity: None,
            skin: 0.1,
        }
    }
}

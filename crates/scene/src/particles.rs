//! The `[particles]` table: how many grains, their radius (one value or a distribution),
//! density and fill, and how they start.

use serde::{Deserialize, Serialize};

use crate::distribution::{Distribution, RadiusText};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "ParticlesText", into = "ParticlesText")]
pub struct Particles {
    pub count: usize,
    /// The grains' radius, m; with a size distribution (`distribution`) or species, the
    /// largest a grain has (what cells, skins and the container's size are checked with).
    pub radius: f64,
    /// `particles.radius` as a distribution table instead of one value.
    pub distribution: Option<Distribution>,
    pub density: f64,
    /// The fill as a solid fraction of the container's volume instead of a count: read, turned
    /// into `count` (the nearest whole number of grains) and left out of the resolved scene.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solid_fraction: Option<f64>,
    /// How the grains start: at rest where they were placed, or poured and settled under
    /// `time.gravity` with the box still, before the drive begins.
    #[serde(skip_serializing_if = "Start::is_rest")]
    pub start: Start,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Start {
    /// At rest where placed (random, or a jittered lattice for dense fills).
    #[default]
    Rest,
    /// Placed, then fallen and come to rest under gravity in the still box (the usual start of
    /// an experiment on the ground).
    Settled,
}

impl Start {
    pub fn is_rest(&self) -> bool {
        *self == Start::Rest
    }
}

/// `particles` as the scene text has it: `radius` a number or a distribution table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct ParticlesText {
    count: usize,
    radius: RadiusText,
    density: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    solid_fraction: Option<f64>,
    #[serde(skip_serializing_if = "Start::is_rest")]
    start: Start,
}

impl Default for ParticlesText {
    fn default() -> Self {
        Particles::default().into()
    }
}

impl From<ParticlesText> for Particles {
    fn from(t: ParticlesText) -> Particles {
        let (radius, distribution) = match t.radius {
            RadiusText::One(r) => (r, None),
            RadiusText::Distribution(d) => (d.range().1, Some(d)),
        };
        Particles {
            count: t.count,
            radius,
            distribution,
            density: t.density,
            solid_fraction: t.solid_fraction,
            start: t.start,
        }
    }
}

impl From<Particles> for ParticlesText {
    fn from(p: Particles) -> ParticlesText {
        ParticlesText {
            count: p.count,
            radius: p.radius_text(),
            density: p.density,
            solid_fraction: p.solid_fraction,
            start: p.start,
        }
    }
}

impl Particles {
    /// `radius` as the text gives it: the distribution, or the one value.
    pub fn radius_text(&self) -> RadiusText {
        match &self.distribution {
            Some(d) => RadiusText::Distribution(d.clone()),
            None => RadiusText::One(self.radius),
        }
    }
}

impl Default for Particles {
    fn default() -> Self {
        Particles {
            count: 507,
            radius: 0.002,
            distribution: None,
            density: 7800.0,
            solid_fraction: None,
            start: Start::Rest,
        }
    }
}

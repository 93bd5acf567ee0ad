//! What a scene whose grains differ resolves to: each grain's species and radius drawn from
//! the seed (`Grains`), and one scene of identical grains per species (`proxies`) for the
//! time step and the impact checks.

use serde::Serialize;

use crate::distribution::RadiusText;
use crate::random::Rng;
use crate::scene::Scene;
use crate::species::{resolve_pairs, Species};

/// Mixed into the scene's seed for the radii's stream, so drawing radii leaves the placement's
/// stream as it was.
const RADII_STREAM: u64 = 0x5bd1_e995_c2b2_ae35;

/// A species resolved: every value given.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Kind {
    pub name: String,
    pub count: usize,
    pub radius: RadiusText,
    pub density: f64,
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
}

/// The grains of a scene whose grains differ (several species or a size distribution).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Grains {
    pub kinds: Vec<Kind>,
    /// Each grain's species (an index of `kinds`) and radius, m: species by species.
    pub species: Vec<u16>,
    pub radii: Vec<f64>,
    /// Restitution and friction of species a against b at `a * kinds.len() + b` (symmetric).
    pub restitution: Vec<f64>,
    pub friction: Vec<f64>,
    /// Of each species against the walls.
    pub wall_restitution: Vec<f64>,
    pub wall_friction: Vec<f64>,
}

impl Grains {
    pub fn mass(&self, i: usize) -> f64 {
        let r = self.radii[i];
        self.kinds[self.species[i] as usize].density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r
    }

    pub fn total_mass(&self) -> f64 {
        (0..self.radii.len()).map(|i| self.mass(i)).sum()
    }

    pub fn volume(&self) -> f64 {
        self.radii
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r)
            .sum()
    }

    /// The smallest radius of each species, m.
    pub fn smallest_radii(&self) -> Vec<f64> {
        let mut lo = vec![f64::INFINITY; self.kinds.len()];
        for (s, r) in self.species.iter().zip(&self.radii) {
            lo[*s as usize] = lo[*s as usize].min(*r);
        }
        lo
    }
}

impl Scene {
    /// Whether the grains differ from each other (species, or a size distribution): the
    /// engine then takes its per-grain path.
    pub fn grains_differ(&self) -> bool {
        !self.species.is_empty() || self.particles.distribution.is_some()
    }

    /// The grains of a scene whose grains differ, each one's species and radius drawn from the
    /// scene's seed (a stream of its own); None where every grain is the same.
    pub fn grains(&self) -> Option<Grains> {
        if !self.grains_differ() {
            return None;
        }
        let mut rng = Rng::new(self.seed ^ RADII_STREAM);
        let p = &self.particles;
        let m = &self.material;
        let one = [Species {
            name: "grains".into(),
            count: Some(p.count),
            radius: Some(p.radius_text()),
            ..Species::default()
        }];
        let list: &[Species] = if self.species.is_empty() {
            &one
        } else {
            &self.species
        };
        let kinds: Vec<Kind> = list
            .iter()
            .map(|s| Kind {
                name: s.name.clone(),
                count: s.count.unwrap_or(0),
                radius: s.radius.clone().unwrap_or_else(|| p.radius_text()),
                density: s.density.unwrap_or(p.density),
                youngs_modulus: s.youngs_modulus.unwrap_or(m.youngs_modulus),
                poisson_ratio: s.poisson_ratio.unwrap_or(m.poisson_ratio),
            })
            .collect();
        let n = kinds.len();
        let (mut species, mut radii) = (Vec::new(), Vec::new());
        for (k, kind) in kinds.iter().enumerate() {
            radii.extend(kind.radius.draw(kind.count, &mut rng));
            species.extend(std::iter::repeat_n(k as u16, kind.count));
        }
        let mut g = Grains {
            kinds,
            species,
            radii,
            restitution: vec![m.restitution; n * n],
            friction: vec![m.friction; n * n],
            wall_restitution: vec![m.wall_restitution(); n],
            wall_friction: vec![m.friction; n],
        };
        let pairs = if self.species.is_empty() {
            Vec::new()
        } else {
            resolve_pairs(&self.species, &self.pairs).unwrap_or_default()
        };
        let at = |name: &str| list.iter().position(|s| s.name == name);
        for pair in &pairs {
            let (e, mu) = (
                pair.restitution.unwrap_or(f64::NAN),
                pair.friction.unwrap_or(f64::NAN),
            );
            match (at(&pair.species[0]), at(&pair.species[1])) {
                (Some(a), Some(b)) => {
                    for (x, y) in [(a, b), (b, a)] {
                        g.restitution[x * n + y] = e;
                        g.friction[x * n + y] = mu;
                    }
                }
                (Some(a), None) => {
                    g.wall_restitution[a] = e;
                    g.wall_friction[a] = mu;
                }
                _ => {}
            }
        }
        Some(g)
    }
}

impl Scene {
    /// One scene of identical grains for each species, of its smallest grain and its own
    /// values (its pair with itself and with the wall): where grains differ, the time step
    /// and the impact checks take the most demanding of these (docs/physics.md 9: the
    /// stiffest, lightest pair), not a mean. None where every grain is the same.
    pub fn proxies(&self) -> Option<Vec<Scene>> {
        let g = self.grains()?;
        let n = g.kinds.len();
        let smallest = g.smallest_radii();
        Some(
            g.kinds
                .iter()
                .enumerate()
                .filter(|(k, _)| smallest[*k].is_finite())
                .map(|(k, kind)| {
                    let mut s = self.clone();
                    s.species.clear();
                    s.pairs.clear();
                    s.particles.distribution = None;
                    s.particles.radius = smallest[k];
                    s.particles.density = kind.density;
                    s.material.youngs_modulus = kind.youngs_modulus;
                    s.material.poisson_ratio = kind.poisson_ratio;
                    s.material.restitution = g.restitution[k * n + k];
                    s.material.friction = g.friction[k * n + k];
                    s.material.wall_restitution = Some(g.wall_restitution[k]);
                    s
                })
                .collect(),
        )
    }
}

//! What a scene whose grains differ resolves to: each grain's species and radius drawn from
//! the seed (`Grains`), and one scene of identical grains per species (`proxies`) for the
//! time step and the impact checks.

use serde::Serialize;

use crate::distribution::RadiusText;
use crate::error::{invalid, SceneError};
use crate::limits::{within, DENSITY_RANGE, MAX_FRICTION, RADIUS_RANGE, YOUNGS_RANGE};
use crate::material::ContactModel;
use crate::random::Rng;
use crate::scene::Scene;
use crate::species::{number_shares, resolve_pairs, resolve_species, Species};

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

impl Scene {
    /// A size distribution's defaults spelled out and checked (`particles.radius.*`), and
    /// `particles.radius` made the largest radius any grain has.
    pub(crate) fn resolve_radii(&mut self) -> Result<(), SceneError> {
        if let Some(d) = &self.particles.distribution {
            let d = d.resolved("particles.radius")?;
            self.particles.radius = d.range().1;
            self.particles.distribution = Some(d);
        }
        let p = self.particles.clone();
        for (k, s) in self.species.iter_mut().enumerate() {
            let r = s.radius.clone().unwrap_or_else(|| p.radius_text());
            s.radius = Some(r.resolved(&format!("species[{k}].radius"))?);
        }
        if !self.species.is_empty() {
            let largest = self
                .species
                .iter()
                .filter_map(|s| s.radius.as_ref())
                .map(RadiusText::largest)
                .fold(0.0, f64::max);
            self.particles.radius = largest;
            // the species carry their radii; `particles` keeps the largest, one value
            self.particles.distribution = None;
        }
        Ok(())
    }

    /// Species resolved (`resolve_species`), their pairs listed whole (`resolve_pairs`).
    pub(crate) fn resolve_species(&mut self, count_given: bool) -> Result<(), SceneError> {
        if self.species.is_empty() {
            if let Some(k) = (!self.pairs.is_empty()).then_some(0) {
                return Err(invalid(format!("pairs[{k}]"), "pairs name species, and the scene has none: give [[species]] or leave pairs out".into()));
            }
            return Ok(());
        }
        let count = resolve_species(
            &mut self.species,
            &self.particles,
            &self.material,
            count_given,
        )?;
        self.particles.count = count;
        self.pairs = resolve_pairs(&self.species, &self.pairs)?;
        Ok(())
    }

    /// The mean volume of a grain where grains differ, m^3.
    pub(crate) fn mean_grain_volume(&self) -> f64 {
        let cube = if self.species.is_empty() {
            self.particles.radius_text().mean_cube()
        } else {
            number_shares(&self.species)
                .iter()
                .zip(&self.species)
                .map(|(p, s)| p * s.radius.as_ref().map_or(f64::NAN, RadiusText::mean_cube))
                .sum()
        };
        4.0 / 3.0 * std::f64::consts::PI * cube
    }

    /// Every species' values in the ranges one material's are, each pair's restitution and
    /// friction, and where grains that differ can go.
    pub(crate) fn validate_grains(&self) -> Result<(), SceneError> {
        if !self.grains_differ() {
            return Ok(());
        }
        let key = if self.species.is_empty() {
            "particles.radius"
        } else {
            "species"
        };
        if !self.container.cavities.is_empty() || self.has_meshes() {
            return Err(invalid(key, "grains of several sizes or species go in a plain box for now (no container.cavities, no meshes)".into()));
        }
        let radius_ok = |k: &str, r: &RadiusText| -> Result<(), SceneError> {
            let (lo, hi) = match r {
                RadiusText::One(r) => (*r, *r),
                RadiusText::Distribution(d) => d.range(),
            };
            for v in [lo, hi] {
                within(
                    k,
                    v,
                    RADIUS_RANGE,
                    "m",
                    "grains below 10 um are cohesive powders, above a metre boulders",
                )?;
            }
            Ok(())
        };
        radius_ok("particles.radius", &self.particles.radius_text())?;
        let value = |v: Option<f64>| v.unwrap_or(f64::NAN);
        for (k, s) in self.species.iter().enumerate() {
            let key = |f: &str| format!("species[{k}].{f}");
            if s.count.is_none() {
                return Err(invalid(
                    key("count"),
                    format!("species '{}' has no count", s.name),
                ));
            }
            radius_ok(
                &key("radius"),
                s.radius.as_ref().unwrap_or(&RadiusText::One(f64::NAN)),
            )?;
            within(
                &key("density"),
                value(s.density),
                DENSITY_RANGE,
                "kg/m^3",
                "solids lie between the lightest foams and osmium",
            )?;
            within(
                &key("youngs_modulus"),
                value(s.youngs_modulus),
                YOUNGS_RANGE,
                "Pa",
                "solids lie between soft gels and diamond",
            )?;
            let nu = value(s.poisson_ratio);
            if !(nu > -1.0 && nu < 0.5) {
                return Err(invalid(
                    key("poisson_ratio"),
                    format!("{nu} is outside (-1, 0.5)"),
                ));
            }
        }
        for (k, p) in self.pairs.iter().enumerate() {
            let (e, mu) = (value(p.restitution), value(p.friction));
            let low = self.contact.model == ContactModel::Viscoelastic && e < 0.05;
            if !(e > 0.0 && e <= 1.0) || low {
                return Err(invalid(
                    format!("pairs[{k}].restitution"),
                    format!("{e} is outside (0, 1] (and at least 0.05 for the viscoelastic law)"),
                ));
            }
            if !(0.0..=MAX_FRICTION).contains(&mu) {
                return Err(invalid(
                    format!("pairs[{k}].friction"),
                    format!("{mu} is outside [0, {MAX_FRICTION}]"),
                ));
            }
        }
        Ok(())
    }
}

//! Several kinds of grain in one cavity (`[[species]]`), their pair values (`[[pairs]]`), and
//! the grains a scene resolves to: each one's species and radius, drawn from the seed.
//!
//! Mixing rule for a pair the scene does not give (docs/physics.md 9): restitution
//! sqrt(e_a e_b), friction (mu_a + mu_b) / 2; a species against a wall: its `wall_restitution`
//! and `wall_friction` (default its own restitution and friction, as for one material).

use serde::{Deserialize, Serialize};

use crate::distribution::RadiusText;
use crate::error::{invalid, SceneError};
use crate::material::Material;
use crate::particles::Particles;

/// The name a pair uses for the container's walls.
pub const WALL: &str = "wall";
/// Fractions of the species sum to 1 within this.
pub const FRACTION_SUM_TOLERANCE: f64 = 1e-6;

/// One kind of grain. A key left out is the scene's `particles` or `material` value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Species {
    pub name: String,
    /// Grains of this species; or `fraction` (of `particles.count` by number) or
    /// `mass_fraction` (of the grains' mass): read and turned into `count`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fraction: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_fraction: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<RadiusText>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub youngs_modulus: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wall_restitution: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wall_friction: Option<f64>,
}

/// Restitution and friction of one pair of species, or of a species and `"wall"`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PairSetting {
    pub species: [String; 2],
    #[serde(skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
}

/// The species as the scene resolves them: each key given (from `particles` and `material`
/// where left out), fractions turned into counts summing to `particles.count`; returns the
/// total count. `count_given`: the scene gave `particles.count` (else it is the counts' sum).
pub fn resolve_species(
    species: &mut [Species],
    particles: &Particles,
    material: &Material,
    count_given: bool,
) -> Result<usize, SceneError> {
    let key = |k: usize, f: &str| format!("species[{k}].{f}");
    for (k, s) in species.iter_mut().enumerate() {
        if s.name.is_empty() || s.name == WALL {
            return Err(invalid(key(k, "name"), format!("'{}' is not a name: give each species a name of its own (not \"{WALL}\", which names the walls in pairs)", s.name)));
        }
        let radius = s.radius.clone().unwrap_or_else(|| particles.radius_text());
        s.radius = Some(radius.resolved(&key(k, "radius"))?);
        s.density.get_or_insert(particles.density);
        s.youngs_modulus.get_or_insert(material.youngs_modulus);
        s.poisson_ratio.get_or_insert(material.poisson_ratio);
        s.restitution.get_or_insert(material.restitution);
        s.friction.get_or_insert(material.friction);
        let e = s.restitution.unwrap_or(material.restitution);
        s.wall_restitution
            .get_or_insert(material.wall_restitution.unwrap_or(e));
        let mu = s.friction.unwrap_or(material.friction);
        s.wall_friction.get_or_insert(mu);
    }
    for (k, s) in species.iter().enumerate() {
        if species[..k].iter().any(|o| o.name == s.name) {
            return Err(invalid(
                key(k, "name"),
                format!("'{}' names two species", s.name),
            ));
        }
        let given = [
            s.count.is_some(),
            s.fraction.is_some(),
            s.mass_fraction.is_some(),
        ];
        match given.iter().filter(|g| **g).count() {
            0 => return Err(invalid(key(k, "count"), format!("species '{}' has no count: give count, fraction (of particles.count) or mass_fraction", s.name))),
            1 => {}
            _ => return Err(invalid(key(k, "count"), "give one of count, fraction and mass_fraction".into())),
        }
    }
    let kind = |s: &Species| (s.count.is_some(), s.fraction.is_some());
    if let Some(k) = species.iter().position(|s| kind(s) != kind(&species[0])) {
        return Err(invalid(
            key(k, "count"),
            "give every species a count, or every one a fraction, or every one a mass_fraction"
                .into(),
        ));
    }
    if species[0].count.is_some() {
        let total: usize = species.iter().filter_map(|s| s.count).sum();
        if count_given && total != particles.count {
            return Err(invalid("particles.count", format!("{} is not the species' counts' sum {total}: leave particles.count out or make them agree", particles.count)));
        }
        return Ok(total);
    }
    // fractions: each species' share of the number, from its mass share over its mean grain mass
    let (shares, name): (Vec<f64>, &str) = if species[0].fraction.is_some() {
        (
            species.iter().filter_map(|s| s.fraction).collect(),
            "fraction",
        )
    } else {
        (
            species
                .iter()
                .map(|s| {
                    let r = s.radius.as_ref().map_or(f64::NAN, RadiusText::mean_cube);
                    s.mass_fraction.unwrap_or(0.0) / (s.density.unwrap_or(1.0) * r)
                })
                .collect(),
            "mass_fraction",
        )
    };
    let given: Vec<f64> = species
        .iter()
        .filter_map(|s| s.fraction.or(s.mass_fraction))
        .collect();
    for (k, f) in given.iter().enumerate() {
        if !(f.is_finite() && *f >= 0.0 && *f <= 1.0) {
            return Err(invalid(
                key(k, name),
                format!("{f} is not a fraction in [0, 1]"),
            ));
        }
    }
    let sum: f64 = given.iter().sum();
    if (sum - 1.0).abs() > FRACTION_SUM_TOLERANCE {
        return Err(invalid(
            key(0, name),
            format!("the species' {name}s sum to {sum}, not 1"),
        ));
    }
    let counts = crate::distribution::largest_remainder(particles.count, &shares);
    for (s, c) in species.iter_mut().zip(counts) {
        s.count = Some(c);
        s.fraction = None;
        s.mass_fraction = None;
    }
    Ok(particles.count)
}

/// Every pair of species and every species with the wall, as given or by the mixing rule, in
/// order (a with b for a <= b, then each with the wall); refuses a pair naming no species.
pub fn resolve_pairs(
    species: &[Species],
    pairs: &[PairSetting],
) -> Result<Vec<PairSetting>, SceneError> {
    let index = |k: usize, name: &str| -> Result<Option<usize>, SceneError> {
        if name == WALL {
            return Ok(None);
        }
        species
            .iter()
            .position(|s| s.name == name)
            .map(Some)
            .ok_or_else(|| {
                invalid(
                    format!("pairs[{k}].species"),
                    format!("'{name}' names no species (nor \"{WALL}\")"),
                )
            })
    };
    let mut given = Vec::new();
    for (k, p) in pairs.iter().enumerate() {
        let (a, b) = (index(k, &p.species[0])?, index(k, &p.species[1])?);
        let ends = match (a, b) {
            (None, None) => {
                return Err(invalid(
                    format!("pairs[{k}].species"),
                    "a pair of two walls: name a species".into(),
                ))
            }
            (Some(a), Some(b)) => (a.min(b), Some(a.max(b))),
            (Some(a), None) | (None, Some(a)) => (a, None),
        };
        if given.iter().any(|(e, _)| *e == ends) {
            return Err(invalid(
                format!("pairs[{k}].species"),
                "this pair is given twice".into(),
            ));
        }
        given.push((ends, p));
    }
    let value = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let mut out = Vec::new();
    let n = species.len();
    let pairs_in_order = (0..n)
        .flat_map(|a| (a..n).map(move |b| (a, Some(b))))
        .chain((0..n).map(|a| (a, None)));
    for ends in pairs_in_order {
        let (a, b) = ends;
        let (sa, given) = (
            &species[a],
            given.iter().find(|(e, _)| *e == ends).map(|(_, p)| *p),
        );
        let (e, mu) = match b {
            Some(b) => {
                let sb = &species[b];
                (
                    (value(sa.restitution) * value(sb.restitution)).sqrt(),
                    0.5 * (value(sa.friction) + value(sb.friction)),
                )
            }
            None => (value(sa.wall_restitution), value(sa.wall_friction)),
        };
        out.push(PairSetting {
            species: [
                sa.name.clone(),
                b.map_or(WALL.to_string(), |b| species[b].name.clone()),
            ],
            restitution: Some(given.and_then(|p| p.restitution).unwrap_or(e)),
            friction: Some(given.and_then(|p| p.friction).unwrap_or(mu)),
        });
    }
    Ok(out)
}

/// The number share of each species (their counts', or their fractions': by number as given,
/// by mass over each one's mean grain mass), normalised; radii must be resolved.
pub(crate) fn number_shares(species: &[Species]) -> Vec<f64> {
    let raw: Vec<f64> = species
        .iter()
        .map(|s| match (s.count, s.fraction, s.mass_fraction) {
            (Some(c), _, _) => c as f64,
            (None, Some(f), _) => f,
            (None, None, Some(f)) => {
                f / (s.density.unwrap_or(1.0)
                    * s.radius.as_ref().map_or(f64::NAN, RadiusText::mean_cube))
            }
            _ => 0.0,
        })
        .collect();
    let sum: f64 = raw.iter().sum();
    raw.iter().map(|x| x / sum).collect()
}

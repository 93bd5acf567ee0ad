//! Grains that differ (species, size distributions): each grain's radius and inertia, each
//! pair of species' and each species-wall's material constants, which the force stages
//! gather per contact (`Sizes`; docs/physics.md 9). Scenes of identical grains never come here.

use crate::contact::{History, NormalLaw};
use crate::material::{damping_ratio, dissipative_constant, PairConstants};
use crate::scene::Scene;
use crate::Vec3;

/// What a pair of species (or a species and the wall) shares whatever the grains' sizes.
#[derive(Clone, Copy, Debug)]
struct PairMaterial {
    youngs: f64,
    shear: f64,
    /// The viscoelastic A: a material constant (Brilliantov), set so the pair's restitution
    /// holds at the reference speed for the species' grains of mean volume.
    dissipative_constant: f64,
    damping_ratio: f64,
    friction: f64,
}

pub(crate) struct PerGrain {
    pub radius: Vec<f64>,
    pub species: Vec<u16>,
    pub mass: Vec<f64>,
    pub inertia: Vec<f64>,
    /// dt / m and dt / I: a whole step's kick per unit force and per unit torque.
    pub kick: Vec<f64>,
    pub spin: Vec<f64>,
    pub smallest_radius: f64,
    kinds: usize,
    pairs: Vec<PairMaterial>,
    walls: Vec<PairMaterial>,
}

/// 1/E* and 1/G* of two materials (E, nu) (docs/physics.md 9).
fn effective_moduli((ea, na): (f64, f64), (eb, nb): (f64, f64)) -> (f64, f64) {
    let youngs = 1.0 / ((1.0 - na * na) / ea + (1.0 - nb * nb) / eb);
    let shear = 1.0 / (2.0 * (2.0 - na) * (1.0 + na) / ea + 2.0 * (2.0 - nb) * (1.0 + nb) / eb);
    (youngs, shear)
}

impl PerGrain {
    /// The scene's grains at step `dt`; None where every grain is the same.
    pub fn of(scene: &Scene, dt: f64) -> Option<PerGrain> {
        let g = scene.grains()?;
        let n = g.kinds.len();
        let v_ref = scene.reference_velocity();
        let material = |k: usize| (g.kinds[k].youngs_modulus, g.kinds[k].poisson_ratio);
        // each species' grain of mean volume, for the pair's A
        let nominal: Vec<(f64, f64)> = g
            .kinds
            .iter()
            .map(|k| {
                let r = k.radius.mean_cube().cbrt();
                (r, k.density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r)
            })
            .collect();
        let constants = |youngs: f64, shear: f64, e: f64, mu: f64, (r, m): (f64, f64)| {
            let mut c = PairConstants {
                mass: m,
                radius: r,
                youngs,
                shear,
                rho_h: 4.0 / 3.0 * youngs * r.sqrt(),
                dissipative_constant: 0.0,
                damping_ratio: damping_ratio(e),
                friction: mu,
            };
            c.dissipative_constant = dissipative_constant(e, v_ref, &c);
            PairMaterial {
                youngs,
                shear,
                dissipative_constant: c.dissipative_constant,
                damping_ratio: c.damping_ratio,
                friction: mu,
            }
        };
        let mut pairs = Vec::with_capacity(n * n);
        for a in 0..n {
            for b in 0..n {
                let (youngs, shear) = effective_moduli(material(a), material(b));
                let ((ra, ma), (rb, mb)) = (nominal[a], nominal[b]);
                let reduced = (ra * rb / (ra + rb), ma * mb / (ma + mb));
                let (e, mu) = (g.restitution[a * n + b], g.friction[a * n + b]);
                pairs.push(constants(youngs, shear, e, mu, reduced));
            }
        }
        // the wall is of each species' own material, of infinite mass and radius
        let walls = (0..n)
            .map(|a| {
                let (youngs, shear) = effective_moduli(material(a), material(a));
                constants(
                    youngs,
                    shear,
                    g.wall_restitution[a],
                    g.wall_friction[a],
                    nominal[a],
                )
            })
            .collect();
        let mass: Vec<f64> = (0..g.radii.len()).map(|i| g.mass(i)).collect();
        let inertia: Vec<f64> = mass
            .iter()
            .zip(&g.radii)
            .map(|(m, r)| 0.4 * m * r * r)
            .collect();
        Some(PerGrain {
            kick: mass.iter().map(|m| dt / m).collect(),
            spin: inertia.iter().map(|i| dt / i).collect(),
            smallest_radius: g.radii.iter().copied().fold(f64::INFINITY, f64::min),
            radius: g.radii,
            species: g.species,
            mass,
            inertia,
            kinds: n,
            pairs,
            walls,
        })
    }

    fn constants(&self, m: &PairMaterial, mass: f64, radius: f64) -> PairConstants {
        PairConstants {
            mass,
            radius,
            youngs: m.youngs,
            shear: m.shear,
            rho_h: 4.0 / 3.0 * m.youngs * radius.sqrt(),
            dissipative_constant: m.dissipative_constant,
            damping_ratio: m.damping_ratio,
            friction: m.friction,
        }
    }

    /// The constants of grains i and j in contact: R*, m* theirs, the rest their species'.
    #[inline]
    pub fn pair(&self, i: usize, j: usize) -> PairConstants {
        let (si, sj) = (self.species[i] as usize, self.species[j] as usize);
        let (ri, rj) = (self.radius[i], self.radius[j]);
        let (mi, mj) = (self.mass[i], self.mass[j]);
        self.constants(
            &self.pairs[si * self.kinds + sj],
            mi * mj / (mi + mj),
            ri * rj / (ri + rj),
        )
    }

    /// The constants of grain i against a wall.
    #[inline]
    pub fn wall(&self, i: usize) -> PairConstants {
        self.constants(
            &self.walls[self.species[i] as usize],
            self.mass[i],
            self.radius[i],
        )
    }

    /// Contact types: each pair of species (a, b), a <= b, at a n + b, and each species with
    /// the walls at n^2 + a (entries a > b stay empty).
    pub fn contact_types(&self) -> usize {
        self.kinds * self.kinds + self.kinds
    }

    /// The contact type of a record (`j` a grain or `WALL`).
    #[inline]
    pub fn contact_type(&self, i: u32, j: u32) -> usize {
        let si = self.species[i as usize] as usize;
        if j == super::contact::WALL {
            return self.kinds * self.kinds + si;
        }
        let sj = self.species[j as usize] as usize;
        si.min(sj) * self.kinds + si.max(sj)
    }

    /// Each contact type's name from the species' names ("a-b", "a-wall"), None for the
    /// empty entries.
    pub fn contact_names(&self, names: &[String]) -> Vec<Option<String>> {
        let n = self.kinds;
        (0..self.contact_types())
            .map(|t| match (t / n, t % n) {
                (a, b) if a < n && a <= b => Some(format!("{}-{}", names[a], names[b])),
                (a, _) if a < n => None,
                _ => Some(format!("{}-wall", names[t - n * n])),
            })
            .collect()
    }

    /// The tangential springs' energy by contact type, the pair list's and the walls', into
    /// `out` (kept between evaluations, so the step allocates nothing).
    pub fn springs_by_type(
        &self,
        out: &mut Vec<f64>,
        (pairs, history, live): (&[[u32; 2]], &[History], &[bool]),
        wall_ids: &[(u32, u32)],
        wall_history: &[History],
    ) {
        out.clear();
        out.resize(self.contact_types(), 0.0);
        // most listed pairs hold no spring: adding their +0.0 to a sum of energies (>= +0.0)
        // leaves it as it is, to the bit, so they are skipped, by their `live` flags first
        // (false: the default history) so that their histories are not read
        debug_assert_eq!(live.len(), pairs.len());
        for (k, _) in live.iter().enumerate().filter(|(_, &l)| l) {
            let h = &history[k];
            if h.energy != 0.0 {
                let [i, j] = pairs[k];
                out[self.contact_type(i, j)] += h.energy;
            }
        }
        for (&(i, _), h) in wall_ids.iter().zip(wall_history) {
            out[self.contact_type(i, super::contact::WALL)] += h.energy;
        }
    }

    /// The lever arms of i and j to their contact point at centre distance `dist`: shared in
    /// proportion to the radii, so they sum to the distance and friction conserves angular
    /// momentum exactly (equal grains: half each, as identical grains' are).
    #[inline(always)]
    pub fn arms(&self, i: usize, j: usize, dist: f64) -> (f64, f64) {
        let (ri, rj) = (self.radius[i], self.radius[j]);
        (dist * (ri / (ri + rj)), dist * (rj / (ri + rj)))
    }
}

/// The elastic energy of the listed pairs' contacts where grains differ, J.
pub(super) fn pair_elastic_energy<N: NormalLaw>(
    g: &PerGrain,
    pairs: &[[u32; 2]],
    x: &[Vec3],
) -> f64 {
    let mut sum = 0.0;
    for &[i, j] in pairs {
        let (i, j) = (i as usize, j as usize);
        let xi = g.radius[i] + g.radius[j] - (x[i] - x[j]).norm();
        if xi > 0.0 {
            sum += N::new(&g.pair(i, j)).energy(xi);
        }
    }
    sum
}

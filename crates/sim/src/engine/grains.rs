//! Grains that differ (species, size distributions): each grain's radius and inertia, each
//! pair of species' and each species-wall's material constants, and the pair stage that reads
//! them contact by contact (docs/physics.md 9). Scenes of identical grains never come here.

use super::contact::{tangential, Dissipative, Kernel, Tally};
use super::state::{Accumulation, Kinematics};
use crate::contact::{step_normal_force, History, NormalLaw, TangentialLaw};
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

    /// The tangential springs' energy by contact type: the pair list's and the walls'.
    pub fn springs_by_type(
        &self,
        pairs: &[[u32; 2]],
        history: &[History],
        wall_ids: &[(u32, u32)],
        wall_history: &[History],
    ) -> Vec<f64> {
        let mut out = vec![0.0; self.contact_types()];
        for (&[i, j], h) in pairs.iter().zip(history) {
            out[self.contact_type(i, j)] += h.energy;
        }
        for (&(i, _), h) in wall_ids.iter().zip(wall_history) {
            out[self.contact_type(i, super::contact::WALL)] += h.energy;
        }
        out
    }

    /// The lever arms of i and j to their contact point at centre distance `dist`: shared in
    /// proportion to the radii, so they sum to the distance and friction conserves angular
    /// momentum exactly (equal grains: half each, as the scalar path).
    #[inline(always)]
    pub fn arms(&self, i: usize, j: usize, dist: f64) -> (f64, f64) {
        let (ri, rj) = (self.radius[i], self.radius[j]);
        (dist * (ri / (ri + rj)), dist * (rj / (ri + rj)))
    }
}

impl<N: NormalLaw, T: TangentialLaw> Kernel<N, T> {
    /// The pair stage where grains differ: every listed pair with its own R*, m* and its
    /// species' constants, in pair order, into `acc` and `active`; pairs that came apart
    /// release their history.
    #[allow(clippy::too_many_arguments)]
    pub fn pairs_of_grains(
        &self,
        g: &PerGrain,
        pairs: &[[u32; 2]],
        history: &mut [History],
        live: &mut [bool],
        s: &Kinematics,
        acc: &mut Accumulation,
        active: &mut Vec<Dissipative>,
        tally: &mut Tally,
    ) {
        for (k, &[i, j]) in pairs.iter().enumerate() {
            let (iu, ju) = (i as usize, j as usize);
            let d = s.positions[iu] - s.positions[ju];
            let dist2 = d.norm_squared();
            let reach = g.radius[iu] + g.radius[ju];
            if dist2 >= reach * reach {
                if T::ENABLED && live[k] {
                    if history[k] != History::default() {
                        tally.tangential += history[k].energy;
                        history[k] = History::default();
                    }
                    live[k] = false;
                }
                continue;
            }
            let dist = dist2.sqrt();
            let n = d / dist;
            let xi = reach - dist;
            let pc = g.pair(iu, ju);
            let law = N::new(&pc);
            let (ki, kj) = (0.5 * g.kick[iu], 0.5 * g.kick[ju]);
            let v_rel =
                (s.velocities[iu] + s.forces[iu] * ki) - (s.velocities[ju] + s.forces[ju] * kj);
            let dv = s.velocities[iu] - s.velocities[ju];
            let xi_dot = -v_rel.dot(&n);
            let approach = -dv.dot(&n) * self.dt;
            let normal = step_normal_force(&law, xi, xi_dot, approach, self.dt, self.dt / pc.mass);
            let (ai, aj) = g.arms(iu, ju, dist);
            let mut contact = Dissipative {
                i,
                j,
                n,
                arm: ai,
                normal: normal.total - normal.elastic,
                ..Dissipative::default()
            };
            let mut force = n * normal.total;
            if T::ENABLED {
                live[k] = true;
                let predicted = |i: usize| s.spins[i] + s.torques[i] * (0.5 * g.spin[i]);
                let v_c = v_rel - (predicted(iu) * ai + predicted(ju) * aj).cross(&n);
                let moved = (dv - (s.spins[iu] * ai + s.spins[ju] * aj).cross(&n)) * self.dt;
                let out = tangential(
                    &T::new(&pc),
                    xi,
                    approach,
                    &normal,
                    &n,
                    &v_c,
                    &moved,
                    &mut history[k],
                );
                tally.stored(&out);
                tally.sliding_contacts += out.sliding as u32;
                contact.tangential = out.force;
                contact.sliding = out.sliding;
                force += out.force;
                let lever = n.cross(&out.force);
                acc.torques[iu] += lever * (-ai);
                acc.torques[ju] += lever * (-aj);
            }
            tally.max_overlap = tally.max_overlap.max(xi);
            tally.contacts += 1;
            acc.forces[iu] += force;
            acc.forces[ju] -= force;
            acc.mark(iu);
            acc.mark(ju);
            active.push(contact);
        }
    }
}

/// A pair record's contact-point velocity where grains differ: v_i - v_j - (a_i w_i + a_j w_j)
/// x n, velocities and spins advanced by `share` of each grain's own kick.
#[inline]
pub(super) fn pair_velocity_of_grains<T: TangentialLaw>(
    g: &PerGrain,
    c: &Dissipative,
    [v, f, w, t]: [&[Vec3]; 4],
    share: f64,
) -> Vec3 {
    let (i, j) = (c.i as usize, c.j as usize);
    let vi = v[i] + f[i] * (share * g.kick[i]);
    let vj = v[j] + f[j] * (share * g.kick[j]);
    if !T::ENABLED {
        return vi - vj;
    }
    let aj = c.arm * (g.radius[j] / g.radius[i]);
    let wi = w[i] + t[i] * (share * g.spin[i]);
    let wj = w[j] + t[j] * (share * g.spin[j]);
    vi - vj - (wi * c.arm + wj * aj).cross(&c.n)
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

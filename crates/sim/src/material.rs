//! Effective material values of a contact pair and the constants the contact laws read.

use serde::Serialize;

use crate::restitution::{v_star_for, HERTZ_TIME};
use crate::scene::{ContactModel, Scene};

/// Everything a contact law needs about one kind of contact (particle-particle or particle-wall).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct PairConstants {
    /// Effective mass m*, kg.
    pub mass: f64,
    /// Effective radius R*, m.
    pub radius: f64,
    /// Effective Young's modulus E*, Pa.
    pub youngs: f64,
    /// Effective shear modulus G*, Pa.
    pub shear: f64,
    /// rho_h = (4/3) E* sqrt(R*).
    pub rho_h: f64,
    /// Viscoelastic dissipative constant A, s (F = rho_h xi^1.5 + 1.5 A rho_h sqrt(xi) xi').
    pub dissipative_constant: f64,
    /// ln e / sqrt(ln^2 e + pi^2), <= 0: the damping ratio of LIGGGHTS's hertz law.
    pub damping_ratio: f64,
    /// Coulomb friction coefficient.
    pub friction: f64,
}

impl PairConstants {
    /// Hertz contact time at impact speed v (no damping).
    pub fn hertz_time(&self, v: f64) -> f64 {
        HERTZ_TIME * (self.mass / self.rho_h).powf(0.4) * v.powf(-0.2)
    }

    /// Scaled impact speed v* of the viscoelastic law at speed v.
    pub fn v_star(&self, v: f64) -> f64 {
        (1.5 * self.dissipative_constant * (self.rho_h / self.mass).powf(0.4)).sqrt() * v.powf(0.1)
    }
}

/// The scene's contact constants: one set for particle pairs, one for particle-wall contacts.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Contacts {
    pub particle: PairConstants,
    pub wall: PairConstants,
    pub model: ContactModel,
    /// Speed at which the viscoelastic restitution equals the scene's e, m/s.
    pub reference_velocity: f64,
}

impl Contacts {
    /// The scene's contact constants; where grains differ, those of the species whose own
    /// contacts are the shortest (its smallest grain: `Scene::proxies`), which the time step
    /// and the checks follow.
    pub fn of(scene: &Scene) -> Contacts {
        let Some(proxies) = scene.proxies() else {
            return Contacts::of_identical(scene);
        };
        proxies
            .iter()
            .map(Contacts::of_identical)
            .min_by(|a, b| {
                let v = a.reference_velocity;
                a.shortest_hertz_time(v)
                    .total_cmp(&b.shortest_hertz_time(v))
            })
            .unwrap_or_else(|| Contacts::of_identical(scene))
    }

    fn of_identical(scene: &Scene) -> Contacts {
        let m = &scene.material;
        let r = scene.particles.radius;
        let mass = scene.particle_mass();
        let nu = m.poisson_ratio;
        // identical materials: 1/E* = 2 (1 - nu^2)/E, 1/G* = 4 (2 - nu)(1 + nu)/E
        let youngs_pp = m.youngs_modulus / (2.0 * (1.0 - nu * nu));
        let shear_pp = m.youngs_modulus / (4.0 * (2.0 - nu) * (1.0 + nu));
        let v_ref = scene.reference_velocity();
        // the wall is of the particles' material, with infinite mass and radius
        let pair = |mass: f64, radius: f64, restitution: f64| {
            let rho_h = 4.0 / 3.0 * youngs_pp * radius.sqrt();
            let mut c = PairConstants {
                mass,
                radius,
                youngs: youngs_pp,
                shear: shear_pp,
                rho_h,
                dissipative_constant: 0.0,
                damping_ratio: damping_ratio(restitution),
                friction: m.friction,
            };
            c.dissipative_constant = dissipative_constant(restitution, v_ref, &c);
            c
        };
        Contacts {
            particle: pair(mass / 2.0, r / 2.0, m.restitution),
            wall: pair(mass, r, m.wall_restitution()),
            model: scene.contact.model,
            reference_velocity: v_ref,
        }
    }

    /// Shortest Hertz contact time of the scene's contacts at speed v.
    pub fn shortest_hertz_time(&self, v: f64) -> f64 {
        self.particle.hertz_time(v).min(self.wall.hertz_time(v))
    }
}

/// A such that e(v_ref) equals `e` for this pair: beta = v*^2 / v_ref^(1/5), A = (2/3) beta (m*/rho_h)^(2/5).
pub fn dissipative_constant(e: f64, v_ref: f64, pair: &PairConstants) -> f64 {
    let vs = v_star_for(e);
    let beta = vs * vs / v_ref.powf(0.2);
    2.0 / 3.0 * beta * (pair.mass / pair.rho_h).powf(0.4)
}

/// LIGGGHTS's b = ln e / sqrt(ln^2 e + pi^2) (0 for e = 1).
pub fn damping_ratio(e: f64) -> f64 {
    let l = e.ln();
    l / (l * l + std::f64::consts::PI * std::f64::consts::PI).sqrt()
}

/// The speed time steps are keyed to: the faster of the reference speed and the box's top wall
/// speed 2 A w (the fastest impact a driven box gives a grain at rest).
pub fn impact_speed(scene: &Scene, contacts: &Contacts) -> f64 {
    contacts.reference_velocity.max(scene.top_wall_speed())
}

/// How many times `limits.max_overlap` an elastic Hertz impact at the scene's fastest speed may
/// reach before the scene is refused: the run's own check stops what goes beyond the limit
/// itself; past this margin no step can make the contact a Hertz one.
pub const IMPACT_OVERLAP_MARGIN: f64 = 3.0;
/// The scaled impact speed v* up to which the viscoelastic law's restitution is inverted (its
/// [3/6] approximant decreases monotonically on [0, 10]; restitution there is about 0.001).
pub const MAX_V_STAR: f64 = 10.0;

/// Refuses a scene whose fastest impact would press grains into each other (or a wall) by more
/// than `IMPACT_OVERLAP_MARGIN` times `limits.max_overlap` of a radius: the elastic Hertz peak
/// overlap xi = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), at the impact speed (the reference
/// speed or the box's 2 A w) and at the speed of a fall across the box under gravity.
pub fn check_impacts(scene: &Scene) -> Result<(), crate::SceneError> {
    if let Some(proxies) = scene.proxies() {
        return proxies.iter().try_for_each(check_impacts);
    }
    let contacts = Contacts::of(scene);
    let g = nalgebra::Vector3::from(scene.time.gravity).norm();
    let longest = scene.container.size.iter().copied().fold(0.0, f64::max);
    let fall = (2.0 * g * longest).sqrt();
    let (v, key) = if fall > impact_speed(scene, &contacts) {
        (fall, "time.gravity")
    } else if contacts.reference_velocity > scene.top_wall_speed() {
        (contacts.reference_velocity, "contact.reference_velocity")
    } else if scene.drive.frequency / 5.0 > scene.drive.amplitude / 0.0128 {
        (scene.top_wall_speed(), "drive.frequency")
    } else {
        (scene.top_wall_speed(), "drive.amplitude")
    };
    if scene.contact.model == ContactModel::Viscoelastic {
        // the law's damping is fixed at the reference speed; far below the impact speed it
        // makes every impact overdamped (v* beyond the [3/6] inversion's range)
        let v_star = contacts.particle.v_star(v).max(contacts.wall.v_star(v));
        if v_star.is_nan() || v_star > MAX_V_STAR {
            return Err(crate::SceneError::Invalid {
                key: "contact.reference_velocity".into(),
                why: format!(
                    "restitution {} at {:.3e} m/s makes impacts at {v:.3e} m/s overdamped (v* = {v_star:.3e}, \
                     beyond {MAX_V_STAR}: the grains stick instead of rebounding); give a reference speed nearer the \
                     impacts, or leave it out (the box's top speed 2 A w)",
                    scene.material.restitution, contacts.reference_velocity
                ),
            });
        }
    }
    let r = scene.particles.radius;
    let peak = |c: &PairConstants| {
        (15.0 * c.mass * v * v / (16.0 * c.youngs * c.radius.sqrt())).powf(0.4) / r
    };
    let overlap = peak(&contacts.particle).max(peak(&contacts.wall));
    let limit = IMPACT_OVERLAP_MARGIN * scene.limits.max_overlap;
    if overlap.is_nan() || overlap > limit {
        return Err(crate::SceneError::Invalid {
            key: key.into(),
            why: format!(
                "grains meeting at {v:.3e} m/s would overlap by {:.3}% of their radius (limits.max_overlap \
                 is {}%; beyond {}x that no contact law or step holds them apart): lower the speed \
                 (drive.amplitude x drive.frequency, contact.reference_velocity, time.gravity) or use stiffer \
                 grains (material.youngs_modulus)",
                100.0 * overlap,
                100.0 * scene.limits.max_overlap,
                IMPACT_OVERLAP_MARGIN
            ),
        });
    }
    Ok(())
}

/// The Hertz time that time-step fractions are of: the shortest contact's, at the impact speed.
pub fn step_hertz_time(scene: &Scene, contacts: &Contacts) -> f64 {
    contacts.shortest_hertz_time(impact_speed(scene, contacts))
}

/// The scene's time step if it gives one: `time.dt`, or `dt_fraction` of `step_hertz_time`.
/// None: the default, which the timestep module chooses.
pub fn time_step(scene: &Scene, contacts: &Contacts) -> Option<f64> {
    match (scene.time.dt, scene.time.dt_fraction) {
        (Some(dt), _) => Some(dt),
        (None, Some(f)) => Some(f * step_hertz_time(scene, contacts)),
        (None, None) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::restitution::pade_3_6;

    #[test]
    fn seed_hertz_time_matches_physics_md() {
        let c = Contacts::of(&Scene::default());
        let tau = c.particle.hertz_time(0.82);
        assert!((tau - 1.3e-5).abs() < 0.1e-5, "{tau}");
    }

    #[test]
    fn each_contact_kind_gets_the_scene_restitution_at_v_ref() {
        let s = Scene::default();
        let c = Contacts::of(&s);
        for p in [c.particle, c.wall] {
            assert!((pade_3_6(p.v_star(c.reference_velocity)) - 0.9).abs() < 1e-9);
        }
        // one A per pair: with the particle pair's A a wall contact would be more elastic
        let mut wall_with_pp_a = c.wall;
        wall_with_pp_a.dissipative_constant = c.particle.dissipative_constant;
        assert!(pade_3_6(wall_with_pp_a.v_star(c.reference_velocity)) > 0.9);
    }

    #[test]
    fn a_wall_restitution_of_its_own_changes_only_the_wall_contacts() {
        let plain = Contacts::of(&Scene::default());
        let s = Scene::seed_with(&["material.wall_restitution=0.8".into()]).unwrap();
        let c = Contacts::of(&s);
        assert_eq!(
            c.particle.dissipative_constant,
            plain.particle.dissipative_constant
        );
        assert!((pade_3_6(c.wall.v_star(c.reference_velocity)) - 0.8).abs() < 1e-9);
        assert!((c.wall.damping_ratio - damping_ratio(0.8)).abs() < 1e-15);
        assert!(Scene::seed_with(&["material.wall_restitution=1.2".into()])
            .unwrap_err()
            .to_string()
            .contains("material.wall_restitution"));
        // absent, it is not written: a scene without it reads and prints as before
        assert!(!Scene::default().to_toml().contains("wall_restitution"));
        assert_eq!(Scene::from_toml(&s.to_toml()).unwrap(), s);
    }
}

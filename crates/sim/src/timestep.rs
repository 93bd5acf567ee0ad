//! The default time step: the coarsest step of the converge ladder, from `DEFAULT_DT_FRACTION`
//! of the Hertz time down, at which this scene's own collisions (head-on and, with friction,
//! oblique, sticking and sliding, begun anywhere within a step) keep their rebound.

pub use crate::collide::Rebound;
use crate::collide::{collide, Impact, Target};
use crate::material::Contacts;
pub use crate::material::{impact_speed, step_hertz_time as hertz_time};
use crate::restitution::exact_collision;
use crate::scene::{ContactModel, Scene, DEFAULT_DT_FRACTION};

/// Restitution error allowed at the default step, relative to the exact value (docs/physics.md 3).
pub const RESTITUTION_TOLERANCE: f64 = 0.005;
/// Tangential error allowed at the default step: of the centre's tangential velocity and of the
/// rim speed R w after an oblique impact, against the converged values, in units of the
/// impact's tangential speed (the spin itself is a small residual of a tangential oscillation
/// about five times its size, so 1% of it would ask ~4x finer steps for ~1e-5 of the energy).
pub const TANGENTIAL_TOLERANCE: f64 = 0.01;
/// Impacts checked: at the impact speed and at this multiple of it (lumps meet walls faster).
pub const FASTEST_IMPACT: f64 = 4.0;
/// Entry phases per collision: where within a step the surfaces meet.
pub const ENTRY_PHASES: u32 = 4;
/// A sticking oblique impact: tangential over normal speed (docs/physics.md's sliding starts at
/// 3.5 mu (1 + e) for a sphere on a wall).
pub const STICKING_SLOPE: f64 = 1.0 / 16.0;
/// A sliding oblique impact: this multiple of the speed ratio where gross sliding begins.
pub const SLIDING_MARGIN: f64 = 2.0;
/// The converged answer an oblique (or LIGGGHTS) impact is held to: this fraction of its
/// contact time as the step (entry-phase spread below 2e-5 there).
pub const REFERENCE_FRACTION: f64 = 1e-3;

/// Time steps as fractions of the Hertz time: `gdamp converge`'s ladder (its default is the
/// first twelve) and the steps the default is chosen from (from `DEFAULT_DT_FRACTION` down).
pub const LADDER: [f64; 17] = [
    1.0 / 3.0,
    1.0 / 5.0,
    1.0 / 7.0,
    1.0 / 10.0,
    1.0 / 14.0,
    1.0 / 20.0,
    1.0 / 30.0,
    1.0 / 50.0,
    1.0 / 70.0,
    1.0 / 100.0,
    1.0 / 140.0,
    1.0 / 200.0,
    1.0 / 300.0,
    1.0 / 500.0,
    1.0 / 700.0,
    1.0 / 1000.0,
    1.0 / 1400.0,
];

/// The coarsest ladder step, from `DEFAULT_DT_FRACTION` of the Hertz time down, at which every
/// collision check is within tolerance: strongly damped (large v*), elastic and frictional
/// contacts need finer steps than a head-on seed collision. The converged answers are computed
/// once and reused for every step tried.
pub fn default_time_step(scene: &Scene, contacts: &Contacts) -> f64 {
    let tau = hertz_time(scene, contacts);
    let checks = collision_checks(scene, contacts);
    let ladder: Vec<f64> = LADDER
        .iter()
        .copied()
        .filter(|f| *f <= DEFAULT_DT_FRACTION * (1.0 + 1e-9))
        .collect();
    for &f in &ladder {
        if collision_errors(scene, &checks, f * tau).is_some_and(|e| e.within()) {
            return f * tau;
        }
    }
    ladder[ladder.len() - 1] * tau
}

/// One collision the default step must reproduce, and its converged rebound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionCheck {
    pub impact: Impact,
    pub converged: Rebound,
}

/// Worst errors of a set of checks at one step, over their entry phases.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CollisionErrors {
    /// Relative restitution error.
    pub restitution: f64,
    /// Tangential velocity and rim speed error, in units of the tangential impact speed.
    pub tangential: f64,
}

impl CollisionErrors {
    pub fn within(&self) -> bool {
        self.restitution <= RESTITUTION_TOLERANCE && self.tangential <= TANGENTIAL_TOLERANCE
    }
}

/// Particle and wall collisions: head-on at the impact speed and `FASTEST_IMPACT` times it,
/// and with friction oblique ones at the impact speed, sticking and sliding. Head-on
/// viscoelastic collisions are held to the exact solution; the others (whose answer has no
/// closed form, or for LIGGGHTS's law only a nominal one) to the engine at `REFERENCE_FRACTION`.
pub fn collision_checks(scene: &Scene, contacts: &Contacts) -> Vec<CollisionCheck> {
    use rayon::prelude::*;
    let v = impact_speed(scene, contacts);
    let mu = scene.material.friction;
    let sliding_slope = SLIDING_MARGIN * 3.5 * mu * (1.0 + scene.material.restitution);
    let mut impacts = Vec::new();
    for (target, pair) in [
        (Target::Particle, &contacts.particle),
        (Target::Wall, &contacts.wall),
    ] {
        impacts.push((Impact::head_on(target, v), pair));
        impacts.push((Impact::head_on(target, FASTEST_IMPACT * v), pair));
        if mu > 0.0 {
            impacts.push((Impact::oblique(target, v, STICKING_SLOPE * v), pair));
            impacts.push((Impact::oblique(target, v, sliding_slope * v), pair));
        }
    }
    // the references are independent runs: on the pool (a run's start-up waits for them)
    let converged: Vec<Option<Rebound>> = impacts
        .par_iter()
        .map(|(impact, pair)| {
            let exact = (scene.contact.model == ContactModel::Viscoelastic
                && impact.tangential_velocity == 0.0)
                .then(|| Rebound {
                    restitution: exact_collision(pair.v_star(impact.velocity)).restitution,
                    tangential: 1.0,
                    spin: 0.0,
                });
            exact.or_else(|| {
                let dt = REFERENCE_FRACTION * contacts.shortest_hertz_time(impact.velocity);
                rebound(scene, impact, dt)
            })
        })
        .collect();
    // a reference that cannot be computed leaves that check out
    impacts
        .iter()
        .zip(converged)
        .filter_map(|(&(impact, _), converged)| {
            Some(CollisionCheck {
                impact,
                converged: converged?,
            })
        })
        .collect()
}

/// The worst errors of `checks` at step `dt` over `ENTRY_PHASES` entry phases; None when a
/// collision fails at this step.
pub fn collision_errors(
    scene: &Scene,
    checks: &[CollisionCheck],
    dt: f64,
) -> Option<CollisionErrors> {
    use rayon::prelude::*;
    let runs: Vec<(&CollisionCheck, u32)> = checks
        .iter()
        .flat_map(|c| (0..ENTRY_PHASES).map(move |k| (c, k)))
        .collect();
    // each collision on the pool; the worst taken in order (a max: the same either way)
    let errors: Vec<Option<CollisionErrors>> = runs
        .par_iter()
        .map(|&(c, k)| {
            let impact = Impact {
                phase: k as f64 / ENTRY_PHASES as f64,
                ..c.impact
            };
            let r = rebound(scene, &impact, dt)?;
            let e = c.converged;
            // head-on impacts hold the restitution; an oblique pair's normal turns as the
            // grains slide past, so its rebound along the first normal is not a restitution
            Some(if impact.tangential_velocity == 0.0 {
                CollisionErrors {
                    restitution: (r.restitution - e.restitution).abs() / e.restitution,
                    tangential: 0.0,
                }
            } else {
                CollisionErrors {
                    restitution: 0.0,
                    tangential: (r.tangential - e.tangential)
                        .abs()
                        .max((r.spin - e.spin).abs()),
                }
            })
        })
        .collect();
    let mut worst = CollisionErrors::default();
    for e in errors {
        let e = e?;
        worst.restitution = worst.restitution.max(e.restitution);
        worst.tangential = worst.tangential.max(e.tangential);
    }
    Some(worst)
}

/// The rebound of one collision at step `dt`.
pub fn rebound(scene: &Scene, impact: &Impact, dt: f64) -> Option<Rebound> {
    let mut s = scene.clone();
    // soft grains overlap deeply at 4x the speed at any step: that is the material, not the step
    s.limits.max_overlap = s.limits.max_overlap.max(0.5);
    Some(
        collide(&s, impact, dt)
            .ok()?
            .rebound(scene.particles.radius),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step_of(extra: &[&str]) -> (f64, f64) {
        let s = Scene::seed_with(&extra.iter().map(|x| x.to_string()).collect::<Vec<_>>()).unwrap();
        let c = Contacts::of(&s);
        (default_time_step(&s, &c), hertz_time(&s, &c))
    }

    #[test]
    fn the_seed_gets_a_ladder_step_and_damped_or_elastic_contacts_finer() {
        let (dt, tau) = step_of(&[]);
        let seed = dt / tau;
        assert!(
            LADDER.iter().any(|f| (seed / f - 1.0).abs() < 1e-12) && seed <= DEFAULT_DT_FRACTION,
            "{seed}"
        );
        // strongly damped: large v*; elastic: no damping to hide the step's error
        let (dt, tau) = step_of(&["material.restitution=0.2"]);
        assert!(dt / tau < seed / 1.4, "e = 0.2: {} vs {seed}", dt / tau);
        let (dt, tau) = step_of(&["material.restitution=1"]);
        assert!(
            dt / tau <= seed * (1.0 + 1e-12),
            "e = 1: {} vs {seed}",
            dt / tau
        );
        // soft grains: deep overlaps at 4x the reference speed are no reason to refine (every
        // collision runs at the seed's step; what refines them, to tau_H/30, is the sticking
        // impact's rim speed, as before the onset correction)
        let soft = ["material.youngs_modulus=2e8", "material.poisson_ratio=0.1"];
        let (dt, tau) = step_of(&soft);
        let s = Scene::seed_with(&soft.map(String::from)).unwrap();
        let c = Contacts::of(&s);
        let errors = collision_errors(&s, &collision_checks(&s, &c), seed * tau);
        assert!(errors.is_some_and(|e| e.restitution <= RESTITUTION_TOLERANCE));
        assert!(dt / tau >= seed / 2.5, "{} vs {seed}", dt / tau);
    }

    #[test]
    fn the_step_is_keyed_to_the_faster_of_reference_and_wall_speed() {
        // a reference speed below 2 A w must not coarsen the step
        let (slow, _) = step_of(&["contact.reference_velocity=0.1"]);
        let (seed, _) = step_of(&[]);
        assert!(slow <= seed * (1.0 + 1e-12), "{slow} vs {seed}");
    }

    #[test]
    fn friction_adds_oblique_checks_and_they_hold_at_the_default() {
        let s = Scene::default();
        let c = Contacts::of(&s);
        let checks = collision_checks(&s, &c);
        assert_eq!(checks.len(), 8, "{checks:?}");
        let dt = default_time_step(&s, &c);
        let errors = collision_errors(&s, &checks, dt).unwrap();
        assert!(errors.within(), "{errors:?}");
        let frictionless = Scene::seed_with(&["material.friction=0".into()]).unwrap();
        assert_eq!(collision_checks(&frictionless, &c).len(), 4);
    }
}

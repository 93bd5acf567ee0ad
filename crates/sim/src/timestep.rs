//! The default time step: the converge chart's fraction of the Hertz time, refined until this
//! scene's own collisions keep their restitution.

use crate::collide::{collide, Target};
use crate::material::Contacts;
use crate::restitution::exact_collision;
use crate::scene::{ContactModel, Scene, DEFAULT_DT_FRACTION};

/// Restitution error allowed at the default step, relative to the exact value (PHYSICS.md 3).
pub const RESTITUTION_TOLERANCE: f64 = 0.005;
/// Impacts checked: at the reference speed and at this multiple of it (lumps meet walls faster).
pub const FASTEST_IMPACT: f64 = 4.0;
const MAX_HALVINGS: u32 = 8;

/// `DEFAULT_DT_FRACTION` of the Hertz time, halved while a particle or wall collision at the
/// reference speed or `FASTEST_IMPACT` times it misses the exact restitution by more than
/// `RESTITUTION_TOLERANCE`: strongly damped (large v*) and elastic contacts need finer steps
/// than the seed's. A collision through the engine costs microseconds; the four exact solutions
/// (~30 ms together) are the same for every step tried, so they are solved once.
pub fn default_time_step(scene: &Scene, contacts: &Contacts) -> f64 {
    let mut dt = DEFAULT_DT_FRACTION * contacts.shortest_hertz_time(contacts.reference_velocity);
    // LIGGGHTS's law has a nominal, not an exact, restitution to check against
    if scene.contact.model != ContactModel::Viscoelastic {
        return dt;
    }
    let cases = collision_checks(contacts);
    for _ in 0..MAX_HALVINGS {
        if keeps_restitution(scene, &cases, dt) {
            break;
        }
        dt /= 2.0;
    }
    dt
}

/// One collision the default step must reproduce, and its exact restitution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionCheck {
    pub target: Target,
    pub speed: f64,
    pub exact: f64,
}

/// Particle and wall collisions at the reference speed and `FASTEST_IMPACT` times it, with the
/// exact restitution of each (it depends on v* only, not on the step).
pub fn collision_checks(contacts: &Contacts) -> Vec<CollisionCheck> {
    let v = contacts.reference_velocity;
    [
        (Target::Particle, &contacts.particle),
        (Target::Wall, &contacts.wall),
    ]
    .into_iter()
    .flat_map(|(target, pair)| {
        [v, FASTEST_IMPACT * v].map(|speed| CollisionCheck {
            target,
            speed,
            exact: exact_collision(pair.v_star(speed)).restitution,
        })
    })
    .collect()
}

/// Whether every check collides within the tolerance at `dt`.
fn keeps_restitution(scene: &Scene, cases: &[CollisionCheck], dt: f64) -> bool {
    let mut s = scene.clone();
    s.time.dt = Some(dt);
    s.time.dt_fraction = None;
    // soft grains overlap deeply at 4x the speed at any step: that is the material, not the step
    s.limits.max_overlap = s.limits.max_overlap.max(0.5);
    cases.iter().all(|c| match collide(&s, c.target, c.speed) {
        Ok(r) => (r.restitution - c.exact).abs() <= RESTITUTION_TOLERANCE * c.exact,
        Err(_) => false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step_of(extra: &[&str]) -> (f64, f64) {
        let s = Scene::seed_with(&extra.iter().map(|x| x.to_string()).collect::<Vec<_>>()).unwrap();
        let c = Contacts::of(&s);
        (
            default_time_step(&s, &c),
            c.shortest_hertz_time(c.reference_velocity),
        )
    }

    #[test]
    fn the_seed_gets_the_charts_fraction_and_damped_or_elastic_contacts_finer() {
        let (dt, tau) = step_of(&[]);
        assert!(
            (dt / tau - DEFAULT_DT_FRACTION).abs() < 1e-12,
            "{}",
            dt / tau
        );
        for e in ["0.2", "1"] {
            let (dt, tau) = step_of(&[&format!("material.restitution={e}")]);
            assert!(
                dt / tau < DEFAULT_DT_FRACTION / 1.5,
                "e = {e}: {}",
                dt / tau
            );
        }
        let (dt, tau) = step_of(&["contact.model=hertz", "material.restitution=0.2"]);
        assert!((dt / tau - DEFAULT_DT_FRACTION).abs() < 1e-12);
        // soft grains: deep overlaps at 4x the reference speed are no reason to refine
        let (dt, tau) = step_of(&["material.youngs_modulus=2e8", "material.poisson_ratio=0.1"]);
        assert!(
            (dt / tau - DEFAULT_DT_FRACTION).abs() < 1e-12,
            "{}",
            dt / tau
        );
    }
}

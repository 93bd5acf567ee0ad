//! Single collisions through the real engine against the exact solution of the contact law.

use gdamp_sim::collide::{collide, Impact, Target};
use gdamp_sim::restitution::{exact_collision, HERTZ_TIME};
use gdamp_sim::setup::time_step_of;
use gdamp_sim::Scene;

fn scene(extra: &[&str]) -> Scene {
    Scene::seed_with(&extra.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
}

/// Impact speeds and restitutions that put v* across [0.05, 1.5].
const CASES: &[(&str, f64)] = &[
    ("0.999", 0.8),
    ("0.95", 0.3),
    ("0.9", 0.82),
    ("0.9", 3.0),
    ("0.7", 1.0),
    ("0.4", 2.0),
    ("0.25", 1.5),
    ("0.18", 0.9),
];

#[test]
fn restitution_matches_exact_solution_particle_and_wall() {
    let mut covered = (f64::MAX, 0.0_f64);
    for target in [Target::Particle, Target::Wall] {
        for &(e, v) in CASES {
            let s = scene(&[&format!("material.restitution={e}")]);
            let r = collide(&s, &Impact::head_on(target, v), time_step_of(&s)).unwrap();
            let exact = exact_collision(r.v_star).restitution;
            covered = (covered.0.min(r.v_star), covered.1.max(r.v_star));
            let err = (r.restitution - exact).abs() / exact;
            assert!(
                err < 0.005,
                "{target:?} e={e} v={v}: v*={:.3} measured {:.5} exact {:.5}",
                r.v_star,
                r.restitution,
                exact
            );
            // the Pade [3/6] the scene constants come from: 0.03% up to v* = 1, 1% at 1.5
            let pade_err = (r.restitution_model - exact).abs() / exact;
            assert!(
                pade_err < if r.v_star <= 1.0 { 3e-4 } else { 1e-2 },
                "v*={}: Pade off by {pade_err}",
                r.v_star
            );
        }
    }
    assert!(
        covered.0 <= 0.05 && covered.1 >= 1.5,
        "v* covered only {covered:?}"
    );
}

#[test]
fn scene_restitution_holds_at_reference_speed_for_both_contact_kinds() {
    let s = scene(&[]);
    let v_ref = s.reference_velocity();
    for target in [Target::Particle, Target::Wall] {
        let r = collide(&s, &Impact::head_on(target, v_ref), time_step_of(&s)).unwrap();
        assert!(
            (r.restitution - 0.9).abs() < 0.9 * 0.005,
            "{target:?}: {}",
            r.restitution
        );
    }
}

#[test]
fn elastic_contact_lasts_the_hertz_time() {
    // at the default step (the contact's end is interpolated), restitution to 1e-4 at the thesis's
    for (dt, tolerance) in [(None, 0.005), (Some("time.dt=1e-7"), 1e-4)] {
        let mut keys = vec!["material.restitution=1", "material.friction=0"];
        keys.extend(dt);
        elastic_contacts(&scene(&keys), tolerance);
    }
    // and the Hertz time constant itself
    assert!((exact_collision(0.0).duration - HERTZ_TIME).abs() < 1e-4);
}

fn elastic_contacts(s: &Scene, restitution_tolerance: f64) {
    for target in [Target::Particle, Target::Wall] {
        for v in [0.1, 0.82, 3.0] {
            let r = collide(s, &Impact::head_on(target, v), time_step_of(s)).unwrap();
            assert!(
                (r.contact_time / r.hertz_time - 1.0).abs() < 0.01,
                "{target:?} v={v}: {} vs {}",
                r.contact_time,
                r.hertz_time
            );
            assert!(
                (r.restitution - 1.0).abs() < restitution_tolerance,
                "dt = {:.3e}: {}",
                r.dt,
                r.restitution
            );
        }
    }
}

#[test]
fn liggghts_hertz_restitution_is_the_same_at_every_speed() {
    // LIGGGHTS's damping (Tsuji's form) makes e independent of speed, but with the
    // no-attraction clip the value is only near the nominal e: this is the seed tool's behaviour.
    // at tau_H/200: the law is speed-independent, the error of its xi^(1/4) onset at a coarse
    // step is not (spread 1.1e-3 at the default tau_H/50, 2.7e-4 here)
    let s = scene(&[
        "contact.model=hertz",
        "material.restitution=0.7",
        "time.dt_fraction=0.005",
    ]);
    let measured: Vec<f64> = [0.1, 1.0, 5.0]
        .iter()
        .map(|&v| {
            collide(&s, &Impact::head_on(Target::Particle, v), time_step_of(&s))
                .unwrap()
                .restitution
        })
        .collect();
    for e in &measured {
        assert!((e - measured[0]).abs() < 1e-3, "{measured:?}");
        assert!((e - 0.7).abs() < 0.7 * 0.05, "{measured:?}");
    }
}

#[test]
fn restitution_is_the_same_wherever_in_a_step_a_contact_begins() {
    // the onset and end of the normal force are integrated over the part of a step the contact
    // lasted: at the seed's default step (tau_H/14 since), head-on restitution over eight entry
    // phases spreads by less than 0.5% and each is within 0.5% of the exact value, particle
    // and wall, at the impact speed and at 4x it
    use gdamp_sim::material::Contacts;
    use gdamp_sim::timestep::{hertz_time, impact_speed};
    let s = scene(&[]);
    let c = Contacts::of(&s);
    let dt = time_step_of(&s);
    assert!(dt >= hertz_time(&s, &c) / 14.0 * (1.0 - 1e-9), "{dt}");
    for target in [Target::Particle, Target::Wall] {
        for v in [1.0, 4.0].map(|k| k * impact_speed(&s, &c)) {
            let e: Vec<f64> = (0..8)
                .map(|k| {
                    let impact = Impact {
                        phase: k as f64 / 8.0,
                        ..Impact::head_on(target, v)
                    };
                    collide(&s, &impact, dt).unwrap().restitution
                })
                .collect();
            let exact =
                exact_collision(collide(&s, &Impact::head_on(target, v), dt).unwrap().v_star)
                    .restitution;
            let (lo, hi) = e
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            assert!((hi - lo) / exact < 0.005, "{target:?} v={v}: {e:?}");
            for x in &e {
                assert!(
                    (x - exact).abs() / exact < 0.005,
                    "{target:?} v={v}: {x} vs {exact}"
                );
            }
        }
    }
}

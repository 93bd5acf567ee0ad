//! Oblique impacts: the tangential law converges in the time step and over where in a step a
//! contact begins, slides exactly where Coulomb says, and agrees with LIGGGHTS 3.8.

use gdamp_sim::collide::{collide, Impact, Target};
use gdamp_sim::engine::State;
use gdamp_sim::setup::time_step_of;
use gdamp_sim::timestep::TANGENTIAL_TOLERANCE;
use gdamp_sim::{Scene, Simulation, Vec3};

fn scene(extra: &[&str]) -> Scene {
    Scene::seed_with(&extra.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
}

/// The case: the seed's steel at 0.8 m/s normal, 0.05 m/s tangential (sticking).
const V: f64 = 0.8;
const STICK: f64 = 0.05;

/// (v_t'/v_t, R w/v_t) over `phases` entry phases.
fn rebounds(s: &Scene, target: Target, vt: f64, phases: u32) -> Vec<(f64, f64)> {
    let r = s.particles.radius;
    (0..phases)
        .map(|k| {
            let impact = Impact {
                phase: k as f64 / phases as f64,
                ..Impact::oblique(target, V, vt)
            };
            let b = collide(s, &impact, time_step_of(s)).unwrap().rebound(r);
            (b.tangential, b.spin)
        })
        .collect()
}

fn spread(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let lo = values.clone().fold(f64::INFINITY, f64::min);
    let hi = values.fold(f64::NEG_INFINITY, f64::max);
    (hi - lo) / (0.5 * (hi + lo)).abs()
}

#[test]
fn oblique_impacts_converge_over_entry_phases_and_time_steps() {
    for model in ["viscoelastic", "hertz"] {
        let model_key = format!("contact.model={model}");
        for target in [Target::Wall, Target::Particle] {
            // converged: a thousandth of a contact time
            let fine = rebounds(
                &scene(&[&model_key, "time.dt_fraction=0.001"]),
                target,
                STICK,
                2,
            );
            let (vt0, spin0) = fine[0];
            // at a hundredth the answer no longer depends on where in a step the contact began
            let at_100 = rebounds(
                &scene(&[&model_key, "time.dt_fraction=0.01"]),
                target,
                STICK,
                8,
            );
            // LIGGGHTS's law: a normal force that starts as xi^(1/4) x its rate
            let limit = if model == "viscoelastic" {
                0.002
            } else {
                0.005
            };
            for (what, s) in [
                ("v_t'/v_t", spread(at_100.iter().map(|r| r.0))),
                ("R w/v_t", spread(at_100.iter().map(|r| r.1))),
            ] {
                assert!(
                    s < limit,
                    "{model} {target:?} tau_H/100: {what} spreads {s:.5}"
                );
            }
            // at the default step: the tangential rebound within 1% of the tangential speed,
            // and v_t'/v_t within 1% of itself
            let default = rebounds(&scene(&[&model_key]), target, STICK, 8);
            for (vt, spin) in default {
                assert!(
                    (vt - vt0).abs() < TANGENTIAL_TOLERANCE && (spin - spin0).abs() < TANGENTIAL_TOLERANCE,
                    "{model} {target:?} default: ({vt:.5}, {spin:.5}) vs converged ({vt0:.5}, {spin0:.5})"
                );
                assert!(
                    (vt / vt0 - 1.0).abs() < 0.01,
                    "{model} {target:?}: {vt} vs {vt0}"
                );
            }
        }
    }
}

#[test]
fn a_sphere_sliding_on_a_wall_loses_exactly_mu_times_its_normal_impulse() {
    // gross sliding: VT > 3.5 mu (1 + e) V; then Delta v_t = mu (1 + e) V, R Delta w = 2.5 times it
    // LIGGGHTS's law lets its damping exceed the cap while a contact sticks, which it does for
    // an instant as it begins: 0.2% beyond Coulomb at mu = 0.3 when converged, and a first
    // step weighted by where it began adds more at coarse steps: hold it at a thousandth.
    for (model, step) in [
        ("viscoelastic", None),
        ("hertz", Some("time.dt_fraction=0.001")),
    ] {
        for mu in ["0.1", "0.3"] {
            let mut keys = vec![
                format!("contact.model={model}"),
                format!("material.friction={mu}"),
            ];
            keys.extend(step.map(String::from));
            let s = Scene::seed_with(&keys).unwrap();
            let mu: f64 = mu.parse().unwrap();
            let vt = 2.0 * 3.5 * mu * 2.0 * V;
            for phase in [0.0, 0.3, 0.7] {
                let c = collide(
                    &s,
                    &Impact {
                        phase,
                        ..Impact::oblique(Target::Wall, V, vt)
                    },
                    time_step_of(&s),
                )
                .unwrap();
                // (LIGGGHTS's law sticks for the first few thousandths of a contact time)
                assert!(
                    c.sliding || step.is_some(),
                    "{model} mu {mu}: did not slide throughout"
                );
                let exact = mu * (1.0 + c.restitution) * V;
                let dv = vt - c.tangential_velocity_after;
                let r_dw = s.particles.radius * c.angular_velocity_after;
                assert!(
                    (dv / exact - 1.0).abs() < 0.003,
                    "{model} mu {mu}: {dv} vs {exact}"
                );
                assert!(
                    (r_dw / (2.5 * exact) - 1.0).abs() < 0.003,
                    "{model} mu {mu}: {r_dw} vs {}",
                    2.5 * exact
                );
            }
        }
    }
}

#[test]
fn two_spheres_sliding_past_each_other_exchange_mu_times_their_normal_impulse() {
    // The pair's normal turns as the spheres slide past (by ~3e-3 rad here), so the wall's
    // formula holds in the contact frame, not along the initial axes: sum the impulses there.
    for model in ["viscoelastic", "hertz"] {
        let mut s = scene(&[&format!("contact.model={model}")]);
        let report = collide(
            &s,
            &Impact::oblique(Target::Particle, V, 1.0),
            time_step_of(&s),
        )
        .unwrap();
        assert!(report.sliding, "{model}");
        let (r, dt) = (s.particles.radius, Simulation::constants_of(&s).dt);
        s.drive.amplitude = 0.0;
        s.contact.reference_velocity = Some(s.reference_velocity().max(0.8));
        s.time.dt = Some(dt);
        s.container.size = [40.0 * r; 3];
        let gap = 2.5 * V * dt;
        let mut sim = Simulation::with_state(
            &s,
            State {
                positions: vec![
                    Vec3::new(-r - gap / 2.0, 0.0, 0.0),
                    Vec3::new(r + gap / 2.0, 0.0, 0.0),
                ],
                velocities: vec![Vec3::new(V / 2.0, 0.5, 0.0), Vec3::new(-V / 2.0, -0.5, 0.0)],
                angular_velocities: vec![],
            },
        )
        .unwrap();
        let (mut normal, mut tangential, mut started) = (0.0, 0.0, false);
        for _ in 0..10_000 {
            sim.step().unwrap();
            let f = sim.forces()[0];
            let d = sim.positions()[0] - sim.positions()[1];
            let n = d / d.norm();
            if f.norm() > 0.0 {
                started = true;
                normal += f.dot(&n) * dt;
                tangential += (f - n * f.dot(&n)).norm() * dt;
            } else if started {
                break;
            }
        }
        let mu = s.material.friction;
        assert!(
            (tangential / (mu * normal) - 1.0).abs() < 0.003,
            "{model}: {tangential} vs {}",
            mu * normal
        );
    }
}

/// LIGGGHTS 3.8.0's oblique impacts (`bench/liggghts/oblique.py`): (target, case, dt/tau_H) ->
/// phase means of (restitution, v_t'/v_t, R w/v_t).
fn liggghts(target: &str, case: &str, fraction: f64) -> (f64, f64, f64) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../bench/liggghts/results/oblique.csv"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| {
            r[col("target")] == target
                && r[col("case")] == case
                && (r[col("dt_over_tau")].parse::<f64>().unwrap() / fraction - 1.0).abs() < 1e-6
        })
        .collect();
    assert_eq!(rows.len(), 8, "{target} {case} {fraction}");
    let mean = |name: &str| {
        rows.iter()
            .map(|r| r[col(name)].parse::<f64>().unwrap())
            .sum::<f64>()
            / 8.0
    };
    (mean("restitution"), mean("vt_ratio"), mean("spin_ratio"))
}

#[test]
fn hertz_agrees_with_liggghts_on_oblique_impacts() {
    // LIGGGHTS converges at first order (its damping sees the half-step velocity and its spring
    // starts a whole step early): its converged answer is L(1e-3) + (L(1e-3) - L(1e-2)) / 9
    let s = scene(&["contact.model=hertz", "time.dt_fraction=0.001"]);
    for (target, name) in [(Target::Wall, "wall"), (Target::Particle, "pair")] {
        for (case, vt) in [("stick", STICK), ("slide", 1.0)] {
            let (e1, t1, w1) = liggghts(name, case, 1e-3);
            let (e2, t2, w2) = liggghts(name, case, 1e-2);
            let extrapolate = |a: f64, b: f64| a + (a - b) / 9.0;
            let b = collide(&s, &Impact::oblique(target, V, vt), time_step_of(&s))
                .unwrap()
                .rebound(s.particles.radius);
            let ours = (b.restitution, b.tangential, b.spin);
            let theirs = (
                extrapolate(e1, e2),
                extrapolate(t1, t2),
                extrapolate(w1, w2),
            );
            for (what, a, b) in [
                ("restitution", ours.0, theirs.0),
                ("v_t'/v_t", ours.1, theirs.1),
                ("R w/v_t", ours.2, theirs.2),
            ] {
                assert!(
                    (a / b - 1.0).abs() < 0.005,
                    "{name} {case} {what}: gdamp {a:.5}, LIGGGHTS {b:.5}"
                );
            }
        }
    }
}

#[test]
fn eta_counts_the_particles_of_the_state_not_the_scenes_count() {
    let s = scene(&[]);
    let r = s.particles.radius;
    let state = State {
        positions: vec![Vec3::new(-2.0 * r, 0.0, 0.0), Vec3::new(2.0 * r, 0.0, 0.0)],
        ..State::default()
    };
    let sim = Simulation::with_state(&s, state).unwrap();
    let m = 2.0 * s.particle_mass();
    let e_max = 4.0 * m * (s.drive.amplitude * s.omega()).powi(2);
    assert!(
        (sim.constants().e_max / e_max - 1.0).abs() < 1e-12,
        "{} vs {e_max}",
        sim.constants().e_max
    );
}

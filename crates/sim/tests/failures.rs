//! Every way a run can stop being physics is detected and reported with a time step that would work.

use gdamp_sim::engine::State;
use gdamp_sim::{Scene, SimError, Simulation, Vec3};

fn scene(extra: &[&str]) -> Scene {
    Scene::seed_with(&extra.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
}

fn run_until_error(s: &Scene, steps: u64) -> SimError {
    let mut sim = Simulation::new(s).unwrap();
    sim.steps(steps)
        .expect_err("the run should have been stopped")
}

#[test]
fn too_large_a_time_step_overlaps_and_names_a_better_one() {
    let s = scene(&["time.dt=2e-5"]);
    let err = run_until_error(&s, 200_000);
    assert_eq!(err.kind(), "overlap", "{err}");
    assert!(err.suggested_dt().unwrap() < 2e-6, "{err}");
    assert!(err.to_string().contains("try time.dt"));
}

#[test]
fn grains_too_soft_for_hertz_are_not_blamed_on_the_time_step() {
    // 10^4 times softer than steel: 0.8 m/s impacts overlap by ~20% of the radius at any step
    let s = scene(&["material.youngs_modulus=2e7"]);
    let err = run_until_error(&s, 200_000);
    assert!(
        matches!(err, SimError::Overlap { resolved: true, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("too soft"), "{err}");
    assert!(!err.to_string().contains("try time.dt"), "{err}");
    // the same overlap from too coarse a step is the step's
    let err = run_until_error(&scene(&["time.dt=2e-5"]), 200_000);
    assert!(
        matches!(
            err,
            SimError::Overlap {
                resolved: false,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn energy_from_nothing_is_caught_when_overlaps_are_allowed() {
    // tau_H/2.2 is past Verlet's stability edge for these contacts (docs/converge)
    let s = scene(&["time.dt_fraction=0.45", "limits.max_overlap=1.0"]);
    let dt = Simulation::constants_of(&s).dt;
    let err = run_until_error(&s, 200_000);
    assert_eq!(err.kind(), "energy", "{err}");
    assert!(err.to_string().contains("appeared from nothing"), "{err}");
    assert!(err.suggested_dt().unwrap() <= 0.5 * dt);
}

#[test]
fn energy_lost_by_a_coarse_step_is_caught() {
    // tau_H/5 is stable but loses ~1.7% of the energy scale undissipated within a period
    let s = scene(&["time.dt_fraction=0.2", "limits.energy_tolerance=5e-3"]);
    let dt = Simulation::constants_of(&s).dt;
    let err = run_until_error(&s, 200_000);
    assert_eq!(err.kind(), "energy-loss", "{err}");
    assert!(err.to_string().contains("vanished"), "{err}");
    assert!(err.suggested_dt().unwrap() <= 0.5 * dt);
}

#[test]
fn non_finite_state_is_reported() {
    let s = scene(&[]);
    let mut positions = gdamp_sim::insert::random_positions(&s).unwrap();
    positions[3] = Vec3::new(f64::NAN, 0.0, 0.0);
    let sim = Simulation::with_state(
        &s,
        State {
            positions,
            ..State::default()
        },
    )
    .unwrap();
    let err = sim.check_health().unwrap_err();
    assert!(
        matches!(err, SimError::NotFinite { particle: 3, .. }),
        "{err}"
    );
}

#[test]
fn particle_outside_the_container_is_reported() {
    let s = scene(&["limits.max_overlap=100"]);
    let mut positions = gdamp_sim::insert::random_positions(&s).unwrap();
    positions[7] = Vec3::new(0.0, 0.0, 0.03);
    let sim = Simulation::with_state(
        &s,
        State {
            positions,
            ..State::default()
        },
    )
    .unwrap();
    let err = sim.check_health().unwrap_err();
    assert!(
        matches!(err, SimError::Escaped { particle: 7, .. }),
        "{err}"
    );
}

#[test]
fn default_time_step_runs_the_seed_clean() {
    let s = scene(&[]);
    let two_periods = (2.0 * Simulation::constants_of(&s).steps_per_period) as u64;
    let mut sim = Simulation::new(&s).unwrap();
    sim.steps(two_periods).unwrap();
}

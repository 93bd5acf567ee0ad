//! A settled start: the grains are poured under gravity in the still box and the drive begins
//! with them at rest on the floor; a dense fill is placed without a user's help.

use gdamp_sim::{Scene, Simulation};

fn scene(set: &[&str]) -> Scene {
    Scene::seed_with(&set.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
}

#[test]
fn a_settled_start_rests_on_the_floor_and_is_the_same_every_time() {
    let s = scene(&[
        "particles.count=300",
        "time.gravity=[0.0,0.0,-9.81]",
        "particles.start=settled",
    ]);
    let sim = Simulation::new(&s).unwrap();
    let top = sim
        .positions()
        .iter()
        .map(|p| p[2])
        .fold(f64::MIN, f64::max);
    // 300 grains of 4 mm on a 50 mm floor make about two and a half layers
    assert!(
        top < -0.025 + 0.002 + 3.5 * 0.0033,
        "highest grain at {top} m"
    );
    assert!(sim.velocities().iter().all(|v| v.norm() == 0.0));
    assert_eq!(sim.time(), 0.0);
    let again = Simulation::new(&s).unwrap();
    assert_eq!(sim.positions(), again.positions());
    // placed at random, the same grains fill the whole box
    let loose = Simulation::new(&scene(&[
        "particles.count=300",
        "time.gravity=[0.0,0.0,-9.81]",
    ]))
    .unwrap();
    let top = loose
        .positions()
        .iter()
        .map(|p| p[2])
        .fold(f64::MIN, f64::max);
    assert!(top > 0.015, "{top}");
}

#[test]
fn a_settled_start_needs_gravity_and_the_prescribed_drive() {
    let err = Scene::seed_with(&["particles.start=settled".into()])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("particles.start") && err.contains("time.gravity"),
        "{err}"
    );
}

#[test]
fn a_fill_given_as_a_solid_fraction_becomes_its_count_and_runs() {
    let s = scene(&["particles.solid_fraction=0.536"]);
    assert_eq!(s.particles.count, 1999);
    assert_eq!(s.particles.solid_fraction, None);
    // the resolved scene reads back as itself
    assert_eq!(Scene::from_toml(&s.to_toml()).unwrap(), s);
    let mut sim = Simulation::new(&s).unwrap();
    sim.steps(2000).unwrap();
    for (set, key) in [
        (vec!["particles.solid_fraction=0.7"], "0.58"),
        (
            vec!["particles.solid_fraction=0.3", "particles.count=10"],
            "not both",
        ),
        (
            vec!["particles.solid_fraction=-1"],
            "particles.solid_fraction",
        ),
    ] {
        let err = Scene::seed_with(&set.iter().map(|s| s.to_string()).collect::<Vec<_>>())
            .unwrap_err()
            .to_string();
        assert!(err.contains(key), "{set:?}: {err}");
    }
}

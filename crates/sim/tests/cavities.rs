//! Multicomponent dampers (thesis 4.1): cavities side by side, driven as one container.

use gdamp_sim::collide::{collide, Impact, Target};
use gdamp_sim::engine::State;
use gdamp_sim::setup::time_step_of;
use gdamp_sim::{Scene, Simulation, Vec3};

fn scene(extra: &[&str]) -> Scene {
    Scene::seed_with(&extra.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
}

const TWO: &str = "container.cavities=[{size=[0.06,0.05,0.05]},{size=[0.12,0.05,0.05]}]";

#[test]
fn cavities_lie_side_by_side_and_share_the_grains_by_length() {
    let s = scene(&[TWO, "container.wall_thickness=0.004", "particles.count=600"]);
    assert_eq!(s.container.size, [0.184, 0.05, 0.05]);
    let layout = s.cavity_layout();
    assert_eq!((layout[0].count, layout[1].count), (200, 400));
    assert_eq!((layout[0].first, layout[1].first), (0, 200));
    assert!(
        (layout[0].centre[0] + 0.062).abs() < 1e-15,
        "{:?}",
        layout[0]
    );
    assert!(
        (layout[1].centre[0] - 0.032).abs() < 1e-15,
        "{:?}",
        layout[1]
    );
    // the grains are inserted each in its own cavity, cavity by cavity
    let sim = Simulation::new(&s).unwrap();
    let r = s.particles.radius;
    for c in sim.cavities() {
        for x in &sim.positions()[c.first..c.first + c.count] {
            for k in 0..3 {
                assert!(
                    (x[k] - c.centre[k]).abs() <= 0.5 * c.size[k] - r,
                    "{x:?} in {c:?}"
                );
            }
        }
    }
    // counts per cavity, and the errors that name what to change
    let s = scene(&[
        "container.cavities=[{size=[0.05,0.05,0.05],count=10},{size=[0.05,0.05,0.05],count=30}]",
        "container.split=\"count\"",
    ]);
    assert_eq!(s.particles.count, 40);
    let err = Scene::seed_with(&["container.cavities=[{size=[0.05,0.05,0.05],count=10}]".into()])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("container.cavities[0].count") && err.contains("split"),
        "{err}"
    );
    let err = Scene::seed_with(&["container.cavities=[{size=[0.05,0.003,0.05]}]".into()])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("container.cavities[0].size") && err.contains("diameter"),
        "{err}"
    );
    let err = Scene::seed_with(&[
        "container.cavities=[{size=[0.05,0.05,0.05]},{size=[0.0001,0.05,0.05]}]".into(),
        "particles.count=3".into(),
    ])
    .unwrap_err()
    .to_string();
    assert!(err.contains("container.cavities[1].size"), "{err}");
}

#[test]
fn one_cavity_gives_the_bits_of_the_plain_box() {
    let plain = scene(&[]);
    let one = scene(&["container.cavities=[{size=[0.05,0.05,0.05]}]"]);
    let run = |s: &Scene| {
        let mut sim = Simulation::new(s).unwrap();
        sim.steps(60_000).unwrap();
        (sim.snapshot(), sim.energy(), sim.wall_sample())
    };
    let (a, b) = (run(&plain), run(&one));
    assert!(a.1.contacts + a.1.wall_contacts > 0 || a.0.accumulators.wall_work != 0.0);
    assert_eq!(a, b);
}

#[test]
fn a_cavity_does_not_feel_its_neighbour() {
    // cavity 0's grains are inserted first, so they start the same whatever cavity 1 holds;
    // with no cross-talk through the shared (zero-thickness) wall they stay the same to the bit
    let run = |second: &str| {
        let s = scene(&[
            &format!("container.cavities=[{{size=[0.05,0.05,0.05],count=300}},{{size=[0.05,0.05,0.05],count={second}}}]"),
            "container.split=\"count\"",
        ]);
        let mut sim = Simulation::new(&s).unwrap();
        sim.steps(80_000).unwrap();
        let first = sim.cavities()[0].clone();
        let w = sim.wall_sample();
        (
            sim.positions()[..first.count].to_vec(),
            sim.velocities()[..first.count].to_vec(),
            w.wall_work[..6].to_vec(),
            w,
        )
    };
    let (a, b) = (run("250"), run("40"));
    assert_eq!(a.0, b.0, "cavity 0's positions depend on cavity 1");
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2, "cavity 0's wall work depends on cavity 1");
    // the books: the walls' work sums to the total
    for w in [&a.3, &b.3] {
        let sum: f64 = w.wall_work.iter().sum();
        assert!(
            (sum - w.work).abs() <= 1e-12 * w.work.abs().max(1e-9),
            "{sum} vs {}",
            w.work
        );
        assert!(
            w.wall_work[..6].iter().any(|&x| x != 0.0)
                && w.wall_work[6..].iter().any(|&x| x != 0.0)
        );
    }
}

#[test]
fn grains_hitting_a_shared_wall_from_both_sides_each_rebound_with_the_restitution() {
    // thesis appendix C: LIGGGHTS lets two grains touch through a zero-thickness wall between
    // cavities. Two grains meet the shared wall at x = 0 from either side at the same moment,
    // mirror images; each must rebound as from a wall alone.
    let s = scene(&[
        "container.cavities=[{size=[0.05,0.05,0.05],count=1},{size=[0.05,0.05,0.05],count=1}]",
        "container.split=\"count\"",
        "drive.amplitude=0",
        "contact.reference_velocity=0.8",
        "material.friction=0",
    ]);
    let dt = time_step_of(&s);
    let (r, v) = (s.particles.radius, 0.8);
    let gap = 3.0 * v * dt;
    let state = State {
        positions: vec![Vec3::new(-r - gap, 0.0, 0.0), Vec3::new(r + gap, 0.0, 0.0)],
        velocities: vec![Vec3::new(v, 0.0, 0.0), Vec3::new(-v, 0.0, 0.0)],
        angular_velocities: vec![],
    };
    let mut sim = Simulation::with_state(&s, state).unwrap();
    sim.steps((4.0 * r / v / dt) as u64).unwrap();
    let after = sim.velocities();
    // the same grain on a plain wall, through the same engine
    let plain = scene(&[
        "drive.amplitude=0",
        "contact.reference_velocity=0.8",
        "material.friction=0",
    ]);
    let alone = collide(
        &plain,
        &Impact::head_on(Target::Wall, v),
        time_step_of(&plain),
    )
    .unwrap();
    for (k, sign) in [(0, -1.0), (1, 1.0)] {
        let e = sign * after[k][0] / v;
        assert!(
            (e - alone.restitution).abs() < 1e-6 && (e - 0.9).abs() < 0.005,
            "grain {k} rebounds with {e}, alone on a wall {}",
            alone.restitution
        );
        assert!(after[k][1].abs() < 1e-12 && after[k][2].abs() < 1e-12);
    }
    assert_eq!(sim.energy().contacts, 0, "the grains touched each other");
}

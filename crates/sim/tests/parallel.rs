//! Large scenes take the parallel path; their results must not depend on the thread count.

use gdamp_sim::engine::PARALLEL_PARTICLES;
use gdamp_sim::{Scene, Simulation};

/// Grains of one block of the parallel pair stage: the scene has more, so blocks really are split.
const PAIR_BLOCK: usize = 4096;

fn run_with_threads(threads: usize, scene: &Scene, steps: u64) -> gdamp_sim::snapshot::Snapshot {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(scene).unwrap();
        sim.steps(steps).unwrap();
        sim.snapshot()
    })
}

#[test]
fn large_scene_results_do_not_depend_on_thread_count() {
    let count = PARALLEL_PARTICLES + 2000;
    // the seed's solid fraction, a box that fits the count, the grains already moving
    let side = (count as f64 * 4.0 / 3.0 * std::f64::consts::PI * 0.002f64.powi(3) / 0.3).cbrt();
    let s = Scene::seed_with(&[
        format!("particles.count={count}"),
        format!("container.size=[{side}, {side}, {side}]"),
        "drive.frequency=40".into(),
        "time.dt=2e-7".into(),
    ])
    .unwrap();
    let one = run_with_threads(1, &s, 3000);
    let two = run_with_threads(2, &s, 3000);
    assert!(
        one.positions.len() > 2 * PAIR_BLOCK && one.pairs.len() > PAIR_BLOCK,
        "too few grains and pairs to exercise the parallel path"
    );
    assert!(one.contacts + one.wall_contacts > 0, "no contact happened");
    assert_eq!(one, two);
}

#[test]
fn a_large_bed_under_gravity_does_not_depend_on_thread_count() {
    // half the box's volume, placed on a lattice and pressed under strong gravity: the grains
    // press on each other within a thousand steps, and every accumulator starts at the
    // grain's weight (the dense path)
    let keys = [
        "particles.count=9000",
        "container.size=[0.1,0.1,0.06]",
        "time.gravity=[0.0,0.0,-20000.0]",
        "time.dt=6.3539e-7",
    ];
    let s = Scene::seed_with(&keys.map(String::from)).unwrap();
    let one = run_with_threads(1, &s, 1500);
    let two = run_with_threads(2, &s, 1500);
    assert!(
        one.contacts as usize > one.positions.len(),
        "the grains do not press on each other: {} contacts",
        one.contacts
    );
    assert_eq!(one, two);
}

//! Large scenes take the parallel path; their results must not depend on the thread count.

use gdamp_sim::engine::PARALLEL_PARTICLES;
use gdamp_sim::{Scene, Simulation};

/// More pairs than one parallel work item, so chunks really are split.
const PAIR_CHUNK_MIN: usize = 4096;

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
        one.pairs.len() > PAIR_CHUNK_MIN,
        "too few pairs to exercise the parallel path"
    );
    assert!(one.contacts + one.wall_contacts > 0, "no contact happened");
    assert_eq!(one, two);
}

// The settled 900-grain bed of issue 23 (bench/dense.sh's, without the big binary): 900 seed
// grains under gravity in the 50 mm box, a 1e-5 m wiggle, dt = 6.3539e-7 s, settled 0.15 s,
// then STEPS steps timed (thread CPU time), three times. The settled state is cached in
// FILE (default /tmp/gdamp-bed.state) so that a profiler sees only the timed steps:
// cargo run --release -p gdamp-sim --example bed -- [STEPS] [FILE] [KEY=VALUE...]
use gdamp_sim::{Scene, Simulation};

#[path = "common/cpu.rs"]
mod cpu;
use cpu::cpu_seconds;
#[path = "common/state.rs"]
mod state;
use state::{formed, read, write};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let steps: u64 = args.first().map_or(100_000, |s| s.parse().unwrap());
    let file = args
        .get(1)
        .cloned()
        .unwrap_or("/tmp/gdamp-bed.state".into());
    let mut keys: Vec<String> = [
        "particles.count=900",
        "drive.amplitude=0.00001",
        "time.gravity=[0.0,0.0,-9.81]",
        "time.dt=6.3539e-7",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    keys.extend(args.iter().skip(2).cloned());
    let scene = Scene::seed_with(&keys).unwrap();
    let state = read(&file, scene.particles.count).unwrap_or_else(|| {
        let mut sim = Simulation::new(&scene).unwrap();
        sim.steps((0.15 / sim.dt()).round() as u64).unwrap();
        let s = formed(&sim, &scene);
        write(&file, &s);
        s
    });
    // BED_REPS=1 for a profiler
    let reps: usize = std::env::var("BED_REPS").map_or(3, |s| s.parse().unwrap());
    for _ in 0..reps {
        let mut sim = Simulation::with_state(&scene, state.clone()).unwrap();
        let (c0, t0) = (cpu_seconds(), std::time::Instant::now());
        sim.steps(steps).unwrap();
        let cpu = cpu_seconds() - c0;
        let e = sim.energy();
        println!(
            "cpu {:.2} us/step, wall {:.2} us/step, contacts {} + {} wall, pairs {}, builds {}",
            cpu * 1e6 / steps as f64,
            t0.elapsed().as_secs_f64() * 1e6 / steps as f64,
            e.contacts,
            e.wall_contacts,
            sim.neighbour_pairs().len(),
            sim.list_builds()
        );
    }
}

// A large scene on pools of 1 and 2 threads from one formed state, alternating (bench/threads.sh,
// without the big binary): the scene file (default bench/damper.toml) and its KEY=VALUE
// overrides, formed FORM seconds (default 0.2) at restitution 0.3 and a step of 2.54e-6 s (as
// bench/layer.toml forms its layer) and cached in FILE, then STEPS steps timed REPS times (env,
// default 3) on each pool: wall clock and the process's CPU time, and a hash of the end state's
// bits, which must be the same on both pools.
// cargo run --release -p gdamp-sim --example threads -- [STEPS] [FILE] [SCENE.toml] [KEY=VALUE...]
use std::hash::Hasher;

use gdamp_sim::{Scene, Simulation};

#[path = "common/cpu.rs"]
mod cpu;
use cpu::process_seconds;
#[path = "common/state.rs"]
mod state;
use state::{formed, read, write};

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let steps: u64 = if args.is_empty() {
        300
    } else {
        args.remove(0).parse().unwrap()
    };
    let file = if args.is_empty() {
        "/tmp/gdamp-damper.state".to_string()
    } else {
        args.remove(0)
    };
    let toml = match args.first().filter(|a| a.ends_with(".toml")) {
        Some(_) => args.remove(0),
        None => format!("{}/../../bench/damper.toml", env!("CARGO_MANIFEST_DIR")),
    };
    let text = std::fs::read_to_string(&toml).unwrap();
    let scene = Scene::from_toml_with(&text, &args).unwrap();
    let form: f64 = std::env::var("FORM").map_or(0.2, |s| s.parse().unwrap());
    let state = read(&file, scene.particles.count).unwrap_or_else(|| {
        let mut keys = args.clone();
        keys.extend(
            [
                "material.restitution=0.3",
                "time.dt=2.54e-6",
                "limits.energy_tolerance=1",
            ]
            .map(String::from),
        );
        let forming = Scene::from_toml_with(&text, &keys).unwrap();
        let mut sim = Simulation::new(&forming).unwrap();
        let t0 = std::time::Instant::now();
        sim.steps((form / sim.dt()).round() as u64).unwrap();
        eprintln!("formed in {:.1} s", t0.elapsed().as_secs_f64());
        let s = formed(&sim, &scene);
        write(&file, &s);
        s
    });
    let reps: usize = std::env::var("REPS").map_or(3, |s| s.parse().unwrap());
    let pools: Vec<rayon::ThreadPool> = [1, 2]
        .iter()
        .map(|&t| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap()
        })
        .collect();
    for _ in 0..reps {
        for pool in &pools {
            pool.install(|| {
                let mut sim = Simulation::with_state(&scene, state.clone()).unwrap();
                let (c0, t0) = (process_seconds(), std::time::Instant::now());
                sim.steps(steps).unwrap();
                let wall = t0.elapsed().as_secs_f64();
                let cpu = process_seconds() - c0;
                let e = sim.energy();
                let mut h = std::collections::hash_map::DefaultHasher::new();
                for v in sim.positions().iter().chain(&sim.angular_velocities()) {
                    for x in v.iter() {
                        h.write_u64(x.to_bits());
                    }
                }
                h.write_u64(e.dissipated().to_bits());
                let n = scene.particles.count as f64;
                println!(
                    "threads {} wall {:.1} ns/particle-step ({:.3} ms/step), cpu {:.1} ns, \
                     contacts {} + {} wall ({:.2} per grain), pairs {}, builds {}, bits {:016x}",
                    pool.current_num_threads(),
                    wall * 1e9 / (n * steps as f64),
                    wall * 1e3 / steps as f64,
                    cpu * 1e9 / (n * steps as f64),
                    e.contacts,
                    e.wall_contacts,
                    2.0 * e.contacts as f64 / n,
                    sim.neighbour_pairs().len(),
                    sim.list_builds(),
                    h.finish()
                );
            });
        }
    }
}

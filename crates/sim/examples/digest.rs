// A digest of the engine's bits on several scenes (states, contact histories and energy books),
// to check that a speed-up changes no result: run before and after, compare the lines.
// cargo run --release -p gdamp-sim --example digest
use std::hash::{Hash, Hasher};

use gdamp_sim::{Scene, Simulation};

fn digest(name: &str, extra: &[&str], steps: u64) {
    let args: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    let scene = Scene::seed_with(&args).unwrap();
    // the settled bed from `--example bed`'s cache, when there is one
    let formed = (name == "bed")
        .then(|| std::fs::read("/tmp/gdamp-bed.state").ok())
        .flatten();
    let mut sim = match formed {
        Some(b) if b.len() == 9 * 8 * scene.particles.count => {
            let f: Vec<f64> = b
                .chunks(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                .collect();
            let n = scene.particles.count;
            let v = |k: usize| -> Vec<gdamp_sim::Vec3> {
                (0..n)
                    .map(|i| {
                        gdamp_sim::Vec3::new(
                            f[3 * (k * n + i)],
                            f[3 * (k * n + i) + 1],
                            f[3 * (k * n + i) + 2],
                        )
                    })
                    .collect()
            };
            let state = gdamp_sim::engine::State {
                positions: v(0),
                velocities: v(1),
                angular_velocities: v(2),
            };
            Simulation::with_state(&scene, state).unwrap()
        }
        _ => Simulation::new(&scene).unwrap(),
    };
    sim.steps(steps).unwrap();
    let mut h = std::collections::hash_map::DefaultHasher::new();
    // Debug prints every f64 in its shortest round-trip form: equal text, equal bits
    format!("{:?}", sim.snapshot()).hash(&mut h);
    format!("{:?}", sim.energy()).hash(&mut h);
    println!(
        "{name:10} {:016x}  dissipated {:.12e}",
        h.finish(),
        sim.energy().dissipated()
    );
}

fn main() {
    let bed = [
        "particles.count=900",
        "drive.amplitude=0.00001",
        "time.gravity=[0.0,0.0,-9.81]",
        "time.dt=6.3539e-7",
    ];
    digest("seed", &[], 150_000);
    digest("bed", &bed, 20_000);
    let smooth_bed: Vec<&str> = bed.iter().copied().chain(["material.friction=0"]).collect();
    digest("bed", &smooth_bed, 20_000);
    digest("hertz", &["contact.model=\"hertz\""], 150_000);
    let large = [
        "particles.count=9000",
        "container.size=[0.1,0.1,0.1]",
        "time.gravity=[0.0,0.0,-9.81]",
    ];
    digest("large", &large, 4_000);
}

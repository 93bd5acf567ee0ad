// Cost of one neighbour-list rebuild on states a real run passes through, for optimising
// `PairList::rebuild` in isolation (the whole-run figure is `gdamp bench`):
//   cargo run --release -p gdamp-sim --example rebuild -- [KEY=VALUE...]
// (REPS=N in the environment: rounds over the states, best reported; default 20.)
// Forms the scene for 0.2 s of simulated time (seed: one period), then records the positions
// and box at `SAMPLES` moments 100 steps apart and times rebuilding the list on them in turn,
// contact histories made non-default for touching pairs as the engine would.
use gdamp_sim::contact::History;
use gdamp_sim::drive::Drive;
use gdamp_sim::neighbor::PairList;
use gdamp_sim::{Scene, Simulation, Vec3};

const SAMPLES: usize = 200;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = Scene::seed_with(&args).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let form = (0.2 / sim.dt()) as u64;
    sim.steps(form).unwrap();
    let drive = Drive::of(&scene);
    let size = Vec3::from(scene.container.size);
    let r = scene.particles.radius;
    let mut states = Vec::new();
    for _ in 0..SAMPLES {
        sim.steps(100).unwrap();
        let lo = drive.centre(sim.time()) - size * 0.5;
        states.push((sim.positions().to_vec(), lo));
    }
    let cand: usize = states
        .iter()
        .map(|(x, lo)| candidates(x, lo, &size, 2.0 * r + scene.contact.skin * r))
        .sum();
    println!(
        "{:.0} candidates per particle",
        cand as f64 / SAMPLES as f64 / scene.particles.count as f64
    );
    let mut list = PairList::new(2.0 * r, scene.contact.skin * r);
    let touched = History {
        spring: Vec3::new(1e-9, 0.0, 0.0),
        energy: 1e-12,
        excess: -1.0,
    };
    let mut best = f64::INFINITY;
    let mut pairs = 0;
    let reps: usize = std::env::var("REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    for _ in 0..reps {
        let mut spent = 0.0;
        pairs = 0;
        for (x, lo) in &states {
            let t0 = std::time::Instant::now();
            list.rebuild(x, lo, &size);
            spent += t0.elapsed().as_secs_f64();
            pairs += list.pairs.len();
            for (k, &[i, j]) in list.pairs.iter().enumerate() {
                if (x[i as usize] - x[j as usize]).norm_squared() < 4.0 * r * r {
                    list.history[k] = touched;
                }
            }
        }
        best = best.min(spent);
    }
    println!(
        "{:.3} us per rebuild ({} particles, {:.1} listed pairs on average)",
        best * 1e6 / SAMPLES as f64,
        scene.particles.count,
        pairs as f64 / SAMPLES as f64
    );
}

/// Particles in the 27 cells around each particle (itself included), summed: the work a full
/// stencil does.
fn candidates(x: &[Vec3], lo: &Vec3, size: &Vec3, cell: f64) -> usize {
    let dims: [usize; 3] = std::array::from_fn(|k| ((size[k] / cell).floor() as usize).max(1));
    let c = |p: &Vec3| -> [usize; 3] {
        std::array::from_fn(|k| {
            let f = ((p[k] - lo[k]) / size[k] * dims[k] as f64).floor();
            (f.max(0.0) as usize).min(dims[k] - 1)
        })
    };
    let cs: Vec<[usize; 3]> = x.iter().map(c).collect();
    let mut n = 0;
    for a in &cs {
        for b in &cs {
            if (0..3).all(|k| a[k].abs_diff(b[k]) <= 1) {
                n += 1;
            }
        }
    }
    n
}

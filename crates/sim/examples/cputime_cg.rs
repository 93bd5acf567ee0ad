// Steps the seed scene from a fixed formed state for a given count (for callgrind instruction counts).
use gdamp_sim::engine::State;
use gdamp_sim::{Scene, Simulation};
fn main() {
    let steps: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000);
    let scene = Scene::default();
    let mut forming = scene.clone();
    forming.time.dt = Some(5e-7);
    forming.material.friction = 0.0;
    let mut sim = Simulation::new(&forming).unwrap();
    sim.steps(20_000).unwrap();
    let state = State {
        positions: sim.positions().to_vec(),
        velocities: sim.velocities(),
        angular_velocities: vec![],
    };
    let mut sim = Simulation::with_state(&scene, state).unwrap();
    sim.steps(steps).unwrap();
    println!("{}", sim.neighbour_pairs().len());
}

// Energy balance of one collision: cargo run -p gdamp-sim --example one_collision -- KEY=VALUE...
use gdamp_sim::engine::State;
use gdamp_sim::{Scene, Simulation, Vec3};
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut s = Scene::seed_with(&args).unwrap();
    s.drive.amplitude = 0.0;
    s.contact.reference_velocity = Some(0.8);
    s.container.size = [0.1; 3];
    let r = s.particles.radius;
    for wall in [false, true] {
        let state = if wall {
            State {
                positions: vec![Vec3::new(-0.05 + r + 1e-6, 0.0, 0.0)],
                velocities: vec![Vec3::new(-0.8, 0.0, 0.0)],
                ..State::default()
            }
        } else {
            State {
                positions: vec![
                    Vec3::new(-r - 1e-6, 0.0, 0.0),
                    Vec3::new(r + 1e-6, 0.0, 0.0),
                ],
                velocities: vec![Vec3::new(0.4, 0.0, 0.0), Vec3::new(-0.4, 0.0, 0.0)],
                ..State::default()
            }
        };
        let mut sim = Simulation::with_state(&s, state).unwrap();
        let e0 = sim.energy();
        sim.steps(1000).unwrap();
        let e = sim.energy();
        println!(
            "wall={wall} K0={:.6e} K={:.6e} D={:.6e} err={:.3e} rel={:.2e}",
            e0.stored(),
            e.stored(),
            e.dissipated(),
            e.balance_error(),
            e.balance_error() / e0.stored()
        );
    }
}

// Energy terms of a sphere sliding on the floor under gravity.
use gdamp_sim::engine::State;
use gdamp_sim::{Scene, Simulation, Vec3};
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut s = Scene::seed_with(&args).unwrap();
    s.drive.amplitude = 0.0;
    s.contact.reference_velocity = Some(1.0);
    s.time.gravity = [0.0, 0.0, -9.81];
    s.container.size = [0.5, 0.05, 0.05];
    s.limits.energy_tolerance = 1.0;
    let r = s.particles.radius;
    let m = s.particle_mass();
    let rho_h = gdamp_sim::material::Contacts::of(&s).wall.rho_h;
    let sag = (m * 9.81 / rho_h).powf(2.0 / 3.0);
    let st = State {
        positions: vec![Vec3::new(-0.2, 0.0, -0.025 + r - sag)],
        velocities: vec![Vec3::new(0.5, 0.0, 0.0)],
        angular_velocities: vec![],
    };
    let mut sim = Simulation::with_state(&s, st).unwrap();
    for _ in 0..10 {
        sim.steps(1000).unwrap();
        let e = sim.energy();
        println!("{:?}\n err={:.3e}", e, e.balance_error());
    }
}

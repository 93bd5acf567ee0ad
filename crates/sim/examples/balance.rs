// Prints the energy balance of a scene over time: cargo run -p gdamp-sim --example balance -- KEY=VALUE...
use gdamp_sim::{Scene, Simulation};
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut s = Scene::seed_with(&args).unwrap();
    s.limits.energy_tolerance = 1.0;
    let mut sim = Simulation::new(&s).unwrap();
    let t0 = std::time::Instant::now();
    for _ in 0..20 {
        sim.steps(50_000).unwrap();
        let e = sim.energy();
        println!(
            "t={:.4} W={:.4e} D={:.4e} (n {:.3e} t {:.3e} s {:.3e}) K={:.4e} Kr={:.3e} U={:.3e} Ut={:.3e} err={:.3e} rel={:.2e} contacts={} wall={}",
            e.time, e.wall_work, e.dissipated(), e.dissipated_normal, e.dissipated_tangential, e.dissipated_sliding,
            e.kinetic_translational, e.kinetic_rotational, e.elastic_normal, e.elastic_tangential,
            e.balance_error(), e.balance_error() / e.wall_work.abs().max(1e-30), e.contacts, e.wall_contacts
        );
    }
    let steps = sim.step_index() as f64;
    println!("{:.3} us/step", t0.elapsed().as_secs_f64() * 1e6 / steps);
}

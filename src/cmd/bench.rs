//! `gdamp bench`: microseconds per step on a scene from a formed state.

use gdamp_sim::engine::State;
use gdamp_sim::Simulation;

use crate::scene_args::{CliResult, SceneArgs};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Steps to time.
    #[arg(long, default_value_t = 200_000)]
    steps: u64,
    /// Drive periods to form the state first (run at 5x the time step).
    #[arg(long, default_value_t = 1.0)]
    form_periods: f64,
    /// Repetitions of the timed run (the best is reported).
    #[arg(long, default_value_t = 3)]
    repeat: u32,
    #[arg(long)]
    json: bool,
}

pub fn main(args: Args) -> CliResult {
    let scene = args.scene.load()?;
    let dt = Simulation::constants_of(&scene).dt;
    // form the state (collected granulate, contacts) cheaply at a coarser step
    let mut forming = scene.clone();
    forming.time.dt = Some(5.0 * dt);
    forming.time.dt_fraction = None;
    let mut sim = Simulation::new(&forming)?;
    let form_steps = (args.form_periods * sim.constants().steps_per_period) as u64;
    sim.steps(form_steps)?;
    let state = State {
        positions: sim.positions().to_vec(),
        velocities: sim.velocities().to_vec(),
        angular_velocities: sim.angular_velocities().to_vec(),
    };
    let mut best = f64::INFINITY;
    let mut contacts = 0;
    let mut pairs = 0;
    for _ in 0..args.repeat.max(1) {
        let mut sim = Simulation::with_state(&scene, state.clone())?;
        let t0 = std::time::Instant::now();
        sim.steps(args.steps)?;
        best = best.min(t0.elapsed().as_secs_f64());
        contacts = sim.energy().contacts + sim.energy().wall_contacts;
        pairs = sim.neighbour_pairs().len();
    }
    let n = scene.particles.count as f64;
    let us_per_step = best * 1e6 / args.steps as f64;
    let particle_steps = n * args.steps as f64 / best;
    if args.json {
        println!(
            "{}",
            serde_json::json!({"particles": scene.particles.count, "steps": args.steps, "dt": dt,
                "us_per_step": us_per_step, "particle_steps_per_s": particle_steps, "contacts_at_end": contacts, "listed_pairs": pairs})
        );
    } else {
        println!(
            "gdamp_us_per_step={us_per_step:.3} particle_steps_per_s={particle_steps:.3e} particles={} steps={} dt={dt:e} contacts_at_end={contacts} listed_pairs={pairs}",
            scene.particles.count, args.steps
        );
    }
    Ok(())
}

//! `gdamp scene`: the resolved scene, every default spelled out, and the time step it runs at.

use gdamp_run::estimate::{render, Estimate, Estimating as _};
use gdamp_sim::Simulation;

use crate::scene_args::{CliResult, SceneArgs};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Periods the cost estimate is for (default: the scene's time.periods).
    #[arg(long)]
    periods: Option<u32>,
}

pub fn main(args: Args) -> CliResult {
    let scene = args.scene.load()?;
    print!("{}", scene.to_toml());
    gdamp_sim::material::check_impacts(&scene)?;
    let c = Simulation::constants_of(&scene);
    let how = match (scene.time.dt, scene.time.dt_fraction) {
        (Some(_), _) => "time.dt",
        (None, Some(_)) => "time.dt_fraction",
        (None, None) => "the default: gdamp_sim::timestep",
    };
    // a comment, so the output stays a scene that runs as printed
    println!(
        "\n# runs at dt = {:.4e} s = tau_H/{:.1} ({how}), {:.0} steps per period",
        c.dt,
        1.0 / c.dt_over_hertz_time,
        c.steps_per_period
    );
    let estimate = Estimate::at_step(&scene, c.dt, args.periods.unwrap_or(scene.time.periods));
    for line in render(&estimate, &estimate.drivers(&scene)).lines() {
        println!("# {line}");
    }
    Ok(())
}

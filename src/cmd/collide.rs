//! `gdamp collide`: one collision through the real engine, measured against the theory.

use gdamp_run::collision::{collide_at_phases, render, render_phases};
use gdamp_sim::collide::{collide, Impact, Target};
use gdamp_sim::scene::ContactModel;

use crate::scene_args::{CliResult, SceneArgs};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Contact model (default: the scene's).
    #[arg(long, value_enum)]
    model: Option<Model>,
    /// Collide two particles, or a particle with a wall.
    #[arg(long, value_enum, default_value = "particle")]
    target: TargetArg,
    /// Impact speed (relative normal velocity), m/s.
    #[arg(long)]
    velocity: f64,
    /// Relative tangential velocity at impact, m/s: the wall's particle comes in at (-V, VT, 0);
    /// a pair at (V, VT, 0)/2 and minus that.
    #[arg(long, default_value_t = 0.0, value_name = "VT")]
    tangential_velocity: f64,
    /// Repeat the collision with the contact beginning at N evenly spaced points within a step,
    /// and report the spread: a converged step gives the same answer at every one.
    #[arg(long, value_name = "N")]
    phases: Option<u32>,
    /// Print JSON instead of a table (with --phases: an array, one report per phase).
    #[arg(long)]
    json: bool,
}

#[derive(clap::ValueEnum, Clone, Copy)]
enum Model {
    Viscoelastic,
    Hertz,
}

#[derive(clap::ValueEnum, Clone, Copy)]
enum TargetArg {
    Particle,
    Wall,
}

pub fn main(args: Args) -> CliResult {
    let mut scene = args.scene.load()?;
    if let Some(m) = args.model {
        scene.contact.model = match m {
            Model::Viscoelastic => ContactModel::Viscoelastic,
            Model::Hertz => ContactModel::Hertz,
        };
    }
    let target = match args.target {
        TargetArg::Particle => Target::Particle,
        TargetArg::Wall => Target::Wall,
    };
    let impact = Impact::oblique(target, args.velocity, args.tangential_velocity);
    let dt = gdamp_sim::setup::time_step_of(&scene);
    let Some(phases) = args.phases else {
        let r = collide(&scene, &impact, dt)?;
        if args.json {
            println!("{}", serde_json::to_string_pretty(&r)?);
        } else {
            print!("{}", render(&r, &scene));
        }
        return Ok(());
    };
    let reports = collide_at_phases(&scene, &impact, dt, phases)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&reports)?);
    } else {
        print!("{}", render_phases(&reports, &scene));
    }
    Ok(())
}

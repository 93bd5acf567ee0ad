//! `gdamp collide`: one collision through the real engine, measured against the theory.

use gdamp_sim::collide::{collide, Target};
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
    /// Print JSON instead of a table.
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
    let r = collide(&scene, target, args.velocity)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(());
    }
    println!(
        "{} collision, {} model, impact speed {} m/s",
        match target {
            Target::Particle => "particle-particle",
            Target::Wall => "particle-wall",
        },
        r.model,
        r.velocity
    );
    println!(
        "  restitution        {:.6}  (model {:.6}, v* = {:.4})",
        r.restitution, r.restitution_model, r.v_star
    );
    println!(
        "  contact time       {:.4e} s  (Hertz {:.4e} s, ratio {:.4})",
        r.contact_time,
        r.hertz_time,
        r.contact_time / r.hertz_time
    );
    println!("  max overlap        {:.4e} m", r.max_overlap);
    println!("  steps in contact   {}  (dt = {:.3e} s)", r.steps, r.dt);
    println!(
        "  dissipative A      {:.4e} s  (restitution {} holds at {:.4} m/s)",
        r.dissipative_constant, scene.material.restitution, r.reference_velocity
    );
    Ok(())
}

//! `gdamp predict`: eta for a scene without simulating: the effective-gap model
//! (docs/model.md), with its uncertainty, and the plain quasi-particle model, whose layer is the
//! grains' volume at a random-packing solid fraction. A multicomponent damper gets both per
//! cavity and combined.

use gdamp_analyze::quasi::DEFAULT_PACKING;
pub use gdamp_run::predict::{effective_gap, model, Model};

use crate::scene_args::{CliResult, SceneArgs};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Solid fraction of the packed layer (random packing of spheres: 0.55 loose to 0.64 close).
    #[arg(long, default_value_t = DEFAULT_PACKING)]
    packing: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn main(args: Args) -> CliResult {
    let scene = args.scene.load()?;
    let m = model(&scene, args.packing)?;
    let gap = effective_gap(&scene, scene.drive.amplitude)?;
    let text = if args.json {
        // the quasi-particle model's fields as before, the effective-gap model beside them
        let mut v = match &m {
            Model::Box(p) => serde_json::to_value(p)?,
            Model::Cavities(p) => serde_json::to_value(p)?,
        };
        v["effective_gap"] = serde_json::to_value(&gap)?;
        serde_json::to_string_pretty(&v)? + "\n"
    } else {
        let quasi = match &m {
            Model::Box(p) => gdamp_analyze::report::render_prediction(&scene.name, p),
            Model::Cavities(p) => gdamp_analyze::report::render_cavities_prediction(&scene.name, p),
        };
        gdamp_analyze::report::render_effective_gap(&gap) + "\nquasi-particle model, gap from the packing:\n" + &quasi
    };
    print!("{text}");
    Ok(())
}

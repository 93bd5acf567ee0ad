//! `gdamp predict`: the quasi-particle model's eta for a scene, without simulating. The layer
//! thickness is estimated from the grains' volume at a random-packing solid fraction. A
//! multicomponent damper gets the model per cavity and combined.

use gdamp_analyze::quasi::DEFAULT_PACKING;
pub use gdamp_run::predict::{model, Model};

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
    let text = match (&m, args.json) {
        (Model::Box(p), true) => serde_json::to_string_pretty(p)? + "\n",
        (Model::Cavities(p), true) => serde_json::to_string_pretty(p)? + "\n",
        (Model::Box(p), false) => gdamp_analyze::report::render_prediction(&scene.name, p),
        (Model::Cavities(p), false) => {
            gdamp_analyze::report::render_cavities_prediction(&scene.name, p)
        }
    };
    print!("{text}");
    Ok(())
}

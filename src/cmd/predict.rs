//! `gdamp predict`: the quasi-particle model's eta for a scene, without simulating. The layer
//! thickness is estimated from the grains' volume at a random-packing solid fraction. A
//! multicomponent damper gets the model per cavity and combined.

use gdamp_analyze::params::LoggedCavity;
use gdamp_analyze::quasi::{predict, predict_cavities, DEFAULT_PACKING};
use gdamp_analyze::SceneParams;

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
    // the same path as a log's scene: the fully resolved TOML text
    let params = SceneParams::from_toml(&scene.to_toml())?;
    if scene.container.cavities.is_empty() {
        let p = predict(&params, args.packing)?;
        if args.json {
            println!("{}", serde_json::to_string_pretty(&p)?);
        } else {
            print!(
                "{}",
                gdamp_analyze::report::render_prediction(&scene.name, &p)
            );
        }
        return Ok(());
    }
    // the cavities as the engine lays them out, as a log's metadata would carry them
    let layout: Vec<LoggedCavity> =
        serde_json::from_value(serde_json::to_value(scene.cavity_layout())?)?;
    let p = predict_cavities(&params, &layout, args.packing)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&p)?);
        return Ok(());
    }
    print!(
        "{}",
        gdamp_analyze::report::render_cavities_prediction(&scene.name, &p)
    );
    Ok(())
}

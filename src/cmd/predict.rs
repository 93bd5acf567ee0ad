//! `gdamp predict`: the quasi-particle model's eta for a scene, without simulating. The layer
//! thickness is estimated from the grains' volume at a random-packing solid fraction. A
//! multicomponent damper gets the model per cavity and combined.

use gdamp_analyze::params::LoggedCavity;
use gdamp_analyze::quasi::{
    predict, predict_cavities, CavitiesPrediction, Prediction, DEFAULT_PACKING,
};
use gdamp_analyze::SceneParams;
use gdamp_sim::Scene;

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

/// The model for a plain box, or for each cavity and the damper.
pub enum Model {
    Box(Prediction),
    Cavities(CavitiesPrediction),
}

impl Model {
    /// The damper's model eta, if the model applies.
    pub fn eta(&self) -> Option<f64> {
        match self {
            Model::Box(p) => p.eta_model,
            Model::Cavities(p) => p.eta_model,
        }
    }
}

/// The quasi-particle model of a scene, from the same resolved TOML a log carries.
pub fn model(scene: &Scene, packing: f64) -> Result<Model, Box<dyn std::error::Error>> {
    let mut params = SceneParams::from_toml(&scene.to_toml())?;
    // the cavities as the engine lays them out, as a log's metadata would carry them
    let layout: Vec<LoggedCavity> =
        serde_json::from_value(serde_json::to_value(scene.cavity_layout())?)?;
    if scene.container.cavities.is_empty() {
        params.mesh = layout.first().and_then(|c| c.mesh.clone());
        return Ok(Model::Box(predict(&params, packing)?));
    }
    Ok(Model::Cavities(predict_cavities(
        &params, &layout, packing,
    )?))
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

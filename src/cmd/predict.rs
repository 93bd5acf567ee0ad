//! `gdamp predict`: eta for a scene without simulating: the effective-gap model
//! (docs/model.md), with its uncertainty, and the plain quasi-particle model, whose layer is the
//! grains' volume at a random-packing solid fraction. A multicomponent damper gets both per
//! cavity and combined.

use gdamp_analyze::quasi::DEFAULT_PACKING;
use gdamp_run::predict::predict_scene;
use gdamp_run::predict_response::{
    frequencies, predict_response, render_balances, write_response_chart,
};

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
    /// A structure's response curve by harmonic balance, the damper as the viscous damper of
    /// this prescribed-drive sweep's eta(A) (its results.csv over drive.amplitude).
    #[arg(long, value_name = "RESULTS_CSV")]
    response: Option<std::path::PathBuf>,
    /// Forcing frequencies for --response, Hz: a list or START..STOP:N.
    #[arg(long, default_value = "4.0..6.0:41")]
    frequencies: String,
    /// A simulated structure sweep's results.csv to draw beside the prediction (--plot).
    #[arg(long, value_name = "RESULTS_CSV")]
    simulated: Option<std::path::PathBuf>,
    /// Where to draw the predicted response (FILE.svg and FILE.png).
    #[arg(long, value_name = "FILE")]
    plot: Option<std::path::PathBuf>,
}

fn response(args: &Args, table: &std::path::Path) -> CliResult {
    let scene = args.scene.load()?;
    let balances = predict_response(&scene, table, &frequencies(&args.frequencies)?)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&balances)?);
    } else {
        print!("{}", render_balances(&balances));
    }
    if let Some(plot) = &args.plot {
        let simulated = args.simulated.as_deref();
        for w in write_response_chart(plot, &balances, simulated, &scene)? {
            eprintln!("wrote {}", w.display());
        }
    }
    Ok(())
}

pub fn main(args: Args) -> CliResult {
    if let Some(table) = &args.response {
        return response(&args, table);
    }
    let scene = args.scene.load()?;
    let predicted = predict_scene(&scene, args.packing)?;
    let text = if args.json {
        predicted.json()?
    } else {
        predicted.text(&scene.name)
    };
    print!("{text}");
    Ok(())
}

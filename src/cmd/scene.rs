//! `gdamp scene`: the resolved scene, every default spelled out.

use crate::scene_args::{CliResult, SceneArgs};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
}

pub fn main(args: Args) -> CliResult {
    print!("{}", args.scene.load()?.to_toml());
    Ok(())
}

//! `gdamp info`: what a log holds.

use std::path::PathBuf;

use crate::scene_args::CliResult;

#[derive(clap::Args)]
pub struct Args {
    /// The MCAP log.
    log: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn main(args: Args) -> CliResult {
    let info = gdamp_record::info(&args.log)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
    } else {
        print!("{}", gdamp_record::render_text(&info));
    }
    Ok(())
}

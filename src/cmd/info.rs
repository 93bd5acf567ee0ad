//! `gdamp info`: what a log holds.

use std::io::Write as _;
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
    let text = if args.json {
        serde_json::to_string_pretty(&info)? + "\n"
    } else {
        gdamp_record::render_text(&info)
    };
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        // a reader that stopped early (`gdamp info LOG | head`) is not an error
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}

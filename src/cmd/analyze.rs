//! `gdamp analyze`: replay analysis of a log (crates/analyze): eta per period, steady state,
//! regime, quasi-particle model; tables and charts on request.

use std::path::PathBuf;

use gdamp_analyze::tables::{write_tables, Format};

use crate::scene_args::CliResult;

#[derive(clap::Args)]
pub struct Args {
    /// The MCAP log written by `gdamp run` (a log cut short is analysed up to what it holds).
    log: PathBuf,
    /// Print the analysis as JSON (field names in the README) instead of the table.
    #[arg(long)]
    json: bool,
    /// Write the per-period and per-sample tables as CSV into DIR.
    #[arg(long, value_name = "DIR")]
    csv: Option<PathBuf>,
    /// Write the same tables as Parquet into DIR.
    #[arg(long, value_name = "DIR")]
    parquet: Option<PathBuf>,
    /// Write the charts (SVG and PNG) into DIR.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

pub fn main(args: Args) -> CliResult {
    let (rec, analysis) = gdamp_analyze::analyse_log(&args.log)?;
    let mut written = Vec::new();
    if let Some(dir) = &args.csv {
        written.extend(write_tables(&rec, &analysis, dir, Format::Csv)?);
    }
    if let Some(dir) = &args.parquet {
        written.extend(write_tables(&rec, &analysis, dir, Format::Parquet)?);
    }
    if let Some(dir) = &args.plot {
        written.extend(gdamp_analyze::plot::write_plots(&rec, &analysis, dir)?);
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&analysis)?);
        for w in &analysis.warnings {
            eprintln!("warning: {w}");
        }
    } else {
        print!("{}", gdamp_analyze::report::render_text(&analysis));
    }
    for path in written {
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

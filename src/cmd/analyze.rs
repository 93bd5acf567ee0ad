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
    /// A spring log's eta per cycle against a prescribed-drive amplitude sweep: its
    /// `results.csv` (`gdamp sweep ... --vary drive.amplitude=...`; rows at the log's values of
    /// the sweep's other keys).
    #[arg(long, value_name = "RESULTS_CSV")]
    compare: Option<PathBuf>,
}

pub fn main(args: Args) -> CliResult {
    let (rec, mut analysis) = gdamp_analyze::analyse_log(&args.log)?;
    if let Some(csv) = &args.compare {
        let Some(decay) = analysis.decay.as_mut() else {
            return Err(format!(
                "--compare sets a spring log's decay against a sweep, but {} was run with a prescribed drive (drive.kind = \"sine\")",
                args.log.display()
            )
            .into());
        };
        let points = gdamp_analyze::decay::read_prescribed(csv, &rec.params.scene_toml)?;
        decay.compare(&csv.display().to_string(), points);
    }
    let mut written = Vec::new();
    if let Some(dir) = &args.csv {
        written.extend(write_tables(&rec, &analysis, dir, Format::Csv)?);
    }
    if let Some(dir) = &args.parquet {
        written.extend(write_tables(&rec, &analysis, dir, Format::Parquet)?);
    }
    if let Some(dir) = &args.plot {
        written.extend(gdamp_analyze::plot::write_plots(&rec, &analysis, dir)?);
        if let Some(decay) = &analysis.decay {
            written.extend(gdamp_analyze::plot_decay::write_decay_plots(
                &rec, decay, dir,
            )?);
        }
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

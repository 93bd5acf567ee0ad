//! `gdamp import SCRIPT`: a LIGGGHTS input script as a gdamp scene (crates/import does the work).

use std::path::PathBuf;

use crate::scene_args::CliResult;

#[derive(clap::Args)]
pub struct Args {
    /// The LIGGGHTS input script.
    script: PathBuf,
    /// A variable as LIGGGHTS's `-var NAME VALUE` gives it (an index variable set before the
    /// script runs), e.g. --var dt=2e-6
    #[arg(long = "var", value_name = "NAME=VALUE")]
    vars: Vec<String>,
    /// Write the scene here (default: standard output).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Overwrite an existing output file.
    #[arg(long)]
    force: bool,
    /// Keep a mesh container that is an axis-aligned box as a mesh (default: gdamp's box).
    #[arg(long)]
    keep_mesh: bool,
}

pub fn main(args: Args) -> CliResult {
    let vars = args
        .vars
        .iter()
        .map(|v| {
            v.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .filter(|(k, _)| !k.is_empty())
                .ok_or_else(|| format!("--var {v}: give NAME=VALUE, e.g. --var dt=2e-6"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(out) = &args.output {
        if out.exists() && !args.force {
            return Err(format!("{} exists; --force overwrites it", out.display()).into());
        }
    }
    let scene_dir = args
        .output
        .as_ref()
        .map(|o| o.parent().map(PathBuf::from).unwrap_or_default())
        .map(|d| {
            if d.as_os_str().is_empty() {
                PathBuf::from(".")
            } else {
                d
            }
        });
    let options = gdamp_import::Options {
        vars,
        keep_mesh: args.keep_mesh,
        scene_dir,
    };
    let imported = gdamp_import::import(&args.script, &options)?;
    for note in &imported.notes {
        eprintln!("{note}");
    }
    match &args.output {
        Some(out) => {
            std::fs::write(out, &imported.text)
                .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
            eprintln!(
                "wrote {} ({} notes): {} grains, {} periods at dt = {:e} s",
                out.display(),
                imported.notes.len(),
                imported.scene.particles.count,
                imported.scene.time.periods,
                imported.scene.time.dt.unwrap_or(f64::NAN)
            );
        }
        None => print!("{}", imported.text),
    }
    Ok(())
}

//! `gdamp export`: a log's frames as files other tools open (VTK for ParaView).

use std::path::PathBuf;

use gdamp_analyze::export::export_vtk;

use crate::scene_args::CliResult;

#[derive(clap::Args)]
pub struct Args {
    /// The MCAP log.
    log: PathBuf,
    /// Write VTK XML files into this directory: a .vtu per frame of grains and of the container,
    /// and run.pvd, the time index ParaView opens.
    #[arg(long, value_name = "DIR")]
    vtk: PathBuf,
    /// Every Nth frame only.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    every: u64,
    /// Write into a directory that already holds a run.pvd.
    #[arg(long)]
    force: bool,
}

pub fn main(args: Args) -> CliResult {
    if args.vtk.join("run.pvd").exists() && !args.force {
        return Err(format!(
            "{} already holds a run.pvd; choose another --vtk DIR or pass --force",
            args.vtk.display()
        )
        .into());
    }
    let warn = |w: &str| eprintln!("warning: {w}");
    let e = export_vtk(&args.log, &args.vtk, args.every, &warn)?;
    println!(
        "wrote {} frames of {} grains and the container ({} triangles) to {}; open {} in ParaView",
        e.frames,
        e.grains,
        e.triangles,
        args.vtk.display(),
        e.pvd.display()
    );
    Ok(())
}

//! `gdamp export`: a log's frames as files other tools open (VTK for ParaView).

use std::path::PathBuf;

use gdamp_analyze::params::RunParams;
use gdamp_analyze::vtk::{ContainerShape, VtkWriter};
use gdamp_record::LogReader;
use gdamp_scene::scene::CavityLayout;
use gdamp_scene::RunMetadata;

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

/// The walls as the run had them: its meshes (from the files the log names, checked against
/// their digests) or its boxes (from the log's cavities).
fn container(meta: &RunMetadata, params: &RunParams) -> CliResult<(ContainerShape, Vec<String>)> {
    let mut notes = Vec::new();
    let boxes = |cavities: &[CavityLayout]| {
        ContainerShape::boxes(
            &cavities
                .iter()
                .map(|c| (c.centre, c.size))
                .collect::<Vec<_>>(),
        )
    };
    if meta.meshes.is_none() {
        return Ok((boxes(&params.cavities), notes));
    }
    let mut scene = params.scene.clone();
    if let Err(e) = scene.load_mesh_files() {
        notes.push(format!("the container's meshes cannot be read ({e}): the container is drawn as its bounding box"));
        return Ok((boxes(&params.cavities), notes));
    }
    if let Some(g) = &scene.container.geometry {
        if !meta.same_meshes(&g.sources) {
            notes.push("the mesh files differ from the ones the run used (their digests in the log's `meshes`): drawn as they are now".into());
        }
        let mut shape = ContainerShape::default();
        if g.cavity.is_none() {
            shape = boxes(&params.cavities);
        }
        for s in g.cavity.iter().chain(&g.obstacles) {
            shape.triangles.extend(
                s.surface
                    .facets
                    .iter()
                    .map(|f| f.corners.map(|p| [p[0], p[1], p[2]])),
            );
        }
        return Ok((shape, notes));
    }
    Ok((boxes(&params.cavities), notes))
}

pub fn main(args: Args) -> CliResult {
    if args.vtk.join("run.pvd").exists() && !args.force {
        return Err(format!(
            "{} already holds a run.pvd; choose another --vtk DIR or pass --force",
            args.vtk.display()
        )
        .into());
    }
    let log = LogReader::open(&args.log)?;
    let meta = log.metadata().ok_or_else(|| {
        format!(
            "{} has no gdamp metadata record: it was not written by gdamp run",
            args.log.display()
        )
    })?;
    let at = |e: &dyn std::fmt::Display| format!("{}: {e}", args.log.display());
    let meta = RunMetadata::from_map(meta).map_err(|e| at(&e))?;
    let params = RunParams::from_metadata(&meta).map_err(|e| at(&e))?;
    let (shape, notes) = container(&meta, &params)?;
    for n in notes {
        eprintln!("warning: {n}");
    }
    let mut cavity = Vec::new();
    for c in &params.cavities {
        cavity.extend(std::iter::repeat_n(c.index as u32, c.count));
    }
    let species = params.scene.grains().map(|g| g.species);
    let mut writer = VtkWriter::new(&args.vtk)?;
    for (seen, frame) in (0u64..).zip(log.frames(..)) {
        let frame = match frame {
            Ok(f) => f,
            Err(e) => {
                eprintln!("warning: frames stop at damage: {e}");
                break;
            }
        };
        if seen.is_multiple_of(args.every) {
            writer.frame(&frame, &cavity, species.as_deref(), &shape)?;
        }
    }
    let (pvd, frames) = writer.finish()?;
    println!(
        "wrote {frames} frames of {} grains and the container ({} triangles) to {}; open {} in ParaView",
        cavity.len(),
        shape.triangles.len(),
        args.vtk.display(),
        pvd.display()
    );
    Ok(())
}

//! `gdamp export --vtk`: a log's frames for ParaView, each grain with its cavity and species, and
//! the container's walls as the run had them (through [`crate::vtk`]).

use std::path::{Path, PathBuf};

use gdamp_scene::scene::CavityLayout;
use gdamp_scene::RunMetadata;

use crate::error::Result;
use crate::load::{open, Opened};
use crate::params::RunParams;
use crate::vtk::{ContainerShape, VtkWriter};

/// What an export wrote.
pub struct Exported {
    /// `run.pvd`, the time index ParaView opens.
    pub pvd: PathBuf,
    pub frames: usize,
    pub grains: usize,
    /// The container's triangles.
    pub triangles: usize,
}

/// The walls as the run had them: its meshes (from the files the log names, checked against
/// their digests) or its boxes (from the log's cavities); notes where they cannot be had so.
pub fn container(meta: &RunMetadata, params: &RunParams) -> (ContainerShape, Vec<String>) {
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
        return (boxes(&params.cavities), notes);
    }
    let mut scene = params.scene.clone();
    if let Err(e) = scene.load_mesh_files() {
        notes.push(format!("the container's meshes cannot be read ({e}): the container is drawn as its bounding box"));
        return (boxes(&params.cavities), notes);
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
        return (shape, notes);
    }
    (boxes(&params.cavities), notes)
}

/// Writes every `every`th frame of the log at `log` into `dir` as VTK files and their
/// `run.pvd`; `warn` hears what could not be drawn as run, and where frames stop at damage.
pub fn export_vtk(log: &Path, dir: &Path, every: u64, warn: &dyn Fn(&str)) -> Result<Exported> {
    let Opened {
        log, meta, params, ..
    } = open(log)?;
    let (shape, notes) = container(&meta, &params);
    for n in notes {
        warn(&n);
    }
    let mut cavity = Vec::new();
    for c in &params.cavities {
        cavity.extend(std::iter::repeat_n(c.index as u32, c.count));
    }
    let species = params.scene.grains().map(|g| g.species);
    let mut writer = VtkWriter::new(dir)?;
    for (seen, frame) in (0u64..).zip(log.frames(..)) {
        let frame = match frame {
            Ok(f) => f,
            Err(e) => {
                warn(&format!("frames stop at damage: {e}"));
                break;
            }
        };
        if seen.is_multiple_of(every) {
            writer.frame(&frame, &cavity, species.as_deref(), &shape)?;
        }
    }
    let (pvd, frames) = writer.finish()?;
    Ok(Exported {
        pvd,
        frames,
        grains: cavity.len(),
        triangles: shape.triangles.len(),
    })
}

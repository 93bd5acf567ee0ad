//! Continuing a recorded run: the scene its log recorded and its last snapshot, checked against
//! the mesh files as they are now (a changed file would make it another run).

use std::path::{Path, PathBuf};

use gdamp_record::LogReader;
use gdamp_scene::geometry::MeshSource;
use gdamp_scene::RunMetadata;
use gdamp_sim::snapshot::Snapshot;
use gdamp_sim::Scene;

use crate::recorder::snapshot_from_message;
use crate::Error;

/// The scene the log at `log` recorded, re-read to run now (checked against today's ranges),
/// and its last snapshot; `warn` hears that the log is incomplete.
pub fn resume_point(log: &Path, warn: &dyn Fn(&str)) -> Result<(Scene, Snapshot), Error> {
    let reader = LogReader::open(log)?;
    if let Some(r) = reader.recovery() {
        warn(&format!(
            "{} is incomplete; resuming from the last snapshot it holds; {r}",
            log.display()
        ));
    }
    let meta = reader
        .metadata()
        .ok_or_else(|| {
            format!(
                "{} has no gdamp scene metadata; it was not written by gdamp run",
                log.display()
            )
        })
        .and_then(|m| RunMetadata::from_map(m).map_err(|e| format!("{}: {e}", log.display())))?;
    let mut scene = Scene::from_toml(&meta.scene_toml)?;
    scene.load_mesh_files()?;
    if let Some(g) = &scene.container.geometry {
        // the log names its meshes by path: resuming with a changed file would be another run
        if !meta.same_meshes(&g.sources) {
            let json = |s: &[MeshSource]| serde_json::to_string(s).unwrap_or_default();
            return Err(format!(
                "{}: the mesh files differ from the ones the run used (logged: {}; now: {}); restore them to resume",
                log.display(),
                meta.meshes.as_deref().map_or("none".into(), json),
                json(&g.sources)
            )
            .into());
        }
    }
    let snapshot = reader.last_snapshot()?.ok_or_else(|| {
        format!(
            "{} holds no snapshot to resume from (output.snapshots_per_period = 0?)",
            log.display()
        )
    })?;
    let snapshot =
        snapshot_from_message(&snapshot).map_err(|e| format!("{}: {e}", log.display()))?;
    Ok((scene, snapshot))
}

/// Where a run's log goes unless told: the scene's name with `.mcap`, or beside the log a
/// resumed run continues, `STEM-continued.mcap`.
pub fn default_log(scene: &Scene, resumed: Option<&Path>) -> PathBuf {
    match resumed {
        Some(log) => {
            let stem = log
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| scene.name.clone());
            log.with_file_name(format!("{stem}-continued.mcap"))
        }
        None => PathBuf::from(format!("{}.mcap", scene.name)),
    }
}

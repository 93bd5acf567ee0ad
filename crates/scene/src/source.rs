//! Where a scene comes from as a user gives it: a file (or none: the seed scene), `--set`
//! overrides, and where those overrides' mesh paths point from.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::{Scene, SceneError};

/// A scene as a command names it, loaded with [`Scene::load`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneSource {
    /// The scene file (TOML); None: the seed scene.
    pub scene: Option<PathBuf>,
    /// `--set KEY=VALUE` overrides, in order.
    pub set: Vec<String>,
    /// Where relative mesh paths in the overrides point from (a study's directory; None: the
    /// current one).
    pub mesh_base: Option<PathBuf>,
}

impl SceneSource {
    /// The scene, with `extra` overrides after the source's own.
    pub fn load_with(&self, extra: &[String]) -> Result<Scene, SceneError> {
        let mut overrides = self.set.clone();
        overrides.extend_from_slice(extra);
        Scene::load(self.scene.as_deref(), &overrides, self.mesh_base.as_deref())
    }
}

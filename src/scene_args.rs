//! The scene arguments every command shares: an optional file and `--set KEY=VALUE` overrides.

use std::path::PathBuf;

use gdamp_sim::Scene;

#[derive(clap::Args, Clone, Debug)]
pub struct SceneArgs {
    /// Scene file (TOML). Without it, the seed scene of the thesis.
    pub scene: Option<PathBuf>,
    /// Override any scene value by its dotted key, e.g. --set drive.amplitude=0.02
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Where relative mesh paths point from without a scene file (a study's directory).
    #[arg(skip)]
    pub mesh_base: Option<PathBuf>,
}

pub type CliResult<T = ()> = Result<T, Box<dyn std::error::Error>>;

impl SceneArgs {
    pub fn load(&self) -> CliResult<Scene> {
        self.load_with(&[])
    }

    /// Loads the scene; `extra` overrides come after the user's.
    pub fn load_with(&self, extra: &[String]) -> CliResult<Scene> {
        let text = match &self.scene {
            Some(path) => std::fs::read_to_string(path)
                .map_err(|e| format!("cannot read scene file {}: {e}", path.display()))?,
            None => String::new(),
        };
        let mut overrides = self.set.clone();
        overrides.extend_from_slice(extra);
        let located = |e: gdamp_sim::SceneError| match &self.scene {
            Some(path) => format!("{}: {e}", path.display()),
            None => e.to_string(),
        };
        let mut scene = Scene::from_toml_with(&text, &overrides).map_err(located)?;
        // relative mesh paths are relative to the scene file
        let base = match (&self.scene, &self.mesh_base) {
            (Some(path), _) => path.parent().map(PathBuf::from).unwrap_or_default(),
            (None, Some(base)) => base.clone(),
            (None, None) => PathBuf::new(),
        };
        scene.resolve_mesh_paths(&base);
        load_meshes(&mut scene).map_err(located)?;
        Ok(scene)
    }
}

/// Reads the meshes a scene names from disk.
pub fn load_meshes(scene: &mut Scene) -> Result<(), gdamp_sim::SceneError> {
    scene.load_meshes(&mut |path| std::fs::read(path).map_err(|e| e.to_string()))
}

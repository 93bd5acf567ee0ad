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
        // a mesh path is relative to where it was written: the scene file; a study's values
        // to the study file (`mesh_base`); --set's to the current directory
        let in_file = if self.scene.is_some() && scene.has_meshes() {
            Scene::from_toml(&text).ok()
        } else {
            None
        };
        let file_dir = self
            .scene
            .as_ref()
            .and_then(|p| p.parent())
            .map(PathBuf::from)
            .unwrap_or_default();
        let given_dir = self.mesh_base.clone().unwrap_or_default();
        let from_file = |path: &str, file: Option<&str>| file == Some(path);
        let base_for = |path: &str, file: Option<&str>| {
            if from_file(path, file) {
                file_dir.clone()
            } else {
                given_dir.clone()
            }
        };
        let file_mesh = in_file.as_ref().and_then(|s| s.container.mesh.clone());
        if let Some(m) = &mut scene.container.mesh {
            *m = resolve(m, &base_for(m, file_mesh.as_deref()));
        }
        for (i, o) in scene.container.obstacles.iter_mut().enumerate() {
            let file = in_file
                .as_ref()
                .and_then(|s| s.container.obstacles.get(i))
                .map(|o| o.mesh.clone());
            o.mesh = resolve(&o.mesh, &base_for(&o.mesh, file.as_deref()));
        }
        load_meshes(&mut scene).map_err(located)?;
        Ok(scene)
    }
}

/// `path` joined to `base` when relative.
fn resolve(path: &str, base: &std::path::Path) -> String {
    if std::path::Path::new(path).is_relative() && !base.as_os_str().is_empty() {
        base.join(path).to_string_lossy().into_owned()
    } else {
        path.to_string()
    }
}

/// Reads the meshes a scene names from disk.
pub fn load_meshes(scene: &mut Scene) -> Result<(), gdamp_sim::SceneError> {
    scene.load_meshes(&mut |path| std::fs::read(path).map_err(|e| e.to_string()))
}

/// How long a run may take: every command that runs scenes checks its estimate against it.
#[derive(clap::Args, Clone, Debug)]
pub struct CostArgs {
    /// Refuse a run estimated to take longer than this (90s, 30min, 12h, 2d).
    #[arg(long, value_name = "DURATION", default_value = "1d", value_parser = gdamp_run::estimate::parse_duration)]
    pub max_time: f64,
    /// Run however long the estimate says it takes.
    #[arg(long)]
    pub allow_long: bool,
}

impl CostArgs {
    pub fn limit(&self) -> gdamp_run::estimate::TimeLimit {
        if self.allow_long {
            gdamp_run::estimate::TimeLimit::None
        } else {
            gdamp_run::estimate::TimeLimit::Seconds(self.max_time)
        }
    }
}

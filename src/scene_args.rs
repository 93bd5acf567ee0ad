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
        let scene = Scene::from_toml_with(&text, &overrides).map_err(|e| match &self.scene {
            Some(path) => format!("{}: {e}", path.display()),
            None => e.to_string(),
        })?;
        Ok(scene)
    }
}

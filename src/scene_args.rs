//! The scene arguments every command shares: an optional file and `--set KEY=VALUE` overrides.

use std::path::PathBuf;

use gdamp_scene::source::SceneSource;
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
    /// The scene as the arguments name it.
    pub fn source(&self) -> SceneSource {
        SceneSource {
            scene: self.scene.clone(),
            set: self.set.clone(),
            mesh_base: self.mesh_base.clone(),
        }
    }

    pub fn load(&self) -> CliResult<Scene> {
        self.load_with(&[])
    }

    /// Loads the scene; `extra` overrides come after the user's.
    pub fn load_with(&self, extra: &[String]) -> CliResult<Scene> {
        Ok(self.source().load_with(extra)?)
    }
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

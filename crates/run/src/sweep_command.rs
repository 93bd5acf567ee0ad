//! A sweep as its command asks for it (`gdamp sweep`): the scene, the keys varied, how long
//! each run goes and the sweep's directory, a study file filling what the command leaves open;
//! and `DIR/command.json`, the scene and the keys kept for the charts of a later `--collect`.

use std::path::{Path, PathBuf};

use gdamp_scene::source::SceneSource;
use gdamp_sim::Scene;
use serde::{Deserialize, Serialize};

use crate::plan::{self, Plan, VaryGroup};
use crate::sweep::{points, write_atomic, Point};
use crate::Error;

/// `DIR/command.json`: the sweep's scene and varied keys, for the charts of `--collect`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct SweepCommand {
    #[serde(flatten)]
    pub source: SceneSource,
    pub vary: Vec<String>,
}

impl SweepCommand {
    /// The record of the sweep in `dir`, if it has one that reads.
    pub fn read(dir: &Path) -> Option<SweepCommand> {
        let text = std::fs::read_to_string(dir.join("command.json")).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// The record with its paths absolute: a later `--collect` may start elsewhere.
    pub fn absolute(&self) -> SweepCommand {
        let absolute = |p: &PathBuf| std::path::absolute(p).unwrap_or_else(|_| p.clone());
        let source = &self.source;
        SweepCommand {
            source: SceneSource {
                scene: source.scene.as_ref().map(absolute),
                set: source.set.clone(),
                mesh_base: source.mesh_base.as_ref().map(absolute),
            },
            vary: self.vary.clone(),
        }
    }

    /// Writes the record into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), Error> {
        let text = serde_json::to_string_pretty(self)?;
        write_atomic(&dir.join("command.json"), text.as_bytes())?;
        Ok(())
    }
}

/// A sweep as the command line gives it.
#[derive(Clone, Debug, Default)]
pub struct SweepRequest {
    pub command: SweepCommand,
    /// Drive periods per run (None: the scene's time.periods).
    pub periods: Option<u32>,
    /// Stop each run once the standard error of its steady eta is at most this.
    pub until_steady: Option<f64>,
    /// With `until_steady`: fewest periods per run.
    pub min_periods: u32,
    /// With `until_steady`: most periods per run (None: the scene's time.periods).
    pub max_periods: Option<u32>,
    /// The sweep's directory (None: `sweep-SCENE`).
    pub output: Option<PathBuf>,
}

/// A sweep resolved: the varied keys, the plan of every run, the points and where they run.
pub struct Sweep {
    pub varies: Vec<VaryGroup>,
    pub plan: Plan,
    pub points: Vec<Point>,
    pub dir: PathBuf,
}

impl SweepRequest {
    /// Fills what the command line leaves open from the study file at `path`: its scene, its
    /// overrides and varied keys before the command's, its run lengths and a directory named
    /// after it unless the command gives them; `say` hears the question it asks.
    pub fn apply_study(&mut self, path: &Path, say: &dyn Fn(&str)) -> Result<(), Error> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read study {}: {e}", path.display()))?;
        let study =
            plan::Study::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        if !study.question.is_empty() {
            say(&format!("{}: {}", path.display(), study.question.trim()));
        }
        let here = path.parent().unwrap_or(Path::new("."));
        let source = &mut self.command.source;
        source.scene = study.scene.as_ref().map(|s| here.join(s));
        source.mesh_base = Some(here.to_path_buf());
        source.set = [study.set.clone(), std::mem::take(&mut source.set)].concat();
        let vary = std::mem::take(&mut self.command.vary);
        self.command.vary = [study.vary.clone(), vary].concat();
        if self.periods.is_none() && self.until_steady.is_none() {
            self.periods = study.periods;
            self.until_steady = study.until_steady;
            if self.until_steady.is_some() {
                self.min_periods = study.min_periods.unwrap_or(self.min_periods);
                self.max_periods = self.max_periods.or(study.max_periods);
            }
        }
        if self.output.is_none() {
            let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
            self.output = stem.map(|s| PathBuf::from(format!("sweep-{s}")));
        }
        Ok(())
    }

    /// The varied keys parsed and every point's scene resolved: a bad value stops the sweep
    /// here, before anything runs.
    pub fn resolve(&self) -> Result<Sweep, Error> {
        let varies: Vec<VaryGroup> = self
            .command
            .vary
            .iter()
            .map(|s| plan::parse_group(s))
            .collect::<Result<_, _>>()?;
        plan::check_varies(&varies)?;
        let source = &self.command.source;
        let base = source.load_with(&[])?;
        let plan = Plan::from_flags(
            self.periods,
            self.until_steady,
            self.min_periods,
            self.max_periods,
            base.time.periods,
        )?;
        let load = |o: &[String]| -> Result<Scene, Error> { Ok(source.load_with(o)?) };
        let points = points(&varies, &load, &plan)?;
        let dir = self
            .output
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("sweep-{}", base.name)));
        Ok(Sweep {
            varies,
            plan,
            points,
            dir,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_json_keeps_its_fields_and_order() {
        let command = SweepCommand {
            source: SceneSource {
                scene: Some("/s/seed.toml".into()),
                set: vec!["drive.amplitude=0.02".into()],
                mesh_base: None,
            },
            vary: vec!["material.restitution=0.5,0.9".into()],
        };
        let text = serde_json::to_string_pretty(&command).unwrap();
        // as the command's own struct wrote it before the scene's part was a SceneSource
        let written_before = "{\n  \"scene\": \"/s/seed.toml\",\n  \"set\": [\n    \
            \"drive.amplitude=0.02\"\n  ],\n  \"mesh_base\": null,\n  \"vary\": [\n    \
            \"material.restitution=0.5,0.9\"\n  ]\n}";
        assert_eq!(text, written_before);
        let read: SweepCommand = serde_json::from_str(written_before).unwrap();
        assert_eq!(read.source, command.source);
        assert_eq!(read.vary, command.vary);
    }

    #[test]
    fn a_study_fills_what_the_command_leaves_open() {
        let dir = std::env::temp_dir().join(format!("gdamp-study-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("amplitudes.toml");
        std::fs::write(
            &path,
            "question = \"how?\"\nscene = \"base.toml\"\nset = [\"a=1\"]\n\
             vary = [\"drive.amplitude=0.01,0.02\"]\nuntil_steady = 0.01\nmax_periods = 9\n",
        )
        .unwrap();
        let mut request = SweepRequest {
            command: SweepCommand {
                source: SceneSource {
                    set: vec!["b=2".into()],
                    ..SceneSource::default()
                },
                vary: vec!["particles.count=10,20".into()],
            },
            min_periods: 4,
            ..SweepRequest::default()
        };
        let said = std::cell::RefCell::new(Vec::new());
        request
            .apply_study(&path, &|line| said.borrow_mut().push(line.to_string()))
            .unwrap();
        assert_eq!(said.into_inner(), [format!("{}: how?", path.display())]);
        let source = &request.command.source;
        assert_eq!(source.scene, Some(dir.join("base.toml")));
        assert_eq!(source.mesh_base.as_deref(), Some(dir.as_path()));
        assert_eq!(source.set, ["a=1", "b=2"]);
        assert_eq!(
            request.command.vary,
            ["drive.amplitude=0.01,0.02", "particles.count=10,20"]
        );
        assert_eq!(request.until_steady, Some(0.01));
        assert_eq!((request.min_periods, request.max_periods), (4, Some(9)));
        assert_eq!(request.output, Some(PathBuf::from("sweep-amplitudes")));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

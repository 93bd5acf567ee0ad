//! What a log says about its run, typed: the scene, the engine's constants and the container as
//! it was laid out. Written into the log's `gdamp` metadata record and read back from it here,
//! the one place that knows its keys and what logs written before them lack.

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::geometry::MeshSource;
use crate::scene::{CavityLayout, Scene};

/// A wall as logs and reports name it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallInfo {
    /// Its index in the container (logs written before wall ids lack it: their order is it).
    #[serde(default)]
    pub id: u32,
    pub name: String,
    /// Unit normal into the container (of the wall's plane, or its mean over a curved wall).
    pub normal: [f64; 3],
    /// The region (cavity) it bounds.
    #[serde(default)]
    pub region: u32,
}

/// The engine's constants for the run, as it computed them.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineConstants {
    /// The contact model's name (`contact.model`).
    pub model: String,
    /// Whether contacts carry a tangential history (friction) or none.
    pub tangential: Tangential,
    pub dissipative_constant_particle: f64,
    pub dissipative_constant_wall: f64,
    /// Impact speed at which the restitution holds exactly, m/s.
    pub reference_velocity: f64,
    /// Hertz contact time at the reference speed, s, and the step as a fraction of it.
    pub hertz_time: f64,
    pub dt_over_hertz_time: f64,
    /// One grain's mass and all of them, kg.
    pub particle_mass: f64,
    pub total_mass: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tangential {
    /// Mindlin's spring with a history per contact, capped by Coulomb.
    History,
    /// Frictionless.
    None,
}

impl Tangential {
    fn name(self) -> &'static str {
        match self {
            Tangential::History => "history",
            Tangential::None => "none",
        }
    }
}

/// Where a resumed run came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Resumed {
    /// The log it continues.
    pub from: String,
    /// The step it went on from.
    pub at_step: u64,
}

/// The `gdamp` metadata record of a log.
#[derive(Clone, Debug, PartialEq)]
pub struct RunMetadata {
    /// "gdamp VERSION" of the program that wrote it.
    pub program: String,
    /// The resolved scene as text: what was run, every value spelled out.
    pub scene_toml: String,
    /// The scene's insertion seed, spelled out for readers that do not parse TOML.
    pub seed: Option<u64>,
    /// Time step, s.
    pub dt: f64,
    /// Drive period in steps (not an integer in general): period k starts at step
    /// round(k * steps_per_period).
    pub steps_per_period: f64,
    /// E_max as the engine computed it, J (None in the oldest logs).
    pub e_max: Option<f64>,
    /// None in logs written before they were recorded.
    pub engine: Option<EngineConstants>,
    /// The container's walls by id (a log written before wall ids: the box's six faces).
    pub walls: Vec<WallInfo>,
    /// The cavities and their grains as the engine laid them out (None: a log written before
    /// cavities, whose one box is the scene's).
    pub cavities: Option<Vec<CavityLayout>>,
    /// The meshes the run read, with their digests (None: it read none).
    pub meshes: Option<Vec<MeshSource>>,
    pub start_unix_time: u64,
    pub resumed: Option<Resumed>,
    /// The run's cost estimate as JSON (the record crate's `cost::Estimate`).
    pub estimate: Option<String>,
}

/// A metadata record that does not say what was run.
#[derive(Clone, Debug, PartialEq)]
pub struct MetadataError(pub String);

impl fmt::Display for MetadataError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for MetadataError {}

/// The walls of logs written before walls had ids: the box's six faces, in this order.
fn box_faces() -> Vec<WallInfo> {
    ["-x", "+x", "-y", "+y", "-z", "+z"]
        .iter()
        .enumerate()
        .map(|(face, name)| {
            let mut normal = [0.0; 3];
            normal[face / 2] = if face % 2 == 0 { 1.0 } else { -1.0 };
            WallInfo {
                id: face as u32,
                name: name.to_string(),
                normal,
                region: 0,
            }
        })
        .collect()
}

impl RunMetadata {
    /// The record as the log stores it: one string per key, floats in their shortest exact form.
    pub fn to_map(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        let mut put = |k: &str, v: String| {
            m.insert(k.to_string(), v);
        };
        put("program", self.program.clone());
        put("scene", self.scene_toml.clone());
        put("dt", format!("{:e}", self.dt));
        put("steps_per_period", format!("{}", self.steps_per_period));
        if let Some(e) = self.e_max {
            put("e_max", format!("{e:e}"));
        }
        if let Some(c) = &self.engine {
            put("model", c.model.clone());
            put("tangential", c.tangential.name().into());
            for (k, v) in [
                (
                    "dissipative_constant_particle",
                    c.dissipative_constant_particle,
                ),
                ("dissipative_constant_wall", c.dissipative_constant_wall),
                ("reference_velocity", c.reference_velocity),
                ("hertz_time", c.hertz_time),
                ("dt_over_hertz_time", c.dt_over_hertz_time),
                ("particle_mass", c.particle_mass),
                ("total_mass", c.total_mass),
            ] {
                put(k, format!("{v:e}"));
            }
        }
        put(
            "walls",
            serde_json::to_string(&self.walls).expect("walls serialise"),
        );
        if let Some(c) = &self.cavities {
            put(
                "cavities",
                serde_json::to_string(c).expect("cavities serialise"),
            );
        }
        if let Some(s) = &self.meshes {
            put(
                "meshes",
                serde_json::to_string(s).expect("mesh sources serialise"),
            );
        }
        put("start_unix_time", self.start_unix_time.to_string());
        if let Some(r) = &self.resumed {
            put("resumed_from", r.from.clone());
            put("resumed_at_step", r.at_step.to_string());
        }
        if let Some(e) = &self.estimate {
            put("estimate", e.clone());
        }
        if let Some(seed) = self.seed {
            put("seed", seed.to_string());
        }
        m
    }

    /// Reads the record back; what logs written before a key lack gets its old meaning here.
    pub fn from_map(m: &BTreeMap<String, String>) -> Result<RunMetadata, MetadataError> {
        let bad = |why: String| MetadataError(why);
        let scene_toml = m
            .get("scene")
            .ok_or_else(|| {
                bad("the log's metadata holds no 'scene': it was not written by gdamp run".into())
            })?
            .clone();
        let number = |key: &str| -> Result<Option<f64>, MetadataError> {
            m.get(key)
                .map(|text| {
                    text.trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| bad(format!("metadata '{key}' = '{text}' is not a number")))
                })
                .transpose()
        };
        let positive = |key: &str| -> Result<f64, MetadataError> {
            let text = m
                .get(key)
                .ok_or_else(|| bad(format!("the log's metadata lacks '{key}'")))?;
            text.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| {
                    bad(format!(
                        "metadata '{key}' = '{text}' is not a positive number"
                    ))
                })
        };
        fn json<T: for<'de> Deserialize<'de>>(
            m: &BTreeMap<String, String>,
            key: &str,
            what: &str,
        ) -> Result<Option<T>, MetadataError> {
            m.get(key)
                .map(|text| {
                    serde_json::from_str(text).map_err(|e| {
                        MetadataError(format!("metadata '{key}' is not a list of {what}: {e}"))
                    })
                })
                .transpose()
        }
        let engine = match (m.get("model"), m.get("tangential")) {
            (Some(model), Some(tangential)) => {
                let num = |key: &str| -> Result<f64, MetadataError> {
                    number(key)?.ok_or_else(|| bad(format!("the log's metadata lacks '{key}'")))
                };
                Some(EngineConstants {
                    model: model.clone(),
                    tangential: match tangential.as_str() {
                        "history" => Tangential::History,
                        "none" => Tangential::None,
                        other => {
                            return Err(bad(format!(
                            "metadata 'tangential' = '{other}'; gdamp writes 'history' or 'none'"
                        )))
                        }
                    },
                    dissipative_constant_particle: num("dissipative_constant_particle")?,
                    dissipative_constant_wall: num("dissipative_constant_wall")?,
                    reference_velocity: num("reference_velocity")?,
                    hertz_time: num("hertz_time")?,
                    dt_over_hertz_time: num("dt_over_hertz_time")?,
                    particle_mass: num("particle_mass")?,
                    total_mass: num("total_mass")?,
                })
            }
            _ => None,
        };
        let resumed = match (m.get("resumed_from"), m.get("resumed_at_step")) {
            (Some(from), Some(step)) => Some(Resumed {
                from: from.clone(),
                at_step: step.trim().parse().map_err(|_| {
                    bad(format!(
                        "metadata 'resumed_at_step' = '{step}' is not a step"
                    ))
                })?,
            }),
            _ => None,
        };
        Ok(RunMetadata {
            program: m.get("program").cloned().unwrap_or_default(),
            seed: m.get("seed").and_then(|t| t.trim().parse().ok()),
            dt: positive("dt")?,
            steps_per_period: positive("steps_per_period")?,
            e_max: number("e_max")?,
            engine,
            walls: json(m, "walls", "walls")?.unwrap_or_else(box_faces),
            cavities: json(m, "cavities", "cavities")?,
            meshes: json(m, "meshes", "meshes")?,
            start_unix_time: m
                .get("start_unix_time")
                .and_then(|t| t.trim().parse().ok())
                .unwrap_or(0),
            resumed,
            estimate: m.get("estimate").cloned(),
            scene_toml,
        })
    }

    /// The scene that was run.
    pub fn scene(&self) -> Result<Scene, MetadataError> {
        Scene::from_logged(&self.scene_toml)
            .map_err(|e| MetadataError(format!("the log's scene: {e}")))
    }

    /// The cavities as laid out, or for a log written before cavities, the scene's one box.
    pub fn cavities_of(&self, scene: &Scene) -> Vec<CavityLayout> {
        self.cavities.clone().unwrap_or_else(|| {
            vec![CavityLayout {
                index: 0,
                centre: [0.0; 3],
                size: scene.container.size,
                first: 0,
                count: scene.particles.count,
                mesh: None,
            }]
        })
    }

    /// Whether `now` names the same mesh files, byte for byte, as the run read.
    pub fn same_meshes(&self, now: &[MeshSource]) -> bool {
        let files = |s: &[MeshSource]| -> Vec<(String, String)> {
            s.iter()
                .map(|m| (m.path.clone(), m.digest.clone()))
                .collect()
        };
        self.meshes.as_deref().map(files) == Some(files(now))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn written() -> RunMetadata {
        let scene = Scene::default();
        RunMetadata {
            program: "gdamp 0.1.0".into(),
            scene_toml: scene.to_toml(),
            seed: Some(scene.seed),
            dt: 9.0773e-7,
            steps_per_period: 220337.66,
            e_max: Some(0.0343),
            engine: Some(EngineConstants {
                model: "viscoelastic".into(),
                tangential: Tangential::History,
                dissipative_constant_particle: 1.5e-7,
                dissipative_constant_wall: 1.7e-7,
                reference_velocity: 0.8,
                hertz_time: 1.27e-5,
                dt_over_hertz_time: 1.0 / 14.0,
                particle_mass: 2.6e-4,
                total_mass: 0.13252,
            }),
            walls: box_faces(),
            cavities: Some(scene.cavity_layout()),
            meshes: None,
            start_unix_time: 1_800_000_000,
            resumed: Some(Resumed {
                from: "a.mcap".into(),
                at_step: 440_675,
            }),
            estimate: Some("{}".into()),
        }
    }

    #[test]
    fn a_record_reads_back_as_written_to_the_bit() {
        let m = written();
        let map = m.to_map();
        assert_eq!(RunMetadata::from_map(&map).unwrap(), m);
        assert_eq!(RunMetadata::from_map(&map).unwrap().to_map(), map);
        assert_eq!(m.scene().unwrap(), Scene::default());
    }

    #[test]
    fn an_old_record_gets_the_old_meanings() {
        let mut map = BTreeMap::new();
        map.insert("scene".to_string(), "[particles]\ncount = 80".to_string());
        map.insert("dt".to_string(), "1e-6".to_string());
        map.insert("steps_per_period".to_string(), "1000".to_string());
        let m = RunMetadata::from_map(&map).unwrap();
        assert_eq!(m.walls.len(), 6);
        assert_eq!(m.walls[1].name, "+x");
        let scene = m.scene().unwrap();
        let cavities = m.cavities_of(&scene);
        assert_eq!((cavities.len(), cavities[0].count), (1, 80));
        assert!(m.engine.is_none() && m.resumed.is_none() && m.estimate.is_none());
        map.insert("dt".to_string(), "-1".to_string());
        let err = RunMetadata::from_map(&map).unwrap_err().to_string();
        assert!(err.contains("'dt'"), "{err}");
        map.insert("dt".to_string(), "1e-6".to_string());
        map.insert("walls".to_string(), "[{".to_string());
        let err = RunMetadata::from_map(&map).unwrap_err().to_string();
        assert!(err.contains("'walls'"), "{err}");
    }

    #[test]
    fn meshes_match_by_path_and_digest() {
        let source = |digest: &str| MeshSource {
            key: "container.mesh".into(),
            path: "cube.stl".into(),
            triangles: 12,
            digest: digest.into(),
            flipped: 0,
            side: "inside".into(),
        };
        let mut m = written();
        assert!(!m.same_meshes(&[source("ab")]));
        m.meshes = Some(vec![source("ab")]);
        assert!(m.same_meshes(&[source("ab")]));
        assert!(!m.same_meshes(&[source("cd")]));
    }
}

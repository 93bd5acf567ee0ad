//! The values of a run that the analysis needs, read from a log's metadata and its scene TOML
//! (never from the engine: a log is self-describing).

use std::collections::BTreeMap;
use std::f64::consts::PI;

use serde::Serialize;

use crate::error::{Error, Result};

/// What a scene says about the damper: geometry, drive, grains. From the fully resolved scene
/// TOML (`gdamp scene` / the log's `scene` metadata), so every key must be present.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SceneParams {
    pub name: String,
    /// Drive axis: 0, 1, 2 for x, y, z.
    pub axis: usize,
    /// Drive amplitude A, m.
    pub amplitude: f64,
    /// Drive frequency, Hz.
    pub frequency: f64,
    /// Inner box size, m.
    pub box_size: [f64; 3],
    pub count: usize,
    /// Particle radius, m.
    pub radius: f64,
    /// Particle density, kg/m^3.
    pub density: f64,
    pub restitution: f64,
    pub friction: f64,
    /// A mesh cavity's drive-axis view (None: the box `box_size`).
    pub mesh: Option<LoggedMeshCavity>,
    /// The container on a spring (`drive.kind = "spring"`); None for the prescribed sine.
    pub spring: Option<SpringParams>,
}

/// A container of its own mass on a spring (the scene's `[drive]` with `kind = "spring"`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SpringParams {
    /// Container mass besides the grains, kg.
    pub mass: f64,
    /// Stiffness k = mass (2 pi frequency)^2, N/m (same arithmetic as the engine).
    pub stiffness: f64,
    /// Viscous damping ratio.
    pub damping_ratio: f64,
    /// Forcing amplitude, N (0: a free decay) and frequency, Hz.
    pub force: f64,
    pub forcing_frequency: f64,
}

impl SceneParams {
    /// Reads the values from a resolved scene's TOML text.
    pub fn from_toml(text: &str) -> Result<SceneParams> {
        let table: toml::Table = toml::from_str(text)
            .map_err(|e| Error::Scene(format!("the scene TOML does not parse: {}", e.message())))?;
        let get = |key: &str| -> Result<&toml::Value> {
            let mut node = &table;
            let mut parts = key.split('.').peekable();
            while let Some(part) = parts.next() {
                let v = node
                    .get(part)
                    .ok_or_else(|| Error::Scene(format!("the scene lacks '{key}'")))?;
                if parts.peek().is_none() {
                    return Ok(v);
                }
                node = v
                    .as_table()
                    .ok_or_else(|| Error::Scene(format!("'{part}' in '{key}' is not a table")))?;
            }
            unreachable!("a key has at least one part")
        };
        let num = |key: &str| -> Result<f64> {
            match get(key)? {
                toml::Value::Float(f) => Ok(*f),
                toml::Value::Integer(i) => Ok(*i as f64),
                other => Err(Error::Scene(format!("'{key}' is {other}, not a number"))),
            }
        };
        let positive = |key: &str| -> Result<f64> {
            let v = num(key)?;
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(Error::Scene(format!(
                    "'{key}' is {v}; it must be a positive number"
                )))
            }
        };
        let axis = match get("drive.axis")?.as_str() {
            Some("x") => 0,
            Some("y") => 1,
            Some("z") => 2,
            _ => {
                return Err(Error::Scene(
                    "'drive.axis' must be \"x\", \"y\" or \"z\"".into(),
                ))
            }
        };
        let size = get("container.size")?
            .as_array()
            .filter(|a| a.len() == 3)
            .ok_or_else(|| Error::Scene("'container.size' must be an array of 3 lengths".into()))?;
        let mut box_size = [0.0; 3];
        for (i, v) in size.iter().enumerate() {
            box_size[i] = v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .filter(|s| s.is_finite() && *s > 0.0)
                .ok_or_else(|| {
                    Error::Scene(format!(
                        "'container.size' component {i} is not a positive length"
                    ))
                })?;
        }
        let count = get("particles.count")?
            .as_integer()
            .filter(|&c| c > 0)
            .ok_or_else(|| Error::Scene("'particles.count' must be a positive integer".into()))?
            as usize;
        let amplitude = num("drive.amplitude")?;
        if !(amplitude.is_finite() && amplitude >= 0.0) {
            return Err(Error::Scene(format!(
                "'drive.amplitude' is {amplitude}; it must be >= 0"
            )));
        }
        let kind = match get("drive.kind") {
            Ok(v) => v.as_str().unwrap_or("").to_string(),
            // a scene without the key is a sine drive (its text leaves the default out)
            Err(_) => "sine".to_string(),
        };
        let optional = |key: &str| -> Result<Option<f64>> {
            match get(key) {
                Ok(_) => num(key).map(Some),
                Err(_) => Ok(None),
            }
        };
        let spring = match kind.as_str() {
            "sine" => None,
            "spring" => {
                let mass = positive("drive.mass")?;
                let w = 2.0 * PI * positive("drive.frequency")?;
                Some(SpringParams {
                    mass,
                    stiffness: mass * w * w,
                    damping_ratio: optional("drive.damping_ratio")?.unwrap_or(0.0),
                    force: optional("drive.force")?.unwrap_or(0.0),
                    forcing_frequency: optional("drive.forcing_frequency")?.unwrap_or(0.0),
                })
            }
            other => {
                return Err(Error::Scene(format!(
                    "'drive.kind' is \"{other}\"; this analysis knows \"sine\" and \"spring\""
                )))
            }
        };
        Ok(SceneParams {
            spring,
            name: get("name")?.as_str().unwrap_or("").to_string(),
            axis,
            amplitude,
            frequency: positive("drive.frequency")?,
            box_size,
            count,
            radius: positive("particles.radius")?,
            density: positive("particles.density")?,
            restitution: num("material.restitution")?,
            friction: num("material.friction")?,
            mesh: None,
        })
    }

    /// Drive angular frequency w, rad/s.
    pub fn omega(&self) -> f64 {
        2.0 * PI * self.frequency
    }

    /// Drive period T, s.
    pub fn period(&self) -> f64 {
        1.0 / self.frequency
    }

    /// Mass of one grain, kg (same arithmetic as the engine, so E_max agrees to the last bit).
    pub fn particle_mass(&self) -> f64 {
        let r = self.radius;
        self.density * 4.0 / 3.0 * PI * r * r * r
    }

    /// Total grain mass M, kg.
    pub fn total_mass(&self) -> f64 {
        self.particle_mass() * self.count as f64
    }

    /// E_max = 4 M A^2 w^2 per period, J (PHYSICS.md 5).
    pub fn e_max(&self) -> f64 {
        let a = self.amplitude;
        let w = self.omega();
        4.0 * self.total_mass() * a * a * w * w
    }

    /// Box length along the drive axis, m.
    pub fn length(&self) -> f64 {
        match &self.mesh {
            Some(m) => m.free_length,
            None => self.box_size[self.axis],
        }
    }

    /// Box cross-section normal to the drive axis, m^2.
    pub fn cross_section(&self) -> f64 {
        // a mesh cavity: its free volume spread over its free length
        if let Some(m) = &self.mesh {
            return m.volume / m.free_length;
        }
        let s = self.box_size;
        s[(self.axis + 1) % 3] * s[(self.axis + 2) % 3]
    }

    /// Total grain volume, m^3.
    pub fn grain_volume(&self) -> f64 {
        let r = self.radius;
        self.count as f64 * 4.0 / 3.0 * PI * r * r * r
    }

    pub fn axis_name(&self) -> &'static str {
        ["x", "y", "z"][self.axis]
    }
}

/// A recorded run: the scene plus the time grid the engine used.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunParams {
    pub scene: SceneParams,
    /// Time step, s.
    pub dt: f64,
    /// Drive period in steps (not an integer in general); period k starts at step
    /// round(k * steps_per_period).
    pub steps_per_period: f64,
    /// E_max as the engine wrote it in the metadata, J.
    pub e_max_logged: Option<f64>,
    /// The container's walls, by wall id, as the log names them.
    pub walls: Vec<LoggedWall>,
    /// The cavities and the grains in each, as the engine laid them out (one for a plain box).
    pub cavities: Vec<LoggedCavity>,
    /// The resolved scene's TOML text as logged (to match a sweep's rows to this run).
    #[serde(skip)]
    pub scene_toml: String,
}

/// One cavity of the run's container.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoggedCavity {
    pub index: usize,
    /// Centre in the container frame and inner size, m.
    pub centre: [f64; 3],
    pub size: [f64; 3],
    /// Its grains are `first .. first + count`.
    pub first: usize,
    pub count: usize,
    /// For a cavity with meshes: how the quasi-particle model sees it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<LoggedMeshCavity>,
}

/// A mesh cavity along the drive axis, as the engine measured it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoggedMeshCavity {
    /// Free volume (cavity minus obstacles), m^3.
    pub volume: f64,
    /// Length of the drive-axis line through the free volume's centroid that lies in it, m.
    pub free_length: f64,
    pub method: String,
}

/// One wall of the run's container.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoggedWall {
    pub name: String,
    /// Unit normal into the container.
    pub normal: [f64; 3],
    /// The cavity it bounds.
    #[serde(default)]
    pub region: u32,
}

/// The walls of logs written before walls had ids: the box's six faces, in this order.
fn box_faces() -> Vec<LoggedWall> {
    ["-x", "+x", "-y", "+y", "-z", "+z"]
        .iter()
        .enumerate()
        .map(|(face, name)| {
            let mut normal = [0.0; 3];
            normal[face / 2] = if face % 2 == 0 { 1.0 } else { -1.0 };
            LoggedWall {
                name: name.to_string(),
                normal,
                region: 0,
            }
        })
        .collect()
}

impl RunParams {
    /// From the log's `gdamp` metadata record.
    pub fn from_metadata(meta: &BTreeMap<String, String>) -> Result<RunParams> {
        let scene = meta.get("scene").ok_or_else(|| {
            Error::Scene(
                "the log's metadata holds no 'scene': it was not written by gdamp run".into(),
            )
        })?;
        let scene = SceneParams::from_toml(scene)?;
        let num = |key: &str| -> Result<f64> {
            let text = meta
                .get(key)
                .ok_or_else(|| Error::Scene(format!("the log's metadata lacks '{key}'")))?;
            text.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| {
                    Error::Scene(format!(
                        "metadata '{key}' = '{text}' is not a positive number"
                    ))
                })
        };
        let cavities: Vec<LoggedCavity> = match meta.get("cavities") {
            Some(text) => serde_json::from_str(text).map_err(|e| {
                Error::Scene(format!(
                    "metadata 'cavities' is not a list of cavities: {e}"
                ))
            })?,
            None => vec![LoggedCavity {
                index: 0,
                centre: [0.0; 3],
                size: scene.box_size,
                first: 0,
                count: scene.count,
                mesh: None,
            }],
        };
        let mut scene = scene;
        if let [LoggedCavity { mesh: Some(m), .. }] = cavities.as_slice() {
            scene.mesh = Some(m.clone());
        }

        let mut next = 0;
        for c in &cavities {
            if c.first != next {
                return Err(Error::Scene(format!(
                    "metadata 'cavities': cavity {} starts at grain {} where {next} was expected",
                    c.index, c.first
                )));
            }
            next += c.count;
        }
        if next != scene.count {
            return Err(Error::Scene(format!(
                "metadata 'cavities' hold {next} grains but the scene has {}",
                scene.count
            )));
        }
        Ok(RunParams {
            scene_toml: meta.get("scene").cloned().unwrap_or_default(),
            scene,
            dt: num("dt")?,
            steps_per_period: num("steps_per_period")?,
            e_max_logged: meta.get("e_max").and_then(|v| v.trim().parse().ok()),
            cavities,
            walls: match meta.get("walls") {
                Some(text) => serde_json::from_str(text).map_err(|e| {
                    Error::Scene(format!("metadata 'walls' is not a list of walls: {e}"))
                })?,
                None => box_faces(),
            },
        })
    }

    /// Cavity `k` as a run of its own: its box, its grains, its walls.
    pub fn cavity(&self, k: usize) -> RunParams {
        let c = &self.cavities[k];
        let mut scene = self.scene.clone();
        scene.name = format!("{} cavity {k}", scene.name);
        scene.box_size = c.size;
        scene.count = c.count;
        RunParams {
            scene,
            scene_toml: self.scene_toml.clone(),
            dt: self.dt,
            steps_per_period: self.steps_per_period,
            e_max_logged: None,
            walls: self
                .walls
                .iter()
                .filter(|w| w.region as usize == k)
                .cloned()
                .collect(),
            cavities: vec![LoggedCavity {
                index: 0,
                centre: [0.0; 3],
                first: 0,
                ..c.clone()
            }],
        }
    }

    /// First step of period k: round(k * steps_per_period), as the engine counts.
    pub fn boundary(&self, k: u64) -> u64 {
        (k as f64 * self.steps_per_period).round() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SEED: &str = r#"
name = "seed"
seed = 1
[container]
size = [0.05, 0.05, 0.05]
[drive]
axis = "x"
amplitude = 0.0128
frequency = 5.0
[particles]
count = 507
radius = 0.002
density = 7800.0
[material]
youngs_modulus = 203e9
poisson_ratio = 0.3
restitution = 0.9
friction = 0.1
"#;

    #[test]
    fn seed_values_match_physics_md() {
        let p = SceneParams::from_toml(SEED).unwrap();
        // PHYSICS.md 1: M = 0.13252 kg
        assert!(
            (p.total_mass() - 0.13252).abs() < 5e-6,
            "{}",
            p.total_mass()
        );
        let w = 2.0 * PI * 5.0;
        assert!((p.e_max() - 4.0 * 0.13252 * 0.0128f64.powi(2) * w * w).abs() < 1e-6);
        assert_eq!(p.length(), 0.05);
        assert!((p.cross_section() - 0.0025).abs() < 1e-15);
    }

    #[test]
    fn missing_or_bad_values_are_named() {
        let err = SceneParams::from_toml("[drive]\naxis = \"x\"")
            .unwrap_err()
            .to_string();
        assert!(err.contains("container.size"), "{err}");
        let bad = SEED.replace("frequency = 5.0", "frequency = \"fast\"");
        let err = SceneParams::from_toml(&bad).unwrap_err().to_string();
        assert!(err.contains("drive.frequency"), "{err}");
        let bad = SEED.replace("axis = \"x\"", "axis = \"w\"");
        assert!(SceneParams::from_toml(&bad)
            .unwrap_err()
            .to_string()
            .contains("drive.axis"));
        let err = SceneParams::from_toml("not toml [")
            .unwrap_err()
            .to_string();
        assert!(err.contains("does not parse"), "{err}");
    }

    #[test]
    fn boundaries_round_like_the_engine() {
        let mut meta = BTreeMap::new();
        meta.insert("scene".to_string(), SEED.to_string());
        meta.insert("dt".to_string(), "1e-7".to_string());
        meta.insert("steps_per_period".to_string(), format!("{}", 0.2 / 1e-7));
        let r = RunParams::from_metadata(&meta).unwrap();
        assert_eq!(r.boundary(0), 0);
        assert_eq!(r.boundary(25), 50_000_000);
        meta.insert("steps_per_period".to_string(), "1000.4".to_string());
        let r = RunParams::from_metadata(&meta).unwrap();
        assert_eq!(
            [r.boundary(1), r.boundary(2), r.boundary(3)],
            [1000, 2001, 3001]
        );
        meta.remove("dt");
        assert!(RunParams::from_metadata(&meta)
            .unwrap_err()
            .to_string()
            .contains("'dt'"));
    }
}

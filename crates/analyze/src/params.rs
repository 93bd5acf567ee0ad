//! The run a log records, as the analysis needs it: the scene (read by the scene crate, never by
//! hand), the time grid, and the container's walls and cavities as the engine laid them out.

use gdamp_scene::mesh_cavity::MeshCavity;
use gdamp_scene::metadata::{RunMetadata, WallInfo};
use gdamp_scene::scene::CavityLayout;
use gdamp_scene::Scene;

use crate::error::{Error, Result};

/// A recorded run: the scene plus the time grid the engine used.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunParams {
    pub scene: Scene,
    /// Time step, s.
    pub dt: f64,
    /// Drive period in steps (not an integer in general); period k starts at step
    /// round(k * steps_per_period).
    pub steps_per_period: f64,
    /// E_max as the engine wrote it in the metadata, J.
    pub e_max_logged: Option<f64>,
    /// The container's walls, by wall id, as the log names them.
    pub walls: Vec<WallInfo>,
    /// The cavities and the grains in each, as the engine laid them out (one for a plain box).
    pub cavities: Vec<CavityLayout>,
    /// The resolved scene's TOML text as logged (to match a sweep's rows to this run).
    #[serde(skip)]
    pub scene_toml: String,
}

impl RunParams {
    /// From the log's `gdamp` metadata record.
    pub fn from_metadata(meta: &RunMetadata) -> Result<RunParams> {
        let scene = meta.scene().map_err(|e| Error::Scene(e.to_string()))?;
        let cavities = meta.cavities_of(&scene);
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
        if next != scene.particles.count {
            return Err(Error::Scene(format!(
                "metadata 'cavities' hold {next} grains but the scene has {}",
                scene.particles.count
            )));
        }
        Ok(RunParams {
            scene_toml: meta.scene_toml.clone(),
            scene,
            dt: meta.dt,
            steps_per_period: meta.steps_per_period,
            e_max_logged: meta.e_max,
            cavities,
            walls: meta.walls.clone(),
        })
    }

    /// The drive axis: 0, 1, 2 for x, y, z.
    pub fn axis(&self) -> usize {
        self.scene.drive.axis.index()
    }

    /// The run as one cavity: its one cavity, or with several, the container's overall box
    /// holding every grain (what the whole damper's model and regime are measured against).
    pub fn cavity_layout(&self) -> CavityLayout {
        match self.cavities.as_slice() {
            [one] => one.clone(),
            _ => CavityLayout {
                index: 0,
                centre: [0.0; 3],
                size: self.scene.container.size,
                first: 0,
                count: self.scene.particles.count,
                mesh: None,
            },
        }
    }

    /// The cavity's length along the drive axis (a mesh cavity's free length), m.
    pub fn length(&self) -> f64 {
        self.cavity_layout().length(self.axis())
    }

    /// The cavity's cross-section normal to the drive axis, m^2.
    pub fn cross_section(&self) -> f64 {
        self.cavity_layout().cross_section(self.axis())
    }

    /// The volume of all the grains, m^3.
    pub fn grains_volume(&self) -> f64 {
        self.scene.grains_volume(self.scene.particles.count)
    }

    /// A mesh cavity's drive-axis view (None: a box).
    pub fn mesh(&self) -> Option<&MeshCavity> {
        match self.cavities.as_slice() {
            [one] => one.mesh.as_ref(),
            _ => None,
        }
    }

    /// Cavity `k` as a run of its own: its box, its grains, its walls.
    pub fn cavity(&self, k: usize) -> RunParams {
        let c = &self.cavities[k];
        let mut scene = self.scene.clone();
        scene.name = format!("{} cavity {k}", scene.name);
        scene.container.size = c.size;
        scene.container.cavities.clear();
        scene.particles.count = c.count;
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
            cavities: vec![CavityLayout {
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
    use std::collections::BTreeMap;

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

    fn params(meta: &BTreeMap<String, String>) -> Result<RunParams> {
        RunMetadata::from_map(meta)
            .map_err(|e| Error::Scene(e.to_string()))
            .and_then(|m| RunParams::from_metadata(&m))
    }

    fn seed_meta() -> BTreeMap<String, String> {
        let mut meta = BTreeMap::new();
        meta.insert("scene".to_string(), SEED.to_string());
        meta.insert("dt".to_string(), "1e-7".to_string());
        meta.insert("steps_per_period".to_string(), format!("{}", 0.2 / 1e-7));
        meta
    }

    #[test]
    fn seed_values_match_physics_md() {
        let p = params(&seed_meta()).unwrap();
        // docs/physics.md 1: M = 0.13252 kg
        let m = p.scene.total_mass();
        assert!((m - 0.13252).abs() < 5e-6, "{m}");
        let w = 2.0 * std::f64::consts::PI * 5.0;
        assert!((p.scene.e_max() - 4.0 * 0.13252 * 0.0128f64.powi(2) * w * w).abs() < 1e-6);
        assert_eq!(p.length(), 0.05);
        assert!((p.cross_section() - 0.0025).abs() < 1e-15);
        // a log written before walls and cavities were logged: the box's faces, one cavity
        assert_eq!(p.walls.len(), 6);
        assert_eq!(p.cavities.len(), 1);
        assert_eq!(p.cavities[0].count, 507);
    }

    #[test]
    fn missing_or_bad_values_are_named() {
        let mut meta = seed_meta();
        meta.insert(
            "scene".into(),
            SEED.replace("frequency = 5.0", "frequency = \"fast\""),
        );
        let err = params(&meta).unwrap_err().to_string();
        assert!(err.contains("drive.frequency"), "{err}");
        meta.insert("scene".into(), SEED.replace("axis = \"x\"", "axis = \"w\""));
        let err = params(&meta).unwrap_err().to_string();
        assert!(err.contains("drive.axis"), "{err}");
        meta.insert("scene".into(), "not toml [".into());
        let err = params(&meta).unwrap_err().to_string();
        assert!(err.contains("not valid TOML"), "{err}");
        meta.remove("scene");
        let err = params(&meta).unwrap_err().to_string();
        assert!(err.contains("no 'scene'"), "{err}");
    }

    #[test]
    fn boundaries_round_like_the_engine() {
        let mut meta = seed_meta();
        let r = params(&meta).unwrap();
        assert_eq!(r.boundary(0), 0);
        assert_eq!(r.boundary(25), 50_000_000);
        meta.insert("steps_per_period".to_string(), "1000.4".to_string());
        let r = params(&meta).unwrap();
        assert_eq!(
            [r.boundary(1), r.boundary(2), r.boundary(3)],
            [1000, 2001, 3001]
        );
        meta.remove("dt");
        assert!(params(&meta).unwrap_err().to_string().contains("'dt'"));
    }
}

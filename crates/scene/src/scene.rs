//! Scene files: TOML text <-> typed scene, with every default the thesis's seed scene.

use serde::{Deserialize, Serialize};

use crate::distribution::largest_remainder;
use crate::error::SceneError;
use crate::geometry::{load_one, Geometry};
use crate::limits::{
    positive, within, DENSITY_RANGE, MAX_DESCRIPTION, MAX_FRICTION, MAX_SIZE_IN_RADII,
    RADIUS_RANGE, YOUNGS_RANGE,
};
pub use crate::material::{Contact, ContactModel, Material};
pub use crate::particles::{Particles, Start};
use crate::species::{PairSetting, Species};
use crate::structure::{Mode, Structure, StructureDrive};
use crate::surface::Side;

/// A complete scene. Every field has a default; the defaults are the seed scene (thesis table 3.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scene {
    /// Free text that names the run (default log file name).
    pub name: String,
    /// What the scene is for, in the user's words: kept in every log of it (`gdamp info`
    /// shows the logged scene), left out of the resolved text when empty.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// RNG seed for insertion: same seed, same run.
    pub seed: u64,
    pub container: Container,
    pub drive: Drive,
    /// The host structure's modes (`drive.kind = "structure"` only; absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub structure: Option<Structure>,
    pub particles: Particles,
    pub material: Material,
    pub contact: Contact,
    pub time: Time,
    pub output: Output,
    pub limits: Limits,
    /// Several kinds of grain in the cavity (crate::species); empty: one, `particles` and
    /// `material`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub species: Vec<Species>,
    /// Restitution and friction of pairs of species (and a species with "wall"); the
    /// resolved scene lists every pair.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub pairs: Vec<PairSetting>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Container {
    /// Inner size of the rectangular box, m. With `cavities`, their overall extent (set from
    /// them when the scene is read).
    pub size: [f64; 3],
    /// Boxes side by side along the drive axis, in order, moving as one rigid container
    /// (thesis 4.1); empty: one box of `size`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub cavities: Vec<Cavity>,
    /// Thickness of the walls between neighbouring cavities, m (0: one shared wall).
    pub wall_thickness: f64,
    /// How `particles.count` is shared among the cavities.
    pub split: Split,
    /// An STL file (ASCII or binary) whose closed surface bounds the cavity, instead of the
    /// box: `size` becomes its bounding box. A relative path is relative to the scene file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// Metres per unit of `mesh` (0.001 for a mesh drawn in mm).
    #[serde(skip_serializing_if = "is_one")]
    pub scale: f64,
    /// Where the mesh's origin goes in the container frame, m (after scaling).
    #[serde(skip_serializing_if = "is_origin")]
    pub offset: [f64; 3],
    /// Meshes inside the cavity (the box's or the mesh's): a closed one is an obstacle the
    /// grains stay out of, an open one a sheet they meet from either side.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<MeshPart>,
    /// The meshes' triangles, read by whoever loaded the scene (`Scene::load_meshes`).
    #[serde(skip)]
    pub geometry: Option<std::sync::Arc<Geometry>>,
}

/// One mesh of `container.obstacles`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshPart {
    pub mesh: String,
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub scale: f64,
    #[serde(default, skip_serializing_if = "is_origin")]
    pub offset: [f64; 3],
}

fn one() -> f64 {
    1.0
}

fn is_one(x: &f64) -> bool {
    *x == 1.0
}

fn is_origin(x: &[f64; 3]) -> bool {
    *x == [0.0; 3]
}

/// One cavity of a multicomponent damper.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cavity {
    /// Inner size, m.
    pub size: [f64; 3],
    /// Grains in it (with `split = "count"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// In proportion to each cavity's length along the drive axis (thesis: M2/M1 = L2/L1).
    Length,
    /// As each cavity's `count` says; `particles.count` is their sum.
    Count,
}

/// Where one cavity lies in the container frame and which grains are in it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CavityLayout {
    pub index: usize,
    /// Its centre in the container frame, m.
    pub centre: [f64; 3],
    pub size: [f64; 3],
    /// Its grains are `first .. first + count`.
    pub first: usize,
    pub count: usize,
    /// For a cavity with meshes, how the quasi-particle model sees it (`size` is its bounding box).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<crate::mesh_cavity::MeshCavity>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    pub fn name(self) -> &'static str {
        ["x", "y", "z"][self.index()]
    }
}

impl CavityLayout {
    /// Its length along drive axis `axis`, m: a mesh cavity's free length through its centroid.
    pub fn length(&self, axis: usize) -> f64 {
        match &self.mesh {
            Some(m) => m.free_length,
            None => self.size[axis],
        }
    }

    /// Its cross-section normal to drive axis `axis`, m^2: a mesh cavity's free volume spread
    /// over its free length.
    pub fn cross_section(&self, axis: usize) -> f64 {
        if let Some(m) = &self.mesh {
            return m.volume / m.free_length;
        }
        let s = self.size;
        s[(axis + 1) % 3] * s[(axis + 2) % 3]
    }
}

/// How the container moves along `axis`: prescribed, x(t) = amplitude * sin(2 pi frequency t)
/// (`kind = "sine"`, the default), or as a rigid body of mass `mass` on a linear spring of
/// natural frequency `frequency` (`kind = "spring"`: k = mass (2 pi frequency)^2, the container
/// alone), viscous damping `damping_ratio` (c = 2 damping_ratio mass 2 pi frequency), released at
/// rest from x = amplitude, optionally forced by force sin(2 pi forcing_frequency t).
/// The spring keys are left out of a sine scene's text, so its resolved scene is as before.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Drive {
    #[serde(skip_serializing_if = "DriveKind::is_sine")]
    pub kind: DriveKind,
    pub axis: Axis,
    pub amplitude: f64,
    pub frequency: f64,
    /// Container mass besides the grains, kg (spring only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Viscous damping as a fraction of critical (spring only; absent: 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
    /// Amplitude of a harmonic force on the container, N (spring only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force: Option<f64>,
    /// Its frequency, Hz (needed with `force`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub forcing_frequency: Option<f64>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DriveKind {
    /// Prescribed motion x(t) = A sin(w t): the thesis's shaker.
    #[default]
    Sine,
    /// A container of its own mass on a spring, moved by the grains (free decay, forced response).
    Spring,
    /// A container on a host structure of several modes (`[structure]`, docs/physics.md 10).
    Structure,
}

impl DriveKind {
    pub fn is_sine(&self) -> bool {
        *self == DriveKind::Sine
    }
}

/// The spring drive's constants, resolved from `[drive]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpringDrive {
    /// Container mass, kg.
    pub mass: f64,
    /// Stiffness, N/m.
    pub stiffness: f64,
    /// Viscous coefficient, N s/m.
    pub damping: f64,
    /// Forcing amplitude (N) and angular frequency (rad/s); 0 N without forcing.
    pub force: f64,
    pub forcing_omega: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Time {
    /// Time step, s. Exclusive with `dt_fraction`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Time step as a fraction of the Hertz contact time at the reference speed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt_fraction: Option<f64>,
    /// Drive periods to simulate.
    pub periods: u32,
    pub gravity: [f64; 3],
}

/// Recording rates (used by observers; the engine only schedules the calls).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Output {
    /// Wall samples per drive period.
    pub wall_per_period: u32,
    /// Particle frames per drive period.
    pub frames_per_period: u32,
    /// Energy samples per drive period.
    pub energy_per_period: u32,
    /// Full-state snapshots per drive period (0: none).
    pub snapshots_per_period: u32,
}

/// Failure detection bounds (docs/physics.md 8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limits {
    /// Largest overlap allowed, as a fraction of the radius, before the run stops.
    pub max_overlap: f64,
    /// Largest energy-balance error allowed, relative to the energy scale of the run.
    pub energy_tolerance: f64,
    /// Steps between health checks (energy balance, NaN, escapes).
    pub check_every: u64,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            name: "seed".into(),
            description: String::new(),
            seed: 1,
            container: Container::default(),
            drive: Drive::default(),
            structure: None,
            particles: Particles::default(),
            material: Material::default(),
            contact: Contact::default(),
            time: Time::default(),
            output: Output::default(),
            limits: Limits::default(),
            species: Vec::new(),
            pairs: Vec::new(),
        }
    }
}

impl Default for Container {
    fn default() -> Self {
        Container {
            size: [0.05, 0.05, 0.05],
            cavities: Vec::new(),
            wall_thickness: 0.0,
            split: Split::Length,
            mesh: None,
            scale: 1.0,
            offset: [0.0; 3],
            obstacles: Vec::new(),
            geometry: None,
        }
    }
}

impl Default for Drive {
    fn default() -> Self {
        Drive {
            kind: DriveKind::Sine,
            axis: Axis::X,
            amplitude: 0.0128,
            frequency: 5.0,
            mass: None,
            damping_ratio: None,
            force: None,
            forcing_frequency: None,
        }
    }
}

impl Default for Time {
    fn default() -> Self {
        Time {
            dt: None,
            dt_fraction: None,
            periods: 25,
            gravity: [0.0; 3],
        }
    }
}

impl Default for Output {
    fn default() -> Self {
        Output {
            wall_per_period: 2000,
            frames_per_period: 100,
            energy_per_period: 100,
            snapshots_per_period: 1,
        }
    }
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_overlap: 0.05,
            // 5x what the default step loses (4e-3, docs/converge); an unstable step passes it in 0.01 s
            energy_tolerance: 2e-2,
            check_every: 1000,
        }
    }
}

/// The coarsest time step, as a fraction of the Hertz time, the default is chosen from (when
/// neither `dt` nor `dt_fraction` is given; the engine's `timestep` refines it per scene until the
/// scene's collisions keep their rebound): `gdamp converge` finds eta within 1% here, and a
/// step this coarse is the most a contact is resolved with before overlaps are the step's fault.
/// The densest fill placed: random close packing is 0.64, and walls lower it.
pub const MAX_FILL_FRACTION: f64 = 0.58;

pub const DEFAULT_DT_FRACTION: f64 = 0.1;

/// Keys a scene may hold that the default scene leaves out.
const OPTIONAL_KEYS: &[&str] = &[
    "description",
    "particles.solid_fraction",
    "particles.radius.distribution",
    "particles.radius.min",
    "particles.radius.max",
    "particles.radius.mean",
    "particles.radius.std",
    "particles.radius.median",
    "particles.radius.sigma",
    "particles.radius.values",
    "particles.radius.weights",
    "particles.radius.by",
    "species",
    "pairs",
    "particles.start",
    "container.cavities",
    "container.mesh",
    "container.obstacles",
    "container.offset",
    "container.scale",
    "contact.reference_velocity",
    "drive.damping_ratio",
    "drive.force",
    "drive.forcing_frequency",
    "drive.kind",
    "drive.mass",
    "material.wall_restitution",
    "structure.base_amplitude",
    "structure.damping_ratios",
    "structure.frequencies",
    "structure.masses",
    "structure.mounting",
    "structure.participation",
    "time.dt",
    "time.dt_fraction",
];

impl Scene {
    /// Parses TOML text, applies `--set` overrides, validates.
    pub fn from_toml_with(text: &str, overrides: &[String]) -> Result<Scene, SceneError> {
        Scene::from_toml_in(text, overrides, &MeshDirs::default())
    }

    /// As [`Scene::from_toml_with`], with relative mesh paths made relative to where each was
    /// written: the text's to `dirs.text` (its file's directory), the overrides' to
    /// `dirs.overrides` (a study's directory; empty: the current one).
    pub fn from_toml_in(
        text: &str,
        overrides: &[String],
        dirs: &MeshDirs,
    ) -> Result<Scene, SceneError> {
        let mut table: toml::Table =
            toml::from_str(text).map_err(|e| SceneError::Syntax(e.message().to_string()))?;
        let written = mesh_paths(&mut table, &mut |p| resolve(p, &dirs.text));
        for item in overrides {
            apply_override(&mut table, item)?;
        }
        // a path an override gave, where the text had another or none
        let mut at = 0;
        mesh_paths(&mut table, &mut |p| {
            let given = written.get(at).map(String::as_str) != Some(p);
            at += 1;
            if given {
                resolve(p, &dirs.overrides)
            } else {
                p.to_string()
            }
        });
        check_keys(&table, "")?;
        // through text again so a type error comes with a span that names its key
        let resolved = toml::to_string(&table).map_err(|e| SceneError::Value(e.to_string()))?;
        let scene: Scene = toml::from_str(&resolved).map_err(|e| {
            let key = e
                .span()
                .map(|span| key_at(&resolved, span.start))
                .unwrap_or_default();
            SceneError::Value(format!("{key}: {}", e.message()))
        })?;
        let mut scene = scene;
        let count_given = table
            .get("particles")
            .and_then(|p| p.as_table())
            .is_some_and(|p| p.contains_key("count"));
        scene.resolve_radii()?;
        let counted = scene.species.iter().any(|s| s.count.is_some());
        scene.resolve_solid_fraction(count_given || counted)?;
        scene.resolve_species(count_given)?;
        let frequency_given = table
            .get("drive")
            .and_then(|d| d.as_table())
            .and_then(|d| d.get("frequency"))
            .and_then(|f| f.as_float().or_else(|| f.as_integer().map(|i| i as f64)));
        scene.resolve_structure_frequency(frequency_given)?;
        scene.checked()
    }

    /// A scene built in code (not parsed) resolved and checked as a parsed one is: cavities
    /// give the container's size (and, counted, the grains), every value its range.
    pub fn checked(mut self) -> Result<Scene, SceneError> {
        self.resolve_cavities()?;
        self.validate()?;
        Ok(self)
    }

    /// A scene as a user gives it: a file (None: the seed scene) and `--set` overrides, whose
    /// mesh paths point from `overrides_dir` (a study's directory; None: the current one);
    /// read, checked, and its meshes read from disk.
    pub fn load(
        file: Option<&std::path::Path>,
        overrides: &[String],
        overrides_dir: Option<&std::path::Path>,
    ) -> Result<Scene, SceneError> {
        let text = match file {
            Some(path) => std::fs::read_to_string(path).map_err(|e| SceneError::Read {
                path: path.display().to_string(),
                why: e.to_string(),
            })?,
            None => String::new(),
        };
        let located = |error: SceneError| match file {
            Some(path) => SceneError::InFile {
                path: path.display().to_string(),
                error: Box::new(error),
            },
            None => error,
        };
        let dirs = MeshDirs {
            text: file
                .and_then(|p| p.parent())
                .map(Into::into)
                .unwrap_or_default(),
            overrides: overrides_dir.map(Into::into).unwrap_or_default(),
        };
        let mut scene = Scene::from_toml_in(&text, overrides, &dirs).map_err(located)?;
        scene.load_mesh_files().map_err(located)?;
        Ok(scene)
    }

    /// Reads the meshes the scene names from disk (paths as the scene gives them).
    pub fn load_mesh_files(&mut self) -> Result<(), SceneError> {
        self.load_meshes(&mut |path| std::fs::read(path).map_err(|e| e.to_string()))
    }

    /// The scene a log recorded: its resolved text as the run wrote it, read as it was (not
    /// validated again: a range that tightened since must not make a finished run unreadable;
    /// not resolved again: its counts and cavities are already the run's).
    pub fn from_logged(text: &str) -> Result<Scene, SceneError> {
        let table: toml::Table =
            toml::from_str(text).map_err(|e| SceneError::Syntax(e.message().to_string()))?;
        check_keys(&table, "")?;
        toml::from_str(text).map_err(|e| {
            let key = e
                .span()
                .map(|span| key_at(text, span.start))
                .unwrap_or_default();
            SceneError::Value(format!("{key}: {}", e.message()))
        })
    }

    /// `particles.solid_fraction` becomes `particles.count`: the grains whose volume is that
    /// fraction of the container's (its cavities', for several).
    fn resolve_solid_fraction(&mut self, count_given: bool) -> Result<(), SceneError> {
        let Some(phi) = self.particles.solid_fraction.take() else {
            return Ok(());
        };
        let bad = |why: String| SceneError::Invalid {
            key: "particles.solid_fraction".into(),
            why,
        };
        if count_given {
            return Err(bad(
                "give either particles.count or particles.solid_fraction, not both".into(),
            ));
        }
        if !(phi > 0.0 && phi <= MAX_FILL_FRACTION) {
            return Err(bad(format!(
                "{phi} is outside (0, {}]: random close packing is 0.64 and walls lower it",
                MAX_FILL_FRACTION
            )));
        }
        if self.container.mesh.is_some() || self.container.split == Split::Count {
            return Err(bad(
                "a mesh cavity's or counted cavities' grains are given by particles.count (or each cavity's count)".into(),
            ));
        }
        positive("particles.radius", self.particles.radius)?;
        let volume = self.cavities_volume();
        let r = self.particles.radius;
        let count = (phi * volume / self.grain_volume()).round();
        if !(count >= 1.0 && count <= (u32::MAX / 2) as f64) {
            return Err(bad(format!(
                "{phi} of the container's {volume:e} m^3 is {count:e} grains of radius {r} m; give a fill of at least one grain"
            )));
        }
        self.particles.count = count as usize;
        Ok(())
    }

    /// With cavities: the container's size becomes their overall extent, and with
    /// `split = "count"` the particle count their sum.
    fn resolve_cavities(&mut self) -> Result<(), SceneError> {
        let c = &self.container;
        if c.cavities.is_empty() {
            return Ok(());
        }
        let bad = |key: &str, why: String| SceneError::Invalid {
            key: key.to_string(),
            why,
        };
        if !(c.wall_thickness.is_finite() && c.wall_thickness >= 0.0) {
            return Err(bad(
                "container.wall_thickness",
                format!("{} is not a thickness >= 0 in m", c.wall_thickness),
            ));
        }
        for (k, cavity) in c.cavities.iter().enumerate() {
            let key = format!("container.cavities[{k}]");
            for (i, s) in cavity.size.iter().enumerate() {
                if !(s.is_finite() && *s > 2.0 * self.particles.radius) {
                    return Err(bad(
                        &format!("{key}.size"),
                        format!(
                            "component {i} is {s} m; it must be a length beyond a particle diameter ({} m)",
                            2.0 * self.particles.radius
                        ),
                    ));
                }
            }
            match (self.container.split, cavity.count) {
                (Split::Length, Some(_)) => {
                    return Err(bad(
                        &format!("{key}.count"),
                        "counts per cavity need split = \"count\" (split = \"length\" shares particles.count by length)".into(),
                    ))
                }
                (Split::Count, None) => {
                    return Err(bad(
                        &format!("{key}.count"),
                        "split = \"count\" needs a count in every cavity".into(),
                    ))
                }
                (Split::Count, Some(0)) => {
                    return Err(bad(
                        &format!("{key}.count"),
                        "a cavity needs at least one grain; remove the cavity instead".into(),
                    ))
                }
                _ => {}
            }
        }
        if self.container.split == Split::Count {
            self.particles.count = c.cavities.iter().filter_map(|c| c.count).sum();
        } else if self.particles.count < c.cavities.len() {
            return Err(bad(
                "particles.count",
                format!(
                    "{} grains cannot fill {} cavities",
                    self.particles.count,
                    c.cavities.len()
                ),
            ));
        }
        let axis = self.drive.axis.index();
        let mut size = [0.0_f64; 3];
        for cavity in &self.container.cavities {
            for (s, c) in size.iter_mut().zip(cavity.size) {
                *s = s.max(c);
            }
        }
        size[axis] = self.cavities_length();
        self.container.size = size;
        if let Some(empty) = self.cavity_layout().iter().find(|c| c.count == 0) {
            return Err(bad(
                "particles.count",
                format!(
                    "{} grains shared by length leave cavity {} without one; add grains or give counts (split = \"count\")",
                    self.particles.count, empty.index
                ),
            ));
        }
        Ok(())
    }

    /// The cavities' extent along the drive axis, with the walls between them, m.
    fn cavities_length(&self) -> f64 {
        let c = &self.container;
        let axis = self.drive.axis.index();
        c.cavities.iter().map(|c| c.size[axis]).sum::<f64>()
            + c.wall_thickness * (c.cavities.len() - 1) as f64
    }

    /// The cavities in the container frame and their grains: one, the whole box, without
    /// `container.cavities`; else side by side along the drive axis, centred on the origin, the
    /// grains shared by length (largest remainders, ties to the first) or by count.
    pub fn cavity_layout(&self) -> Vec<CavityLayout> {
        let c = &self.container;
        if c.cavities.is_empty() {
            let mut centre = [0.0; 3];
            let mesh = c.geometry.as_ref().map(|g| {
                if let Some(cavity) = &g.cavity {
                    let (lo, hi) = cavity.surface.bounds();
                    let mid = (lo + hi) * 0.5;
                    centre = [mid[0], mid[1], mid[2]];
                }
                g.mesh_cavity(self.drive.axis.index(), c.size)
            });
            return vec![CavityLayout {
                index: 0,
                centre,
                size: c.size,
                first: 0,
                count: self.particles.count,
                mesh,
            }];
        }
        let axis = self.drive.axis.index();
        let n = self.particles.count;
        let counts: Vec<usize> = match c.split {
            Split::Count => c.cavities.iter().map(|c| c.count.unwrap_or(0)).collect(),
            Split::Length => {
                let lengths: Vec<f64> = c.cavities.iter().map(|c| c.size[axis]).collect();
                largest_remainder(n, &lengths)
            }
        };
        let mut start = -0.5 * self.cavities_length();
        let mut first = 0;
        c.cavities
            .iter()
            .zip(counts)
            .enumerate()
            .map(|(index, (cavity, count))| {
                let mut centre = [0.0; 3];
                centre[axis] = start + 0.5 * cavity.size[axis];
                start += cavity.size[axis] + c.wall_thickness;
                let layout = CavityLayout {
                    index,
                    centre,
                    size: cavity.size,
                    first,
                    count,
                    mesh: None,
                };
                first += count;
                layout
            })
            .collect()
    }

    pub fn from_toml(text: &str) -> Result<Scene, SceneError> {
        Scene::from_toml_with(text, &[])
    }

    /// The seed scene with overrides applied.
    pub fn seed_with(overrides: &[String]) -> Result<Scene, SceneError> {
        Scene::from_toml_with("", overrides)
    }

    /// Full resolved TOML text (every value spelled out).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scene always serialises")
    }

    /// Drive angular frequency, rad/s.
    pub fn omega(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.drive.frequency
    }

    pub fn period(&self) -> f64 {
        1.0 / self.drive.frequency
    }

    /// Gravity's magnitude, m/s^2 (0 in zero g).
    pub fn gravity(&self) -> f64 {
        let [x, y, z] = self.time.gravity;
        (x * x + y * y + z * z).sqrt()
    }

    /// Gamma = A w^2 / g at drive amplitude `amplitude`: how much harder the drive throws the
    /// grains than gravity pulls them (infinite in zero g).
    pub fn gamma(&self, amplitude: f64) -> f64 {
        amplitude * self.omega() * self.omega() / self.gravity()
    }

    /// Largest relative wall speed, 2 A w: the natural reference speed of a driven box.
    pub fn top_wall_speed(&self) -> f64 {
        2.0 * self.drive.amplitude * self.omega()
    }

    /// Speed (m/s) at which the scene's restitution holds exactly.
    pub fn reference_velocity(&self) -> f64 {
        self.contact
            .reference_velocity
            .unwrap_or_else(|| self.top_wall_speed())
    }

    /// A grain's mass, kg (where grains differ, their mean).
    pub fn particle_mass(&self) -> f64 {
        if let Some(g) = self.grains() {
            return g.total_mass() / g.radii.len().max(1) as f64;
        }
        let r = self.particles.radius;
        self.particles.density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r
    }

    /// The volume of `count` of the scene's grains, m^3.
    pub fn grains_volume(&self, count: usize) -> f64 {
        if self.grains_differ() {
            return count as f64 * self.grain_volume();
        }
        let r = self.particles.radius;
        count as f64 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r
    }

    /// One grain's volume, m^3.
    pub fn grain_volume(&self) -> f64 {
        if self.grains_differ() {
            return self.mean_grain_volume();
        }
        let r = self.particles.radius;
        4.0 / 3.0 * std::f64::consts::PI * r * r * r
    }

    /// The volume the grains fill: the cavities' (a mesh cavity's free volume, once its mesh
    /// is loaded), m^3.
    pub fn cavities_volume(&self) -> f64 {
        self.cavity_layout()
            .iter()
            .map(|c| {
                c.mesh
                    .as_ref()
                    .map_or(c.size.iter().product(), |m| m.volume)
            })
            .sum()
    }

    /// Total particle mass M.
    pub fn total_mass(&self) -> f64 {
        if let Some(g) = self.grains() {
            return g.total_mass();
        }
        self.particle_mass() * self.particles.count as f64
    }

    /// The spring drive's constants, or None for the prescribed sine.
    pub fn spring(&self) -> Option<SpringDrive> {
        let d = &self.drive;
        if d.kind != DriveKind::Spring {
            return None;
        }
        let mass = d.mass.unwrap_or(0.0);
        let w = self.omega();
        Some(SpringDrive {
            mass,
            stiffness: mass * w * w,
            damping: 2.0 * d.damping_ratio.unwrap_or(0.0) * mass * w,
            force: d.force.unwrap_or(0.0),
            forcing_omega: 2.0 * std::f64::consts::PI * d.forcing_frequency.unwrap_or(0.0),
        })
    }

    /// The structure carrying the container: its modes and excitation (a spring is one mode with
    /// the container at its antinode); None for the prescribed sine.
    pub fn structure(&self) -> Option<StructureDrive> {
        let d = &self.drive;
        let modes = match (d.kind, &self.structure) {
            (DriveKind::Sine, _) => return None,
            (DriveKind::Structure, Some(s)) => s.modes(),
            _ => {
                let spring = self.spring()?;
                vec![Mode {
                    mass: spring.mass,
                    stiffness: spring.stiffness,
                    damping: spring.damping,
                    mounting: 1.0,
                    participation: 0.0,
                }]
            }
        };
        Some(StructureDrive {
            modes,
            force: d.force.unwrap_or(0.0),
            forcing_omega: 2.0 * std::f64::consts::PI * d.forcing_frequency.unwrap_or(0.0),
            base_amplitude: self
                .structure
                .as_ref()
                .and_then(|s| s.base_amplitude)
                .unwrap_or(0.0),
        })
    }

    /// A structure's periods are its first mode's: `drive.frequency` is set from
    /// `structure.frequencies[0]` (the scene may give it only as that value).
    fn resolve_structure_frequency(&mut self, given: Option<f64>) -> Result<(), SceneError> {
        if self.drive.kind != DriveKind::Structure {
            return Ok(());
        }
        let Some(first) = self
            .structure
            .as_ref()
            .and_then(|s| s.frequencies.first().copied())
        else {
            return Ok(());
        };
        if given.is_some_and(|f| f != first) {
            return Err(SceneError::Invalid {
                key: "drive.frequency".into(),
                why: format!(
                    "a structure counts its periods at its first mode's frequency, structure.frequencies[0] = {first} Hz; leave drive.frequency out (the forcing's is drive.forcing_frequency)"
                ),
            });
        }
        self.drive.frequency = first;
        Ok(())
    }

    /// The container's origin at t = 0: at rest at the origin for the sine (x(0) = 0), released
    /// from `drive.amplitude` for the spring and the structure.
    pub fn initial_centre(&self) -> [f64; 3] {
        let mut c = [0.0; 3];
        if matches!(self.drive.kind, DriveKind::Spring | DriveKind::Structure) {
            c[self.drive.axis.index()] = self.drive.amplitude;
        }
        c
    }

    /// E_max = 4 M A^2 w^2 per period (docs/physics.md 5).
    pub fn e_max(&self) -> f64 {
        let a = self.drive.amplitude;
        let w = self.omega();
        4.0 * self.total_mass() * a * a * w * w
    }

    fn validate(&self) -> Result<(), SceneError> {
        let bad = |key: &str, why: String| {
            Err(SceneError::Invalid {
                key: key.to_string(),
                why,
            })
        };
        if self.description.chars().count() > MAX_DESCRIPTION {
            return bad(
                "description",
                format!(
                    "is {} characters; keep it to {MAX_DESCRIPTION} (it is stored in every log of the scene: put a longer text in a file beside it)",
                    self.description.chars().count()
                ),
            );
        }
        for (i, s) in self.container.size.iter().enumerate() {
            if !(s.is_finite() && *s > 0.0) {
                return bad(
                    "container.size",
                    format!("component {i} is {s}; sizes are positive lengths in m"),
                );
            }
            if *s <= 2.0 * self.particles.radius {
                return bad(
                    "container.size",
                    format!(
                        "component {i} ({s} m) must exceed a particle diameter ({} m)",
                        2.0 * self.particles.radius
                    ),
                );
            }
        }
        if self.container.mesh.is_some()
            && !(self.container.scale.is_finite() && self.container.scale > 0.0)
        {
            return bad(
                "container.scale",
                format!(
                    "{} is not a positive number of m per mesh unit (0.001 for mm)",
                    self.container.scale
                ),
            );
        }
        if self.container.mesh.is_none() {
            let unused = if self.container.scale != 1.0 {
                Some("container.scale")
            } else if self.container.offset != [0.0; 3] {
                Some("container.offset")
            } else {
                None
            };
            if let Some(key) = unused {
                return bad(
                    key,
                    "places container.mesh, and the scene has none; give the mesh or leave the key out".into(),
                );
            }
        } else if self.container.offset.iter().any(|x| !x.is_finite()) {
            return bad(
                "container.offset",
                "components must be finite numbers in m".into(),
            );
        }
        if self.has_meshes() && !self.container.cavities.is_empty() {
            return bad(
                "container.mesh",
                "meshes go in a one-cavity container; give either container.cavities or meshes"
                    .into(),
            );
        }
        positive("drive.frequency", self.drive.frequency)?;
        self.validate_drive()?;
        if !(self.drive.amplitude.is_finite() && self.drive.amplitude >= 0.0) {
            return bad(
                "drive.amplitude",
                format!("{} is not a length >= 0 in m", self.drive.amplitude),
            );
        }
        if self.particles.count == 0 {
            return bad(
                "particles.count",
                "a damper needs at least one particle".into(),
            );
        }
        if self.particles.count > u32::MAX as usize / 2 {
            return bad(
                "particles.count",
                format!("{} is more than this engine indexes", self.particles.count),
            );
        }
        positive("particles.radius", self.particles.radius)?;
        within("particles.radius", self.particles.radius, RADIUS_RANGE, "m",
            "grains below 10 um are cohesive powders (van der Waals forces outweigh their weight and \
             inertia), which gdamp's dry contact laws do not model; a radius above a metre is a boulder, not a grain")?;
        for (i, s) in self.container.size.iter().enumerate() {
            if *s > MAX_SIZE_IN_RADII * self.particles.radius {
                return bad(
                    "container.size",
                    format!(
                        "component {i} ({s} m) is more than {MAX_SIZE_IN_RADII:e} grain radii: positions that far apart \
                         keep too few digits to resolve a contact; shrink the container or enlarge particles.radius"
                    ),
                );
            }
        }
        positive("particles.density", self.particles.density)?;
        within(
            "particles.density",
            self.particles.density,
            DENSITY_RANGE,
            "kg/m^3",
            "solids lie between the lightest foams (about 10 kg/m^3) and osmium (22 590 kg/m^3)",
        )?;
        positive("material.youngs_modulus", self.material.youngs_modulus)?;
        within(
            "material.youngs_modulus",
            self.material.youngs_modulus,
            YOUNGS_RANGE,
            "Pa",
            "solids lie between soft gels (about 1 kPa) and diamond (1.2 TPa)",
        )?;
        let nu = self.material.poisson_ratio;
        if !(nu > -1.0 && nu < 0.5) {
            return bad(
                "material.poisson_ratio",
                format!("{nu} is outside (-1, 0.5)"),
            );
        }
        let restitutions = [
            ("material.restitution", Some(self.material.restitution)),
            ("material.wall_restitution", self.material.wall_restitution),
        ];
        for (key, e) in restitutions {
            let Some(e) = e else { continue };
            if !(e > 0.0 && e <= 1.0) {
                return bad(key, format!("{e} is outside (0, 1]"));
            }
            if self.contact.model == ContactModel::Viscoelastic && e < 0.05 {
                return bad(
                    key,
                    format!("{e} is below 0.05, where the viscoelastic inversion is not defined; use contact.model = \"hertz\""),
                );
            }
        }
        let mu = self.material.friction;
        if !(mu.is_finite() && mu >= 0.0) {
            return bad(
                "material.friction",
                format!("{mu} is not a coefficient >= 0"),
            );
        }
        if mu > MAX_FRICTION {
            return bad(
                "material.friction",
                format!("{mu:e} is above {MAX_FRICTION}: no impact a damper sees slides at that friction, \
                    so {MAX_FRICTION} already means no sliding; measured coefficients lie below 2"),
            );
        }
        if let Some(v) = self.contact.reference_velocity {
            positive("contact.reference_velocity", v)?;
        } else if self.contact.model == ContactModel::Viscoelastic && self.top_wall_speed() <= 0.0 {
            return bad(
                "contact.reference_velocity",
                "the box does not move (amplitude 0), so give the speed at which restitution holds"
                    .into(),
            );
        }
        if !(self.contact.skin.is_finite() && self.contact.skin > 0.0 && self.contact.skin <= 2.0) {
            return bad(
                "contact.skin",
                format!(
                    "{} is outside (0, 2] (a fraction of the radius)",
                    self.contact.skin
                ),
            );
        }
        match (self.time.dt, self.time.dt_fraction) {
            (Some(_), Some(_)) => {
                return bad(
                    "time.dt",
                    "give either time.dt or time.dt_fraction, not both".into(),
                );
            }
            (Some(dt), None) => positive("time.dt", dt)?,
            (None, Some(f)) => {
                positive("time.dt_fraction", f)?;
                if f > 0.5 {
                    return bad(
                        "time.dt_fraction",
                        format!("{f} of a contact time cannot resolve a contact; use <= {DEFAULT_DT_FRACTION}"),
                    );
                }
            }
            (None, None) => {}
        }
        for g in self.time.gravity {
            if !g.is_finite() {
                return bad(
                    "time.gravity",
                    "components must be finite numbers in m/s^2".into(),
                );
            }
        }
        positive("limits.max_overlap", self.limits.max_overlap)?;
        positive("limits.energy_tolerance", self.limits.energy_tolerance)?;
        if self.particles.start == Start::Settled {
            if self.time.gravity.iter().all(|g| *g == 0.0) {
                return bad(
                    "particles.start",
                    "a settled start needs gravity to settle in; give time.gravity (e.g. [0.0, 0.0, -9.81])".into(),
                );
            }
            if self.drive.kind != DriveKind::Sine {
                return bad(
                    "particles.start",
                    "a settled start is for the prescribed drive; a container on a spring or a structure starts as released".into(),
                );
            }
        }
        if self.limits.check_every == 0 {
            return bad("limits.check_every", "must be at least 1 step".into());
        }
        self.validate_grains()
    }
}

impl Scene {
    /// The spring keys: required, allowed and in range by `drive.kind`.
    fn validate_drive(&self) -> Result<(), SceneError> {
        let d = &self.drive;
        let bad = |key: &str, why: String| {
            Err(SceneError::Invalid {
                key: key.to_string(),
                why,
            })
        };
        let spring_keys = [
            ("drive.mass", d.mass),
            ("drive.damping_ratio", d.damping_ratio),
            ("drive.force", d.force),
            ("drive.forcing_frequency", d.forcing_frequency),
        ];
        if d.kind != DriveKind::Structure && self.structure.is_some() {
            return bad(
                "structure",
                "describes a host structure; set drive.kind = \"structure\" to mount the container on it".into(),
            );
        }
        match d.kind {
            DriveKind::Sine => {
                if let Some((key, _)) = spring_keys.iter().find(|(_, v)| v.is_some()) {
                    return bad(
                        key,
                        "belongs to a spring drive; set drive.kind = \"spring\" (the sine drive is prescribed)".into(),
                    );
                }
            }
            DriveKind::Structure => {
                for key in ["drive.mass", "drive.damping_ratio"] {
                    let given = if key == "drive.mass" {
                        d.mass
                    } else {
                        d.damping_ratio
                    };
                    if given.is_some() {
                        return bad(
                            key,
                            "belongs to a spring drive; a structure's modes are structure.masses, structure.frequencies, structure.damping_ratios".into(),
                        );
                    }
                }
                let Some(structure) = &self.structure else {
                    return bad(
                        "structure",
                        "drive.kind = \"structure\" needs a [structure] section: masses, frequencies, mounting (one entry per mode)".into(),
                    );
                };
                self.validate_forcing()?;
                structure.validate(d.forcing_frequency.is_some())?;
                if d.frequency != structure.frequencies[0] {
                    return bad(
                        "drive.frequency",
                        format!(
                            "is {} Hz but a structure counts its periods at structure.frequencies[0] = {} Hz",
                            d.frequency, structure.frequencies[0]
                        ),
                    );
                }
                if structure.mounting[0] == 0.0 && d.amplitude != 0.0 {
                    return bad(
                        "drive.amplitude",
                        "releases the structure in its first mode, but the container sits at that mode's node (structure.mounting[0] = 0): give 0".into(),
                    );
                }
                if structure.base_amplitude.is_none() && d.force.is_none() && d.amplitude == 0.0 {
                    return bad(
                        "drive.amplitude",
                        "the structure starts at rest with nothing to move it: give a release amplitude, drive.force or structure.base_amplitude".into(),
                    );
                }
            }
            DriveKind::Spring => {
                match d.mass {
                    None => {
                        return bad(
                            "drive.mass",
                            "a spring drive needs the container's mass in kg (besides the grains)"
                                .into(),
                        )
                    }
                    Some(m) => positive("drive.mass", m)?,
                }
                if let Some(z) = d.damping_ratio {
                    if !(z.is_finite() && z >= 0.0) {
                        return bad(
                            "drive.damping_ratio",
                            format!("{z} is not a damping ratio >= 0 (a fraction of critical)"),
                        );
                    }
                }
                self.validate_forcing()?;
            }
        }
        Ok(())
    }

    /// `drive.force` and `drive.forcing_frequency` (a spring's or a structure's): a force needs
    /// its frequency.
    fn validate_forcing(&self) -> Result<(), SceneError> {
        let d = &self.drive;
        let bad = |key: &str, why: &str| {
            Err(SceneError::Invalid {
                key: key.to_string(),
                why: why.to_string(),
            })
        };
        let base = self
            .structure
            .as_ref()
            .is_some_and(|s| s.base_amplitude.is_some());
        match (d.force, d.forcing_frequency) {
            (Some(f), Some(w)) => {
                if !f.is_finite() {
                    return bad("drive.force", &format!("{f} is not a force in N"));
                }
                positive("drive.forcing_frequency", w)
            }
            (Some(_), None) => bad(
                "drive.forcing_frequency",
                "drive.force needs the frequency it acts at, in Hz",
            ),
            (None, Some(w)) if base => positive("drive.forcing_frequency", w),
            (None, Some(_)) => bad(
                "drive.force",
                "drive.forcing_frequency is given without a force amplitude in N",
            ),
            (None, None) => Ok(()),
        }
    }
}

/// Applies one `KEY=VALUE` override to the scene table; VALUE is TOML (bare words become strings).
/// Where a scene's relative mesh paths point from (empty: the current directory).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshDirs {
    pub text: std::path::PathBuf,
    pub overrides: std::path::PathBuf,
}

/// `path` joined to `base` when relative.
fn resolve(path: &str, base: &std::path::Path) -> String {
    if std::path::Path::new(path).is_relative() && !base.as_os_str().is_empty() {
        base.join(path).to_string_lossy().into_owned()
    } else {
        path.to_string()
    }
}

/// Rewrites every mesh path of a scene table (`container.mesh`, then each
/// `container.obstacles[i].mesh`, in order) with `map`; the paths as they are now.
fn mesh_paths(table: &mut toml::Table, map: &mut dyn FnMut(&str) -> String) -> Vec<String> {
    let mut seen = Vec::new();
    let Some(container) = table.get_mut("container").and_then(|c| c.as_table_mut()) else {
        return seen;
    };
    let mut visit = |v: &mut toml::Value| {
        if let Some(p) = v.as_str() {
            let now = map(p);
            seen.push(now.clone());
            *v = toml::Value::String(now);
        }
    };
    if let Some(m) = container.get_mut("mesh") {
        visit(m);
    }
    if let Some(list) = container
        .get_mut("obstacles")
        .and_then(|o| o.as_array_mut())
    {
        for o in list {
            if let Some(m) = o.as_table_mut().and_then(|t| t.get_mut("mesh")) {
                visit(m);
            }
        }
    }
    seen
}

fn apply_override(table: &mut toml::Table, item: &str) -> Result<(), SceneError> {
    let (key, raw) = item.split_once('=').ok_or_else(|| {
        SceneError::Override(format!(
            "'{item}' is not KEY=VALUE (e.g. drive.amplitude=0.02)"
        ))
    })?;
    let key = key.trim();
    let raw = raw.trim();
    check_key(key)?;
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").expect("parsed table holds v"),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().expect("split yields one part");
    let mut node = table;
    for part in parts {
        node = match indexed(part) {
            Some((name, k)) => element(node, name, k, key)?,
            None => node
                .entry(part.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .ok_or_else(|| {
                    SceneError::Override(format!("'{part}' in '{key}' is a value, not a table"))
                })?,
        };
    }
    node.insert(last.to_string(), value);
    Ok(())
}

/// `name[K]` as (name, K): one element of an array of tables (`species[1]`, `pairs[0]`,
/// `container.cavities[2]`), counted from 0 in the order the scene gives them.
fn indexed(part: &str) -> Option<(&str, usize)> {
    let (name, rest) = part.split_once('[')?;
    let k = rest.strip_suffix(']')?.trim().parse().ok()?;
    Some((name, k))
}

/// The table at `node[name][k]`, which the scene (or an earlier `--set`) must already hold.
fn element<'a>(
    node: &'a mut toml::Table,
    name: &str,
    k: usize,
    key: &str,
) -> Result<&'a mut toml::Table, SceneError> {
    let list = match node.get_mut(name) {
        Some(toml::Value::Array(list)) => list,
        Some(_) => {
            return Err(SceneError::Override(format!(
                "'{name}' in '{key}' is not a list of tables ([[{name}]]), so it has no [{k}]"
            )))
        }
        None => {
            return Err(SceneError::Override(format!(
                "'{key}' sets a field of the scene's [[{name}]] number {k} (counted from 0), but \
                 the scene has no [[{name}]]; give them in the scene file first"
            )))
        }
    };
    let n = list.len();
    match list.get_mut(k) {
        Some(toml::Value::Table(t)) => Ok(t),
        Some(_) => Err(SceneError::Override(format!(
            "'{name}[{k}]' in '{key}' is not a table"
        ))),
        None => Err(SceneError::Override(format!(
            "'{key}': the scene has {n} [[{name}]] (counted from 0: {name}[0] to {name}[{}]), \
             so there is no {name}[{k}]",
            n.saturating_sub(1)
        ))),
    }
}

/// Whether `key` is one a scene may hold (what `--set` and `--vary` accept), with `name[K].field`
/// for a field of one element of an array of tables (checked when the scene is read).
pub fn check_key(key: &str) -> Result<(), SceneError> {
    let Some(open) = key.find('[') else {
        return check_key_known(key);
    };
    let close = key[open..].find(']').map(|c| open + c);
    let field = close.and_then(|c| key[c + 1..].strip_prefix('.'));
    match (indexed(&key[..close.map_or(key.len(), |c| c + 1)]), field) {
        (Some(_), Some(field)) if !field.is_empty() => check_key_known(&key[..open]),
        _ => Err(SceneError::Override(format!(
            "'{key}' is not KEY or LIST[K].FIELD (e.g. species[1].fraction=0.3, counted from 0)"
        ))),
    }
}

/// The dotted key whose value starts at byte `at` of TOML text written by `toml::to_string`.
fn key_at(text: &str, at: usize) -> String {
    let before = &text[..at.min(text.len())];
    let line = before.rsplit('\n').next().unwrap_or("");
    let key = line.split('=').next().unwrap_or("").trim();
    let section = before
        .lines()
        .rev()
        .find_map(|l| l.trim().strip_prefix('[').and_then(|l| l.strip_suffix(']')))
        .unwrap_or("");
    if section.is_empty() {
        key.to_string()
    } else {
        format!("{section}.{key}")
    }
}

/// Every leaf of a scene table as its dotted key and value, tables walked in order.
pub fn leaves(table: &toml::Table) -> Vec<(String, &toml::Value)> {
    fn walk<'a>(t: &'a toml::Table, prefix: &str, out: &mut Vec<(String, &'a toml::Value)>) {
        for (k, v) in t {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(sub) => walk(sub, &path, out),
                v => out.push((path, v)),
            }
        }
    }
    let mut out = Vec::new();
    walk(table, "", &mut out);
    out
}

/// All dotted keys a scene may hold.
pub fn known_keys() -> Vec<String> {
    let table: toml::Table =
        toml::from_str(&Scene::default().to_toml()).expect("default scene parses");
    let mut keys: Vec<String> = leaves(&table).into_iter().map(|(k, _)| k).collect();
    keys.extend(OPTIONAL_KEYS.iter().map(|s| s.to_string()));
    keys.sort();
    keys
}

fn check_key_known(key: &str) -> Result<(), SceneError> {
    let keys = known_keys();
    if keys.iter().any(|k| k == key) {
        return Ok(());
    }
    let section = key.split('.').next().unwrap_or("");
    let near: Vec<&str> = keys
        .iter()
        .filter(|k| k.split('.').next() == Some(section))
        .map(|s| s.as_str())
        .collect();
    let hint = if near.is_empty() {
        keys.join(", ")
    } else {
        near.join(", ")
    };
    Err(SceneError::UnknownKey {
        key: key.to_string(),
        known: hint,
    })
}

/// Rejects unknown keys anywhere in the file, naming them (serde alone names only the field).
fn check_keys(table: &toml::Table, prefix: &str) -> Result<(), SceneError> {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => check_keys(sub, &path)?,
            _ => check_key_known(&path)?,
        }
    }
    Ok(())
}

impl Scene {
    /// Whether the scene names any mesh.
    pub fn has_meshes(&self) -> bool {
        self.container.mesh.is_some() || !self.container.obstacles.is_empty()
    }

    /// Loads the meshes the scene names through `read` (path -> bytes), checks them, and makes
    /// `container.size` the mesh cavity's bounding box.
    pub fn load_meshes(
        &mut self,
        read: &mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
    ) -> Result<(), SceneError> {
        self.container.geometry = None;
        if !self.has_meshes() {
            return Ok(());
        }
        let c = &self.container;
        if !c.cavities.is_empty() {
            return Err(SceneError::Invalid {
                key: if c.mesh.is_some() {
                    "container.mesh"
                } else {
                    "container.obstacles"
                }
                .into(),
                why:
                    "meshes go in a one-cavity container; give either container.cavities or meshes"
                        .into(),
            });
        }
        let mut sources = Vec::new();
        let cavity = match &c.mesh {
            Some(path) => {
                let (s, src) = load_one(
                    "container.mesh",
                    path,
                    c.scale,
                    c.offset,
                    Side::Inside,
                    read,
                )?;
                sources.push(src);
                Some(s)
            }
            None => None,
        };
        let mut obstacles = Vec::new();
        for (i, o) in c.obstacles.iter().enumerate() {
            let key = format!("container.obstacles[{i}].mesh");
            let (s, src) = load_one(&key, &o.mesh, o.scale, o.offset, Side::Outside, read)?;
            sources.push(src);
            obstacles.push(s);
        }
        if let Some(cav) = &cavity {
            let (lo, hi) = cav.surface.bounds();
            let size = hi - lo;
            self.container.size = [size[0], size[1], size[2]];
        }
        self.container.geometry = Some(std::sync::Arc::new(Geometry {
            cavity,
            obstacles,
            sources,
        }));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_paths_point_from_where_they_were_written() {
        let text = "[container]\nmesh = \"cavity.stl\"\nobstacles = [{ mesh = \"post.stl\" }, { mesh = \"/abs/rod.stl\" }]";
        let dirs = MeshDirs {
            text: "scenes".into(),
            overrides: "studies".into(),
        };
        let s = Scene::from_toml_in(text, &[], &dirs).unwrap();
        assert_eq!(s.container.mesh.as_deref(), Some("scenes/cavity.stl"));
        let o: Vec<&str> = s
            .container
            .obstacles
            .iter()
            .map(|o| o.mesh.as_str())
            .collect();
        assert_eq!(o, ["scenes/post.stl", "/abs/rod.stl"]);
        // an override's path is the overrides'; the text's others stay the text's
        let set = ["container.mesh=other.stl".to_string()];
        let s = Scene::from_toml_in(text, &set, &dirs).unwrap();
        assert_eq!(s.container.mesh.as_deref(), Some("studies/other.stl"));
        assert_eq!(s.container.obstacles[0].mesh, "scenes/post.stl");
        let set = ["container.obstacles=[{mesh=\"a.stl\"}]".to_string()];
        let s = Scene::from_toml_in("", &set, &dirs).unwrap();
        assert_eq!(s.container.obstacles[0].mesh, "studies/a.stl");
    }

    #[test]
    fn a_description_is_kept_and_an_empty_one_leaves_the_text_as_it_was() {
        let s = Scene::seed_with(&["description=\"steel in a 50 mm cube, seed drive\"".into()])
            .unwrap();
        assert_eq!(s.description, "steel in a 50 mm cube, seed drive");
        let text = s.to_toml();
        assert!(text.contains("description = \"steel in a 50 mm cube, seed drive\""));
        assert_eq!(Scene::from_toml(&text).unwrap(), s);
        assert!(!Scene::default().to_toml().contains("description"));
        let long = format!("description=\"{}\"", "x".repeat(MAX_DESCRIPTION + 1));
        let err = Scene::seed_with(&[long]).unwrap_err().to_string();
        assert!(err.contains("description") && err.contains("4000"), "{err}");
    }

    #[test]
    fn one_element_of_a_list_of_tables_is_set_by_its_index() {
        let text = "[[species]]\nname = \"a\"\nfraction = 0.7\n[[species]]\nname = \"b\"\nfraction = 0.3\nradius = 0.0025";
        let set = |items: &[&str]| {
            let items: Vec<String> = items.iter().map(|s| s.to_string()).collect();
            Scene::from_toml_with(text, &items)
        };
        let s = set(&[
            "species[0].fraction=0.4",
            "species[1].fraction=0.6",
            "species[1].radius=0.001",
        ])
        .unwrap();
        let counts: Vec<_> = s.species.iter().map(|k| k.count).collect();
        assert_eq!(counts, [Some(203), Some(304)]);
        assert_eq!(
            s.species[1].radius,
            Some(crate::distribution::RadiusText::One(0.001))
        );
        let cavities = "[container]\ncavities = [{ size = [0.05, 0.05, 0.05] }, { size = [0.05, 0.03, 0.03] }]";
        let s = Scene::from_toml_with(
            cavities,
            &["container.cavities[1].size=[0.05,0.02,0.02]".into()],
        )
        .unwrap();
        assert_eq!(s.container.cavities[1].size, [0.05, 0.02, 0.02]);
        // each mistake says what is wrong and how to write it
        let err = |items: &[&str]| set(items).unwrap_err().to_string();
        let e = err(&["species[2].fraction=0.5"]);
        assert!(
            e.contains("has 2 [[species]]") && e.contains("species[1]"),
            "{e}"
        );
        let e = err(&["species[x].fraction=0.5"]);
        assert!(e.contains("LIST[K].FIELD"), "{e}");
        let e = err(&["specie[0].fraction=0.5"]);
        assert!(e.contains("specie"), "{e}");
        let e = Scene::seed_with(&["pairs[0].restitution=0.5".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("no [[pairs]]"), "{e}");
        let e = err(&["species[0].fractio=0.5"]);
        assert!(e.contains("fractio") && e.contains("mass_fraction"), "{e}");
    }

    #[test]
    fn empty_file_is_the_seed_scene() {
        let s = Scene::from_toml("").unwrap();
        assert_eq!(s, Scene::default());
        assert!((s.total_mass() - 0.13252).abs() < 1e-4);
    }

    #[test]
    fn resolved_text_round_trips() {
        let s = Scene::seed_with(&["time.dt=2e-7".into(), "drive.axis=z".into()]).unwrap();
        assert_eq!(Scene::from_toml(&s.to_toml()).unwrap(), s);
        assert_eq!(s.drive.axis, Axis::Z);
    }

    #[test]
    fn unknown_key_is_named() {
        let err = Scene::seed_with(&["drive.amplitud=0.02".into()])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("drive.amplitud") && err.contains("drive.amplitude"),
            "{err}"
        );
        let err = Scene::from_toml("[drive]\nspeed = 3")
            .unwrap_err()
            .to_string();
        assert!(err.contains("drive.speed"), "{err}");
    }

    #[test]
    fn bad_value_is_named() {
        let err = Scene::seed_with(&["material.restitution=1.5".into()])
            .unwrap_err()
            .to_string();
        assert!(err.contains("material.restitution"), "{err}");
        let err = Scene::seed_with(&["particles.count=lots".into()])
            .unwrap_err()
            .to_string();
        assert!(err.contains("particles.count"), "{err}");
        let err = Scene::from_toml("seed = 1\n[drive]\nfrequency = \"fast\"")
            .unwrap_err()
            .to_string();
        assert!(err.contains("drive.frequency"), "{err}");
        let err =
            Scene::seed_with(&["time.dt=1e-7".into(), "time.dt_fraction=0.01".into()]).unwrap_err();
        assert!(err.to_string().contains("not both"));
    }

    #[test]
    fn a_spring_drive_is_read_and_its_bad_values_are_named() {
        let spring = |more: &[&str]| {
            let mut o: Vec<String> = vec!["drive.kind=spring".into(), "drive.mass=13.25".into()];
            o.extend(more.iter().map(|s| s.to_string()));
            Scene::seed_with(&o)
        };
        let s = spring(&["drive.damping_ratio=0.01"]).unwrap();
        assert_eq!(s.drive.kind, DriveKind::Spring);
        let k = s.spring().unwrap();
        let w = 2.0 * std::f64::consts::PI * 5.0;
        assert!((k.stiffness - 13.25 * w * w).abs() < 1e-9 * k.stiffness);
        assert!((k.damping - 2.0 * 0.01 * 13.25 * w).abs() < 1e-12);
        assert_eq!(k.force, 0.0);
        assert_eq!(s.initial_centre(), [0.0128, 0.0, 0.0]);
        // the resolved text round-trips, and a sine scene's text holds no spring key
        assert_eq!(Scene::from_toml(&s.to_toml()).unwrap(), s);
        let sine = Scene::default().to_toml();
        assert!(!sine.contains("kind") && !sine.contains("mass"), "{sine}");
        assert_eq!(Scene::default().spring(), None);
        assert_eq!(Scene::default().initial_centre(), [0.0; 3]);
        for (set, key) in [
            (vec!["drive.mass=0"], "drive.mass"),
            (vec!["drive.mass=-1"], "drive.mass"),
            (vec!["drive.frequency=0"], "drive.frequency"),
            (vec!["drive.frequency=-5"], "drive.frequency"),
            (vec!["drive.damping_ratio=-0.1"], "drive.damping_ratio"),
            (vec!["drive.force=1"], "drive.forcing_frequency"),
            (vec!["drive.forcing_frequency=5"], "drive.force"),
            (
                vec!["drive.force=1", "drive.forcing_frequency=0"],
                "drive.forcing_frequency",
            ),
            (vec!["drive.kind=pendulum"], "drive.kind"),
        ] {
            let err = spring(&set).unwrap_err().to_string();
            assert!(err.contains(key), "{set:?}: {err}");
        }
        let err = Scene::seed_with(&["drive.kind=spring".into()])
            .unwrap_err()
            .to_string();
        assert!(err.contains("drive.mass"), "{err}");
        let err = Scene::seed_with(&["drive.mass=2".into()])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("drive.mass") && err.contains("spring"),
            "{err}"
        );
    }
}

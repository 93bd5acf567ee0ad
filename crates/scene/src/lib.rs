//! gdamp-scene: what a granular damper is. The scene file (schema, defaults, `--set` overrides,
//! validation), the meshes it names, the physics derived from it (grain mass, E_max, the
//! spring, the cavities' layout), and what a log records about the run. The engine, the
//! recorder, the analysis and the command line all read a scene through this crate alone.

pub mod catalogue;
pub mod columns;
pub mod distribution;
pub mod error;
pub mod geometry;
pub mod grains;
pub mod limits;
pub mod material;
pub mod mesh_cavity;
pub mod metadata;
pub mod particles;
pub mod profile;
pub mod random;
pub mod scene;
pub mod shapes;
pub mod source;
pub mod species;
pub mod structure;
pub mod surface;
pub mod triangle;

pub use error::SceneError;
pub use metadata::RunMetadata;
pub use scene::Scene;

/// 3-vectors of f64, the only vector type of the scene and the engine.
pub type Vec3 = nalgebra::Vector3<f64>;

//! gdamp-sim: soft-sphere DEM for a driven box of grains (a granular damper).
//!
//! The engine never opens a file: it reports through [`Observer`].

pub mod collide;
pub mod contact;
pub mod drive;
pub mod energy;
pub mod engine;
pub mod error;
pub mod footprint;
pub mod geometry;
pub mod insert;
pub mod material;
pub mod neighbor;
pub mod observer;
pub mod restitution;
pub mod scene;
pub mod setup;
pub mod shapes;
pub mod snapshot;
pub mod timestep;
pub mod walls;

pub use engine::Simulation;
pub use error::{SceneError, SimError};
pub use observer::{Observer, Sampling};
pub use scene::Scene;

/// 3-vectors of f64, the engine's only vector type.
pub type Vec3 = nalgebra::Vector3<f64>;

//! gdamp-analyze: replay analysis of gdamp logs (docs/physics.md 5-7), read through gdamp-record
//! only, never the engine: the scene comes from the log's metadata.
//!
//! - [`load`]: the log into columns (/wall, reduced /particles frames, /energy, /period);
//! - [`periods`]: per drive period: dissipation exact and from sampled power, eta, centre-of-mass
//!   harmonics ([`fit`], least squares with faer), impacts, peak force, kinetic energy;
//! - [`steady`]: where the transient ends (MSER), mean, std and standard error of eta;
//! - [`regime`]: collect-and-collide, gaseous or clumped, from measured features;
//! - [`quasi`]: the quasi-particle model (also without a log: [`quasi::predict`]);
//! - [`decay`]: a container on a spring: its decay cycle by cycle, a forced run's response;
//! - [`response`]: a forced or base-excited structure: its steady response per mode;
//! - [`design`]: a damper for a band of amplitudes: the per-cavity table, its interpolation, the search;
//! - [`species`]: grains that differ: each species, and the dissipation by contact type;
//! - [`analysis`]: all of it for one log; [`report`] as text;
//! - [`tables`]: polars tables to CSV / Parquet; [`plot`]: SVG and PNG charts;
//! - [`export`]: a log's frames for ParaView ([`vtk`]);
//! - [`study`]: results tables and charts of many runs (sweeps, convergence studies).
//!
//! ```no_run
//! let rec = gdamp_analyze::load::read("run.mcap")?;
//! let a = gdamp_analyze::analysis::analyse(&rec);
//! println!("eta = {:?} ({})", a.eta_mean, a.regime);
//! # Ok::<(), gdamp_analyze::Error>(())
//! ```

pub mod analysis;
pub mod decay;
pub mod design;
pub mod design_charts;
pub mod error;
pub mod export;
pub mod fit;
pub mod harmonic;
pub mod load;
pub mod mesh_view;
pub mod model;
pub mod output;
pub mod params;
pub mod periods;
pub mod plot;
pub mod plot_decay;
pub mod quasi;
pub mod regime;
pub mod report;
pub mod response;
pub mod species;
pub mod steady;
pub mod study;
pub mod tables;
pub mod vtk;

pub use analysis::{analyse, Analysis, GapSource};
pub use error::{Error, Result};
pub use load::{read, Recording};
pub use params::RunParams;

/// Reads and analyses the log at `path`.
pub fn analyse_log(path: impl AsRef<std::path::Path>) -> Result<(Recording, Analysis)> {
    let rec = read(path)?;
    let a = analyse(&rec);
    Ok((rec, a))
}

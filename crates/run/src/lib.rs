//! Running gdamp scenes: one run recorded to a log ([`record()`]), and sweeps of many runs in one
//! directory, resumable, on an [`Executor`]: threads here ([`Local`]) or a Slurm job array.
//!
//! A sweep in one call: build the [`Point`]s (a name, the values that tell them apart, a
//! resolved scene and a [`Plan`]) and give them to [`sweep::run`]:
//!
//! ```no_run
//! use gdamp_run::{sweep, Local, Plan, Point};
//! let scene = gdamp_sim::Scene::from_toml_with("", &["drive.amplitude=0.02".into()]).unwrap();
//! let points = vec![Point::new(
//!     "a=0.02".into(),
//!     vec![("drive.amplitude".into(), "0.02".into())],
//!     scene,
//!     Plan::Periods(4),
//! )];
//! let outcome = sweep::run("sweep-dir".as_ref(), &points, &Local::new(None), &sweep::Quiet).unwrap();
//! assert!(outcome.complete());
//! for r in outcome.finished() {
//!     println!("{}: eta {:?}", r.name, r.eta_mean);
//! }
//! ```
//!
//! The same call with a [`Slurm`] executor submits the points without a result as one job array
//! and returns at once (`outcome.execution` is `Execution::Submitted`, `outcome.found` says
//! where each point stands); calling it again later gathers what finished and resubmits what
//! failed. Its tasks run `gdamp sweep DIR --task K:I`, which needs nothing but the directory.

pub mod bench;
pub mod chart;
pub mod collision;
pub mod converge;
pub mod design;
pub mod design_mesh;
pub mod design_problem;
pub mod design_structure;
pub mod estimate;
pub mod local;
pub mod plan;
pub mod predict;
pub mod predict_response;
pub mod progress;
pub mod record;
pub mod recorder;
pub mod response_table;
pub mod resume;
pub mod run_result;
pub mod slurm;
pub mod sweep;
pub mod sweep_command;
pub mod sweep_report;
pub mod sweep_run;
pub mod threads;
pub mod watch;

pub use local::Local;
pub use plan::Plan;
pub use record::{record, Recording, Watch};
pub use slurm::Slurm;
pub use sweep::{Executor, Outcome, Point, RunResult, RunState, RunStatus, SweepDir};

/// Errors carry their message to the user; a simulation's failure is a [`gdamp_sim::SimError`].
pub type Error = Box<dyn std::error::Error>;

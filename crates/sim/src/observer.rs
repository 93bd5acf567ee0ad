//! How the engine reports: an observer is called at scheduled steps; the engine never does I/O.

use crate::energy::EnergySample;
use crate::snapshot::Snapshot;
use crate::walls::Outline;
use crate::Vec3;

pub type ObserverError = Box<dyn std::error::Error + Send + Sync>;

/// Steps between calls of each kind (0: never). Counted from step 0, so a resumed run keeps the grid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sampling {
    pub wall_every: u64,
    pub frame_every: u64,
    pub energy_every: u64,
    /// Snapshots are taken at the end of every this many periods.
    pub snapshot_every_periods: u32,
}

/// The walls' side of the contact at one step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WallSample {
    pub time: f64,
    pub step: u64,
    /// Box displacement and velocity along the drive axis.
    pub position: f64,
    pub velocity: f64,
    /// Force of all walls on the granulate, N.
    pub force: Vec3,
    /// Force of each wall on the granulate, by wall id, N.
    pub wall_force: Vec<Vec3>,
    /// Each wall's exact cumulative work (J) and impulse (N s) since t = 0, and its contacts.
    pub wall_work: Vec<f64>,
    pub wall_impulse: Vec<Vec3>,
    pub wall_contacts: Vec<u32>,
    /// Exact cumulative work and impulse of the walls on the granulate since t = 0.
    pub work: f64,
    pub impulse: Vec3,
    pub contacts: u32,
}

/// Particle states at one step, borrowed from the engine.
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    pub time: f64,
    pub step: u64,
    pub radius: f64,
    /// Each grain's radius where grains differ (empty: every one is `radius`).
    pub radii: &'a [f64],
    pub positions: &'a [Vec3],
    pub velocities: &'a [Vec3],
    pub angular_velocities: &'a [Vec3],
    /// World position of the container's origin, and what its walls look like.
    pub container_centre: Vec3,
    pub outline: &'a Outline,
}

/// One drive period, boundaries in whole steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PeriodSummary {
    pub index: u32,
    pub t_start: f64,
    pub t_end: f64,
    pub step_start: u64,
    pub step_end: u64,
    /// Wall work over the period: the energy dissipated in steady state, J.
    pub work: f64,
    pub e_max: f64,
    pub efficiency: f64,
}

/// Receives what the engine reports. Every method may fail; the run then stops with that error.
pub trait Observer {
    fn wall(&mut self, _sample: &WallSample) -> Result<(), ObserverError> {
        Ok(())
    }
    fn frame(&mut self, _frame: &Frame<'_>) -> Result<(), ObserverError> {
        Ok(())
    }
    fn energy(&mut self, _sample: &EnergySample) -> Result<(), ObserverError> {
        Ok(())
    }
    fn period(&mut self, _summary: &PeriodSummary) -> Result<(), ObserverError> {
        Ok(())
    }
    fn snapshot(&mut self, _snapshot: &Snapshot) -> Result<(), ObserverError> {
        Ok(())
    }
    /// Called every check interval with the steps done so far (progress bars).
    fn progress(&mut self, _step: u64, _end_step: u64) {}
}

/// Observes nothing.
pub struct NoObserver;
impl Observer for NoObserver {}

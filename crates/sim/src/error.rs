//! What can go wrong: a bad scene (the scene crate's), or a run that stopped because its numbers
//! stopped being physics.

use std::fmt;

pub use gdamp_scene::SceneError;

/// Why a run stopped early. Each carries the time, the step and a time step that would work.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    Overlap {
        time: f64,
        step: u64,
        overlap: f64,
        radius: f64,
        /// The step resolved the contact: the overlap is the material's, not the integrator's.
        resolved: bool,
        suggested_dt: f64,
    },
    /// The books do not balance: energy appeared (an unstable step) or vanished undissipated.
    EnergyBalance {
        time: f64,
        step: u64,
        error: f64,
        scale: f64,
        suggested_dt: f64,
    },
    NotFinite {
        time: f64,
        step: u64,
        particle: usize,
        suggested_dt: f64,
    },
    Escaped {
        time: f64,
        step: u64,
        particle: usize,
        /// Where it was, in the container frame, m.
        position: [f64; 3],
        suggested_dt: f64,
    },
    /// The observer (a recorder) failed; the run stops rather than lose data.
    Observer(String),
}

impl SimError {
    pub fn suggested_dt(&self) -> Option<f64> {
        match self {
            SimError::Overlap { suggested_dt, .. }
            | SimError::EnergyBalance { suggested_dt, .. }
            | SimError::NotFinite { suggested_dt, .. }
            | SimError::Escaped { suggested_dt, .. } => Some(*suggested_dt),
            SimError::Observer(_) => None,
        }
    }

    /// A short machine name for the cause.
    pub fn kind(&self) -> &'static str {
        match self {
            SimError::Overlap { .. } => "overlap",
            SimError::EnergyBalance { error, .. } if *error < 0.0 => "energy-loss",
            SimError::EnergyBalance { .. } => "energy",
            SimError::NotFinite { .. } => "nan",
            SimError::Escaped { .. } => "escaped",
            SimError::Observer(_) => "observer",
        }
    }
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Overlap { time, step, overlap, radius, resolved: true, .. } => write!(
                f,
                "overlap of {:.3}% of the radius at t = {time:.6} s (step {step}) exceeds limits.max_overlap, \
                 with the contact resolved in time: the grains are too soft (or hit too fast) for the small \
                 overlaps the Hertz law assumes; use a stiffer material or a gentler drive, or raise \
                 limits.max_overlap to accept it (a smaller time step will not help)",
                100.0 * overlap / radius
            ),
            SimError::Overlap { time, step, overlap, radius, suggested_dt, .. } => write!(
                f,
                "overlap of {:.3}% of the radius at t = {time:.6} s (step {step}) exceeds limits.max_overlap: \
                 the time step is too large for the contact stiffness; try time.dt = {suggested_dt:.3e}",
                100.0 * overlap / radius
            ),
            SimError::EnergyBalance { time, step, error, scale, suggested_dt } if *error < 0.0 => write!(
                f,
                "energy vanished that no contact dissipated at t = {time:.6} s (step {step}): the balance is off by \
                 {error:.3e} J ({:.2e} of the run's energy scale {scale:.3e} J, limit limits.energy_tolerance), so \
                 dissipation and efficiency would be wrong by about as much; the time step is too coarse for these \
                 contacts; try time.dt = {suggested_dt:.3e}",
                error / scale
            ),
            SimError::EnergyBalance { time, step, error, scale, suggested_dt } => write!(
                f,
                "energy appeared from nothing at t = {time:.6} s (step {step}): the balance is off by +{error:.3e} J \
                 ({:.2e} of the run's energy scale {scale:.3e} J, limit limits.energy_tolerance): the integration \
                 is unstable, the time step is too large; try time.dt = {suggested_dt:.3e}",
                error / scale
            ),
            SimError::NotFinite { time, step, particle, suggested_dt } => write!(
                f,
                "particle {particle} has a non-finite position or velocity at t = {time:.6} s (step {step}); \
                 try time.dt = {suggested_dt:.3e}"
            ),
            SimError::Escaped { time, step, particle, position, suggested_dt } => write!(
                f,
                "particle {particle} left the container at t = {time:.6} s (step {step}), at ({:.3}, {:.3}, {:.3}) mm \
                 in the container frame: walls moved through it within a step; try time.dt = {suggested_dt:.3e}",
                position[0] * 1e3,
                position[1] * 1e3,
                position[2] * 1e3
            ),
            SimError::Observer(m) => write!(f, "recording failed, run stopped: {m}"),
        }
    }
}

impl std::error::Error for SimError {}

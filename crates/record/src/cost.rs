//! What a run was estimated to cost before it started, and what it cost: the `estimate` entry
//! of the `gdamp` metadata record and the `gdamp.cost` record written as the log is finished.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// A run's cost, estimated from its scene before anything was allocated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    pub periods: u32,
    /// The step it runs at, s.
    pub dt: f64,
    /// Steps in all (f64: a mistyped scene may ask for more than a u64 holds).
    pub steps: f64,
    pub particle_steps: f64,
    /// Memory the engine and the recorder hold at most, bytes.
    pub memory: Memory,
    /// The log's size on disk, bytes.
    pub log_bytes: f64,
    /// Wall time on one thread, s.
    pub wall_seconds: f64,
    /// Contacts per grain the time was estimated with.
    pub contacts_per_grain: f64,
    /// Of `wall_seconds`, the time a settled start takes to settle before the run (0 else).
    #[serde(default)]
    pub settling_seconds: f64,
}

/// Memory by part, bytes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Memory {
    /// The grains' state and force arrays.
    pub grains: f64,
    /// The neighbour and insertion grids.
    pub grid: f64,
    /// The pair list at its densest: a bound, not a mean.
    pub pairs: f64,
    /// Wall meshes.
    pub walls: f64,
    /// The recorder: chunks being written and compressed, a frame's encoding.
    pub log_buffers: f64,
}

impl Memory {
    pub fn total(&self) -> f64 {
        self.grains + self.grid + self.pairs + self.walls + self.log_buffers
    }
}

impl Estimate {
    /// The estimate as the `gdamp` metadata record carries it (`RunMetadata::estimate`).
    pub fn from_json(text: &str) -> Result<Estimate, String> {
        serde_json::from_str(text).map_err(|e| format!("metadata 'estimate': {e}"))
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("an estimate serialises")
    }
}

/// What a run cost: the `gdamp.cost` record.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunCost {
    pub steps: u64,
    pub periods: u32,
    pub wall_seconds: f64,
}

impl RunCost {
    pub fn to_metadata(&self) -> BTreeMap<String, String> {
        [
            ("steps".to_string(), self.steps.to_string()),
            ("periods".to_string(), self.periods.to_string()),
            (
                "wall_seconds".to_string(),
                // fixed width: a run's log has the same size whatever its wall time
                format!("{:020.9}", self.wall_seconds),
            ),
        ]
        .into_iter()
        .collect()
    }

    pub fn from_metadata(meta: &BTreeMap<String, String>) -> Result<RunCost, String> {
        let get = |k: &str| {
            meta.get(k)
                .ok_or_else(|| format!("the '{}' record has no '{k}'", crate::COST_METADATA_NAME))
        };
        let bad = |k: &str| {
            format!(
                "the '{}' record's '{k}' is not a number",
                crate::COST_METADATA_NAME
            )
        };
        Ok(RunCost {
            steps: get("steps")?.parse().map_err(|_| bad("steps"))?,
            periods: get("periods")?.parse().map_err(|_| bad("periods"))?,
            wall_seconds: get("wall_seconds")?
                .parse()
                .map_err(|_| bad("wall_seconds"))?,
        })
    }
}

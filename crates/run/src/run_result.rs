//! What one run of a sweep gave (`runs/NAME.json`): its status, its eta and the models' beside
//! it, and what a failure said.

use gdamp_sim::Scene;
use serde::{Deserialize, Serialize};

/// Whether a run went to the end of its plan.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    #[default]
    Ok,
    /// The simulation stopped with an error (see `error_kind`); what it ran is in the log.
    Failed,
}

impl RunStatus {
    pub fn name(self) -> &'static str {
        match self {
            RunStatus::Ok => "ok",
            RunStatus::Failed => "failed",
        }
    }
}

/// What one run gave: written to `runs/NAME.json` once its log is finished.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    pub name: String,
    pub values: Vec<(String, String)>,
    /// The resolved scene and the plan: a result for anything else is stale and rerun.
    pub fingerprint: String,
    pub status: RunStatus,
    pub error: Option<String>,
    pub error_kind: Option<String>,
    pub suggested_dt: Option<f64>,
    pub eta_mean: Option<f64>,
    pub eta_std: Option<f64>,
    pub eta_stderr: Option<f64>,
    pub steady_from: Option<u32>,
    pub regime: Option<String>,
    pub regime_confidence: Option<f64>,
    /// The quasi-particle model with the gap measured in the run (null where not applicable).
    pub eta_model_measured_gap: Option<f64>,
    /// The quasi-particle model from the scene alone (`gdamp predict`, packing 0.60).
    pub eta_quasi_particle: Option<f64>,
    /// The effective-gap model from the scene alone (`gdamp predict`, docs/model.md) and its
    /// uncertainty.
    pub eta_effective_gap: Option<f64>,
    pub eta_effective_gap_uncertainty: Option<f64>,
    /// Where the scene lies outside what that model was fitted on (under gravity below
    /// Gamma = 10), what that does to its number; absent where it holds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta_effective_gap_caveat: Option<String>,
    pub wall_time: f64,
    pub steps: u64,
    pub periods: u32,
    pub dt: f64,
    /// The log, relative to the sweep directory.
    pub log: String,
    /// A forced or base-excited structure's steady response (absent for every other run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub response: Option<gdamp_analyze::response::SteadyResponse>,
}

impl RunResult {
    /// The models' etas for `scene`, afresh: a table reflects the models as they are now.
    pub(crate) fn take_models(&mut self, scene: &Scene) {
        self.eta_quasi_particle = crate::predict::eta(scene);
        let gap = crate::predict::effective_gap(scene, scene.drive.amplitude).ok();
        self.eta_effective_gap = gap.as_ref().map(|g| g.eta);
        self.eta_effective_gap_uncertainty = gap.as_ref().map(|g| g.uncertainty);
        self.eta_effective_gap_caveat = gap.and_then(|g| g.caveat);
    }
}

//! Mesh cavities as candidates of `gdamp design` (`--mesh FILE`): each holds all the grains
//! and is scored over the band by the effective-gap model (docs/model.md), since a table of
//! simulated boxes says nothing about it; the best of them is then simulated whole beside the
//! table's winner, so the answer rests on simulations either way.

use serde::Serialize;

use crate::design_problem::{simulate, Context, DesignOptions, Problem, Runs};
use crate::plan::{self, Combo, Plan};
use crate::Error;
use gdamp_sim::Scene;

/// One mesh cavity scored over the band.
#[derive(Clone, Debug, Serialize)]
pub struct MeshCandidate {
    pub mesh: String,
    /// The model's worst and mean eta over the band's amplitudes, and its uncertainty at the
    /// worst one (None with a reason when the model has no number for it).
    pub eta_min: Option<f64>,
    pub eta_mean: Option<f64>,
    pub uncertainty_at_min: Option<f64>,
    pub reason: Option<String>,
    /// Simulated whole (the best candidate only): worst and mean over the simulated amplitudes.
    pub eta_simulated_min: Option<f64>,
    pub eta_simulated_mean: Option<f64>,
    pub eta_curve: Vec<MeshCurvePoint>,
}

#[derive(Clone, Debug, Serialize)]
pub struct MeshCurvePoint {
    pub amplitude: f64,
    pub eta_model: f64,
    pub uncertainty: f64,
    pub eta_simulated: Option<f64>,
    pub eta_simulated_std: Option<f64>,
}

/// A mesh cavity holding all the grains, at one amplitude: (varied values, all overrides).
fn mesh_combo(p: &Problem, common: &Combo, mesh: &str, amplitude: f64) -> (Combo, Combo) {
    let varied: Combo = vec![
        ("container.mesh".into(), format!("{mesh:?}")),
        ("drive.amplitude".into(), plan::number_text(amplitude)),
    ];
    let mut all = common.clone();
    all.push(("particles.count".into(), p.count.to_string()));
    all.extend(varied.clone());
    (varied, all)
}

/// Every `--mesh` as a scene holding all the grains, read before anything is simulated: a bad
/// file is said first, and each mesh is read once (the model takes the amplitude apart).
pub fn load(
    args: &DesignOptions,
    p: &Problem,
    common: &Combo,
    cx: &Context,
) -> Result<Vec<(String, Scene)>, Error> {
    args.meshes
        .iter()
        .map(|mesh| {
            let name = mesh.display().to_string();
            let scene = (cx.load)(&plan::overrides(
                &mesh_combo(p, common, &name, p.band.min).1,
            ))
            .map_err(|e| format!("--mesh {name}: {e}"))?;
            Ok((name, scene))
        })
        .collect()
}

/// Scores every mesh (as [`load`] read them) over `amplitudes` with the model, best first, and
/// simulates the best at `simulated_at`.
#[allow(clippy::too_many_arguments)]
pub fn candidates(
    args: &DesignOptions,
    meshes: &[(String, Scene)],
    p: &Problem,
    common: &Combo,
    cx: &Context,
    amplitudes: &[f64],
    simulated_at: &[f64],
    plan: &Plan,
    dir: &std::path::Path,
) -> Result<(Vec<MeshCandidate>, Runs), Error> {
    let mut found = Vec::new();
    for (name, scene) in meshes {
        let mut curve = Vec::new();
        let mut reason = None;
        for &a in amplitudes {
            match crate::predict::effective_gap(scene, a) {
                Ok(m) => curve.push(MeshCurvePoint {
                    amplitude: a,
                    eta_model: m.eta,
                    uncertainty: m.uncertainty,
                    eta_simulated: None,
                    eta_simulated_std: None,
                }),
                Err(e) => {
                    reason = Some(e.to_string());
                    curve.clear();
                    break;
                }
            }
        }
        let worst = curve
            .iter()
            .min_by(|a, b| a.eta_model.total_cmp(&b.eta_model));
        found.push(MeshCandidate {
            mesh: name.clone(),
            eta_min: worst.map(|w| w.eta_model),
            uncertainty_at_min: worst.map(|w| w.uncertainty),
            eta_mean: (!curve.is_empty())
                .then(|| curve.iter().map(|c| c.eta_model).sum::<f64>() / curve.len() as f64),
            reason,
            eta_simulated_min: None,
            eta_simulated_mean: None,
            eta_curve: curve,
        });
    }
    found.sort_by(|a, b| {
        b.eta_min
            .unwrap_or(f64::NEG_INFINITY)
            .total_cmp(&a.eta_min.unwrap_or(f64::NEG_INFINITY))
    });
    let mut runs = Runs {
        simulated: 0,
        reused: 0,
        failed: 0,
    };
    if let Some(best) = found.first_mut().filter(|b| b.eta_min.is_some()) {
        let combos: Vec<(Combo, Combo)> = simulated_at
            .iter()
            .map(|&a| mesh_combo(p, common, &best.mesh, a))
            .collect();
        let (sims, ran, reused) = simulate(args, cx, &combos, plan, dir)?;
        runs = Runs {
            simulated: ran,
            reused,
            failed: sims.iter().filter(|r| r.eta_mean.is_none()).count(),
        };
        for (a, r) in simulated_at.iter().zip(&sims) {
            if let Some(c) = best
                .eta_curve
                .iter_mut()
                .find(|c| (c.amplitude - a).abs() < 1e-12)
            {
                c.eta_simulated = r.eta_mean;
                c.eta_simulated_std = r.eta_std;
            }
        }
        let sim: Vec<f64> = sims.iter().filter_map(|r| r.eta_mean).collect();
        if !sim.is_empty() && sim.len() == simulated_at.len() {
            best.eta_simulated_min = Some(sim.iter().copied().fold(f64::INFINITY, f64::min));
            best.eta_simulated_mean = Some(sim.iter().sum::<f64>() / sim.len() as f64);
        }
    }
    Ok((found, runs))
}

/// The candidates as `gdamp design` prints them.
pub fn render(found: &[MeshCandidate]) -> String {
    let mut s = String::from(
        "mesh cavities, all the grains in each, scored by the effective-gap model (docs/model.md):\n",
    );
    for c in found {
        match (c.eta_min, c.eta_mean) {
            (Some(min), Some(mean)) => {
                s += &format!(
                    "  {}: predicted worst {min:.3} +- {:.3}, mean {mean:.3}",
                    c.mesh,
                    c.uncertainty_at_min.unwrap_or(f64::NAN)
                );
                if let (Some(smin), Some(smean)) = (c.eta_simulated_min, c.eta_simulated_mean) {
                    s += &format!("; simulated worst {smin:.3}, mean {smean:.3}");
                }
                s += "\n";
            }
            _ => {
                s += &format!(
                    "  {}: no model number: {}\n",
                    c.mesh,
                    c.reason.as_deref().unwrap_or("?")
                )
            }
        }
    }
    s
}

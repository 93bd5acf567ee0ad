//! The quasi-particle model's eta for a scene, without simulating (`gdamp predict`).

use gdamp_analyze::model::{predict_damper, DamperPrediction, ModelCavity};
use gdamp_analyze::quasi::{predict, predict_cavities, CavitiesPrediction, Prediction};
use gdamp_scene::Scene;

use crate::Error;

/// The model for a plain box, or for each cavity and the damper.
pub enum Model {
    Box(Prediction),
    Cavities(CavitiesPrediction),
}

impl Model {
    /// The damper's model eta, if the model applies.
    pub fn eta(&self) -> Option<f64> {
        match self {
            Model::Box(p) => p.eta_model,
            Model::Cavities(p) => p.eta_model,
        }
    }
}

/// The quasi-particle model of a scene, on its cavities as the engine lays them out.
pub fn model(scene: &Scene, packing: f64) -> Result<Model, Error> {
    let layout = scene.cavity_layout();
    if scene.container.cavities.is_empty() {
        return Ok(Model::Box(predict(scene, &layout[0], packing)?));
    }
    Ok(Model::Cavities(predict_cavities(scene, &layout, packing)?))
}

/// The model's eta for the scene at the default packing (a multicomponent damper's combines its
/// cavities'), if the model applies.
pub fn eta(scene: &Scene) -> Option<f64> {
    model(scene, gdamp_analyze::quasi::DEFAULT_PACKING)
        .ok()?
        .eta()
}

/// The effective-gap model of a scene (docs/model.md) at amplitude `amplitude`, on its cavities
/// as the engine lays them out (a mesh scene's meshes loaded).
pub fn effective_gap(scene: &Scene, amplitude: f64) -> Result<DamperPrediction, Error> {
    if !scene.drive.kind.is_sine() {
        return Err(
            "the effective-gap model is for a prescribed drive (drive.kind = \"sine\"); a \
                    container on a spring or a structure: gdamp predict --response"
                .into(),
        );
    }
    let cavities = ModelCavity::of_layout(scene, &scene.cavity_layout())?;
    Ok(predict_damper(scene, &cavities, amplitude)?)
}

//! eta for a scene without simulating (`gdamp predict`): the effective-gap model
//! (docs/model.md), with its uncertainty, and the plain quasi-particle model, whose layer is the
//! grains' volume at a random-packing solid fraction. A multicomponent damper gets both per
//! cavity and combined.

use gdamp_analyze::model::{predict_damper, DamperPrediction, ModelCavity};
use gdamp_analyze::quasi::{predict, predict_cavities, CavitiesPrediction, Prediction};
use gdamp_analyze::report::{render_cavities_prediction, render_effective_gap, render_prediction};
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

/// Both models of a scene: the effective-gap model (or why there is none) and the quasi-particle
/// model.
pub struct Predicted {
    pub gap: Result<DamperPrediction, String>,
    pub model: Model,
}

/// Both models of `scene`, the quasi-particle model's layer at solid fraction `packing`. A
/// prescribed drive's effective-gap failure is an error; a carried container (spring,
/// structure) has no prescribed amplitude, and the model says so beside the rest.
pub fn predict_scene(scene: &Scene, packing: f64) -> Result<Predicted, Error> {
    let model = model(scene, packing)?;
    let gap = effective_gap(scene, scene.drive.amplitude).map_err(|e| e.to_string());
    if let (true, Err(e)) = (scene.drive.kind.is_sine(), &gap) {
        return Err(e.clone().into());
    }
    Ok(Predicted { gap, model })
}

impl Predicted {
    /// The quasi-particle model's fields as before, the effective-gap model beside them.
    pub fn json(&self) -> Result<String, Error> {
        let mut v = match &self.model {
            Model::Box(p) => serde_json::to_value(p)?,
            Model::Cavities(p) => serde_json::to_value(p)?,
        };
        v["effective_gap"] = match &self.gap {
            Ok(g) => serde_json::to_value(g)?,
            Err(reason) => serde_json::json!({ "reason": reason }),
        };
        Ok(serde_json::to_string_pretty(&v)? + "\n")
    }

    /// The effective-gap model, then the quasi-particle model of the scene named `name`.
    pub fn text(&self, name: &str) -> String {
        let quasi = match &self.model {
            Model::Box(p) => render_prediction(name, p),
            Model::Cavities(p) => render_cavities_prediction(name, p),
        };
        let gap = match &self.gap {
            Ok(g) => render_effective_gap(g),
            Err(reason) => format!("effective-gap model: none: {reason}\n"),
        };
        gap + "\nquasi-particle model, gap from the packing:\n" + &quasi
    }
}

//! The effective-gap model (docs/model.md): eta against amplitude for any cavity and fill
//! without simulating. The quasi-particle model of docs/physics.md 6 on a gap read from the
//! cavity's geometry: the distance the grains' centre of mass travels between the lump at rest
//! on one end and on the other, the lump being the packed grains or, where they are few, the
//! loose cloud a collision leaves near the wall, whichever is larger.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::quasi::{model_eta, optimum_amplitude, DEFAULT_PACKING};
use gdamp_scene::profile::{AxialProfile, End};
use gdamp_scene::scene::CavityLayout;
use gdamp_scene::Scene;

/// The model's constants, fitted on the committed studies (docs/model.md 4 gives the fit and
/// the spread of each over the fitted points).
pub mod fitted {
    /// Depth of the loose cloud next to a wall, in grain diameters, for rough grains.
    pub const CLOUD_DIAMETERS: f64 = 3.456;
    /// How much deeper the cloud is for frictionless grains, in diameters...
    pub const CLOUD_DIAMETERS_SMOOTH: f64 = 3.671;
    /// ...fading with the friction coefficient over this scale.
    pub const CLOUD_FRICTION_SCALE: f64 = 0.1029;
    /// The simulated peak lies this factor above A_0 = L_eff / pi: the lump forms only once the
    /// drive throws it across the gap with room to spare.
    pub const PEAK_OVER_A0: f64 = 1.283;
    /// Below the peak eta falls as (A / A_peak)^this (the gaseous side, an empirical law).
    pub const GAS_EXPONENT: f64 = 2.517;
    /// Root-mean-square of (model - simulated) over the fitted points, above and at or below the
    /// simulated peak: the model's stated uncertainty.
    pub const SPREAD_ABOVE: f64 = 0.034;
    pub const SPREAD_BELOW: f64 = 0.095;
}

/// How sharply the larger of the packed and the cloud volume wins (a smooth maximum).
const SMOOTH_MAX_POWER: f64 = 4.0;

/// The model's answer for one cavity at one amplitude.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GapPrediction {
    pub amplitude: f64,
    /// The grains' volume, m^3, and the packed lump's at the random-packing fraction.
    pub grains_volume: f64,
    pub packed_volume: f64,
    /// Depth of the loose cloud next to a wall, m, and its volume.
    pub cloud_depth: f64,
    pub cloud_volume: f64,
    /// The lump's volume, m^3: the larger of the packed grains and the cloud (smoothly).
    pub lump_volume: f64,
    /// Where its centre sits at each end along the drive axis, m.
    pub lump_centre: [f64; 2],
    /// The effective gap: the centre's travel between the two ends, m.
    pub effective_gap: f64,
    /// A_0 = L_eff / pi and the predicted peak, m.
    pub a0: f64,
    pub peak_amplitude: f64,
    pub eta: f64,
    /// The model's uncertainty at this amplitude (the fit's spread on its side of the peak).
    pub uncertainty: f64,
    /// "collect-and-collide" above the peak, "gaseous" at or below it.
    pub side: &'static str,
}

/// One cavity as the model needs it.
#[derive(Clone, Debug)]
pub struct ModelCavity {
    pub profile: AxialProfile,
    pub grains: usize,
}

impl ModelCavity {
    /// The cavities of a scene as the engine lays them out: a box from its size, a mesh from
    /// the profile its layout carries.
    pub fn of_layout(scene: &Scene, cavities: &[CavityLayout]) -> Result<Vec<ModelCavity>> {
        let axis = scene.drive.axis.index();
        cavities
            .iter()
            .map(|c| {
                let profile = match &c.mesh {
                    None => AxialProfile::of_box(axis, c.size),
                    Some(m) => m.profile.clone().ok_or_else(|| {
                        Error::Model(format!(
                            "cavity {}: this log was written before gdamp recorded a mesh cavity's \
                             profile along the drive axis; run the scene again (or `gdamp predict` \
                             it) for the effective-gap model",
                            c.index
                        ))
                    })?,
                };
                Ok(ModelCavity {
                    profile,
                    grains: c.count,
                })
            })
            .collect()
    }
}

/// The effective-gap model of one cavity of `scene` at amplitude `amplitude`.
pub fn predict_gap(scene: &Scene, cavity: &ModelCavity, amplitude: f64) -> Result<GapPrediction> {
    use fitted::*;
    let grains_volume = scene.grains_volume(cavity.grains);
    let packed_volume = grains_volume / DEFAULT_PACKING;
    let (total, _) = cavity.profile.total();
    if packed_volume >= total {
        return Err(Error::Model(format!(
            "the grains packed at solid fraction {DEFAULT_PACKING} take {:.0} mm^3, more than the \
             cavity's free {:.0} mm^3: there is no gap",
            packed_volume * 1e9,
            total * 1e9
        )));
    }
    // grains that differ (species, a size distribution): the diameter of their mean volume
    let diameter = if scene.grains_differ() {
        2.0 * (3.0 * scene.grain_volume() / (4.0 * std::f64::consts::PI)).cbrt()
    } else {
        2.0 * scene.particles.radius
    };
    let mu = scene.material.friction;
    let cloud_depth =
        diameter * (CLOUD_DIAMETERS + CLOUD_DIAMETERS_SMOOTH * (-mu / CLOUD_FRICTION_SCALE).exp());
    // the cloud spreads across the cavity as the grains scatter off the walls: its volume is
    // its depth times the cavity's mean section along the drive
    let (lo, hi) = cavity.profile.extent();
    let cloud_volume = cloud_depth * total / (hi - lo);
    let p = SMOOTH_MAX_POWER;
    // a lump can at most fill the cavity: then it has no room to travel
    let lump_volume = (packed_volume.powf(p) + cloud_volume.powf(p))
        .powf(1.0 / p)
        .min(total * (1.0 - 1e-9));
    let lump_centre =
        [End::Low, End::High].map(|end| cavity.profile.end_centroid(lump_volume, end));
    let effective_gap = lump_centre[1] - lump_centre[0];
    let a0 = optimum_amplitude(effective_gap);
    let peak_amplitude = PEAK_OVER_A0 * a0;
    let at_peak = model_eta(effective_gap, peak_amplitude)
        .eta()
        .unwrap_or(0.0);
    let (eta, uncertainty, side) = if amplitude > peak_amplitude {
        let eta = model_eta(effective_gap, amplitude).eta().unwrap_or(0.0);
        (eta, SPREAD_ABOVE, "collect-and-collide")
    } else {
        let ratio = (amplitude / peak_amplitude).max(0.0);
        (at_peak * ratio.powf(GAS_EXPONENT), SPREAD_BELOW, "gaseous")
    };
    Ok(GapPrediction {
        amplitude,
        grains_volume,
        packed_volume,
        cloud_depth,
        cloud_volume,
        lump_volume,
        lump_centre,
        effective_gap,
        a0,
        peak_amplitude,
        eta,
        uncertainty,
        side,
    })
}

/// The model of a whole damper: each cavity's, and their etas weighted by mass.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DamperPrediction {
    pub cavities: Vec<GapPrediction>,
    pub eta: f64,
    pub uncertainty: f64,
    /// Where the scene lies outside what the model holds for (under gravity below Gamma = 10,
    /// with obstacles), what that does to its number.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub caveat: Option<String>,
}

/// The model is fitted in zero g; on the ground it holds once the drive throws the grains off
/// their floor this many times harder than gravity pulls them (the fill study on the ground).
pub const ZERO_G_FROM_GAMMA: f64 = 10.0;

/// What gravity does to the model's number: in the fill study on the ground
/// (docs/studies/fill-gravity.csv) the model reads high, up to 0.62 at Gamma = 1, and is within
/// 0.05 at Gamma = 10 from a 15% fill.
fn gravity_caveat(scene: &Scene, amplitude: f64) -> Option<String> {
    let gamma = scene.gamma(amplitude);
    (scene.gravity() > 0.0 && gamma < ZERO_G_FROM_GAMMA).then(|| {
        format!(
            "fitted in zero g: under gravity at Gamma = A w^2 / g = {gamma:.2} it reads high \
             (the fill study on the ground, docs/studies/fill-gravity.csv: up to 0.62 high \
             at Gamma = 1, 0.33 at 2, 0.16 at 4; within 0.05 from 15% fill at Gamma = \
             {ZERO_G_FROM_GAMMA})"
        )
    })
}

/// What obstacles do to the model's number: they split the lump, which the model does not see
/// (the box with a post, docs/model.md 5: the model up to 0.24 high just past the peak).
fn obstacle_caveat(scene: &Scene) -> Option<String> {
    (!scene.container.obstacles.is_empty()).then(|| {
        "the cavity has obstacles, which split the lump: the model does not see that and reads \
         high near the peak (the box with a post, docs/model.md 5: up to 0.24 high just past the \
         peak, within 0.05 from 40 mm); simulate a design with obstacles"
            .to_string()
    })
}

/// The effective-gap model of every cavity of `scene` at its drive amplitude (or `amplitude`).
pub fn predict_damper(
    scene: &Scene,
    cavities: &[ModelCavity],
    amplitude: f64,
) -> Result<DamperPrediction> {
    let parts = cavities
        .iter()
        .enumerate()
        .map(|(k, c)| {
            predict_gap(scene, c, amplitude).map_err(|e| match cavities.len() {
                1 => e,
                _ => Error::Model(format!("cavity {k}: {e}")),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    // equal density: mass in proportion to the grains' volume
    let total: f64 = parts.iter().map(|p| p.grains_volume).sum();
    let weigh = |f: fn(&GapPrediction) -> f64| {
        parts.iter().map(|p| p.grains_volume * f(p)).sum::<f64>() / total
    };
    Ok(DamperPrediction {
        eta: weigh(|p| p.eta),
        uncertainty: weigh(|p| p.uncertainty),
        cavities: parts,
        caveat: [gravity_caveat(scene, amplitude), obstacle_caveat(scene)]
            .into_iter()
            .flatten()
            .reduce(|a, b| format!("{a}; {b}")),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seed_cavity(scene: &Scene) -> Vec<ModelCavity> {
        ModelCavity::of_layout(scene, &scene.cavity_layout()).unwrap()
    }

    #[test]
    fn the_seed_box_gap_is_its_length_less_the_lump() {
        let scene = Scene::default();
        let c = seed_cavity(&scene);
        let p = predict_gap(&scene, &c[0], 0.03).unwrap();
        // a box: the centres sit half a lump's thickness from each wall
        let thickness = p.lump_volume / 0.0025;
        assert!((p.effective_gap - (0.05 - thickness)).abs() < 1e-9, "{p:?}");
        // the cloud is deeper than the packed layer for the seed's 507 grains
        assert!(p.cloud_volume > p.packed_volume && p.lump_volume > p.cloud_volume);
        assert_eq!(p.side, "collect-and-collide");
        assert!(p.eta > 0.4 && p.eta < 0.55, "{}", p.eta);
    }

    #[test]
    fn a_damper_on_the_ground_is_told_the_model_reads_high_until_gamma_10() {
        let on_ground = |a: &str| {
            let set = [
                "time.gravity=[0.0,0.0,-9.81]".to_string(),
                format!("drive.amplitude={a}"),
            ];
            let scene = Scene::seed_with(&set).unwrap();
            let c = seed_cavity(&scene);
            predict_damper(&scene, &c, scene.drive.amplitude).unwrap()
        };
        // Gamma = A w^2 / g: 1.29 at the seed's 12.8 mm and 5 Hz, 10.06 at 100 mm
        let caveat = on_ground("0.0128").caveat.expect("a caveat at Gamma 1.29");
        assert!(caveat.contains("Gamma = A w^2 / g = 1.29"), "{caveat}");
        assert_eq!(on_ground("0.1").caveat, None);
        let scene = Scene::default();
        let zero_g = predict_damper(&scene, &seed_cavity(&scene), 0.0128).unwrap();
        assert_eq!(zero_g.caveat, None);
        // the JSON of a zero-g run is as before: no caveat key
        assert!(!serde_json::to_string(&zero_g).unwrap().contains("caveat"));
    }

    #[test]
    fn eta_is_continuous_at_the_peak_and_falls_on_either_side() {
        let scene = Scene::default();
        let c = seed_cavity(&scene);
        let peak = predict_gap(&scene, &c[0], 0.02).unwrap().peak_amplitude;
        let at = |a: f64| predict_gap(&scene, &c[0], a).unwrap().eta;
        assert!((at(peak * (1.0 + 1e-9)) - at(peak)).abs() < 1e-6);
        assert!(at(0.5 * peak) < at(peak) && at(2.0 * peak) < at(peak));
    }

    #[test]
    fn friction_shortens_the_cloud() {
        let rough = Scene::default();
        let mut smooth = Scene::default();
        smooth.material.friction = 0.0;
        let g = |s: &Scene| {
            predict_gap(s, &seed_cavity(s)[0], 0.03)
                .unwrap()
                .effective_gap
        };
        assert!(g(&smooth) < g(&rough));
    }

    #[test]
    fn a_size_distribution_is_read_through_its_mean_grain() {
        let one = Scene::default();
        let spread = Scene::seed_with(&[
            "particles.radius={distribution=\"uniform\",min=0.0015,max=0.0025}".into(),
        ])
        .unwrap();
        let p = |s: &Scene| predict_gap(s, &seed_cavity(s)[0], 0.03).unwrap();
        let (a, b) = (p(&one), p(&spread));
        // the grains' volume and the cloud follow the distribution's mean grain
        assert!((b.grains_volume - spread.grains_volume(507)).abs() < 1e-15);
        assert!(b.cloud_depth != a.cloud_depth && b.effective_gap.is_finite());
    }

    #[test]
    fn a_full_cavity_has_no_gap() {
        let mut scene = Scene::default();
        scene.particles.count = 3000;
        let err = predict_gap(&scene, &seed_cavity(&scene)[0], 0.03).unwrap_err();
        assert!(err.to_string().contains("no gap"), "{err}");
    }
}

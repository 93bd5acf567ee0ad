//! The effective-gap model (docs/model.md): eta against amplitude for any cavity and fill
//! without simulating. The quasi-particle model of docs/physics.md 6 on a gap read from the
//! cavity's geometry: the distance the grains' centre of mass travels between the lump at rest
//! on one end and on the other, the lump being the packed grains or, where they are few, the
//! loose cloud a collision leaves near the wall, whichever is larger.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::quasi::{model_eta, optimum_amplitude, DEFAULT_PACKING};
use gdamp_scene::columns::Columns;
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
    /// Where a cavity's two limits differ, the column limit's share of the model's eta is a half
    /// at and below the peak (no knowing which the lump follows) and falls as (A / A_peak)^-this
    /// above it: the harder the drive throws the lump, the more its grains flow across the drive
    /// to fill each end (so the simulations of all four such cavities). Fitted on the necked
    /// hour-glass and the box with a post (docs/studies/model-fit.py; the fit's loss within 10%
    /// from 0.01 to 1.39: the share matters mostly near the peak).
    pub const COLUMN_SHARE_EXPONENT: f64 = 0.46;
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
    /// The model's eta: between its two limits where they differ (a lump that conforms to each
    /// end, and one whose grains keep their lines along the drive), else the first.
    pub eta: f64,
    /// The lump conforming to each end (the fitted model of docs/model.md 3).
    pub eta_conforming: f64,
    /// The lump's grains keeping their lines along the drive (docs/model.md 3), for a cavity
    /// with meshes; None for a box, whose lines carry its lump unchanged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eta_columns: Option<f64>,
    /// The model's uncertainty at this amplitude: the fit's spread on its side of the peak,
    /// and half the two limits' difference.
    pub uncertainty: f64,
    /// "collect-and-collide" above the peak, "gaseous" at or below it.
    pub side: &'static str,
}

/// One cavity as the model needs it.
#[derive(Clone, Debug)]
pub struct ModelCavity {
    pub profile: AxialProfile,
    /// A cavity with meshes: its free space along lines parallel to the drive (None for a box,
    /// and in logs written before gdamp recorded it).
    pub columns: Option<Columns>,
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
                let (profile, columns) = match &c.mesh {
                    None => (AxialProfile::of_box(axis, c.size), None),
                    Some(m) => (
                        m.profile.clone().ok_or_else(|| {
                            Error::Model(format!(
                            "cavity {}: this log was written before gdamp recorded a mesh cavity's \
                             profile along the drive axis; run the scene again (or `gdamp predict` \
                             it) for the effective-gap model",
                            c.index
                        ))
                        })?,
                        m.columns.clone(),
                    ),
                };
                Ok(ModelCavity {
                    profile,
                    columns,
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
    let (eta_conforming, side) = one_body(effective_gap, amplitude);
    let spread = spread(side);
    let eta_columns = cavity
        .columns
        .as_ref()
        .map(|c| column_limit(c, lump_volume, amplitude));
    let (eta, uncertainty) = match eta_columns {
        None => (eta_conforming, spread),
        Some(columns) => {
            let share = 0.5
                * (amplitude / peak_amplitude)
                    .powf(-COLUMN_SHARE_EXPONENT)
                    .min(1.0);
            (
                share * columns + (1.0 - share) * eta_conforming,
                spread + 0.5 * (eta_conforming - columns).abs(),
            )
        }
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
        eta_conforming,
        eta_columns,
        uncertainty,
        side,
    })
}

/// The fit's spread on a side of the peak (`GapPrediction::side`): the model's uncertainty where
/// its two limits agree.
fn spread(side: &str) -> f64 {
    match side {
        "collect-and-collide" => fitted::SPREAD_ABOVE,
        _ => fitted::SPREAD_BELOW,
    }
}

/// A lump crossing gap `gap` as one body at amplitude `amplitude`: the quasi-particle model above
/// its peak, the gaseous side's law at and below it; and which side.
fn one_body(gap: f64, amplitude: f64) -> (f64, &'static str) {
    use fitted::*;
    let peak = PEAK_OVER_A0 * optimum_amplitude(gap);
    if amplitude > peak {
        let eta = model_eta(gap, amplitude).eta().unwrap_or(0.0);
        (eta, "collect-and-collide")
    } else {
        let at_peak = model_eta(gap, peak).eta().unwrap_or(0.0);
        let ratio = (amplitude / peak).max(0.0);
        (at_peak * ratio.powf(GAS_EXPONENT), "gaseous")
    }
}

/// The column limit: the lump's grains keep their lines along the drive (no flow across it). The
/// lines that cross the whole cavity carry their grains as one body, its gap their mean travel;
/// a line an obstacle or a neck divides holds its grains in the chamber they start in, each its
/// own body with its own short gap. The mean of the lump starting at either end, by mass.
fn column_limit(columns: &Columns, lump_volume: f64, amplitude: f64) -> f64 {
    let from = |end: End| {
        let chambers = columns.filled(lump_volume, end);
        let (mut through, mut travel, mut dead, mut dissipated) = (0.0, 0.0, 0.0, 0.0);
        for (c, lines) in &chambers {
            let mass = lines * c.lump;
            if c.through {
                through += mass;
                travel += mass * c.gap;
            } else {
                dead += mass;
                dissipated += mass * one_body(c.gap, amplitude).0;
            }
        }
        if through > 0.0 {
            dissipated += through * one_body(travel / through, amplitude).0;
        }
        match through + dead {
            m if m > 0.0 => dissipated / m,
            _ => 0.0,
        }
    };
    0.5 * (from(End::Low) + from(End::High))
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

/// How far outside the two limits' range the simulated eta lies at worst above the simulated
/// peak, over the four cavities where the limits differ (docs/studies/model.csv: the post, the
/// necked hour-glass, the triangle, the wedge; the worst the post at 16.25 mm; docs/model.md 5).
pub const SHAPE_BAND_MISS: f64 = 0.089;

/// What a cavity that makes the lump change its shape does to the model's number: where its two
/// limits (the lump conforming to each end, its grains keeping their lines) lie further apart
/// than the fit's spread, the model's number lies between them and the truth may be near either.
fn shape_caveat(parts: &[GapPrediction]) -> Option<String> {
    let wide: Vec<String> = parts
        .iter()
        .enumerate()
        .filter_map(|(k, p)| {
            let columns = p.eta_columns?;
            (0.5 * (p.eta_conforming - columns).abs() > spread(p.side)).then(|| {
                let which = match parts.len() {
                    1 => String::new(),
                    _ => format!(" in cavity {k}"),
                };
                format!(
                    "the lump must change its shape between the ends{which} (an obstacle, a neck \
                     or a corner in its path): the model's number lies between {:.3} (the lump \
                     conforming to each end) and {columns:.3} (its grains keeping their lines \
                     along the drive), nearer the first the harder the drive throws the lump",
                    p.eta_conforming
                )
            })
        })
        .collect();
    (!wide.is_empty()).then(|| {
        format!(
            "{}; simulated cavities of that kind lie between the two or up to {SHAPE_BAND_MISS} \
             outside (docs/model.md 5): simulate the design",
            wide.join("; ")
        )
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
        caveat: [gravity_caveat(scene, amplitude), shape_caveat(&parts)]
            .into_iter()
            .flatten()
            .reduce(|a, b| format!("{a}; {b}")),
        cavities: parts,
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
    fn a_box_has_one_limit_and_its_number_is_the_fitted_model_s() {
        let scene = Scene::default();
        let c = seed_cavity(&scene);
        assert!(c[0].columns.is_none());
        for a in [0.008, 0.0128, 0.03] {
            let p = predict_gap(&scene, &c[0], a).unwrap();
            assert_eq!((p.eta_columns, p.eta), (None, p.eta_conforming));
            let fitted_spread = match p.side {
                "gaseous" => fitted::SPREAD_BELOW,
                _ => fitted::SPREAD_ABOVE,
            };
            assert_eq!(p.uncertainty, fitted_spread);
        }
    }

    use gdamp_scene::columns::Line;

    #[test]
    fn lines_a_wall_divides_hold_their_grains_short_of_the_far_end() {
        // a 50 mm box in 2 x 2 lines, one of them divided by a wall 10 mm from its low end
        let through = vec![-0.025f32, 0.025];
        let columns = |divided: Vec<f32>| Columns {
            cell_area: 0.025 * 0.025,
            lines: vec![
                Line {
                    repeat: 3,
                    walls: through.clone(),
                },
                Line {
                    repeat: 1,
                    walls: divided,
                },
            ],
        };
        let (open, split) = (
            columns(through.clone()),
            columns(vec![-0.025, -0.015, -0.015, 0.025]),
        );
        let lump = 0.005 * 0.05 * 0.05; // a 5 mm layer of the open box
        for a in [0.015, 0.03, 0.06] {
            let plain = column_limit(&open, lump, a);
            // every line carries its 5 mm as one body over the box's 45 mm
            // (to the f32 the lines hold)
            assert!((plain - one_body(0.045, a).0).abs() < 1e-6, "{a}: {plain}");
        }
        // past the open box's peak (18.5 mm), the divided line's grains, thrown across 5 mm from
        // the low end and 35 mm from the high one, dissipate less
        for a in [0.03, 0.06] {
            assert!(
                column_limit(&split, lump, a) < column_limit(&open, lump, a),
                "{a}"
            );
        }
    }

    #[test]
    fn a_full_cavity_has_no_gap() {
        let mut scene = Scene::default();
        scene.particles.count = 3000;
        let err = predict_gap(&scene, &seed_cavity(&scene)[0], 0.03).unwrap_err();
        assert!(err.to_string().contains("no gap"), "{err}");
    }
}

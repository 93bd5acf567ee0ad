//! The whole analysis of one recording: pure functions from recorded data to a report.

use serde::Serialize;

use crate::fit::{fit_harmonics, HarmonicFit};
use crate::load::{CostReport, Recording};
use crate::periods::{periods, Period, HARMONICS};
use crate::quasi::{
    self, combined_model, optimum_amplitude, packed_layer_thickness, ModelEta, RANDOM_LOOSE_PACKING,
};
use crate::regime::{classify, impulse_phase_lock, Classification, Features};
use crate::steady::{detect, Steady};

/// Quantile of the per-frame slab thickness taken as the packed layer (the most compact
/// frames, robust to a single odd frame).
pub const LAYER_QUANTILE: f64 = 0.10;

/// The run as the log describes it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunSummary {
    pub name: String,
    pub axis: String,
    pub amplitude: f64,
    pub frequency: f64,
    /// The box, or a mesh cavity's bounding box.
    pub box_size: [f64; 3],
    /// A mesh cavity: its free volume (m^3) and free length along the drive (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh_cavity: Option<[f64; 2]>,
    pub particles: usize,
    pub radius: f64,
    pub restitution: f64,
    pub friction: f64,
    pub total_mass: f64,
    pub e_max: f64,
    pub dt: f64,
    pub steps_per_period: f64,
    pub wall_samples: usize,
    pub frames: usize,
    pub energy_samples: usize,
}

/// The analysis against the engine's own /period numbers.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EngineCheck {
    pub periods_compared: usize,
    /// Largest |eta from /wall - eta_engine| over periods whose boundaries have /wall samples.
    pub max_eta_difference: f64,
    /// |E_max - the metadata's e_max| / E_max.
    pub e_max_relative_difference: Option<f64>,
}

/// Where the quasi-particle model's gap comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GapSource {
    /// Box length - the layer measured in the frames, in a collect-and-collide run.
    Frames,
    /// The centre of mass's range over the steady periods, in a collect-and-collide run whose
    /// cavity has obstacles: they split the lump, so the thinnest slab that holds the grains is
    /// no layer.
    CentreOfMassRange,
    /// Box length - the layer the grains make at the default random-packing fraction, when no
    /// lump forms.
    PackingEstimate,
    /// A damper of several cavities: each has its own (`cavities[]`).
    Cavities,
}

impl GapSource {
    /// Its name in reports and in `gdamp analyze --json`.
    pub fn name(self) -> &'static str {
        match self {
            GapSource::Frames => "frames",
            GapSource::CentreOfMassRange => "centre-of-mass range",
            GapSource::PackingEstimate => "packing estimate",
            GapSource::Cavities => "cavities: each its own gap (cavities[])",
        }
    }
}

impl Serialize for GapSource {
    fn serialize<S: serde::Serializer>(
        &self,
        serializer: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

/// The quasi-particle model against the run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct QuasiParticle {
    /// Thickness of the layer measured from the frames, m: per frame the thinnest slab along the
    /// drive axis that holds 95% of the grains (scaled to all, plus a diameter); of the steady
    /// frames, the 10% quantile (the most compact moments).
    pub layer_thickness: f64,
    /// Solid fraction of that layer: grain volume / (thickness * cross-section).
    pub layer_solid_fraction: f64,
    /// Where `gap_length` comes from.
    pub gap_source: GapSource,
    /// L_g, m: box length - layer thickness, or as `gap_source` says.
    pub gap_length: f64,
    /// A_0 = L_g / pi, m.
    pub a0: f64,
    pub amplitude: f64,
    pub amplitude_over_a0: f64,
    pub applicable: bool,
    /// The model's eta at the run's amplitude; null when not applicable.
    pub eta_model: Option<f64>,
    pub collision_phase: Option<f64>,
    /// Why the model does not apply (null when it does).
    pub reason: Option<String>,
    /// Measured steady eta.
    pub eta_measured: Option<f64>,
    /// eta_measured - eta_model.
    pub eta_difference: Option<f64>,
    /// Range of the centre of mass relative to the box over the steady periods, m: the distance a
    /// packed lump travels, so a second measure of L_g in collect-and-collide.
    pub com_range: Option<f64>,
    /// The gap from the grains' volume at the default random-packing fraction 0.60, m.
    pub gap_packing_estimate: f64,
    pub notes: Vec<String>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Analysis {
    pub log: String,
    pub complete: bool,
    pub warnings: Vec<String>,
    pub run: RunSummary,
    pub periods: Vec<Period>,
    pub steady: Option<Steady>,
    /// First steady period's index.
    pub steady_from: Option<u32>,
    pub eta_mean: Option<f64>,
    pub eta_std: Option<f64>,
    pub eta_stderr: Option<f64>,
    /// Mean over the steady periods of eta from the sampled power (the coarse log's figure).
    pub eta_sampled_mean: Option<f64>,
    /// Centre of mass relative to the box, fitted over all steady frames.
    pub com_fit: Option<HarmonicFit>,
    pub regime: String,
    pub regime_confidence: f64,
    pub regime_features: Features,
    pub classification: Classification,
    pub quasi_particle: QuasiParticle,
    /// The effective-gap model from the scene alone, beside the simulated eta (docs/model.md).
    pub effective_gap: EffectiveGap,
    pub engine_check: EngineCheck,
    /// Each cavity on its own (one, the whole, for a plain box). The damper's eta above is
    /// theirs combined: E_diss the sum of their wall work, E_max from the total mass.
    pub cavities: Vec<CavityReport>,
    /// A container on a spring: its decay cycle by cycle (and a forced run's response).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decay: Option<crate::decay::Decay>,
    /// A forced or base-excited spring or structure: the steady response per mode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub response: Option<crate::response::SteadyResponse>,
    /// What the run was estimated to cost against what it took.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost: Option<CostReport>,
    /// Where grains differ: each species, and the dissipation by contact type.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub species: Option<crate::species::SpeciesReport>,
}

/// The effective-gap model of the logged scene, and how far the run is from it.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct EffectiveGap {
    pub eta_model: Option<f64>,
    pub uncertainty: Option<f64>,
    /// Simulated minus model eta.
    pub eta_difference: Option<f64>,
    /// Why there is no model eta.
    pub reason: Option<String>,
    /// Each cavity's model: its lump, the effective gap, A_0 and the peak.
    pub prediction: Option<crate::model::DamperPrediction>,
}

impl EffectiveGap {
    fn of(p: &crate::params::RunParams, eta_mean: Option<f64>) -> EffectiveGap {
        let s = &p.scene;
        if !s.drive.kind.is_sine() {
            return EffectiveGap {
                reason: Some(
                    "a container on a spring or a structure has no prescribed amplitude: the model is \
                     for a driven box (its eta(A) feeds `gdamp predict --response`)"
                        .into(),
                ),
                ..EffectiveGap::default()
            };
        }
        let model = crate::model::ModelCavity::of_layout(s, &p.cavities)
            .and_then(|c| crate::model::predict_damper(s, &c, s.drive.amplitude));
        match model {
            Ok(m) => EffectiveGap {
                eta_model: Some(m.eta),
                uncertainty: Some(m.uncertainty),
                eta_difference: eta_mean.map(|e| e - m.eta),
                reason: None,
                prediction: Some(m),
            },
            Err(e) => EffectiveGap {
                reason: Some(e.to_string()),
                ..EffectiveGap::default()
            },
        }
    }
}

/// One cavity of a multicomponent damper, analysed as a damper of its own.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CavityReport {
    pub index: usize,
    pub box_size: [f64; 3],
    pub particles: usize,
    /// Its grains' mass, kg, and its E_max = 4 m A^2 w^2, J.
    pub mass: f64,
    pub e_max: f64,
    /// Its eta over its own steady periods.
    pub eta_mean: Option<f64>,
    pub eta_std: Option<f64>,
    /// Mean wall work per steady period, J.
    pub work: Option<f64>,
    pub regime: String,
    pub gap_length: f64,
    pub a0: f64,
    pub eta_model: Option<f64>,
}

impl CavityReport {
    fn of(index: usize, a: &Analysis) -> CavityReport {
        let steady: Vec<f64> = match a.steady_from {
            Some(from) => a
                .periods
                .iter()
                .filter(|p| p.index >= from)
                .map(|p| p.work)
                .collect(),
            None => Vec::new(),
        };
        CavityReport {
            index,
            box_size: a.run.box_size,
            particles: a.run.particles,
            mass: a.run.total_mass,
            e_max: a.run.e_max,
            eta_mean: a.eta_mean,
            eta_std: a.eta_std,
            work: mean(steady.iter().copied()),
            regime: a.regime.clone(),
            gap_length: a.quasi_particle.gap_length,
            a0: a.quasi_particle.a0,
            eta_model: a.quasi_particle.eta_model,
        }
    }
}

/// The q-quantile (0..1) of `x` (sorted copy, nearest rank).
fn quantile(x: &[f64], q: f64) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    let mut v = x.to_vec();
    v.sort_unstable_by(f64::total_cmp);
    let i = ((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1);
    Some(v[i])
}

fn mean(x: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = x.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// Analyses a recording: the whole damper, and each cavity on its own.
pub fn analyse(rec: &Recording) -> Analysis {
    let mut whole = analyse_one(rec);
    whole.effective_gap = EffectiveGap::of(&rec.params, whole.eta_mean);
    whole.decay = crate::decay::decay(rec);
    whole.response = crate::response::steady_response(rec);
    whole.cost = rec.cost.clone();
    whole.species = crate::species::species_report(rec, |r| {
        let a = analyse_one(r);
        crate::species::SpeciesMotion {
            com_mean: a.com_fit.as_ref().map(|f| f.mean),
            com_amplitude: a
                .com_fit
                .as_ref()
                .and_then(|f| f.harmonics.first().map(|h| h.amplitude)),
            regime: a.regime,
            regime_confidence: a.regime_confidence,
        }
    });
    if rec.cavities.is_empty() {
        whole.cavities = vec![CavityReport::of(0, &whole)];
        return whole;
    }
    let parts: Vec<Analysis> = rec.cavities.iter().map(analyse_one).collect();
    whole.cavities = parts
        .iter()
        .enumerate()
        .map(|(k, a)| CavityReport::of(k, a))
        .collect();
    // the whole container's gap and regime mean nothing: each cavity has its own
    let regimes: Vec<&str> = parts.iter().map(|a| a.regime.as_str()).collect();
    if regimes.iter().any(|r| *r != regimes[0]) {
        whole.regime = "mixed".into();
        whole.regime_confidence = f64::NAN;
    } else {
        whole.regime = regimes[0].into();
        whole.regime_confidence = parts
            .iter()
            .map(|a| a.regime_confidence)
            .fold(f64::INFINITY, f64::min);
    }
    let q = &mut whole.quasi_particle;
    let model = combined_model(
        &parts
            .iter()
            .map(|a| (a.run.total_mass, a.quasi_particle.eta_model))
            .collect::<Vec<_>>(),
    );
    q.gap_source = GapSource::Cavities;
    q.gap_length = f64::NAN;
    q.a0 = f64::NAN;
    q.amplitude_over_a0 = f64::NAN;
    q.layer_thickness = f64::NAN;
    q.layer_solid_fraction = f64::NAN;
    q.collision_phase = None;
    q.com_range = None;
    q.gap_packing_estimate = f64::NAN;
    q.applicable = model.is_some();
    q.eta_model = model;
    q.reason = parts.iter().enumerate().find_map(|(k, a)| {
        a.quasi_particle
            .reason
            .as_ref()
            .map(|r| format!("cavity {k}: {r}"))
    });
    q.eta_difference = match (model, whole.eta_mean) {
        (Some(m), Some(e)) => Some(e - m),
        _ => None,
    };
    q.notes =
        vec!["the damper's model eta is its cavities' model etas weighted by their mass".into()];
    for (k, a) in parts.iter().enumerate() {
        whole
            .warnings
            .extend(a.warnings.iter().map(|w| format!("cavity {k}: {w}")));
    }
    whole
}

fn analyse_one(rec: &Recording) -> Analysis {
    let p = &rec.params;
    let s = &p.scene;
    let mut warnings = rec.warnings.clone();
    let periods = periods(rec);
    if periods.is_empty() {
        warnings.push(format!(
            "the log holds no whole drive period of /wall samples (last sample at step {}, a period is {} steps)",
            rec.wall.step.last().copied().unwrap_or(0),
            p.steps_per_period
        ));
    }
    if periods.iter().any(|q| !q.work_exact) {
        warnings.push(
            "some period boundaries fall between /wall samples (wall samples per period do not divide the steps \
             per period): their work is interpolated between neighbouring samples"
                .into(),
        );
    }
    if !rec.complete {
        if let Some(last) = periods.last() {
            warnings.push(format!(
                "incomplete log: analysed {} whole periods, up to t = {:.6} s",
                periods.len(),
                last.t_end
            ));
        }
    }
    let etas: Vec<f64> = periods.iter().map(|q| q.eta).collect();
    let steady = detect(&etas);
    let steady_periods: &[Period] = match &steady {
        Some(st) => &periods[st.start..],
        None => &[],
    };
    let steady_from_step = steady_periods.first().map(|q| q.step_start).unwrap_or(0);
    let steady_to_step = steady_periods
        .last()
        .map(|q| q.step_end)
        .unwrap_or(u64::MAX);

    // the centre of mass over all steady frames
    let f = &rec.frames;
    let idx: Vec<usize> = (0..f.len())
        .filter(|&i| f.step[i] >= steady_from_step && f.step[i] < steady_to_step)
        .collect();
    let t: Vec<f64> = idx.iter().map(|&i| f.time[i]).collect();
    let u: Vec<f64> = idx
        .iter()
        .map(|&i| f.com_relative(s.drive.axis.index(), i))
        .collect();
    let com_fit = fit_harmonics(&t, &u, s.omega(), HARMONICS);

    // the packed layer and the gap
    let mut notes = Vec::new();
    let slabs: Vec<f64> = idx.iter().map(|&i| f.slab_thickness[i]).collect();
    let slabs = if slabs.is_empty() {
        f.slab_thickness.clone()
    } else {
        slabs
    };
    let estimate_layer = packed_layer_thickness(s, &p.cavity_layout(), quasi::DEFAULT_PACKING);
    let gap_packing_estimate = p.length() - estimate_layer;
    let (layer, fraction) = match quantile(&slabs, LAYER_QUANTILE) {
        Some(h) => (h, p.grains_volume() / (h * p.cross_section())),
        None => {
            notes.push("the log holds no particle frames: the layer cannot be measured".into());
            (f64::NAN, f64::NAN)
        }
    };
    let eta_mean = steady.as_ref().map(|st| st.mean);
    let com_range = mean(steady_periods.iter().filter_map(|q| q.com_range));

    // regime: the swing is measured against the gap a packed layer would leave, a value of the
    // scene alone, so the classification does not depend on the layer measurement
    let n_steady = steady_periods.len();
    let features = Features {
        com_swing: com_range.map_or(f64::NAN, |r| r / gap_packing_estimate),
        phase_lock: com_fit.as_ref().map_or(f64::NAN, |c| c.r2),
        com_phase_deg: com_fit
            .as_ref()
            .and_then(|c| c.harmonics.first())
            .map(|h| h.phase_deg),
        impulse_top2: mean(steady_periods.iter().map(|q| q.impulse_top2)).unwrap_or(f64::NAN),
        impulse_phase_lock: impulse_phase_lock(rec, steady_from_step, steady_to_step),
        impacts_per_period: mean(steady_periods.iter().map(|q| q.impacts as f64))
            .unwrap_or(f64::NAN),
        wall_contact_fraction: mean(steady_periods.iter().map(|q| q.wall_contact_fraction))
            .unwrap_or(f64::NAN),
        eta_mean: eta_mean.unwrap_or(f64::NAN),
        eta_cv: steady.as_ref().map_or(f64::NAN, |st| {
            if st.mean != 0.0 {
                st.std / st.mean.abs()
            } else {
                f64::NAN
            }
        }),
    };
    let classification = classify(&features);
    if n_steady < 2 {
        warnings.push(format!(
            "only {n_steady} steady periods: the regime and the statistics are uncertain"
        ));
    }

    // the gap: measured where the grains travel as a lump, estimated where they do not
    let lump = classification.regime == "collect-and-collide";
    let split_lump = !s.container.obstacles.is_empty();
    let (gap, gap_source) = if let (true, true, Some(range)) = (lump, split_lump, com_range) {
        notes.push(format!(
            "the cavity has obstacles, which split the lump: the densest slab ({:.2} mm) is no \
             layer, so the gap is the centre of mass's travel, {:.2} mm",
            layer * 1e3,
            range * 1e3
        ));
        (range, GapSource::CentreOfMassRange)
    } else if lump && layer.is_finite() && layer < p.length() {
        if fraction < RANDOM_LOOSE_PACKING {
            notes.push(format!(
                "the lump is looser than a random packing: solid fraction {fraction:.2} (random loose packing is \
                 {RANDOM_LOOSE_PACKING}), so its layer is thicker and its gap shorter than a packing estimate gives"
            ));
        }
        (p.length() - layer, GapSource::Frames)
    } else {
        if !lump {
            notes.push(format!(
                "no lump forms in a {} run: the densest slab seen ({:.2} mm, solid fraction {fraction:.2}) is no packed \
                 layer, so the gap is the one a layer at solid fraction {} would leave",
                classification.regime,
                layer * 1e3,
                quasi::DEFAULT_PACKING
            ));
        }
        (gap_packing_estimate, GapSource::PackingEstimate)
    };
    let model = quasi::model_eta(gap, s.drive.amplitude);
    let a0 = optimum_amplitude(gap);

    // against the engine
    let diffs: Vec<f64> = periods
        .iter()
        .filter_map(|q| Some((q.eta_wall? - q.eta_engine?).abs()))
        .collect();
    let engine_check = EngineCheck {
        periods_compared: diffs.len(),
        max_eta_difference: diffs.iter().copied().fold(0.0, f64::max),
        e_max_relative_difference: p.e_max_logged.map(|e| ((s.e_max() - e) / s.e_max()).abs()),
    };

    let quasi_particle = QuasiParticle {
        layer_thickness: layer,
        layer_solid_fraction: fraction,
        gap_source,
        gap_length: gap,
        a0,
        amplitude: s.drive.amplitude,
        amplitude_over_a0: s.drive.amplitude / a0,
        applicable: model.eta().is_some(),
        eta_model: model.eta(),
        collision_phase: model.phase(),
        reason: model.reason().map(str::to_string),
        eta_measured: eta_mean,
        eta_difference: match (&model, eta_mean) {
            (ModelEta::Applicable { eta, .. }, Some(m)) => Some(m - eta),
            _ => None,
        },
        com_range,
        gap_packing_estimate,
        notes,
    };
    Analysis {
        log: rec.path.clone(),
        complete: rec.complete,
        warnings,
        run: RunSummary {
            name: s.name.clone(),
            axis: s.drive.axis.name().into(),
            amplitude: s.drive.amplitude,
            frequency: s.drive.frequency,
            box_size: s.container.size,
            mesh_cavity: p.mesh().map(|m| [m.volume, m.free_length]),
            particles: s.particles.count,
            radius: s.particles.radius,
            restitution: s.material.restitution,
            friction: s.material.friction,
            total_mass: s.total_mass(),
            e_max: s.e_max(),
            dt: p.dt,
            steps_per_period: p.steps_per_period,
            wall_samples: rec.wall.len(),
            frames: rec.frames.len(),
            energy_samples: rec.energy.step.len(),
        },
        steady_from: steady_periods.first().map(|q| q.index),
        eta_mean,
        eta_std: steady.as_ref().map(|st| st.std),
        eta_stderr: steady.as_ref().map(|st| st.stderr),
        eta_sampled_mean: mean(steady_periods.iter().map(|q| q.eta_sampled)),
        steady,
        com_fit,
        regime: classification.regime.clone(),
        regime_confidence: classification.confidence,
        regime_features: features,
        classification,
        quasi_particle,
        effective_gap: EffectiveGap::default(),
        engine_check,
        periods,
        cavities: Vec::new(),
        decay: None,
        response: None,
        cost: None,
        species: None,
    }
}

//! Reading a log into columns: /wall samples, per-frame reductions of /particles (the grains'
//! positions are reduced as they stream by and not kept), /energy, the engine's /period
//! summaries. Through gdamp-record only.

use std::path::Path;

use gdamp_record::{
    EnergySample, GdampMessage, LogReader, Messages, ParticleFrame, PeriodSummary, WallSample,
};

use gdamp_scene::RunMetadata;
use serde::Serialize;

use crate::error::{Error, Result};

use crate::params::RunParams;

/// Fraction of the grains the densest slab of a frame must hold (the rest may be strays).
pub const SLAB_FRACTION: f64 = 0.95;

/// /wall as columns; the drive-axis components where a vector is reduced to one number.
#[derive(Clone, Debug, Default)]
pub struct WallColumns {
    pub step: Vec<u64>,
    pub time: Vec<f64>,
    /// Box displacement and velocity along the drive axis.
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    /// Force of all walls on the granulate, N.
    pub force: Vec<[f64; 3]>,
    /// Drive-axis force of the face at the negative / positive end of the drive axis, N.
    pub face_minus: Vec<f64>,
    pub face_plus: Vec<f64>,
    /// Exact cumulative wall work since t = 0, J.
    pub work: Vec<f64>,
    /// Exact cumulative drive-axis impulse since t = 0, N s.
    pub impulse: Vec<f64>,
    pub contacts: Vec<u32>,
}

impl WallColumns {
    pub fn len(&self) -> usize {
        self.step.len()
    }
    pub fn is_empty(&self) -> bool {
        self.step.is_empty()
    }
    /// Index of the sample at `step`, if there is one.
    pub fn at_step(&self, step: u64) -> Option<usize> {
        self.step.binary_search(&step).ok()
    }
}

/// /particles reduced to what the analysis uses, one row per frame.
#[derive(Clone, Debug, Default)]
pub struct FrameColumns {
    pub step: Vec<u64>,
    pub time: Vec<f64>,
    /// Centre of mass of the granulate, world frame, m.
    pub com: Vec<[f64; 3]>,
    /// Box centre along the drive axis, world frame, m.
    pub box_centre: Vec<f64>,
    /// Drive-axis thickness of the thinnest slab that holds [`SLAB_FRACTION`] of the grains,
    /// scaled to all of them and including the grains' diameter, m.
    pub slab_thickness: Vec<f64>,
}

impl FrameColumns {
    pub fn len(&self) -> usize {
        self.step.len()
    }
    pub fn is_empty(&self) -> bool {
        self.step.is_empty()
    }
    /// Centre of mass relative to the box centre along the drive axis, m.
    pub fn com_relative(&self, axis: usize, i: usize) -> f64 {
        self.com[i][axis] - self.box_centre[i]
    }
}

/// /energy as columns.
#[derive(Clone, Debug, Default)]
pub struct EnergyColumns {
    pub step: Vec<u64>,
    pub time: Vec<f64>,
    /// Translational + rotational kinetic energy, J.
    pub kinetic: Vec<f64>,
    /// Total dissipated energy since t = 0, J.
    pub dissipated: Vec<f64>,
}

/// Walls whose per-wall values a column sums: all of a group, and those pushing along +axis
/// (`minus`: the face at the negative end) and along -axis (`plus`).
struct WallGroup {
    all: Vec<usize>,
    minus: Vec<usize>,
    plus: Vec<usize>,
}

/// Everything read from one log.
#[derive(Clone, Debug)]
pub struct Recording {
    pub path: String,
    pub params: RunParams,
    pub wall: WallColumns,
    pub frames: FrameColumns,
    pub energy: EnergyColumns,
    /// The engine's own per-period numbers.
    pub periods: Vec<PeriodSummary>,
    pub complete: bool,
    /// Problems that did not stop the analysis (a truncated log, a damaged channel).
    pub warnings: Vec<String>,
    /// With several cavities, each as a recording of its own: its walls' samples, its grains'
    /// frames, its geometry and mass (no /energy or engine periods); empty for one box.
    pub cavities: Vec<Recording>,
    /// The run's cost: estimated before it started, and as it ran (None in logs written
    /// before estimates, or for a cavity's part).
    pub cost: Option<CostReport>,
    /// Where grains differ: each species as a recording of its own (the whole's /wall, its
    /// grains' frames: for its centre of mass and regime), in the scene's order.
    pub species: Vec<(String, Recording)>,
    /// The run's `gdamp.contacts` record: energy dissipated by contact type, and "total".
    pub contacts: Option<std::collections::BTreeMap<String, String>>,
}

/// Reads every message of one channel; a damaged channel keeps what came before the damage
/// (and says so in `warnings`).
pub fn read_all<T: GdampMessage>(
    msgs: Messages<'_, T>,
    warnings: &mut Vec<String>,
    mut f: impl FnMut(T),
) {
    for m in msgs {
        match m {
            Ok(m) => f(m),
            // a damaged chunk is skipped and said; the rest is analysed
            Err(e @ gdamp_record::Error::SkippedChunk { .. }) => {
                warnings.push(format!("{}: {e}", T::TOPIC));
            }
            Err(e) => {
                warnings.push(format!("{}: reading stopped at damage: {e}", T::TOPIC));
                break;
            }
        }
    }
}

/// A log opened, before any channel is read.
pub struct Opened {
    pub log: LogReader,
    /// Its `gdamp` record, and what the analysis takes from it.
    pub meta: RunMetadata,
    pub params: RunParams,
    /// The warnings so far (a log cut short).
    pub warnings: Vec<String>,
}

/// Opens the log at `path` and reads what was run from its metadata, with the errors `read`
/// gives before it reads any channel.
pub fn open(path: &Path) -> Result<Opened> {
    let log = LogReader::open(path)?;
    let mut warnings = Vec::new();
    if let Some(r) = log.recovery() {
        warnings.push(format!("{}: {r}; analysing what it holds", path.display()));
    }
    let meta = log.metadata().ok_or_else(|| match log.recovery() {
        Some(r) => Error::Scene(format!(
            "{} is damaged before its gdamp metadata record, which says what was run: {r}",
            path.display()
        )),
        None => Error::Scene(format!(
            "{} has no gdamp metadata record: it was not written by gdamp run",
            path.display()
        )),
    })?;
    let at = |e: &dyn std::fmt::Display| Error::Scene(format!("{}: {e}", path.display()));
    let meta = RunMetadata::from_map(meta).map_err(|e| at(&e))?;
    let params = RunParams::from_metadata(&meta).map_err(|e| at(&e))?;
    Ok(Opened {
        log,
        meta,
        params,
        warnings,
    })
}

/// Opens and reads the log at `path`.
pub fn read(path: impl AsRef<Path>) -> Result<Recording> {
    let path = path.as_ref();
    let Opened {
        log,
        meta,
        params,
        mut warnings,
    } = open(path)?;
    let axis = params.axis();
    let walls = &params.walls;
    let cavities = &params.cavities;
    let split = cavities.len() > 1;

    // which walls a sample's per-wall values are summed over: all of them, and each cavity's;
    // of those, the ones that push the granulate along +axis and along -axis
    let group = |region: Option<u32>| -> WallGroup {
        let ids = |keep: &dyn Fn(&gdamp_scene::metadata::WallInfo) -> bool| -> Vec<usize> {
            (0..walls.len())
                .filter(|&id| region.is_none_or(|r| walls[id].region == r) && keep(&walls[id]))
                .collect()
        };
        WallGroup {
            all: ids(&|_| true),
            minus: ids(&|w| w.normal[axis] > 0.5),
            plus: ids(&|w| w.normal[axis] < -0.5),
        }
    };
    let whole = group(None);
    let parts: Vec<WallGroup> = if split {
        (0..cavities.len() as u32).map(|k| group(Some(k))).collect()
    } else {
        Vec::new()
    };

    let mut wall = WallColumns::default();
    let mut cavity_wall = vec![WallColumns::default(); parts.len()];
    let mut unsplit = 0usize;
    read_all(log.wall(..), &mut warnings, |w: WallSample| {
        if w.force.len() != 3 || w.impulse.len() != 3 {
            return;
        }
        if wall.step.last().is_some_and(|&s| s >= w.step) {
            return; // keep steps strictly increasing (a repeated sample adds nothing)
        }
        let axis_force = |ids: &[usize]| -> f64 {
            ids.iter()
                .map(|&id| w.wall_force.get(3 * id + axis).copied().unwrap_or(0.0))
                .sum()
        };
        let push = |c: &mut WallColumns,
                    g: &WallGroup,
                    force: [f64; 3],
                    work: f64,
                    impulse: f64,
                    contacts: u32| {
            c.step.push(w.step);
            c.time.push(w.time);
            c.position.push(w.position);
            c.velocity.push(w.velocity);
            c.force.push(force);
            c.face_minus.push(axis_force(&g.minus));
            c.face_plus.push(axis_force(&g.plus));
            c.work.push(work);
            c.impulse.push(impulse);
            c.contacts.push(contacts);
        };
        push(
            &mut wall,
            &whole,
            [w.force[0], w.force[1], w.force[2]],
            w.work,
            w.impulse[axis],
            w.contacts,
        );
        let n = walls.len();
        if split {
            if w.wall_work.len() != n
                || w.wall_impulse.len() != 3 * n
                || w.wall_contacts.len() != n
                || w.wall_force.len() != 3 * n
            {
                unsplit += 1;
                return;
            }
            for (columns, g) in cavity_wall.iter_mut().zip(&parts) {
                let ids = &g.all;
                let force = [0, 1, 2].map(|d| ids.iter().map(|&id| w.wall_force[3 * id + d]).sum());
                let work = ids.iter().map(|&id| w.wall_work[id]).sum();
                let impulse = ids.iter().map(|&id| w.wall_impulse[3 * id + axis]).sum();
                let contacts = ids.iter().map(|&id| w.wall_contacts[id]).sum();
                push(columns, g, force, work, impulse, contacts);
            }
        }
    });
    if unsplit > 0 {
        warnings.push(format!(
            "/wall: {unsplit} samples lack per-wall work, impulse or contacts, so the cavities cannot be told apart there"
        ));
    }

    let mut frames = FrameColumns::default();
    let mut cavity_frames = vec![FrameColumns::default(); cavity_wall.len()];
    let mut scratch = Vec::new();
    // where grains differ, each species' grains: a range, as the scene lists them
    let grains = params.scene.grains();
    let mut species_ranges = Vec::new();
    for k in grains.iter().flat_map(|g| &g.kinds) {
        let first = species_ranges
            .last()
            .map_or(0, |r: &std::ops::Range<usize>| r.end);
        species_ranges.push(first..first + k.count);
    }
    let mut species_frames = vec![FrameColumns::default(); species_ranges.len()];
    let mut bad_frames = 0usize;
    read_all(log.frames(..), &mut warnings, |f: ParticleFrame| {
        if frames.step.last().is_some_and(|&s| s >= f.step) {
            return;
        }
        let Some((com, slab)) = reduce_frame(&f, axis, 0..f.positions().len(), &mut scratch) else {
            bad_frames += 1;
            return;
        };
        let centre = f.box_centre.get(axis).copied().unwrap_or(0.0);
        let push = |c: &mut FrameColumns, com, box_centre, slab| {
            c.step.push(f.step);
            c.time.push(f.time);
            c.com.push(com);
            c.box_centre.push(box_centre);
            c.slab_thickness.push(slab);
        };
        push(&mut frames, com, centre, slab);
        for (columns, range) in species_frames.iter_mut().zip(&species_ranges) {
            if let Some((com, slab)) = reduce_frame(&f, axis, range.clone(), &mut scratch) {
                push(columns, com, centre, slab);
            }
        }
        for (columns, c) in cavity_frames.iter_mut().zip(cavities) {
            if let Some((com, slab)) =
                reduce_frame(&f, axis, c.first..c.first + c.count, &mut scratch)
            {
                push(columns, com, centre + c.centre[axis], slab);
            }
        }
    });
    if bad_frames > 0 {
        warnings.push(format!(
            "/particles: {bad_frames} frames without particles or box centre were skipped"
        ));
    }

    let mut energy = EnergyColumns::default();
    read_all(log.energy(..), &mut warnings, |e: EnergySample| {
        if energy.step.last().is_some_and(|&s| s >= e.step) {
            return;
        }
        energy.step.push(e.step);
        energy.time.push(e.time);
        energy
            .kinetic
            .push(e.kinetic_translational + e.kinetic_rotational);
        energy.dissipated.push(e.dissipated());
    });

    let mut periods = Vec::new();
    read_all(log.periods(), &mut warnings, |p| periods.push(p));

    if wall.is_empty() {
        // a damaged log says where, not "no samples"
        return Err(Error::TooShort(if warnings.is_empty() {
            format!(
                "{} holds no /wall samples: nothing to analyse (output.wall_per_period = 0?)",
                path.display()
            )
        } else {
            format!(
                "{} holds no readable /wall sample: {}{}",
                path.display(),
                warnings[0],
                match warnings.len() {
                    1 => String::new(),
                    n => format!(" (and {} more like it)", n - 1),
                }
            )
        }));
    }
    let complete = log.is_complete();
    let path = path.display().to_string();
    // a part of the run (a cavity, a species): its walls' samples and its grains' frames alone
    let part = |params: RunParams, wall: WallColumns, frames: FrameColumns| Recording {
        path: path.clone(),
        params,
        wall,
        frames,
        energy: EnergyColumns::default(),
        periods: Vec::new(),
        complete,
        warnings: Vec::new(),
        cavities: Vec::new(),
        cost: None,
        species: Vec::new(),
        contacts: None,
    };
    let cavities = cavity_wall
        .into_iter()
        .zip(cavity_frames)
        .zip(&params.cavities)
        .map(|((wall, frames), c)| part(params.cavity(c.index), wall, frames))
        .collect();
    let species = grains
        .iter()
        .flat_map(|g| &g.kinds)
        .zip(species_frames)
        .map(|(k, frames)| (k.name.clone(), part(params.clone(), wall.clone(), frames)))
        .collect();
    let contacts = log
        .metadata_records()
        .iter()
        .find(|(name, _)| name == gdamp_record::CONTACTS_METADATA_NAME)
        .map(|(_, m)| m.clone());
    let cost = cost_report(&log, &meta, &mut warnings);
    Ok(Recording {
        path,
        params,
        wall,
        frames,
        energy,
        periods,
        complete,
        warnings,
        cavities,
        cost,
        species,
        contacts,
    })
}

/// The estimate the log's metadata carries beside what the run took (its `gdamp.cost` record,
/// absent when the run was killed, and the file's size).
fn cost_report(
    log: &LogReader,
    meta: &RunMetadata,
    warnings: &mut Vec<String>,
) -> Option<CostReport> {
    let estimate = match gdamp_record::cost::Estimate::from_json(meta.estimate.as_deref()?) {
        Ok(e) => e,
        Err(e) => {
            warnings.push(e);
            return None;
        }
    };
    let cost = log
        .metadata_records()
        .iter()
        .find(|(name, _)| name == gdamp_record::COST_METADATA_NAME)
        .and_then(
            |(_, m)| match gdamp_record::cost::RunCost::from_metadata(m) {
                Ok(c) => Some(c),
                Err(e) => {
                    warnings.push(e);
                    None
                }
            },
        );
    Some(CostReport::new(estimate, cost, log.size()))
}

/// Centre of mass and densest-slab thickness of grains `grains` of one frame (None if it has
/// none of them or no box centre). Grains are weighted by r^3 (equal density).
fn reduce_frame(
    f: &ParticleFrame,
    axis: usize,
    grains: std::ops::Range<usize>,
    scratch: &mut Vec<f64>,
) -> Option<([f64; 3], f64)> {
    let all = f.positions();
    if grains.end > all.len() || grains.is_empty() || f.box_centre.len() != 3 {
        return None;
    }
    let first = grains.start;
    let pos = &all[grains];
    let mut sum = [0.0f64; 3];
    let mut mass = 0.0f64;
    scratch.clear();
    let mut rmax = 0.0f64;
    for (k, p) in pos.iter().enumerate() {
        let r = f.radius_of(first + k) as f64;
        let m = r * r * r;
        for d in 0..3 {
            sum[d] += m * p[d] as f64;
        }
        mass += m;
        rmax = rmax.max(r);
        scratch.push(p[axis] as f64);
    }
    if mass.is_nan() || mass <= 0.0 {
        return None;
    }
    let com = sum.map(|s| s / mass);
    Some((com, densest_slab(scratch, rmax)))
}

/// Thickness of the thinnest slab (along one axis) holding [`SLAB_FRACTION`] of the centres,
/// scaled up to all of them (centres spread evenly over a layer), plus a diameter.
pub fn densest_slab(coords: &mut [f64], radius: f64) -> f64 {
    let n = coords.len();
    coords.sort_unstable_by(f64::total_cmp);
    let m = ((SLAB_FRACTION * n as f64).ceil() as usize).clamp(1, n);
    let span = (0..=n - m)
        .map(|j| coords[j + m - 1] - coords[j])
        .fold(f64::INFINITY, f64::min);
    let scale = if m > 1 {
        (n - 1) as f64 / (m - 1) as f64
    } else {
        1.0
    };
    span * scale + 2.0 * radius
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slab_of_an_even_layer_is_its_thickness() {
        // 200 centres spread evenly over [0, 8 mm] of grains of radius 1 mm: a 10 mm layer
        let mut c: Vec<f64> = (0..200).map(|i| 0.008 * i as f64 / 199.0).collect();
        let h = densest_slab(&mut c, 0.001);
        assert!((h - 0.010).abs() < 1e-12, "{h}");
        // the same layer plus 5 strays far away: the strays do not count
        let mut c2: Vec<f64> = (0..200)
            .map(|i| 0.008 * i as f64 / 199.0)
            .chain((0..5).map(|k| 0.03 + 0.001 * k as f64))
            .collect();
        let h2 = densest_slab(&mut c2, 0.001);
        assert!((h2 - 0.010).abs() < 0.001, "{h2}");
    }
}

/// A run's estimated cost against its actual one; each ratio is actual / estimated.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CostReport {
    pub estimate: gdamp_record::cost::Estimate,
    /// None when the run did not finish its log (killed): only its size is known.
    pub actual: Option<gdamp_record::cost::RunCost>,
    pub log_bytes: u64,
    /// Actual over estimated: wall time per period, log bytes per period, steps per period.
    pub wall_time_ratio: Option<f64>,
    pub log_bytes_ratio: Option<f64>,
    pub steps_ratio: Option<f64>,
}

impl CostReport {
    pub fn new(
        estimate: gdamp_record::cost::Estimate,
        actual: Option<gdamp_record::cost::RunCost>,
        log_bytes: u64,
    ) -> CostReport {
        // per period: a run stopped early (a plan met, a failure) is compared for what it ran
        let per = |x: f64, periods: u32| x / periods.max(1) as f64;
        let planned = estimate.periods;
        let ratio = |a: f64, e: f64| (e > 0.0).then(|| a / e);
        let wall_time_ratio = actual.and_then(|c| {
            ratio(
                per(c.wall_seconds, c.periods),
                per(estimate.wall_seconds, planned),
            )
        });
        let steps_ratio = actual
            .and_then(|c| ratio(per(c.steps as f64, c.periods), per(estimate.steps, planned)));
        let log_bytes_ratio = actual.and_then(|c| {
            ratio(
                per(log_bytes as f64, c.periods),
                per(estimate.log_bytes, planned),
            )
        });
        CostReport {
            estimate,
            actual,
            log_bytes,
            wall_time_ratio,
            log_bytes_ratio,
            steps_ratio,
        }
    }
}

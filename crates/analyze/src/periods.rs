//! Per drive period: dissipation (exact and from sampled power), efficiency, centre-of-mass
//! oscillation, impacts, peak wall force, kinetic energy. Period k runs from step
//! round(k * steps_per_period) to round((k + 1) * steps_per_period), as in the engine; /wall
//! samples are matched to the boundaries by step.

use serde::Serialize;

use crate::fit::{fit_harmonics, HarmonicFit};
use crate::load::Recording;

/// Harmonics fitted to the centre of mass: the fundamental and the next two.
pub const HARMONICS: usize = 3;
/// Impulse increments below this fraction of M A w count as no contact (friction noise).
pub const IMPULSE_FLOOR: f64 = 1e-6;
/// Gaps without impulse shorter than this fraction of a period do not end an impact (a loose
/// lump hits a wall as a burst of grain contacts).
pub const IMPACT_MERGE: f64 = 0.05;

/// One drive period.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Period {
    pub index: u32,
    pub step_start: u64,
    pub step_end: u64,
    pub t_start: f64,
    pub t_end: f64,
    /// Dissipated energy from the exact cumulative wall work, J: the engine's /period record
    /// when the log has one, else the /wall samples' at the boundaries.
    pub work: f64,
    /// Whether the work is exact: from /period, or both boundaries had a /wall sample
    /// (otherwise it is interpolated between samples).
    pub work_exact: bool,
    /// The same from the sampled v_wall * F, trapezoid rule, J.
    pub work_sampled: f64,
    pub e_max: f64,
    /// work / e_max.
    pub eta: f64,
    /// work_sampled / e_max.
    pub eta_sampled: f64,
    /// The engine's eta for this period (/period), if logged.
    pub eta_engine: Option<f64>,
    /// eta from the /wall samples' cumulative work, when both boundaries have one: what the
    /// engine check compares with `eta_engine`.
    pub eta_wall: Option<f64>,
    /// Wall samples in the period (both ends).
    pub wall_samples: usize,
    /// Impacts: runs of sample intervals over which the exact drive-axis impulse grows with one
    /// sign (each sign is one wall), ended by a change of sign or a gap without impulse longer
    /// than [`IMPACT_MERGE`] of a period.
    pub impacts: u32,
    /// Fraction of the period's drive-axis impulse delivered by its two largest impacts.
    pub impulse_top2: f64,
    /// Largest sampled |F| of the walls on the granulate, N.
    pub peak_force: f64,
    /// Fraction of wall samples with at least one particle-wall contact.
    pub wall_contact_fraction: f64,
    /// Mean kinetic energy (translational + rotational) over the period's /energy samples, J.
    pub kinetic_mean: Option<f64>,
    /// Centre of mass relative to the box centre along the drive axis: fitted harmonics.
    pub com: Option<HarmonicFit>,
    /// Its range (max - min) over the period's frames, m.
    pub com_range: Option<f64>,
    pub frames: usize,
}

impl Period {
    /// Fundamental amplitude of the centre-of-mass fit, m.
    pub fn com_amplitude(&self, order: usize) -> Option<f64> {
        self.com
            .as_ref()
            .and_then(|f| f.harmonics.get(order - 1))
            .map(|h| h.amplitude)
    }
    pub fn com_phase(&self, order: usize) -> Option<f64> {
        self.com
            .as_ref()
            .and_then(|f| f.harmonics.get(order - 1))
            .map(|h| h.phase_deg)
    }
}

/// Cumulative work at `step`: the sample's value, or linear in step between the neighbours.
fn work_at(rec: &Recording, step: u64) -> Option<(f64, bool)> {
    let w = &rec.wall;
    if let Some(i) = w.at_step(step) {
        return Some((w.work[i], true));
    }
    let j = w.step.partition_point(|&s| s < step);
    if j == 0 || j >= w.len() {
        return None;
    }
    let (s0, s1) = (w.step[j - 1] as f64, w.step[j] as f64);
    let f = (step as f64 - s0) / (s1 - s0);
    Some((w.work[j - 1] + f * (w.work[j] - w.work[j - 1]), false))
}

/// Index range [lo, hi) of sorted `steps` within [a, b] (both ends included).
fn range_incl(steps: &[u64], a: u64, b: u64) -> (usize, usize) {
    (
        steps.partition_point(|&s| s < a),
        steps.partition_point(|&s| s <= b),
    )
}

/// The engine's /period record of the stretch b0..b1, if the log has one.
fn engine_record(
    rec: &Recording,
    b0: u64,
    b1: u64,
) -> Option<&gdamp_record::messages::PeriodSummary> {
    rec.periods
        .iter()
        .find(|q| q.step_start == b0 && q.step_end == b1)
}

/// All whole periods the log covers.
pub fn periods(rec: &Recording) -> Vec<Period> {
    let p = &rec.params;
    let s = &p.scene;
    let w = &rec.wall;
    let (Some(&first), Some(&last)) = (w.step.first(), w.step.last()) else {
        return Vec::new();
    };
    let e_max = s.e_max();
    let omega = s.omega();
    let mut out = Vec::new();
    let mut k = (first as f64 / p.steps_per_period).floor() as u64;
    while p.boundary(k) < first {
        k += 1;
    }
    loop {
        let (b0, b1) = (p.boundary(k), p.boundary(k + 1));
        // a period the /wall samples stop short of still counts when the engine recorded it
        if b1 > last && engine_record(rec, b0, b1).is_none() {
            break;
        }
        let window = Window {
            index: k as u32,
            step_start: b0,
            step_end: b1,
            omega,
            t_origin: 0.0,
            steps: p.steps_per_period,
            e_max,
        };
        let Some(period) = window.measure(rec) else {
            break;
        };
        out.push(period);
        k += 1;
    }
    out
}

/// A stretch of the log measured as a period is: a drive period, or one cycle of a container
/// on a spring (its own length and frequency; times in the fit counted from `t_origin`).
#[derive(Clone, Copy, Debug)]
pub struct Window {
    pub index: u32,
    pub step_start: u64,
    pub step_end: u64,
    /// Angular frequency of the harmonic fit, rad/s.
    pub omega: f64,
    /// Time the fit's phases are counted from, s (0: the drive's own phase).
    pub t_origin: f64,
    /// Its length in steps (what the impact merge gap is a fraction of).
    pub steps: f64,
    /// The energy eta is measured against, J.
    pub e_max: f64,
}

impl Window {
    /// The window's measures, or None when the log does not reach both ends.
    pub fn measure(&self, rec: &Recording) -> Option<Period> {
        let p = &rec.params;
        let s = &p.scene;
        let w = &rec.wall;
        let (b0, b1, omega, e_max) = (self.step_start, self.step_end, self.omega, self.e_max);
        let momentum = s.total_mass() * s.drive.amplitude * s.omega();
        let floor = IMPULSE_FLOOR * momentum;
        let record = engine_record(rec, b0, b1);
        let wall_work = match (work_at(rec, b0), work_at(rec, b1)) {
            (Some((w0, x0)), Some((w1, x1))) => Some((w1 - w0, x0 && x1)),
            _ => None,
        };
        let (work, work_exact) = match (record, wall_work) {
            (Some(q), _) => (q.work, true),
            (None, Some(w)) => w,
            (None, None) => return None,
        };
        let (lo, hi) = range_incl(&w.step, b0, b1);
        // trapezoid of the sampled power v_wall * F along the drive axis
        let power = |i: usize| w.velocity[i] * w.force[i][s.drive.axis.index()];
        let mut work_sampled = 0.0;
        for i in lo..hi.saturating_sub(1) {
            work_sampled += 0.5 * (power(i) + power(i + 1)) * (w.time[i + 1] - w.time[i]);
        }
        // impacts from the exact impulse increments: a run of intervals pushing one way (one
        // wall), through gaps without impulse shorter than IMPACT_MERGE of a period
        let merge_steps = (IMPACT_MERGE * self.steps) as u64;
        let mut events: Vec<f64> = Vec::new();
        let mut sign = 0i8;
        let mut last_push = 0u64;
        let mut total = 0.0;
        for i in lo..hi.saturating_sub(1) {
            let d = w.impulse[i + 1] - w.impulse[i];
            let sg = if d > floor {
                1
            } else if d < -floor {
                -1
            } else {
                0
            };
            if sg == 0 {
                continue;
            }
            total += d.abs();
            if sg == sign && w.step[i] - last_push <= merge_steps {
                *events.last_mut().expect("an open event") += d.abs();
            } else {
                events.push(d.abs());
            }
            sign = sg;
            last_push = w.step[i + 1];
        }
        events.sort_by(|a, b| b.total_cmp(a));
        let top2 = if total > 0.0 {
            events.iter().take(2).sum::<f64>() / total
        } else {
            0.0
        };
        let peak_force = (lo..hi)
            .map(|i| {
                let f = w.force[i];
                (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt()
            })
            .fold(0.0, f64::max);
        let in_period = hi.saturating_sub(1).max(lo) - lo; // samples [b0, b1)
        let touching = (lo..lo + in_period).filter(|&i| w.contacts[i] > 0).count();
        // kinetic energy
        let (elo, ehi) = range_incl(&rec.energy.step, b0, b1.saturating_sub(1));
        let kinetic_mean = (ehi > elo)
            .then(|| rec.energy.kinetic[elo..ehi].iter().sum::<f64>() / (ehi - elo) as f64);
        // centre of mass relative to the box
        let f = &rec.frames;
        let (flo, fhi) = range_incl(&f.step, b0, b1);
        let t: Vec<f64> = f.time[flo..fhi].iter().map(|t| t - self.t_origin).collect();
        let u: Vec<f64> = (flo..fhi)
            .map(|i| f.com_relative(s.drive.axis.index(), i))
            .collect();
        let fit_hi = if fhi > flo && f.step[fhi - 1] == b1 {
            u.len() - 1
        } else {
            u.len()
        };
        let com = fit_harmonics(&t[..fit_hi], &u[..fit_hi], omega, HARMONICS);
        let com_range = (!u.is_empty()).then(|| {
            u.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - u.iter().copied().fold(f64::INFINITY, f64::min)
        });
        let index = self.index;
        let eta_engine = record.map(|q| q.efficiency);
        let eta_wall = wall_work
            .filter(|&(_, exact)| exact && e_max > 0.0)
            .map(|(w, _)| w / e_max);
        let dt = p.dt;
        Some(Period {
            index,
            step_start: b0,
            step_end: b1,
            t_start: b0 as f64 * dt,
            t_end: b1 as f64 * dt,
            work,
            work_exact,
            work_sampled,
            e_max,
            eta: if e_max > 0.0 { work / e_max } else { 0.0 },
            eta_sampled: if e_max > 0.0 {
                work_sampled / e_max
            } else {
                0.0
            },
            eta_engine,
            eta_wall,
            wall_samples: hi - lo,
            impacts: events.len() as u32,
            impulse_top2: top2,
            peak_force,
            wall_contact_fraction: if in_period > 0 {
                touching as f64 / in_period as f64
            } else {
                0.0
            },
            kinetic_mean,
            com,
            com_range,
            frames: fhi - flo,
        })
    }
}

//! `gdamp design --structure`: for a structure's first mode at its forcing level, the one-box
//! damper (cavity length, fill) whose resonant amplitude is smallest, by harmonic balance on a
//! design table's eta (count x length x amplitude), its winner and the scene's own box then
//! simulated whole on the structure at their predicted resonances.

use std::path::Path;

use serde::Serialize;

use gdamp_analyze::decay::PrescribedPoint;
use gdamp_analyze::design::{amplitude_levels, Band, Cell, Table};
use gdamp_analyze::harmonic::balance;
use gdamp_scene::Scene;

use crate::design_problem::{Context, MAX_FILL};
use crate::plan::{number_text, Plan};
use crate::sweep::{self, Point, Quiet, SweepDir};
use crate::{Error, Local};

/// One damper on the structure.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    pub length: f64,
    pub count: usize,
    pub mass: f64,
    /// The predicted resonance: its frequency (Hz) and the container's amplitude there (m).
    pub peak_frequency: f64,
    pub peak_amplitude: f64,
    /// The same damper simulated on the structure at that frequency (None: not simulated).
    pub simulated_amplitude: Option<f64>,
    pub simulated_steady: Option<bool>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StructureDesign {
    /// The empty structure's resonant amplitude, m, and its frequency, Hz.
    pub empty_peak_amplitude: f64,
    pub empty_peak_frequency: f64,
    pub candidates_scored: usize,
    pub winner: Candidate,
    /// The scene's own box with its grains, for reference.
    pub scene_box: Candidate,
    pub runners_up: Vec<Candidate>,
}

/// eta(A) of one cavity from the table at the table's amplitudes (where it has a value).
fn curve(table: &Table, count: usize, length: f64, amplitudes: &[f64]) -> Vec<PrescribedPoint> {
    amplitudes
        .iter()
        .filter_map(|&a| {
            Some(PrescribedPoint {
                amplitude: a,
                eta: table.eta(count as f64, length, a)?,
                eta_stderr: f64::NAN,
                regime: String::new(),
            })
        })
        .collect()
}

/// The predicted resonance of `scene`'s structure with a damper of `grains` kg and curve
/// `points`: the largest root over frequencies around the first mode.
fn resonance(scene: &Scene, grains: f64, points: &[PrescribedPoint]) -> (f64, f64) {
    let d = scene.structure().expect("a structure scene");
    let f1 = d.modes[0].omega() / (2.0 * std::f64::consts::PI);
    (0..=80)
        .map(|i| {
            let f = f1 * (0.85 + 0.3 * i as f64 / 80.0);
            let w = 2.0 * std::f64::consts::PI * f;
            let amplitude = if points.is_empty() {
                let mut e = d.clone();
                e.forcing_omega = w;
                e.empty_response(w).container.0
            } else {
                let mut e = d.clone();
                e.forcing_omega = w;
                balance(&e, grains, points, w)
                    .roots
                    .last()
                    .map_or(0.0, |r| r.amplitude)
            };
            (f, amplitude)
        })
        .fold((f1, 0.0), |best, p| if p.1 > best.1 { p } else { best })
}

/// Scores every box of the table's counts (up to the scene's grains) and lengths (by
/// `length_step` up to `max_length`), then simulates the winner and the scene's box.
pub fn design(
    base: &Scene,
    table_csv: &Path,
    max_length: f64,
    length_step: f64,
    periods: u32,
    cache: &Path,
    cx: &Context,
) -> Result<StructureDesign, Error> {
    let Some(structure) = base.structure() else {
        return Err("--structure designs for a structure: give a scene with drive.kind = \"structure\" (or \"spring\") and drive.force".into());
    };
    if structure.force == 0.0 && structure.base_amplitude == 0.0 {
        return Err("--structure needs the excitation level: give drive.force (or structure.base_amplitude)".into());
    }
    if !(length_step > 0.0 && max_length > length_step) {
        return Err(format!("--max-length {max_length} and --length-step {length_step}: give a step below the length").into());
    }
    let axis = base.drive.axis.index();
    let across: Vec<usize> = (0..3).filter(|&i| i != axis).collect();
    let size = base.container.size;
    let cell = Cell {
        cross_section: [size[across[0]], size[across[1]]],
        radius: base.particles.radius,
    };
    let text = std::fs::read_to_string(table_csv)
        .map_err(|e| format!("--table {}: {e}", table_csv.display()))?;
    let table = Table::from_csv(cell, &text)
        .map_err(|e| format!("--table {}: {e}", table_csv.display()))?;
    let mut counts: Vec<usize> = table.points.iter().map(|p| p.count).collect();
    counts.sort_unstable();
    counts.dedup();
    counts.retain(|&n| n <= base.particles.count);
    if counts.is_empty() {
        return Err(format!(
            "the table has no count of at most the scene's {} grains",
            base.particles.count
        )
        .into());
    }
    let (lo, hi) = table
        .points
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(a, b), p| {
            (a.min(p.amplitude), b.max(p.amplitude))
        });
    let amplitudes = amplitude_levels(Band::new(lo, hi)?);
    let grain = base.particle_mass();
    let score = |count: usize, length: f64| -> Candidate {
        let points = curve(&table, count, length, &amplitudes);
        let (f, a) = resonance(base, grain * count as f64, &points);
        Candidate {
            length,
            count,
            mass: grain * count as f64,
            peak_frequency: f,
            peak_amplitude: a,
            simulated_amplitude: None,
            simulated_steady: None,
        }
    };
    let mut scored = Vec::new();
    for &count in &counts {
        let mut length =
            (cell.min_length(count as f64, MAX_FILL) / length_step).ceil() * length_step;
        while length <= max_length * (1.0 + 1e-9) {
            let c = score(count, length);
            if c.peak_amplitude > 0.0 {
                scored.push(c);
            }
            length += length_step;
        }
    }
    if scored.is_empty() {
        return Err("no box of the table's counts fits --max-length".into());
    }
    scored.sort_by(|a, b| a.peak_amplitude.total_cmp(&b.peak_amplitude));
    let (ef, ea) = resonance(base, 0.0, &[]);
    let mut winner = scored[0].clone();
    let mut scene_box = score(base.particles.count, size[axis]);
    (cx.say)(&format!(
        "scored {} boxes; simulating the winner ({} grains, {:.0} mm) and the scene's box at their resonances",
        scored.len(),
        winner.count,
        winner.length * 1e3
    ));
    let mut points = Vec::new();
    for (name, c) in [("winner", &winner), ("scene-box", &scene_box)] {
        let mut s = size;
        s[axis] = c.length;
        let overrides = vec![
            format!("container.size=[{}, {}, {}]", s[0], s[1], s[2]),
            format!("particles.count={}", c.count),
            format!("drive.forcing_frequency={}", number_text(c.peak_frequency)),
        ];
        let scene = (cx.load)(&overrides)?;
        let values = overrides
            .iter()
            .map(|o| {
                let (k, v) = o.split_once('=').unwrap_or((o, ""));
                (k.to_string(), v.to_string())
            })
            .collect();
        points.push(Point::new(
            name.into(),
            values,
            scene,
            Plan::Periods(periods),
        ));
    }
    let outcome = sweep::run(cache, &points, &Local::new(None), &Quiet)?;
    for (c, r) in [&mut winner, &mut scene_box]
        .into_iter()
        .zip(outcome.results.iter())
    {
        if let Some(resp) = r.as_ref().and_then(|r| r.response.as_ref()) {
            c.simulated_amplitude = Some(resp.amplitude);
            c.simulated_steady = Some(resp.steady);
        }
    }
    SweepDir::at(cache).write_table(&outcome.finished())?;
    Ok(StructureDesign {
        empty_peak_amplitude: ea,
        empty_peak_frequency: ef,
        candidates_scored: scored.len(),
        runners_up: scored[1..scored.len().min(6)].to_vec(),
        winner,
        scene_box,
    })
}

/// The design as text.
pub fn render(d: &StructureDesign) -> String {
    let line = |label: &str, c: &Candidate| {
        format!(
            "{label:<10} {:>5} grains ({:.3} kg), box {:>5.1} mm: predicted peak {:.2} mm at {:.3} Hz{}\n",
            c.count,
            c.mass,
            c.length * 1e3,
            c.peak_amplitude * 1e3,
            c.peak_frequency,
            match (c.simulated_amplitude, c.simulated_steady) {
                (Some(a), Some(s)) => format!(", simulated {:.2} mm{}", a * 1e3, if s { "" } else { " (not steady)" }),
                _ => String::new(),
            }
        )
    };
    let mut s = format!(
        "empty structure: peak {:.2} mm at {:.3} Hz; {} boxes scored\n",
        d.empty_peak_amplitude * 1e3,
        d.empty_peak_frequency,
        d.candidates_scored
    );
    s += &line("winner", &d.winner);
    s += &line("scene box", &d.scene_box);
    for c in &d.runners_up {
        s += &line("runner-up", c);
    }
    s
}

//! The per-period and per-sample tables as polars DataFrames, written as CSV or Parquet.
//!
//! Files: `periods`, `wall` (one row per /wall sample), `frames` (one row per particle frame,
//! reduced to the centre of mass and the densest slab), `energy` (one row per /energy sample).

use std::path::{Path, PathBuf};

use polars::prelude::*;

use crate::analysis::Analysis;
use crate::error::{Error, Result};
use crate::load::Recording;
use crate::output::write_table;
pub use crate::output::Format;
use crate::params::RunParams;

/// Index of the period holding `step` (a boundary step belongs to the period it starts).
fn period_of(p: &RunParams, step: u64) -> u32 {
    let mut k = (step as f64 / p.steps_per_period).floor() as u64;
    while p.boundary(k + 1) <= step {
        k += 1;
    }
    while k > 0 && p.boundary(k) > step {
        k -= 1;
    }
    k as u32
}

fn col<T, S>(name: &str, v: T) -> Column
where
    Series: NamedFrom<T, S>,
    S: ?Sized,
{
    Column::new(name.into(), v)
}

fn frame(height: usize, columns: Vec<Column>) -> Result<DataFrame> {
    DataFrame::new(height, columns).map_err(|e| Error::Scene(format!("cannot build a table: {e}")))
}

/// One row per period.
pub fn periods_table(a: &Analysis) -> Result<DataFrame> {
    let ps = &a.periods;
    let steady_from = a.steady_from.unwrap_or(u32::MAX);
    let h = |order: usize, f: fn(&crate::fit::Harmonic) -> f64| -> Vec<Option<f64>> {
        ps.iter()
            .map(|p| {
                p.com
                    .as_ref()
                    .and_then(|c| c.harmonics.get(order - 1))
                    .map(f)
            })
            .collect()
    };
    let mut cols = vec![
        col("period", ps.iter().map(|p| p.index).collect::<Vec<u32>>()),
        col(
            "steady",
            ps.iter()
                .map(|p| p.index >= steady_from)
                .collect::<Vec<bool>>(),
        ),
        col(
            "step_start",
            ps.iter().map(|p| p.step_start).collect::<Vec<u64>>(),
        ),
        col(
            "step_end",
            ps.iter().map(|p| p.step_end).collect::<Vec<u64>>(),
        ),
        col(
            "t_start",
            ps.iter().map(|p| p.t_start).collect::<Vec<f64>>(),
        ),
        col("t_end", ps.iter().map(|p| p.t_end).collect::<Vec<f64>>()),
        col("work", ps.iter().map(|p| p.work).collect::<Vec<f64>>()),
        col(
            "work_exact",
            ps.iter().map(|p| p.work_exact).collect::<Vec<bool>>(),
        ),
        col(
            "work_sampled",
            ps.iter().map(|p| p.work_sampled).collect::<Vec<f64>>(),
        ),
        col("e_max", ps.iter().map(|p| p.e_max).collect::<Vec<f64>>()),
        col("eta", ps.iter().map(|p| p.eta).collect::<Vec<f64>>()),
        col(
            "eta_sampled",
            ps.iter().map(|p| p.eta_sampled).collect::<Vec<f64>>(),
        ),
        col(
            "eta_engine",
            ps.iter()
                .map(|p| p.eta_engine)
                .collect::<Vec<Option<f64>>>(),
        ),
        col(
            "wall_samples",
            ps.iter()
                .map(|p| p.wall_samples as u64)
                .collect::<Vec<u64>>(),
        ),
        col(
            "impacts",
            ps.iter().map(|p| p.impacts).collect::<Vec<u32>>(),
        ),
        col(
            "impulse_top2",
            ps.iter().map(|p| p.impulse_top2).collect::<Vec<f64>>(),
        ),
        col(
            "peak_force",
            ps.iter().map(|p| p.peak_force).collect::<Vec<f64>>(),
        ),
        col(
            "wall_contact_fraction",
            ps.iter()
                .map(|p| p.wall_contact_fraction)
                .collect::<Vec<f64>>(),
        ),
        col(
            "kinetic_mean",
            ps.iter()
                .map(|p| p.kinetic_mean)
                .collect::<Vec<Option<f64>>>(),
        ),
        col(
            "com_mean",
            ps.iter()
                .map(|p| p.com.as_ref().map(|c| c.mean))
                .collect::<Vec<Option<f64>>>(),
        ),
    ];
    for order in 1..=crate::periods::HARMONICS {
        cols.push(col(
            &format!("com_amplitude_{order}"),
            h(order, |h| h.amplitude),
        ));
        cols.push(col(
            &format!("com_phase_deg_{order}"),
            h(order, |h| h.phase_deg),
        ));
    }
    cols.push(col(
        "com_r2",
        ps.iter()
            .map(|p| p.com.as_ref().map(|c| c.r2))
            .collect::<Vec<Option<f64>>>(),
    ));
    cols.push(col(
        "com_range",
        ps.iter().map(|p| p.com_range).collect::<Vec<Option<f64>>>(),
    ));
    cols.push(col(
        "frames",
        ps.iter().map(|p| p.frames as u64).collect::<Vec<u64>>(),
    ));
    frame(ps.len(), cols)
}

/// One row per /wall sample.
pub fn wall_table(rec: &Recording) -> Result<DataFrame> {
    let w = &rec.wall;
    let axis = rec.params.axis();
    let cols = vec![
        col("step", w.step.clone()),
        col("time", w.time.clone()),
        col(
            "period",
            w.step
                .iter()
                .map(|&s| period_of(&rec.params, s))
                .collect::<Vec<u32>>(),
        ),
        col("position", w.position.clone()),
        col("velocity", w.velocity.clone()),
        col(
            "force_x",
            w.force.iter().map(|f| f[0]).collect::<Vec<f64>>(),
        ),
        col(
            "force_y",
            w.force.iter().map(|f| f[1]).collect::<Vec<f64>>(),
        ),
        col(
            "force_z",
            w.force.iter().map(|f| f[2]).collect::<Vec<f64>>(),
        ),
        col("face_minus_force", w.face_minus.clone()),
        col("face_plus_force", w.face_plus.clone()),
        col(
            "power",
            (0..w.len())
                .map(|i| w.velocity[i] * w.force[i][axis])
                .collect::<Vec<f64>>(),
        ),
        col("work", w.work.clone()),
        col("impulse", w.impulse.clone()),
        col("contacts", w.contacts.clone()),
    ];
    frame(w.len(), cols)
}

/// One row per particle frame.
pub fn frames_table(rec: &Recording) -> Result<DataFrame> {
    let f = &rec.frames;
    let axis = rec.params.axis();
    let cols = vec![
        col("step", f.step.clone()),
        col("time", f.time.clone()),
        col(
            "period",
            f.step
                .iter()
                .map(|&s| period_of(&rec.params, s))
                .collect::<Vec<u32>>(),
        ),
        col("com_x", f.com.iter().map(|c| c[0]).collect::<Vec<f64>>()),
        col("com_y", f.com.iter().map(|c| c[1]).collect::<Vec<f64>>()),
        col("com_z", f.com.iter().map(|c| c[2]).collect::<Vec<f64>>()),
        col("box_centre", f.box_centre.clone()),
        col(
            "com_relative",
            (0..f.len())
                .map(|i| f.com_relative(axis, i))
                .collect::<Vec<f64>>(),
        ),
        col("slab_thickness", f.slab_thickness.clone()),
    ];
    frame(f.len(), cols)
}

/// One row per /energy sample.
pub fn energy_table(rec: &Recording) -> Result<DataFrame> {
    let e = &rec.energy;
    let cols = vec![
        col("step", e.step.clone()),
        col("time", e.time.clone()),
        col(
            "period",
            e.step
                .iter()
                .map(|&s| period_of(&rec.params, s))
                .collect::<Vec<u32>>(),
        ),
        col("kinetic", e.kinetic.clone()),
        col("dissipated", e.dissipated.clone()),
    ];
    frame(e.step.len(), cols)
}

/// Writes the four tables into `dir` (created if absent); returns the files written.
pub fn write_tables(
    rec: &Recording,
    a: &Analysis,
    dir: &Path,
    format: Format,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Write {
        path: dir.to_path_buf(),
        reason: e.to_string(),
    })?;
    let mut written = Vec::new();
    for (name, mut df) in [
        ("periods", periods_table(a)?),
        ("wall", wall_table(rec)?),
        ("frames", frames_table(rec)?),
        ("energy", energy_table(rec)?),
    ] {
        written.push(write_table(&mut df, dir, name, format)?);
    }
    Ok(written)
}

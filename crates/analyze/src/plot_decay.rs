//! Charts of a container on a spring: its displacement and envelope against time, and eta per
//! cycle against the cycle's amplitude beside a prescribed-drive sweep's curve.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::decay::Decay;
use crate::error::{Error, Result};
use crate::load::Recording;
use crate::plot::{both, e2s, finish, min_max, pad, register_embedded_font, DrawResult, FAMILY};

/// Samples of x(t) drawn at most (the log holds thousands per cycle).
const TRACE_POINTS: usize = 20_000;

fn draw_trace<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    rec: &Recording,
    d: &Decay,
    name: &str,
) -> DrawResult {
    root.fill(&WHITE).map_err(e2s)?;
    let w = &rec.wall;
    let stride = (w.len() / TRACE_POINTS).max(1);
    let (t0, t1) = min_max(w.time.iter().copied());
    let (lo, hi) = min_max(w.position.iter().map(|x| x * 1e3));
    let (lo, hi) = pad(lo, hi);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{name}: container displacement and envelope"),
            (FAMILY, 22),
        )
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d(t0..t1.max(t0 + 1e-9), lo..hi)
        .map_err(e2s)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("x (mm)")
        .label_style((FAMILY, 15))
        .draw()
        .map_err(e2s)?;
    chart
        .draw_series(LineSeries::new(
            (0..w.len())
                .step_by(stride)
                .map(|i| (w.time[i], w.position[i] * 1e3)),
            BLUE.mix(0.6),
        ))
        .map_err(e2s)?
        .label("x(t)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    chart
        .draw_series(
            d.turning_points
                .iter()
                .map(|p| Circle::new((p.time, p.position * 1e3), 3, RED.filled())),
        )
        .map_err(e2s)?
        .label("turning points (envelope)")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, RED.filled()));
    finish(&mut chart, &root, SeriesLabelPosition::UpperRight)
}

fn draw_eta_amplitude<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    d: &Decay,
    name: &str,
) -> DrawResult {
    root.fill(&WHITE).map_err(e2s)?;
    let prescribed = d
        .comparison
        .as_ref()
        .map(|c| c.points.as_slice())
        .unwrap_or(&[]);
    let (a_lo, a_hi) = min_max(
        d.cycles
            .iter()
            .map(|c| c.amplitude * 1e3)
            .chain(prescribed.iter().map(|p| p.amplitude * 1e3))
            .chain([0.0]),
    );
    let (e_lo, e_hi) = min_max(
        d.cycles
            .iter()
            .map(|c| c.eta)
            .chain(prescribed.iter().map(|p| p.eta))
            .chain([0.0]),
    );
    let (a_lo, a_hi) = pad(a_lo, a_hi);
    let (e_lo, e_hi) = pad(e_lo, e_hi);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{name}: eta per cycle of the free decay (M/m = {:.0})",
                d.mass_ratio
            ),
            (FAMILY, 22),
        )
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d(a_lo..a_hi, e_lo..e_hi)
        .map_err(e2s)?;
    chart
        .configure_mesh()
        .x_desc("amplitude A (mm)")
        .y_desc("eta = E_lost per cycle / (4 M A^2 w^2)")
        .label_style((FAMILY, 15))
        .draw()
        .map_err(e2s)?;
    chart
        .draw_series(LineSeries::new(
            d.cycles.iter().map(|c| (c.amplitude * 1e3, c.eta)),
            BLUE.stroke_width(1),
        ))
        .map_err(e2s)?;
    chart
        .draw_series(
            d.cycles
                .iter()
                .map(|c| Circle::new((c.amplitude * 1e3, c.eta), 3, BLUE.filled())),
        )
        .map_err(e2s)?
        .label("free decay, one point per cycle")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, BLUE.filled()));
    if let Some(c) = &d.comparison {
        chart
            .draw_series(LineSeries::new(
                prescribed.iter().map(|p| (p.amplitude * 1e3, p.eta)),
                RED.stroke_width(2),
            ))
            .map_err(e2s)?
            .label(format!(
                "prescribed sine, {} runs ({})",
                prescribed.len(),
                c.source
            ))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
        chart
            .draw_series(prescribed.iter().flat_map(|p| {
                let (x, e) = (p.amplitude * 1e3, p.eta);
                let s = if p.eta_stderr.is_finite() {
                    p.eta_stderr
                } else {
                    0.0
                };
                [
                    PathElement::new(
                        vec![(x, e - 2.0 * s), (x, e + 2.0 * s)],
                        RED.stroke_width(2),
                    ),
                    PathElement::new(vec![(x, e), (x, e)], RED.stroke_width(2)),
                ]
            }))
            .map_err(e2s)?;
        chart
            .draw_series(
                prescribed
                    .iter()
                    .map(|p| TriangleMarker::new((p.amplitude * 1e3, p.eta), 5, RED.filled())),
            )
            .map_err(e2s)?;
    }
    finish(&mut chart, &root, SeriesLabelPosition::UpperRight)
}

/// Writes `decay.svg/png` (x(t) and its envelope) and `eta_amplitude.svg/png` into `dir`.
pub fn write_decay_plots(rec: &Recording, d: &Decay, dir: &Path) -> Result<Vec<PathBuf>> {
    register_embedded_font()?;
    std::fs::create_dir_all(dir).map_err(|e| Error::Write {
        path: dir.to_path_buf(),
        reason: e.to_string(),
    })?;
    let name = rec.params.scene.name.as_str();
    let mut out = Vec::new();
    both(
        dir,
        "decay",
        &mut out,
        |r| draw_trace(r, rec, d, name),
        |r| draw_trace(r, rec, d, name),
    )?;
    both(
        dir,
        "eta_amplitude",
        &mut out,
        |r| draw_eta_amplitude(r, d, name),
        |r| draw_eta_amplitude(r, d, name),
    )?;
    Ok(out)
}

//! Charts of an analysis, each as SVG and PNG: efficiency per period, the centre of mass against
//! the box over the last periods, wall force against drive phase, measured against the model.
//! Text is drawn with DejaVu Sans compiled into the program (`fonts/`), so PNGs need no system
//! fonts; SVGs name the family "sans-serif".

use std::path::{Path, PathBuf};

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::analysis::Analysis;
use crate::error::{Error, Result};
use crate::load::Recording;
pub(crate) use crate::output::{both, e2s, register_embedded_font, DrawResult, FAMILY};
use crate::quasi::{collision_phase, eta_of_phase};

/// Draws the legend in `corner` of a chart and presents the drawing: how every chart here ends.
pub(crate) fn finish<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    root: &DrawingArea<DB, Shift>,
    corner: SeriesLabelPosition,
) -> DrawResult {
    chart
        .configure_series_labels()
        .label_font((FAMILY, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(corner)
        .draw()
        .map_err(e2s)?;
    root.present().map_err(e2s)
}

pub(crate) fn pad(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = (hi - lo).abs().max(1e-12 * hi.abs().max(1.0));
    (lo - 0.08 * span, hi + 0.08 * span)
}

pub(crate) fn min_max(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        })
}

fn draw_eta<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, a: &Analysis) -> DrawResult {
    root.fill(&WHITE).map_err(e2s)?;
    let ps = &a.periods;
    let n = ps.len().max(1) as f64;
    let (lo, hi) = min_max(
        ps.iter()
            .flat_map(|p| [p.eta, p.eta_sampled])
            .chain(a.quasi_particle.eta_model)
            .chain([0.0]),
    );
    let (lo, hi) = pad(lo, hi);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{}: efficiency per period", a.run.name),
            (FAMILY, 22),
        )
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d(-0.5..n - 0.5, lo..hi)
        .map_err(e2s)?;
    chart
        .configure_mesh()
        .x_desc("period")
        .y_desc("eta = E_diss / E_max")
        .label_style((FAMILY, 15))
        .draw()
        .map_err(e2s)?;
    let pts = |f: fn(&crate::periods::Period) -> f64| {
        ps.iter()
            .map(move |p| (p.index as f64, f(p)))
            .collect::<Vec<_>>()
    };
    chart
        .draw_series(LineSeries::new(pts(|p| p.eta), BLUE.stroke_width(2)))
        .map_err(e2s)?
        .label("exact wall work")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    chart
        .draw_series(
            pts(|p| p.eta)
                .into_iter()
                .map(|c| Circle::new(c, 4, BLUE.filled())),
        )
        .map_err(e2s)?;
    chart
        .draw_series(LineSeries::new(pts(|p| p.eta_sampled), RED))
        .map_err(e2s)?
        .label("sampled v_wall F (trapezoid)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
    if let (Some(m), Some(from)) = (a.eta_mean, a.steady_from) {
        chart
            .draw_series(LineSeries::new(
                vec![(from as f64, m), (n - 1.0, m)],
                GREEN.stroke_width(2),
            ))
            .map_err(e2s)?
            .label(format!("steady mean {m:.4}"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREEN.stroke_width(2)));
    }
    if let Some(m) = a.quasi_particle.eta_model {
        chart
            .draw_series(LineSeries::new(vec![(-0.5, m), (n - 0.5, m)], BLACK))
            .map_err(e2s)?
            .label(format!("quasi-particle model {m:.4}"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    }
    finish(&mut chart, &root, SeriesLabelPosition::LowerRight)
}

fn draw_com<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    rec: &Recording,
    a: &Analysis,
) -> DrawResult {
    root.fill(&WHITE).map_err(e2s)?;
    let s = &rec.params.scene;
    let f = &rec.frames;
    let last = a.periods.len();
    let from = a
        .periods
        .get(last.saturating_sub(3))
        .map_or(0, |p| p.step_start);
    let to = a.periods.last().map_or(u64::MAX, |p| p.step_end);
    let idx: Vec<usize> = (0..f.len())
        .filter(|&i| f.step[i] >= from && f.step[i] <= to)
        .collect();
    let half = rec.params.length() / 2.0;
    let (t0, t1) = min_max(idx.iter().map(|&i| f.time[i]));
    let (t0, t1) = if t0 < t1 { (t0, t1) } else { (0.0, 1.0) };
    let (lo, hi) = pad(
        (-half - s.drive.amplitude) * 1e3,
        (half + s.drive.amplitude) * 1e3,
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{}: centre of mass and box walls, last periods", a.run.name),
            (FAMILY, 22),
        )
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d(t0..t1, lo..hi)
        .map_err(e2s)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(format!("{} [mm], world frame", s.drive.axis.name()))
        .label_style((FAMILY, 15))
        .draw()
        .map_err(e2s)?;
    let series = |g: &dyn Fn(usize) -> f64| {
        idx.iter()
            .map(|&i| (f.time[i], g(i) * 1e3))
            .collect::<Vec<_>>()
    };
    for (sign, label) in [(-1.0, "box walls"), (1.0, "")] {
        let line = chart
            .draw_series(LineSeries::new(
                series(&|i| f.box_centre[i] + sign * half),
                BLACK.stroke_width(2),
            ))
            .map_err(e2s)?;
        if !label.is_empty() {
            line.label(label).legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2))
            });
        }
    }
    chart
        .draw_series(LineSeries::new(
            series(&|i| f.box_centre[i]),
            BLACK.mix(0.4),
        ))
        .map_err(e2s)?
        .label("box centre")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.4)));
    chart
        .draw_series(LineSeries::new(
            series(&|i| f.com[i][s.drive.axis.index()]),
            BLUE.stroke_width(2),
        ))
        .map_err(e2s)?
        .label("granulate centre of mass")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    finish(&mut chart, &root, SeriesLabelPosition::UpperRight)
}

fn draw_force<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    rec: &Recording,
    a: &Analysis,
) -> DrawResult {
    root.fill(&WHITE).map_err(e2s)?;
    let s = &rec.params.scene;
    let w = &rec.wall;
    let from = a
        .steady_from
        .and_then(|k| a.periods.iter().find(|p| p.index == k))
        .map_or(0, |p| p.step_start);
    let to = a.periods.last().map_or(u64::MAX, |p| p.step_end);
    let omega = s.omega();
    let pts: Vec<(f64, f64)> = (0..w.len())
        .filter(|&i| w.step[i] >= from && w.step[i] <= to)
        .map(|i| {
            (
                (omega * w.time[i]).to_degrees().rem_euclid(360.0),
                w.force[i][s.drive.axis.index()],
            )
        })
        .collect();
    let (lo, hi) = min_max(pts.iter().map(|p| p.1).chain([0.0]));
    let (lo, hi) = pad(lo, hi);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{}: wall force on the granulate against drive phase (steady periods)",
                a.run.name
            ),
            (FAMILY, 20),
        )
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(72)
        .build_cartesian_2d(0.0..360.0, lo..hi)
        .map_err(e2s)?;
    chart
        .configure_mesh()
        .x_desc("drive phase w t mod 360 [deg] (box at +A at 90)")
        .y_desc(format!("F_{} [N]", s.drive.axis.name()))
        .label_style((FAMILY, 15))
        .draw()
        .map_err(e2s)?;
    chart
        .draw_series(
            pts.iter()
                .map(|&p| Circle::new(p, 2, BLUE.mix(0.5).filled())),
        )
        .map_err(e2s)?;
    root.present().map_err(e2s)
}

fn draw_model<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, a: &Analysis) -> DrawResult {
    root.fill(&WHITE).map_err(e2s)?;
    let q = &a.quasi_particle;
    let x_meas = q.amplitude_over_a0;
    let x_max = if x_meas.is_finite() {
        (x_meas * 1.3).max(4.0)
    } else {
        4.0
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{}: measured efficiency against the quasi-particle model",
                a.run.name
            ),
            (FAMILY, 20),
        )
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..x_max, 0.0..1.08)
        .map_err(e2s)?;
    chart
        .configure_mesh()
        .x_desc("A / A_0   (A_0 = L_g / pi)")
        .y_desc("eta")
        .label_style((FAMILY, 15))
        .draw()
        .map_err(e2s)?;
    let curve: Vec<(f64, f64)> = (0..=400)
        .map(|i| 1.0 + (x_max - 1.0) * i as f64 / 400.0)
        .filter_map(|x| collision_phase(std::f64::consts::PI / x).map(|phi| (x, eta_of_phase(phi))))
        .collect();
    chart
        .draw_series(LineSeries::new(curve, BLACK.stroke_width(2)))
        .map_err(e2s)?
        .label("model: eta = (1 - cos phi)^2 / 4, phi - sin phi = L_g / A")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(0.0, 0.0), (1.0, 1.08)],
            BLACK.mix(0.06).filled(),
        )))
        .map_err(e2s)?
        .label("A < A_0: gaseous, model not applicable")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], BLACK.mix(0.15).filled()));
    if let (Some(m), true) = (a.eta_mean, x_meas.is_finite()) {
        let sd = a.eta_std.unwrap_or(0.0);
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(x_meas, m - sd), (x_meas, m + sd)],
                RED.stroke_width(2),
            )))
            .map_err(e2s)?;
        chart
            .draw_series(std::iter::once(Circle::new((x_meas, m), 6, RED.filled())))
            .map_err(e2s)?
            .label(format!(
                "measured {m:.3} +- {sd:.3} (std), regime {}",
                a.regime
            ))
            .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    }
    finish(&mut chart, &root, SeriesLabelPosition::UpperRight)
}

/// Writes all charts into `dir` (created if absent); returns the files written.
pub fn write_plots(rec: &Recording, a: &Analysis, dir: &Path) -> Result<Vec<PathBuf>> {
    register_embedded_font()?;
    std::fs::create_dir_all(dir).map_err(|e| Error::Write {
        path: dir.to_path_buf(),
        reason: e.to_string(),
    })?;
    let mut out = Vec::new();
    both(dir, "eta", &mut out, |r| draw_eta(r, a), |r| draw_eta(r, a))?;
    both(
        dir,
        "com",
        &mut out,
        |r| draw_com(r, rec, a),
        |r| draw_com(r, rec, a),
    )?;
    both(
        dir,
        "wall_force",
        &mut out,
        |r| draw_force(r, rec, a),
        |r| draw_force(r, rec, a),
    )?;
    both(
        dir,
        "model",
        &mut out,
        |r| draw_model(r, a),
        |r| draw_model(r, a),
    )?;
    Ok(out)
}

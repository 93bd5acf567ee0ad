//! A structure sweep's frequency response: its `results.csv` columns (each run's steady
//! amplitude and phase, per mode, beside the empty structure's) and its charts (amplitude and
//! phase against the forcing frequency, one curve per force or ground level, the empty
//! structure's analytic curve dashed beside each).

use gdamp_analyze::study::{Chart, Curve, ResultColumn};
use gdamp_sim::Scene;

use crate::plan::{self as sweep, VaryGroup};
use crate::run_result::RunResult;

/// The response columns (null for a run without a response).
pub fn columns(results: &[RunResult]) -> Vec<ResultColumn> {
    let f = |name: String, g: &dyn Fn(&gdamp_analyze::response::SteadyResponse) -> f64| {
        ResultColumn::F64(
            name,
            results.iter().map(|r| r.response.as_ref().map(g)).collect(),
        )
    };
    let mut cols = vec![
        f("amplitude".into(), &|r| r.amplitude),
        f("phase_lag_deg".into(), &|r| r.phase_lag_deg),
        f("amplitude_empty".into(), &|r| r.amplitude_empty),
        f("phase_lag_empty_deg".into(), &|r| r.phase_lag_empty_deg),
    ];
    let modes = results
        .iter()
        .filter_map(|r| r.response.as_ref().map(|s| s.modes.len()))
        .max()
        .unwrap_or(0);
    for k in 0..modes {
        let n = k + 1;
        let m = move |g: fn(&gdamp_analyze::response::ModeResponse) -> f64| {
            move |r: &gdamp_analyze::response::SteadyResponse| r.modes.get(k).map_or(f64::NAN, g)
        };
        cols.extend([
            f(format!("mode{n}_amplitude"), &m(|m| m.amplitude)),
            f(format!("mode{n}_phase_lag_deg"), &m(|m| m.phase_lag_deg)),
            f(
                format!("mode{n}_amplitude_empty"),
                &m(|m| m.amplitude_empty),
            ),
        ]);
    }
    cols.extend([
        f("grains_force".into(), &|r| r.grains_force),
        f("equivalent_damping".into(), &|r| r.equivalent_damping),
        f("equivalent_damping_ratio".into(), &|r| {
            r.equivalent_damping_ratio
        }),
        f("response_change".into(), &|r| r.amplitude_change),
        f("response_periods".into(), &|r| r.periods_fitted as f64),
    ]);
    cols.push(ResultColumn::Str(
        "response_steady".into(),
        results
            .iter()
            .map(|r| {
                r.response
                    .as_ref()
                    .map(|s| if s.steady { "yes" } else { "no" }.to_string())
            })
            .collect(),
    ));
    cols
}

/// Which quantity a chart draws.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Drawn {
    Amplitude,
    Phase,
}

/// The response curve (container amplitude in mm, or its lag in degrees) against the forcing
/// frequency, one curve per value of the other varied keys, each with the empty structure's
/// analytic curve dashed beside it; None unless the first varied key is the forcing frequency
/// and some run has a response.
pub fn response_chart(
    load: &dyn Fn(&[String]) -> Option<Scene>,
    varies: &[VaryGroup],
    results: &[RunResult],
    drawn: Drawn,
) -> Option<Chart> {
    let xv = varies[0].first();
    if xv.key != "drive.forcing_frequency" || results.iter().all(|r| r.response.is_none()) {
        return None;
    }
    let ((lo, hi), groups) = crate::chart::span_and_groups(varies, results)?;
    let value = |a: f64, lag: f64| match drawn {
        Drawn::Amplitude => a * 1e3,
        Drawn::Phase => lag,
    };
    let mut curves = Vec::new();
    for (rest, rs) in &groups {
        let label = if rest.is_empty() {
            "simulated".to_string()
        } else {
            sweep::legend(rest)
        };
        let mut points: Vec<(f64, f64, Option<f64>)> = rs
            .iter()
            .filter_map(|r| {
                let x: f64 = r.values[0].1.parse().ok()?;
                let s = r.response.as_ref()?;
                Some((x, value(s.amplitude, s.phase_lag_deg), None))
            })
            .collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        curves.push(Curve {
            label,
            points,
            model: false,
            ..Curve::default()
        });
    }
    for (rest, _) in &groups {
        let points = (0..=120)
            .filter_map(|i| {
                let x = lo + (hi - lo) * i as f64 / 120.0;
                let mut o = sweep::overrides(rest);
                o.push(format!("drive.forcing_frequency={}", sweep::number_text(x)));
                let d = load(&o)?.structure()?;
                let e = d.empty_response(d.forcing_omega).container;
                Some((x, value(e.0, e.1), None))
            })
            .collect();
        let label = if rest.is_empty() {
            "empty structure (analytic)".to_string()
        } else {
            format!("empty, {}", sweep::legend(rest))
        };
        curves.push(Curve {
            label,
            points,
            model: true,
            ..Curve::default()
        });
    }
    let (title, y_label) = match drawn {
        Drawn::Amplitude => ("frequency response", "container amplitude [mm]"),
        Drawn::Phase => ("phase", "lag behind the excitation [deg]"),
    };
    Some(Chart {
        title: title.into(),
        x_label: "forcing frequency [Hz]".into(),
        y_label: y_label.into(),
        log_x: false,
        log_y: false,
        legend_top: true,
        curves,
        marks: Vec::new(),
    })
}

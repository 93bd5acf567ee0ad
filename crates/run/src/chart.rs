//! The chart of a sweep: eta against its first varied key, with the quasi-particle model
//! beside each curve, on the axis a reader expects (amplitude in mm).

use gdamp_analyze::study::{key_axis, Chart, Curve};
use gdamp_sim::Scene;

use crate::plan::{self as sweep, Combo, VaryGroup};
use crate::RunResult;

/// Eta against the first key, one curve per value of the other groups, with the
/// quasi-particle model (from the scene) dashed beside each. When the first group co-varies
/// several keys, its first key is the x axis and the others move with it along each curve.
/// `load` gives the sweep's scene with overrides (`KEY=VALUE`) applied, for the model.
pub fn eta_chart(
    load: &dyn Fn(&[String]) -> Option<Scene>,
    varies: &[VaryGroup],
    results: &[RunResult],
) -> Option<Chart> {
    let xv = varies[0].first();
    let along = varies[0].members.len();
    let ((lo, hi), groups) = span_and_groups(varies, results)?;
    let mut curves = Vec::new();
    for (rest, rs) in &groups {
        let label = if rest.is_empty() {
            "simulated (bars: std)".to_string()
        } else {
            sweep::overrides(rest).join(", ")
        };
        curves.push(Curve {
            label,
            points: rs
                .iter()
                .filter_map(|r| {
                    let x: f64 = r.values[0].1.parse().ok()?;
                    Some((x, r.eta_mean?, r.eta_std))
                })
                .collect(),
            model: false,
        });
    }
    // the model curve, densely between the swept ends, for each group; keys that move with x
    // are known only at the swept points, so there the model is drawn through those
    let key = &xv.key;
    for (rest, rs) in &groups {
        let points: Vec<(f64, f64, Option<f64>)> = if along > 1 {
            let mut p: Vec<(f64, f64, Option<f64>)> = rs
                .iter()
                .filter_map(|r| Some((r.values[0].1.parse().ok()?, r.eta_quasi_particle?, None)))
                .collect();
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            p
        } else {
            (0..=80)
                .filter_map(|i| {
                    let f = i as f64 / 80.0;
                    let x = if xv.log && lo > 0.0 {
                        (lo.ln() + f * (hi.ln() - lo.ln())).exp()
                    } else {
                        lo + f * (hi - lo)
                    };
                    let mut o = sweep::overrides(rest);
                    o.push(format!("{key}={}", sweep::number_text(x)));
                    let s = load(&o)?;
                    Some((x, crate::predict::eta(&s)?, None))
                })
                .collect()
        };
        if points.is_empty() {
            continue;
        }
        // the model ignores most keys (friction, restitution): one curve where they agree
        if let Some(same) = curves
            .iter_mut()
            .find(|c: &&mut Curve| c.model && c.points == points)
        {
            same.label = "quasi-particle model (packing 0.60)".into();
            continue;
        }
        let label = if rest.is_empty() {
            "quasi-particle model (packing 0.60)".to_string()
        } else {
            format!("model, {}", sweep::overrides(rest).join(", "))
        };
        curves.push(Curve {
            label,
            points,
            model: true,
        });
    }
    let with: Vec<&str> = varies[0].members[1..]
        .iter()
        .map(|v| v.key.as_str())
        .collect();
    // the axis in the unit a reader expects (amplitude in mm), the scene's SI values scaled
    let axis = key_axis(key);
    for c in &mut curves {
        for p in &mut c.points {
            p.0 *= axis.scale;
        }
    }
    Some(Chart {
        title: if with.is_empty() {
            format!("eta against {key}")
        } else {
            format!("eta against {key} (with {})", with.join(", "))
        },
        x_label: axis.label,
        y_label: "eta (steady mean)".into(),
        log_x: xv.log,
        log_y: false,
        curves,
        marks: Vec::new(),
        legend_top: false,
    })
}

/// Results grouped by the values of the other varied keys.
pub type Groups<'a> = Vec<(Combo, Vec<&'a RunResult>)>;

/// The first varied key's swept span (None unless its values are numbers), and the results
/// grouped by the values of the other varied keys, in order of first appearance (a curve each).
pub fn span_and_groups<'a>(
    varies: &[VaryGroup],
    results: &'a [RunResult],
) -> Option<((f64, f64), Groups<'a>)> {
    // the pairs of the first group come first in every result's values
    let along = varies[0].members.len();
    let xs: Vec<f64> = varies[0]
        .first()
        .values
        .iter()
        .map(|v| v.parse().ok())
        .collect::<Option<_>>()?;
    let span = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let mut groups: Groups = Vec::new();
    for r in results {
        let rest: Combo = r.values[along..].to_vec();
        match groups.iter_mut().find(|g| g.0 == rest) {
            Some(g) => g.1.push(r),
            None => groups.push((rest, vec![r])),
        }
    }
    Some((span, groups))
}

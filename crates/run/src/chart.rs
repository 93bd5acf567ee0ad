//! The chart of a sweep: eta against its first varied key, with the models beside each curve,
//! on the axis a reader expects (amplitude in mm).

use gdamp_analyze::study::{key_axis, Chart, Curve};
use gdamp_sim::Scene;

use crate::plan::{self as sweep, Combo, VaryGroup};
use crate::run_result::{RunResult, RunStatus};

/// One model a chart draws beside the simulations: from a scene, or from a result's column.
struct Model {
    name: &'static str,
    of_scene: fn(&Scene) -> Option<f64>,
    of_result: fn(&RunResult) -> Option<f64>,
}

/// Eta against the first key, one curve per value of the other groups, with the
/// effective-gap and the plain quasi-particle model (from the scene) dashed beside each. When the first group co-varies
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
    for (k, (rest, rs)) in groups.iter().enumerate() {
        let label = if rest.is_empty() {
            "simulated (bars: std)".to_string()
        } else {
            sweep::legend(rest)
        };
        curves.push(Curve {
            label,
            points: rs
                .iter()
                .filter(|r| r.status != RunStatus::Failed)
                .filter_map(|r| {
                    let x: f64 = r.values[0].1.parse().ok()?;
                    Some((x, r.eta_mean?, r.eta_std))
                })
                .collect(),
            model: false,
            group: Some(k),
            ..Curve::default()
        });
    }
    // the models' curves, densely between the swept ends, for each group; keys that move with
    // x are known only at the swept points, so there a model is drawn through those
    let key = &xv.key;
    let models: [Model; 2] = [
        Model {
            name: "effective-gap model",
            of_scene: |s| {
                Some(
                    crate::predict::effective_gap(s, s.drive.amplitude)
                        .ok()?
                        .eta,
                )
            },
            of_result: |r| r.eta_effective_gap,
        },
        Model {
            name: "quasi-particle model (packing 0.60)",
            of_scene: crate::predict::eta,
            of_result: |r| r.eta_quasi_particle,
        },
    ];
    for (m, model) in models.iter().enumerate() {
        let first = curves.len();
        for (k, (rest, rs)) in groups.iter().enumerate() {
            let points: Vec<(f64, f64, Option<f64>)> = if along > 1 {
                let mut p: Vec<(f64, f64, Option<f64>)> = rs
                    .iter()
                    .filter_map(|r| {
                        Some((r.values[0].1.parse().ok()?, (model.of_result)(r)?, None))
                    })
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
                        Some((x, (model.of_scene)(&s)?, None))
                    })
                    .collect()
            };
            if points.is_empty() {
                continue;
            }
            // a model that ignores a key (the plain one: friction, restitution): one curve
            // where they agree
            if let Some(same) = curves[first..]
                .iter_mut()
                .find(|c: &&mut Curve| c.points == points)
            {
                same.label = model.name.into();
                continue;
            }
            // beside several curves, each model is drawn in its curve's colour and named once
            let line = if m == 0 { "dashed" } else { "dotted" };
            let label = if groups.len() == 1 {
                model.name.to_string()
            } else if curves[first..].is_empty() {
                format!("{} ({line}, in each curve's colour)", model.name)
            } else {
                String::new()
            };
            curves.push(Curve {
                label,
                points,
                model: true,
                group: Some(k),
                dotted: m > 0,
            });
        }
    }
    // the quantity without its unit, as a title names it
    let quantity = |key: &str| {
        let label = key_axis(key).label;
        label
            .rsplit_once(" [")
            .map_or(label.clone(), |(q, _)| q.to_string())
    };
    let with: Vec<String> = varies[0].members[1..]
        .iter()
        .map(|v| quantity(&v.key))
        .collect();
    // the axis in the unit a reader expects (amplitude in mm), the scene's SI values scaled
    let axis = key_axis(key);
    for c in &mut curves {
        for p in &mut c.points {
            p.0 *= axis.scale;
        }
    }
    let mut title = if with.is_empty() {
        format!("eta against {}", quantity(key))
    } else {
        format!("eta against {} (with {})", quantity(key), with.join(", "))
    };
    // a failed run's eta is of the periods before it stopped: not a point of the curve
    let failed = results
        .iter()
        .filter(|r| r.status == RunStatus::Failed)
        .count();
    if failed > 0 {
        let runs = if failed == 1 { "run" } else { "runs" };
        title += &format!(" ({failed} failed {runs} not drawn: results.csv says why)");
    }
    let legend_top = legend_goes_on_top(&curves, xv.log);
    Some(Chart {
        title,
        x_label: axis.label,
        y_label: "eta (steady mean)".into(),
        log_x: xv.log,
        log_y: false,
        curves,
        marks: Vec::new(),
        legend_top,
    })
}

/// The legend's corner on the right: the upper one when more of what is drawn lies in the
/// lower right than in the upper right (a model's dense curve counts a tenth a point).
fn legend_goes_on_top(curves: &[Curve], log_x: bool) -> bool {
    let at = |x: f64| {
        if log_x {
            x.max(f64::MIN_POSITIVE).ln()
        } else {
            x
        }
    };
    let points = || {
        curves
            .iter()
            .flat_map(|c| c.points.iter().map(move |p| (c.model, p)))
    };
    let span = |v: &mut dyn Iterator<Item = f64>| {
        v.filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            })
    };
    let (x0, x1) = span(&mut points().map(|(_, p)| at(p.0)));
    let (y0, y1) = span(&mut points().map(|(_, p)| p.1));
    let (mut low, mut high) = (0.0, 0.0);
    for (model, p) in points() {
        let (x, y) = ((at(p.0) - x0) / (x1 - x0), (p.1 - y0) / (y1 - y0));
        let weight = if model { 0.1 } else { 1.0 };
        if x > 0.55 && y < 0.4 {
            low += weight;
        } else if x > 0.55 && y > 0.6 {
            high += weight;
        }
    }
    low > high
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::parse_group;

    #[test]
    fn a_failed_run_is_no_point_of_its_curve_and_the_title_says_so() {
        let varies = vec![parse_group("drive.amplitude=0.01,0.02,0.03").unwrap()];
        let results: Vec<RunResult> = ["0.01", "0.02", "0.03"]
            .iter()
            .enumerate()
            .map(|(i, a)| RunResult {
                values: vec![("drive.amplitude".into(), a.to_string())],
                eta_mean: Some(0.5 + 0.1 * i as f64),
                // the middle one stopped after a period: its eta is not a steady one
                status: if i == 1 {
                    RunStatus::Failed
                } else {
                    RunStatus::Ok
                },
                ..RunResult::default()
            })
            .collect();
        let chart = eta_chart(&|_| None, &varies, &results).unwrap();
        let simulated: Vec<f64> = chart.curves[0].points.iter().map(|p| p.0).collect();
        assert_eq!(simulated, vec![10.0, 30.0], "amplitudes drawn, mm");
        assert!(
            chart
                .title
                .ends_with("(1 failed run not drawn: results.csv says why)"),
            "{}",
            chart.title
        );
        let all_ok: Vec<RunResult> = results
            .into_iter()
            .map(|r| RunResult {
                status: RunStatus::Ok,
                ..r
            })
            .collect();
        let chart = eta_chart(&|_| None, &varies, &all_ok).unwrap();
        assert_eq!(chart.curves[0].points.len(), 3);
        assert_eq!(chart.title, "eta against amplitude A");
    }

    #[test]
    fn the_legend_goes_where_the_curves_leave_room() {
        let curve = |points: Vec<(f64, f64, Option<f64>)>| Curve {
            points,
            ..Curve::default()
        };
        // rising: the upper right is taken, the lower right free
        let rising = curve(vec![(1.0, 0.2, None), (2.0, 0.5, None), (3.0, 0.9, None)]);
        assert!(!legend_goes_on_top(&[rising], false));
        let falling = curve(vec![(1.0, 0.9, None), (2.0, 0.5, None), (3.0, 0.2, None)]);
        assert!(legend_goes_on_top(&[falling], false));
    }
}

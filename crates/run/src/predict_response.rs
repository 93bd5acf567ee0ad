//! `gdamp predict --response`: a structure's response curve with the damper as the
//! amplitude-dependent viscous damper of a prescribed-drive eta(A) table, by harmonic balance
//! (`gdamp_analyze::harmonic`), and its chart beside a simulated sweep's curve.

use std::path::{Path, PathBuf};

use gdamp_analyze::decay::read_prescribed;
use gdamp_analyze::harmonic::{balance, Balance};
use gdamp_analyze::study::{chart_place, write_chart, Chart, Curve, Marks};
use gdamp_scene::Scene;

use crate::Error;

/// The forcing frequencies of `--frequencies`, Hz: a list or START..STOP:N.
pub fn frequencies(spec: &str) -> Result<Vec<f64>, Error> {
    let spec = format!("drive.forcing_frequency={spec}");
    let vary = crate::plan::parse_vary(&spec).map_err(|e| format!("--frequencies: {e}"))?;
    let frequencies = vary
        .values
        .iter()
        .map(|v| {
            v.parse::<f64>()
                .map_err(|_| format!("--frequencies: {v} is not a number of Hz"))
        })
        .collect::<Result<_, _>>()?;
    Ok(frequencies)
}

/// The balance at each forcing frequency (Hz) for `scene`'s structure and grains, from the
/// prescribed-drive sweep table at `table` (its `drive.amplitude` and `eta_mean` columns).
pub fn predict_response(
    scene: &Scene,
    table: &Path,
    frequencies: &[f64],
) -> Result<Vec<Balance>, Error> {
    let Some(structure) = scene.structure() else {
        return Err("--response needs a structure or a spring: set drive.kind = \"structure\" (or \"spring\")".into());
    };
    if structure.force == 0.0 && structure.base_amplitude == 0.0 {
        return Err(
            "--response needs an excitation: give drive.force or structure.base_amplitude".into(),
        );
    }
    let points = read_prescribed(table, "")?;
    Ok(frequencies
        .iter()
        .map(|&f| {
            let mut d = structure.clone();
            d.forcing_omega = 2.0 * std::f64::consts::PI * f;
            balance(&d, scene.total_mass(), &points, d.forcing_omega)
        })
        .collect())
}

/// A structure sweep's simulated curve in `results.csv`: (forcing frequency, amplitude) of the
/// rows whose `drive.force` (if varied) is the scene's.
pub fn simulated_curve(results: &Path, scene: &Scene) -> Result<Vec<(f64, f64)>, Error> {
    let table = gdamp_analyze::output::TextTable::read(results)?;
    let col = |name: &str| table.column(name);
    let (Some(f), Some(a)) = (col("drive.forcing_frequency"), col("amplitude")) else {
        return Err(format!(
            "{}: not a structure sweep over drive.forcing_frequency (needs its amplitude column)",
            results.display()
        )
        .into());
    };
    let force = col("drive.force");
    let mut out: Vec<(f64, f64)> = table
        .rows
        .iter()
        .filter_map(|cells| {
            let num = |k: usize| cells.get(k).and_then(|c| c.parse::<f64>().ok());
            if let Some(k) = force {
                if num(k) != scene.drive.force {
                    return None;
                }
            }
            Some((num(f)?, num(a)?))
        })
        .collect();
    out.sort_by(|p, q| p.0.total_cmp(&q.0));
    Ok(out)
}

/// Predicted (every root; the largest as the curve), the empty structure's and the simulated
/// amplitudes against the forcing frequency, in mm.
pub fn response_chart(balances: &[Balance], simulated: &[(f64, f64)], label: &str) -> Chart {
    let mm = 1e3;
    let mut curves = vec![
        Curve {
            label: format!("predicted (harmonic balance), {label}"),
            points: balances
                .iter()
                .filter_map(|b| Some((b.forcing_frequency, b.roots.last()?.amplitude * mm, None)))
                .collect(),
            model: true,
            ..Curve::default()
        },
        Curve {
            label: "empty structure (analytic)".into(),
            points: balances
                .iter()
                .map(|b| (b.forcing_frequency, b.amplitude_empty * mm, None))
                .collect(),
            model: true,
            ..Curve::default()
        },
    ];
    if !simulated.is_empty() {
        curves.insert(
            0,
            Curve {
                label: format!("simulated, {label}"),
                points: simulated.iter().map(|&(f, a)| (f, a * mm, None)).collect(),
                model: false,
                ..Curve::default()
            },
        );
    }
    let others: Vec<(f64, f64)> = balances
        .iter()
        .flat_map(|b| {
            let n = b.roots.len().saturating_sub(1);
            b.roots[..n]
                .iter()
                .map(|r| (b.forcing_frequency, r.amplitude * mm))
                .collect::<Vec<_>>()
        })
        .collect();
    let marks = if others.is_empty() {
        Vec::new()
    } else {
        vec![Marks {
            label: "other roots (jump)".into(),
            points: others,
            ring: false,
        }]
    };
    Chart {
        title: "frequency response: simulated and predicted".into(),
        x_label: "forcing frequency [Hz]".into(),
        y_label: "container amplitude [mm]".into(),
        log_x: false,
        log_y: false,
        legend_top: true,
        curves,
        marks,
    }
}

/// The balance at each forcing frequency: the empty structure's amplitude, every root's (those
/// whose eta is extrapolated beyond the table starred), the largest root's eta and damping.
pub fn render_balances(balances: &[Balance]) -> String {
    let mut text =
        "forcing Hz  empty mm  predicted mm (every root)  eta   c_eq N s/m\n".to_string();
    for b in balances {
        let roots: Vec<String> = b
            .roots
            .iter()
            .map(|r| {
                format!(
                    "{:.3}{}",
                    r.amplitude * 1e3,
                    if r.extrapolated { "*" } else { "" }
                )
            })
            .collect();
        let last = b.roots.last();
        text += &format!(
            "{:>10.4}  {:>8.3}  {:<26}  {:.3}  {:.3}\n",
            b.forcing_frequency,
            b.amplitude_empty * 1e3,
            roots.join(", "),
            last.map_or(f64::NAN, |r| r.eta),
            last.map_or(f64::NAN, |r| r.equivalent_damping),
        );
    }
    text + "(* eta extrapolated beyond the table's amplitudes)\n"
}

/// Draws the predicted response beside the simulated sweep's curve in `simulated` (a
/// results.csv), if any, as `plot`.svg and .png; the files written.
pub fn write_response_chart(
    plot: &Path,
    balances: &[Balance],
    simulated: Option<&Path>,
    scene: &Scene,
) -> Result<Vec<PathBuf>, Error> {
    let simulated = match simulated {
        Some(p) => simulated_curve(p, scene)?,
        None => Vec::new(),
    };
    let label = match (
        scene.drive.force,
        scene.structure.as_ref().and_then(|s| s.base_amplitude),
    ) {
        (Some(f), _) if f != 0.0 => format!("F = {f} N"),
        (_, Some(a)) => format!("A_b = {} mm", a * 1e3),
        _ => String::new(),
    };
    let chart = response_chart(balances, &simulated, &label);
    let (dir, name) = chart_place(plot, "response");
    Ok(write_chart(dir, &name, &chart)?)
}

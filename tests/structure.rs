//! Dampers on structures through the real program: the empty structure's frequency response
//! against the analytic one (force and base excitation), and bad structures named by key.

mod common;
use common::*;

/// `results.csv` as rows of (column, value).
fn results(dir: &std::path::Path) -> Vec<Vec<(String, String)>> {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

fn number(row: &[(String, String)], key: &str) -> f64 {
    let v = &row
        .iter()
        .find(|(k, _)| k == key)
        .unwrap_or_else(|| panic!("no {key}"))
        .1;
    v.parse().unwrap_or_else(|_| panic!("{key} = {v}"))
}

fn text<'a>(row: &'a [(String, String)], key: &str) -> &'a str {
    &row.iter().find(|(k, _)| k == key).unwrap().1
}

#[test]
fn the_empty_structure_answers_as_its_analytic_frf_to_the_force_and_to_the_ground() {
    for (name, extra) in [
        ("force", vec![]),
        (
            "base",
            vec![
                "--set",
                "structure.base_amplitude=0.002",
                "--set",
                "structure.participation=[1.2, 0.4]",
                "--set",
                "drive.force=0.0",
            ],
        ),
    ] {
        let dir = temp(&format!("empty-structure-{name}"));
        let _ = std::fs::remove_dir_all(&dir);
        let mut args = vec![
            "sweep",
            &*Box::leak(fixture("empty-structure.toml").into_boxed_str()),
            "--vary",
            "drive.forcing_frequency=3.0,5.0,7.5",
            "-o",
            dir.to_str().unwrap(),
            "--jobs",
            "2",
        ];
        args.extend(extra);
        ok(&args);
        let rows = results(&dir);
        assert_eq!(rows.len(), 3);
        for row in &rows {
            let (a, a0) = (number(row, "amplitude"), number(row, "amplitude_empty"));
            assert!((a / a0 - 1.0).abs() < 2e-3, "{name}: {a} against {a0}");
            let (p, p0) = (
                number(row, "phase_lag_deg"),
                number(row, "phase_lag_empty_deg"),
            );
            assert!((p - p0).abs() < 0.2, "{name}: lag {p} against {p0}");
            assert_eq!(text(row, "response_steady"), "yes", "{name}");
            // the one grain never met a wall: the modes are the empty structure's
            assert_eq!(number(row, "grains_force"), 0.0, "{name}");
            for k in ["mode1", "mode2"] {
                let m = number(row, &format!("{k}_amplitude"));
                assert_eq!(
                    m,
                    number(row, &format!("{k}_amplitude_empty")),
                    "{name} {k}"
                );
            }
        }
        for chart in ["response.svg", "response.png", "phase.svg", "phase.png"] {
            assert!(dir.join(chart).exists(), "{name}: no {chart}");
        }
    }
}

#[test]
fn bad_structures_are_named_by_key() {
    let scene = fixture("empty-structure.toml");
    for (set, key) in [
        ("structure.masses=[2.0, 0.0]", "structure.masses"),
        (
            "structure.damping_ratios=[0.1, -0.05]",
            "structure.damping_ratios",
        ),
        ("structure.mounting=[1.0, -0.6, 0.2]", "structure.mounting"),
    ] {
        let err = fails_cleanly(&["scene", &scene, "--set", set]);
        assert!(err.contains(key), "{set}: {err}");
    }
}

/// The vertex of the parabola through the largest point and its neighbours: (frequency, peak).
fn peak(points: &[(f64, f64)]) -> (f64, f64) {
    let i = (0..points.len())
        .max_by(|&a, &b| points[a].1.total_cmp(&points[b].1))
        .unwrap();
    if i == 0 || i + 1 == points.len() {
        return points[i];
    }
    let ((x0, y0), (x1, y1), (x2, y2)) = (points[i - 1], points[i], points[i + 1]);
    // Lagrange through three points, its derivative's zero
    let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
    let c = y0 - a * x0 * x0 - b * x0;
    let x = -b / (2.0 * a);
    (x, a * x * x + b * x + c)
}

#[test]
fn harmonic_balance_predicts_the_forced_seed_damper_s_response_curve() {
    // forced.toml at 7 frequencies and two force levels, against the prediction from the
    // prescribed-drive eta(A) table of docs/spring (the same damper at the same restitution)
    let frequencies = "4.0,4.5,4.75,5.0,5.25,5.5,6.0";
    let dir = temp("forced-response");
    let _ = std::fs::remove_dir_all(&dir);
    ok(&[
        "sweep",
        &fixture("forced.toml"),
        "--vary",
        &format!("drive.forcing_frequency={frequencies}"),
        "--vary",
        "drive.force=15,30",
        "-o",
        dir.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    let rows = results(&dir);
    let table = root().join("docs/spring/prescribed.csv");
    for force in [15.0, 30.0] {
        let mut simulated: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| number(r, "drive.force") == force)
            .map(|r| (number(r, "drive.forcing_frequency"), number(r, "amplitude")))
            .collect();
        simulated.sort_by(|a, b| a.0.total_cmp(&b.0));
        let predicted = json(&ok(&[
            "predict",
            &fixture("forced.toml"),
            "--set",
            &format!("drive.force={force}"),
            "--response",
            table.to_str().unwrap(),
            "--frequencies",
            frequencies,
            "--json",
        ]));
        let predicted: Vec<(f64, f64)> = predicted
            .as_array()
            .unwrap()
            .iter()
            .map(|b| {
                let roots = b["roots"].as_array().unwrap();
                (
                    b["forcing_frequency"].as_f64().unwrap(),
                    roots.last().unwrap()["amplitude"].as_f64().unwrap(),
                )
            })
            .collect();
        let (fs, a_s) = peak(&simulated);
        let (fp, a_p) = peak(&predicted);
        assert!(
            (a_p / a_s - 1.0).abs() < 0.10,
            "{force} N: peak {a_p} predicted against {a_s} simulated"
        );
        assert!(
            (fp / fs - 1.0).abs() < 0.02,
            "{force} N: peak at {fp} Hz predicted against {fs} Hz"
        );
    }
}

#[test]
fn equivalent_damping_from_a_free_decay_and_from_a_forced_run_agree_at_the_same_amplitude() {
    // the forced seed damper at resonance settles near 21 mm; a free decay of the same damper
    // and container from 24 mm passes through it
    let forced = temp("forced-c-eq.mcap");
    ok(&[
        "run",
        &fixture("forced.toml"),
        "-o",
        forced.to_str().unwrap(),
        "--force",
    ]);
    let r = json(&ok(&["analyze", "--json", forced.to_str().unwrap()]));
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k}: {v}"));
    let response = &r["response"];
    let (amplitude, c_forced) = (f(response, "amplitude"), f(response, "equivalent_damping"));
    let forced_noise = f(response, "equivalent_damping_change").abs() * c_forced;
    let decay = temp("decay-c-eq.mcap");
    ok(&[
        "run",
        &fixture("free-decay.toml"),
        "--set",
        "drive.amplitude=0.024",
        "--periods",
        "9",
        "-o",
        decay.to_str().unwrap(),
        "--force",
    ]);
    let d = json(&ok(&["analyze", "--json", decay.to_str().unwrap()]));
    // the first cycle forms the lump; the rest against a line in A, its scatter the noise
    let cycles: Vec<(f64, f64)> = d["decay"]["cycles"].as_array().unwrap()[1..]
        .iter()
        .map(|c| (f(c, "amplitude"), f(c, "equivalent_damping")))
        .collect();
    assert!(cycles.len() >= 6, "{d}");
    let n = cycles.len() as f64;
    let (ma, mc) = (
        cycles.iter().map(|c| c.0).sum::<f64>() / n,
        cycles.iter().map(|c| c.1).sum::<f64>() / n,
    );
    let slope = cycles.iter().map(|c| (c.0 - ma) * (c.1 - mc)).sum::<f64>()
        / cycles.iter().map(|c| (c.0 - ma).powi(2)).sum::<f64>();
    let scatter = (cycles
        .iter()
        .map(|c| (c.1 - mc - slope * (c.0 - ma)).powi(2))
        .sum::<f64>()
        / (n - 2.0))
        .sqrt();
    let (lo, hi) = (cycles.last().unwrap().0, cycles[0].0);
    assert!(
        lo < amplitude && amplitude < hi,
        "{amplitude} outside {lo}..{hi}"
    );
    let c_decay = mc + slope * (amplitude - ma);
    let noise = scatter.hypot(forced_noise);
    assert!(
        (c_decay - c_forced).abs() < 3.0 * noise.max(0.01 * c_forced),
        "at {amplitude} m: decay {c_decay} +- {scatter}, forced {c_forced} +- {forced_noise}"
    );
}

#[test]
fn design_for_a_structure_scores_boxes_and_simulates_the_winner_on_it() {
    let cache = temp("design-structure");
    let out = json(&ok(&[
        "design",
        &fixture("two-modes.toml"),
        "--structure",
        "--table",
        root().join("docs/design/table.csv").to_str().unwrap(),
        "--max-periods",
        "6",
        "--cache",
        cache.to_str().unwrap(),
        "--json",
    ]));
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k}: {v}"));
    let (winner, scene_box) = (&out["winner"], &out["scene_box"]);
    // the winner's predicted peak is the least of all scored, below the empty structure's
    assert!(
        f(winner, "peak_amplitude") <= f(scene_box, "peak_amplitude"),
        "{out}"
    );
    assert!(
        f(winner, "peak_amplitude") < f(&out, "empty_peak_amplitude"),
        "{out}"
    );
    for r in out["runners_up"].as_array().unwrap() {
        assert!(
            f(r, "peak_amplitude") >= f(winner, "peak_amplitude"),
            "{out}"
        );
    }
    // both were simulated on the structure
    assert!(f(winner, "simulated_amplitude") > 0.0, "{out}");
    assert!(f(scene_box, "simulated_amplitude") > 0.0, "{out}");
    // a prescribed drive has no structure to design for
    let err = fails_cleanly(&[
        "design",
        "--structure",
        "--table",
        root().join("docs/design/table.csv").to_str().unwrap(),
    ]);
    assert!(err.contains("drive.kind"), "{err}");
}

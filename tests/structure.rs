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
        .map(|l| header.iter().cloned().zip(l.split(',').map(String::from)).collect())
        .collect()
}

fn number(row: &[(String, String)], key: &str) -> f64 {
    let v = &row.iter().find(|(k, _)| k == key).unwrap_or_else(|| panic!("no {key}")).1;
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
            let (p, p0) = (number(row, "phase_lag_deg"), number(row, "phase_lag_empty_deg"));
            assert!((p - p0).abs() < 0.2, "{name}: lag {p} against {p0}");
            assert_eq!(text(row, "response_steady"), "yes", "{name}");
            // the one grain never met a wall: the modes are the empty structure's
            assert_eq!(number(row, "grains_force"), 0.0, "{name}");
            for k in ["mode1", "mode2"] {
                let m = number(row, &format!("{k}_amplitude"));
                assert_eq!(m, number(row, &format!("{k}_amplitude_empty")), "{name} {k}");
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
        ("structure.damping_ratios=[0.1, -0.05]", "structure.damping_ratios"),
        ("structure.mounting=[1.0, -0.6, 0.2]", "structure.mounting"),
    ] {
        let err = fails_cleanly(&["scene", &scene, "--set", set]);
        assert!(err.contains(key), "{set}: {err}");
    }
}

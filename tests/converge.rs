//! End-to-end: `gdamp converge` on the small fast scene with a short ladder.

use std::process::Command;

mod common;
use common::{fixture, temp};

#[test]
fn a_short_ladder_tables_both_models_fits_the_error_and_marks_the_stability_edge() {
    let dir = temp("ladder");
    let scene = fixture("small-fast.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_gdamp"))
        .args(["converge", scene.as_str(), "--periods", "1"])
        .args([
            "--fractions",
            "0.45,0.1,0.05,0.025",
            "-o",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("converge.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 8);
    let num = |r: &Vec<&str>, name: &str| -> f64 { r[col(name)].parse().unwrap() };
    for (i, model) in ["viscoelastic", "hertz"].iter().enumerate() {
        let rs = &rows[4 * i..4 * i + 4];
        assert!(rs.iter().all(|r| r[col("model")] == *model), "{csv}");
        // tau_H/2.2 is beyond Verlet's stability edge: the run stops, energy appearing
        assert_eq!(rs[0][col("status")], "blows-up", "{csv}");
        assert!(rs[0].join(",").contains("try time.dt"), "{csv}");
        // the finer steps finish, with their errors against the converged value of the fit
        for r in &rs[1..] {
            assert_ne!(r[col("status")], "blows-up", "{csv}");
            assert!(
                num(r, "eta_error").is_finite() && num(r, "eta_step_error") >= 0.0,
                "{csv}"
            );
            assert!(num(r, "energy_error").abs() < 0.05, "{csv}");
            assert!(num(r, "cost_s_per_period") > 0.0);
        }
        // the time-step error is second order: a quarter from tau_H/10 to tau_H/20
        let ratio = num(&rs[2], "eta_step_error") / num(&rs[1], "eta_step_error");
        assert!((ratio - 0.25).abs() < 1e-9, "{csv}");
        let e_err = num(&rs[3], "restitution_error");
        assert!(e_err < 0.005, "{csv}");
        // at most one recommended step per model, and never a failed one
        let rec: Vec<_> = rs
            .iter()
            .filter(|r| r[col("recommended")] == "yes")
            .collect();
        assert!(
            rec.len() <= 1 && rec.iter().all(|r| r[col("status")] == "ok"),
            "{csv}"
        );
    }
    for f in ["converge.parquet", "converge.svg", "converge.png"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    assert!(
        stdout.contains("cheapest time step with eta within 1%")
            || stdout.contains("no time step is accurate"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_default_time_step_is_the_one_the_seed_chart_recommends() {
    // docs/converge/converge.csv is `gdamp converge -o docs/converge` (README, "Time step")
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/converge/converge.csv");
    let csv = std::fs::read_to_string(path).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let chosen: Vec<f64> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| r[col("model")] == "viscoelastic" && r[col("recommended")] == "yes")
        .map(|r| r[col("dt_fraction")].parse().unwrap())
        .collect();
    assert_eq!(chosen.len(), 1, "{csv}");
    // the step the seed runs at, as a fraction of the Hertz time the ladder is of
    let seed = gdamp_sim::Scene::default();
    let c = gdamp_sim::Simulation::constants_of(&seed);
    let tau = gdamp_sim::timestep::hertz_time(&seed, &c.contacts);
    let default = c.dt / tau;
    assert!(
        (chosen[0] / default - 1.0).abs() < 1e-9,
        "chart {} vs default {default}",
        chosen[0]
    );
}

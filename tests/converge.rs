//! End-to-end: `gdamp converge` on the small fast scene with a short ladder.

use std::process::Command;

mod common;
use common::{fixture, temp};

#[test]
fn a_short_ladder_tables_both_models_and_marks_the_stability_edge() {
    let dir = temp("ladder");
    let scene = fixture("small-fast.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_gdamp"))
        .args(["converge", scene.as_str(), "--periods", "1"])
        .args(["--fractions", "0.1,0.05,0.025", "-o", dir.to_str().unwrap()])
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
    assert_eq!(rows.len(), 6);
    for (i, model) in ["viscoelastic", "hertz"].iter().enumerate() {
        let rs = &rows[3 * i..3 * i + 3];
        assert!(rs.iter().all(|r| r[col("model")] == *model), "{csv}");
        // tau_H/10 is beyond the stability edge of this scene: the run stops with an error
        assert_eq!(rs[0][col("status")], "blows-up", "{csv}");
        // the finest is the reference: no error against itself
        assert_eq!(rs[2][col("eta_error")], "0.0", "{csv}");
        assert_eq!(rs[2][col("status")], "ok", "{csv}");
        let e_err: f64 = rs[2][col("restitution_error")].parse().unwrap();
        assert!(e_err < 0.01, "{csv}");
        let cost: f64 = rs[2][col("cost_s_per_period")].parse().unwrap();
        assert!(cost > 0.0);
    }
    for f in ["converge.parquet", "converge.svg", "converge.png"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    assert!(stdout.contains("cheapest time step within 1%"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

//! End-to-end: `gdamp design` through the real program. A tiny problem (40 grains in 20 mm
//! cavities at 50 Hz, two periods per run) simulates its table and designs, then reruns from
//! the cache without simulating; the committed seed table answers a search without simulating.

use std::path::Path;
use std::time::SystemTime;

mod common;
use common::{fails_cleanly, fixture, json, ok_output, root};

/// Every run file of a cache with its modification time.
fn run_files(cache: &Path) -> Vec<(String, SystemTime)> {
    let mut out = Vec::new();
    for table in std::fs::read_dir(cache).unwrap() {
        let runs = table.unwrap().path().join("runs");
        for f in std::fs::read_dir(&runs).unwrap() {
            let f = f.unwrap();
            out.push((
                f.file_name().to_string_lossy().into_owned(),
                f.metadata().unwrap().modified().unwrap(),
            ));
        }
    }
    out.sort();
    out
}

fn tiny(cache: &str, simulate_points: &str) -> Vec<String> {
    [
        "design",
        &fixture("small-fast.toml"),
        "--band",
        "0.01..0.012",
        "--count",
        "40",
        "--parts",
        "2",
        "--max-length",
        "0.026",
        "--cross-section",
        "0.02,0.02",
        "--length-step",
        "0.002",
        "--max-periods",
        "2",
        "--simulate-points",
        simulate_points,
        "--cache",
        cache,
        "--json",
    ]
    .map(String::from)
    .to_vec()
}

#[test]
fn a_tiny_design_simulates_once_then_answers_from_the_cache() {
    let cache = common::temp("cache");
    let c = cache.display().to_string();
    let args = tiny(&c, "2");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let first = ok_output(&args);
    let v = json(&String::from_utf8_lossy(&first.stdout));
    assert!(v["table_runs"]["simulated"].as_u64().unwrap() >= 8, "{v}");
    assert!(v["design_runs"]["simulated"].as_u64().unwrap() >= 2, "{v}");
    assert_eq!(v["table_runs"]["failed"], 0, "{v}");
    let designs = v["designs"].as_array().unwrap();
    assert_eq!(designs[0]["role"], "winner");
    for d in designs {
        let cav = d["cavities"].as_array().unwrap();
        let grains: u64 = cav.iter().map(|c| c["count"].as_u64().unwrap()).sum();
        assert_eq!(grains, 40, "{d}");
        let length: f64 = cav.iter().map(|c| c["length"].as_f64().unwrap()).sum();
        if d["role"] != "scene" && d["role"] != "three-part" {
            assert!(length <= 0.026 + 1e-9, "{d}");
        }
        let (min, mean) = (
            d["eta_min"].as_f64().unwrap(),
            d["eta_mean"].as_f64().unwrap(),
        );
        assert!((0.0..=1.2).contains(&min) && min <= mean, "{d}");
        for p in d["eta_curve"].as_array().unwrap() {
            assert!(p["amplitude"].as_f64().is_some() && p["eta_predicted"].as_f64().is_some());
            assert!(p.get("eta_simulated").is_some());
        }
    }
    // the winner was simulated whole at both ends of the band
    let w = &designs[0];
    let simulated: Vec<f64> = w["eta_curve"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|p| p["eta_simulated"].as_f64())
        .collect();
    assert_eq!(simulated.len(), 2, "{w}");
    assert!(w["eta_simulated_min"].as_f64().is_some(), "{w}");
    let files = run_files(&cache);
    assert!(files.iter().any(|f| f.0.ends_with(".mcap")));

    // again: nothing simulated, the same answer, no run file touched
    let again = ok_output(&args);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(!stderr.contains("simulating"), "{stderr}");
    let u = json(&String::from_utf8_lossy(&again.stdout));
    assert_eq!(u["table_runs"]["simulated"], 0, "{u}");
    assert_eq!(u["design_runs"]["simulated"], 0, "{u}");
    assert_eq!(u["designs"], v["designs"]);
    assert_eq!(run_files(&cache), files);

    // the cached table answers through --table as well, with no cache at all
    let table = Path::new(u["table_dir"].as_str().unwrap()).join("table.csv");
    let elsewhere = common::temp("unused-cache");
    let t = table.display().to_string();
    let e = elsewhere.display().to_string();
    let mut args = tiny(&e, "0");
    args.extend(["--table".into(), t]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let w = json(&String::from_utf8_lossy(&ok_output(&args).stdout));
    assert_eq!(w["designs"][0]["cavities"], v["designs"][0]["cavities"]);
    assert!(!elsewhere.exists());
}

#[test]
fn the_committed_seed_table_gives_the_documented_design_without_simulating() {
    let table = root().join("docs/design/table.csv");
    let t = table.display().to_string();
    let cache = common::temp("no-cache");
    let c = cache.display().to_string();
    let plots = common::temp("plots");
    std::fs::create_dir_all(&plots).unwrap();
    let plot = plots.join("design.png").display().to_string();
    let out = ok_output(&[
        "design",
        "--band",
        "0.01..0.07",
        "--table",
        &t,
        "--simulate-points",
        "0",
        "--cache",
        &c,
        "--json",
        "--plot",
        &plot,
    ]);
    let v = json(&String::from_utf8_lossy(&out.stdout));
    assert!(!cache.exists());
    // the candidates' chart and the table's two, on the amplitude axis in mm
    for chart in ["candidates", "table-amplitudes", "table-counts"] {
        let svg = std::fs::read_to_string(plots.join(format!("design-{chart}.svg")))
            .unwrap_or_else(|e| panic!("design-{chart}.svg: {e}"));
        assert!(svg.contains("eta"), "{chart}");
    }
    let candidates = std::fs::read_to_string(plots.join("design-candidates.svg")).unwrap();
    assert!(candidates.contains("amplitude A [mm]"));
    let designs = v["designs"].as_array().unwrap();
    let role = |r: &str| designs.iter().find(|d| d["role"] == r).unwrap();
    let winner = role("winner");
    // docs/design.md: the winner's predicted worst case beats one box's and the 1:2:3 damper's
    let best_box = role("best-single-box")["eta_min"].as_f64().unwrap();
    let three = role("three-part");
    let w = winner["eta_min"].as_f64().unwrap();
    assert!(w > best_box + 0.05, "{w} vs one box {best_box}");
    assert!(w > three["eta_min"].as_f64().unwrap(), "{winner} {three}");
    assert!(three["rank"].as_u64().unwrap() > 1);
    assert!(
        winner["cavities"].as_array().unwrap().len() >= 2,
        "{winner}"
    );
    // the table's interpolation error was measured against held-out runs
    assert!(v["table"]["held_out"].as_array().unwrap().len() >= 6);
}

#[test]
fn mesh_cavities_are_scored_by_the_model_and_the_best_is_simulated() {
    let cache = common::temp("mesh-cache");
    let c = cache.display().to_string();
    let mut args = tiny(&c, "2");
    for m in ["hexagon.stl", "cube.stl"] {
        args.extend([
            "--mesh".into(),
            root().join("fixtures/meshes").join(m).display().to_string(),
        ]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let v = json(&String::from_utf8_lossy(&ok_output(&args).stdout));
    let meshes = v["meshes"].as_array().unwrap();
    assert_eq!(meshes.len(), 2, "{v}");
    let worst = |m: &serde_json::Value| m["eta_min"].as_f64().unwrap();
    assert!(worst(&meshes[0]) >= worst(&meshes[1]), "best first: {v}");
    for m in meshes {
        let curve = m["eta_curve"].as_array().unwrap();
        // the band's scoring amplitudes, each with the model's eta and uncertainty
        assert_eq!(
            curve.len(),
            v["amplitudes"].as_array().unwrap().len(),
            "{m}"
        );
        assert!(curve
            .iter()
            .all(|p| p["uncertainty"].as_f64().unwrap() > 0.0));
        let mean = m["eta_mean"].as_f64().unwrap();
        assert!(worst(m) <= mean && mean <= 1.0, "{m}");
    }
    // the best one simulated whole at both ends of the band, the other not
    assert!(meshes[0]["eta_simulated_min"].as_f64().is_some(), "{v}");
    assert!(meshes[1]["eta_simulated_min"].is_null(), "{v}");
    assert_eq!(v["mesh_runs"]["simulated"], 2, "{v}");
    // a mesh that is no file is named
    let mut bad = tiny(&c, "0");
    bad.extend(["--mesh".into(), "/nonexistent/cavity.stl".into()]);
    let bad: Vec<&str> = bad.iter().map(String::as_str).collect();
    let err = fails_cleanly(&bad);
    assert!(err.contains("/nonexistent/cavity.stl"), "{err}");
}

#[test]
fn bad_flags_say_what_is_wrong() {
    let table = root().join("docs/design/table.csv").display().to_string();
    for (extra, says) in [
        (vec!["--band", "0.07..0.01"], "reversed"),
        (vec!["--band", "0.01-0.07"], "A_MIN..A_MAX"),
        (vec!["--band", "0.01..x"], "'x' is not a number"),
        (
            vec!["--band", "0.01..0.07", "--max-length", "0.02"],
            "need a cavity at least",
        ),
        (
            vec!["--band", "0.01..0.07", "--cross-section", "0.003,0.05"],
            "too small for grains",
        ),
        (
            vec!["--band", "0.01..0.07", "--cross-section", "0.05"],
            "W,H",
        ),
        (
            vec!["--band", "0.01..0.07", "--cavities", "0"],
            "at least one cavity",
        ),
        (
            vec!["--band", "0.01..0.07", "--cavities", "5", "--parts", "4"],
            "--parts 4 cannot fill 5",
        ),
        (
            vec![
                "--band",
                "0.01..0.07",
                "--cavities",
                "3",
                "--max-length",
                "0.03",
            ],
            "3 cavities for 507 grains need",
        ),
        (vec!["--band", "0.01..0.07", "--mass=-1"], "positive mass"),
        (
            vec!["--band", "0.01..0.07", "--frequency", "0"],
            "positive frequency",
        ),
        (
            vec!["--band", "0.01..0.07", "--table", "/nonexistent.csv"],
            "cannot read the design table",
        ),
        (
            vec![
                "--band",
                "0.01..0.07",
                "--table",
                &table,
                "--cross-section",
                "0.04,0.05",
            ],
            "another cross-section",
        ),
        (
            vec![
                "--band",
                "0.005..0.07",
                "--table",
                &table,
                "--simulate-points",
                "0",
            ],
            "lies outside",
        ),
    ] {
        let mut args = vec!["design"];
        args.extend(extra.iter().copied());
        let e = fails_cleanly(&args);
        assert!(e.contains(says), "{args:?}: {e}");
    }
    // a spring drive has no prescribed amplitude to design for
    let e = fails_cleanly(&[
        "design",
        &fixture("free-decay.toml"),
        "--band",
        "0.01..0.07",
    ]);
    assert!(e.contains("prescribed drive"), "{e}");
}

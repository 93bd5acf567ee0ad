//! End-to-end: `gdamp analyze` and `gdamp predict` on the fixture logs of fixtures/logs/
//! (made by fixtures/regenerate.sh from fixtures/scenes/). Expected values are derived here from
//! the scene files and the raw log (through gdamp-record), never copied from the analysis.

use std::f64::consts::PI;

use gdamp_record::LogReader;

mod common;
use common::*;

fn log(name: &str) -> String {
    root()
        .join("fixtures/logs")
        .join(format!("{name}.mcap"))
        .display()
        .to_string()
}

fn scene_file(name: &str) -> String {
    root()
        .join("fixtures/scenes")
        .join(format!("{name}.toml"))
        .display()
        .to_string()
}

fn analyze(path: &str) -> serde_json::Value {
    json(&ok(&["analyze", path, "--json"]))
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The values a fixture scene file gives, read with this test's own arithmetic.
struct Scene {
    amplitude: f64,
    omega: f64,
    size: [f64; 3],
    count: f64,
    radius: f64,
    density: f64,
}

impl Scene {
    fn read(name: &str) -> Scene {
        let t: toml::Table =
            toml::from_str(&std::fs::read_to_string(scene_file(name)).unwrap()).unwrap();
        let size: Vec<f64> = t["container"]["size"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect();
        assert_eq!(
            t["drive"]["axis"].as_str(),
            Some("x"),
            "these tests assume the drive along x"
        );
        Scene {
            amplitude: t["drive"]["amplitude"].as_float().unwrap(),
            omega: 2.0 * PI * t["drive"]["frequency"].as_float().unwrap(),
            size: [size[0], size[1], size[2]],
            count: t["particles"]["count"].as_integer().unwrap() as f64,
            radius: t["particles"]["radius"].as_float().unwrap(),
            density: t["particles"]["density"].as_float().unwrap(),
        }
    }
    fn grain_volume(&self) -> f64 {
        self.count * 4.0 / 3.0 * PI * self.radius.powi(3)
    }
    fn e_max(&self) -> f64 {
        4.0 * self.grain_volume() * self.density * self.amplitude.powi(2) * self.omega.powi(2)
    }
    /// L_g for a layer of all grains over the cross-section at solid fraction `phi`.
    fn gap(&self, phi: f64) -> f64 {
        self.size[0] - self.grain_volume() / (phi * self.size[1] * self.size[2])
    }
}

/// eta per period straight from the log: the /wall cumulative work at the period boundaries
/// round(k * steps_per_period), over E_max of the scene file.
fn eta_from_wall(name: &str) -> Vec<f64> {
    let reader = LogReader::open(log(name)).unwrap();
    let spp: f64 = reader.metadata().unwrap()["steps_per_period"]
        .parse()
        .unwrap();
    let walls: Vec<(u64, f64)> = reader
        .wall(..)
        .map(|w| w.map(|w| (w.step, w.work)).unwrap())
        .collect();
    let work_at = |step: u64| walls.iter().find(|w| w.0 == step).map(|w| w.1);
    let e_max = Scene::read(name).e_max();
    let mut etas = Vec::new();
    for k in 0u64.. {
        let (a, b) = (
            (k as f64 * spp).round() as u64,
            ((k + 1) as f64 * spp).round() as u64,
        );
        match (work_at(a), work_at(b)) {
            (Some(wa), Some(wb)) => etas.push((wb - wa) / e_max),
            _ => break,
        }
    }
    etas
}

/// phi - sin(phi) = c by Newton from phi = pi (the function is convex there, so it converges
/// from above).
fn phase(c: f64) -> f64 {
    let mut phi = PI;
    for _ in 0..100 {
        phi -= (phi - phi.sin() - c) / (1.0 - phi.cos());
    }
    phi
}

#[test]
fn fixture_logs_are_small_and_complete() {
    for name in ["collect-and-collide", "gaseous", "clumped"] {
        let bytes = std::fs::metadata(log(name)).unwrap().len();
        assert!(bytes <= 2_000_000, "{name}: {bytes} bytes");
        let r = analyze(&log(name));
        assert_eq!(r["complete"], true, "{name}");
        assert!(
            r["warnings"].as_array().unwrap().is_empty(),
            "{name}: {}",
            r["warnings"]
        );
    }
}

#[test]
fn each_fixture_gets_its_regime() {
    for (name, regime) in [
        ("collect-and-collide", "collect-and-collide"),
        ("gaseous", "gaseous"),
        ("clumped", "clumped"),
    ] {
        let r = analyze(&log(name));
        assert_eq!(
            r["regime"], regime,
            "{name}: features {}",
            r["regime_features"]
        );
        assert!(
            f(&r["regime_confidence"]) > 0.8,
            "{name}: {}",
            r["classification"]
        );
    }
}

#[test]
fn eta_per_period_is_the_wall_work_over_e_max() {
    for name in ["collect-and-collide", "gaseous", "clumped"] {
        let expected = eta_from_wall(name);
        let r = analyze(&log(name));
        let periods = r["periods"].as_array().unwrap();
        assert_eq!(periods.len(), expected.len(), "{name}");
        assert!(expected.len() >= 10, "{name}: {} periods", expected.len());
        for (p, e) in periods.iter().zip(&expected) {
            assert!(
                (f(&p["eta"]) - e).abs() <= 1e-12 * e.abs().max(1e-3),
                "{name}: {p} vs {e}"
            );
        }
        // the steady statistics over the periods the analysis calls steady
        let from = r["steady_from"].as_u64().unwrap() as usize;
        let tail = &expected[from..];
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        let std =
            (tail.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (tail.len() - 1) as f64).sqrt();
        assert!((f(&r["eta_mean"]) - mean).abs() < 1e-12, "{name}");
        assert!((f(&r["eta_std"]) - std).abs() < 1e-12, "{name}");
        assert!(
            (f(&r["eta_stderr"]) - std / (tail.len() as f64).sqrt()).abs() < 1e-12,
            "{name}"
        );
        assert!(from <= expected.len() / 2, "{name}: transient until {from}");
    }
}

#[test]
fn analysis_equals_the_engines_own_period_numbers() {
    let mut runs: Vec<String> = ["collect-and-collide", "gaseous", "clumped"]
        .iter()
        .map(|n| log(n))
        .collect();
    // and a run made now by this build's engine
    let fresh = temp("small-fast.mcap");
    let small = root().join("fixtures/scenes/small-fast.toml");
    ok(&[
        "run",
        small.to_str().unwrap(),
        "-o",
        fresh.to_str().unwrap(),
    ]);
    runs.push(fresh.display().to_string());
    for path in runs {
        let reader = LogReader::open(&path).unwrap();
        let engine: Vec<_> = reader.periods().map(|p| p.unwrap()).collect();
        let r = analyze(&path);
        let periods = r["periods"].as_array().unwrap();
        assert_eq!(periods.len(), engine.len(), "{path}");
        for (p, e) in periods.iter().zip(&engine) {
            assert_eq!(p["index"].as_u64(), Some(e.index as u64));
            assert_eq!(p["step_start"].as_u64(), Some(e.step_start), "{path}");
            assert_eq!(p["step_end"].as_u64(), Some(e.step_end), "{path}");
            assert!(
                (f(&p["work"]) - e.work).abs() <= 1e-12 * e.work.abs(),
                "{path}: {p} vs {e:?}"
            );
            assert!(
                (f(&p["e_max"]) - e.e_max).abs() <= 1e-12 * e.e_max,
                "{path}"
            );
            assert!(
                (f(&p["eta"]) - e.efficiency).abs() <= 1e-12 * e.efficiency.abs().max(1e-6),
                "{path}"
            );
        }
        assert!(f(&r["engine_check"]["max_eta_difference"]) <= 1e-12);
    }
}

#[test]
fn collect_and_collide_gap_and_model_match_the_geometry() {
    let name = "collect-and-collide";
    let s = Scene::read(name);
    let r = analyze(&log(name));
    let q = &r["quasi_particle"];
    assert_eq!(q["gap_source"], "frames", "{q}");
    let gap = f(&q["gap_length"]);
    // the layer of all grains over the cross-section, no denser than random close packing and
    // no looser than solid fraction 0.25 (simulated lumps are loose: about 0.3 here and in the
    // seed scene)
    let (lo, hi) = (s.gap(0.25), s.gap(0.64));
    assert!(
        lo < gap && gap < hi,
        "L_g = {gap} outside [{lo}, {hi}]: {q}"
    );
    let fraction = f(&q["layer_solid_fraction"]);
    assert!(
        (fraction - s.grain_volume() / ((s.size[0] - gap) * s.size[1] * s.size[2])).abs() < 1e-12
    );
    // the lump's travel, the centre-of-mass range, is a second measure of the same gap
    let travel = f(&q["com_range"]);
    assert!(
        (travel - gap).abs() < 0.15 * gap,
        "travel {travel} vs gap {gap}"
    );
    assert!((f(&q["a0"]) - gap / PI).abs() < 1e-15);
    assert_eq!(q["applicable"], true);
    let expected = (1.0 - phase(gap / s.amplitude).cos()).powi(2) / 4.0;
    assert!(
        (f(&q["eta_model"]) - expected).abs() < 1e-12,
        "{q} vs {expected}"
    );
    let eta = f(&r["eta_mean"]);
    assert!((f(&q["eta_difference"]) - (eta - expected)).abs() < 1e-12);
    // steady from period to period, unlike the gaseous run
    assert!(f(&r["eta_std"]) < 0.05 * eta, "{}", r["eta_std"]);
    // with the measured gap, the model predicts the measured efficiency
    assert!((eta - expected).abs() < 0.05, "eta {eta}, model {expected}");
    // the centre of mass swings across the gap, opposite to the box at the fundamental
    let h1 = &r["com_fit"]["harmonics"][0];
    assert!(f(&h1["amplitude"]) > 0.3 * gap, "{h1}");
}

#[test]
fn below_a0_the_model_gives_a_reason_not_a_number() {
    for name in ["gaseous", "clumped"] {
        let s = Scene::read(name);
        let r = analyze(&log(name));
        let q = &r["quasi_particle"];
        assert!(s.amplitude < f(&q["a0"]), "{name}: {q}");
        assert!(q["eta_model"].is_null(), "{name}: {q}");
        assert_eq!(q["applicable"], false);
        assert!(
            q["reason"].as_str().unwrap().contains("below A_0"),
            "{name}: {q}"
        );
        assert!(q["eta_difference"].is_null());
        // no lump forms: the gap is the one a random-packed layer would leave
        assert_eq!(q["gap_source"], "packing estimate");
        assert!(
            (f(&q["gap_length"]) - s.gap(0.6)).abs() < 1e-12,
            "{name}: {q}"
        );
    }
    // gaseous: eta fluctuates period to period, clumped: near zero
    let gas = analyze(&log("gaseous"));
    assert!(
        f(&gas["eta_std"]) > 0.1 * f(&gas["eta_mean"]),
        "{}",
        gas["eta_std"]
    );
    let clumped = analyze(&log("clumped"));
    assert!(
        f(&clumped["eta_mean"]).abs() < 0.02,
        "{}",
        clumped["eta_mean"]
    );
}

#[test]
fn a_truncated_log_is_analysed_up_to_what_it_holds() {
    let full = std::fs::read(log("collect-and-collide")).unwrap();
    let cut = temp("cut.mcap");
    std::fs::write(&cut, &full[..full.len() * 6 / 10]).unwrap();
    let out = gdamp(&["analyze", cut.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("warning") && stderr.contains("incomplete"),
        "{stderr}"
    );
    let r = json(&String::from_utf8(out.stdout).unwrap());
    assert_eq!(r["complete"], false);
    let whole = analyze(&log("collect-and-collide"));
    let (short, long) = (
        r["periods"].as_array().unwrap(),
        whole["periods"].as_array().unwrap(),
    );
    assert!(
        !short.is_empty() && short.len() < long.len(),
        "{} of {}",
        short.len(),
        long.len()
    );
    for (a, b) in short.iter().zip(long) {
        assert_eq!(a["eta"], b["eta"]);
    }
    // cut before the first period is flushed: a clear error, no panic
    let stub = temp("stub.mcap");
    std::fs::write(&stub, &full[..full.len() / 50]).unwrap();
    let err = fails(&["analyze", stub.to_str().unwrap()]);
    assert!(err.contains("stub.mcap"), "{err}");
    // the text report says it too
    let text = ok(&["analyze", cut.to_str().unwrap()]);
    assert!(
        text.contains("INCOMPLETE") && text.contains("warning: incomplete log"),
        "{text}"
    );
}

#[test]
fn tables_and_charts_are_written() {
    let (csv, parquet, plots) = (temp("csv"), temp("parquet"), temp("plots"));
    let out = ok(&[
        "analyze",
        &log("collect-and-collide"),
        "--csv",
        csv.to_str().unwrap(),
        "--parquet",
        parquet.to_str().unwrap(),
        "--plot",
        plots.to_str().unwrap(),
    ]);
    assert!(out.contains("regime: collect-and-collide"), "{out}");
    let r = analyze(&log("collect-and-collide"));
    let n = r["periods"].as_array().unwrap().len();
    let periods = std::fs::read_to_string(csv.join("periods.csv")).unwrap();
    let mut lines = periods.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(lines.clone().count(), n);
    let eta_col = header
        .iter()
        .position(|h| *h == "eta")
        .expect("an eta column");
    let first: f64 = lines
        .next()
        .unwrap()
        .split(',')
        .nth(eta_col)
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(first, f(&r["periods"][0]["eta"]));
    let wall = std::fs::read_to_string(csv.join("wall.csv")).unwrap();
    assert_eq!(
        wall.lines().count() - 1,
        r["run"]["wall_samples"].as_u64().unwrap() as usize
    );
    for name in ["periods", "wall", "frames", "energy"] {
        let bytes = std::fs::read(parquet.join(format!("{name}.parquet"))).unwrap();
        assert!(
            bytes.starts_with(b"PAR1") && bytes.ends_with(b"PAR1"),
            "{name}.parquet"
        );
    }
    for name in ["eta", "com", "wall_force", "model"] {
        let png = std::fs::read(plots.join(format!("{name}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG"), "{name}.png");
        let svg = std::fs::read_to_string(plots.join(format!("{name}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("<text"), "{name}.svg");
    }
}

#[test]
fn predict_uses_the_grain_volume_at_random_packing() {
    let s = Scene::read("collect-and-collide");
    let p = json(&ok(&[
        "predict",
        &scene_file("collect-and-collide"),
        "--json",
    ]));
    assert_eq!(p["packing_fraction"], 0.6);
    assert!((f(&p["gap_length"]) - s.gap(0.6)).abs() < 1e-12, "{p}");
    assert!((f(&p["a0"]) - s.gap(0.6) / PI).abs() < 1e-12);
    let expected = (1.0 - phase(s.gap(0.6) / s.amplitude).cos()).powi(2) / 4.0;
    assert!((f(&p["eta_model"]) - expected).abs() < 1e-12, "{p}");
    assert_eq!(p["regime"], "collect-and-collide");
    let close = json(&ok(&[
        "predict",
        &scene_file("collect-and-collide"),
        "--packing",
        "0.64",
        "--json",
    ]));
    assert!((f(&close["gap_length"]) - s.gap(0.64)).abs() < 1e-12);
    // below A_0: no number
    let low = json(&ok(&[
        "predict",
        &scene_file("collect-and-collide"),
        "--set",
        "drive.amplitude=0.002",
        "--json",
    ]));
    assert!(
        low["eta_model"].is_null() && low["reason"].as_str().unwrap().contains("below A_0"),
        "{low}"
    );
    assert_eq!(low["regime"], "gaseous");
    // the seed: near the thesis optimum A = 12.8 mm
    let seed = json(&ok(&["predict", "--json"]));
    assert!((f(&seed["amplitude_over_a0"]) - 1.0).abs() < 0.1, "{seed}");
    let text = ok(&["predict"]);
    assert!(text.contains("A_0") && text.contains("random"), "{text}");
}

#[test]
fn bad_input_gets_a_clear_error() {
    let err = fails(&["analyze", "/nonexistent/run.mcap"]);
    assert!(err.contains("/nonexistent/run.mcap"), "{err}");
    let err = fails(&["analyze", &scene_file("gaseous")]);
    assert!(err.contains("not an MCAP"), "{err}");
    let empty = temp("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    fails(&["analyze", empty.to_str().unwrap()]);
    let err = fails(&["predict", "--packing", "2"]);
    assert!(err.contains("packing"), "{err}");
    let err = fails(&["predict", "--set", "particles.count=20000"]);
    assert!(err.contains("no gap"), "{err}");
    let err = fails(&["predict", "--set", "drive.amplitud=1"]);
    assert!(err.contains("drive.amplitud"), "{err}");
}

/// At the default step the period boundaries fall between /wall samples: every recorded
/// period is still analysed, exactly as the engine booked it, and without a warning.
#[test]
fn a_default_step_run_analyses_every_period_exactly() {
    let out = temp("default-step.mcap");
    let o = out.to_str().unwrap();
    ok(&["run", "--set", "time.periods=3", "-o", o]);
    let a = analyze(o);
    let periods = a["periods"].as_array().unwrap();
    assert_eq!(periods.len(), 3, "{a}");
    for p in periods {
        assert_eq!(p["eta"], p["eta_engine"], "{p}");
        assert_eq!(p["work_exact"], true);
    }
    let warnings = a["warnings"].to_string();
    assert!(!warnings.contains("fall between"), "{warnings}");
}

/// A log cut inside its first chunk is named as damaged, not as a run that recorded nothing;
/// a corrupt chunk in the middle is skipped with the time span it held, and the rest analysed.
#[test]
fn a_damaged_log_names_the_damage_and_analyses_the_rest() {
    let out = temp("to-damage.mcap");
    let o = out.to_str().unwrap();
    ok(&[
        "run",
        &scene_file("small-fast"),
        "--set",
        "time.periods=3",
        "-o",
        o,
    ]);
    let bytes = std::fs::read(&out).unwrap();
    let chunks: Vec<(usize, usize)> = mcap_records(&bytes)
        .into_iter()
        .filter(|r| r.1 == MCAP_CHUNK)
        .map(|(at, _, len)| (at, len))
        .collect();
    // cut in the middle of the first chunk (the metadata before it is kept whole)
    let cut = temp("cut.mcap");
    std::fs::write(&cut, &bytes[..chunks[0].0 + chunks[0].1 / 2]).unwrap();
    let err = fails_cleanly(&["analyze", cut.to_str().unwrap()]);
    assert!(
        err.contains("incomplete log") && err.contains("ends inside the chunk"),
        "{err}"
    );
    assert!(chunks.len() >= 3, "{} chunks", chunks.len());
    let (start, len) = chunks[1];
    let mut flipped = bytes.clone();
    for b in &mut flipped[start + len / 2..start + len / 2 + 16] {
        *b ^= 0xff;
    }
    let bad = temp("flipped.mcap");
    std::fs::write(&bad, &flipped).unwrap();
    let a = analyze(bad.to_str().unwrap());
    let warnings = a["warnings"].to_string();
    assert!(
        warnings.contains("corrupt chunk at offset")
            && warnings.contains("skipped it: the messages from t ="),
        "{warnings}"
    );
    assert!(!a["periods"].as_array().unwrap().is_empty(), "{a}");
}

//! End-to-end: the real `gdamp` program as a user runs it.

mod common;
use common::*;

/// Efficiency per period from `gdamp run`'s table.
fn efficiencies(stdout: &str) -> Vec<String> {
    stdout
        .lines()
        .filter(|l| {
            l.split_whitespace().count() == 5
                && l.trim_start()
                    .chars()
                    .next()
                    .is_some_and(|c| c.is_ascii_digit())
        })
        .map(|l| l.split_whitespace().last().unwrap().to_string())
        .collect()
}

#[test]
fn collide_reports_the_scene_restitution_at_its_reference_speed() {
    for target in ["particle", "wall"] {
        let r = json(&ok(&[
            "collide",
            "--velocity",
            "0.80425",
            "--target",
            target,
            "--json",
        ]));
        let e = r["restitution"].as_f64().unwrap();
        assert!((e - 0.9).abs() < 0.0045, "{target}: {r}");
        for key in [
            "restitution_model",
            "contact_time",
            "hertz_time",
            "max_overlap",
            "steps",
            "dissipative_constant",
            "reference_velocity",
            "dt",
        ] {
            assert!(r.get(key).is_some(), "missing {key}: {r}");
        }
    }
    let hertz = json(&ok(&[
        "collide",
        "--model",
        "hertz",
        "--velocity",
        "1",
        "--json",
    ]));
    assert_eq!(hertz["model"], "hertz");
}

#[test]
fn run_records_a_log_that_info_describes() {
    let log = temp("small.mcap");
    let out = ok(&[
        "run",
        &fixture("small-fast.toml"),
        "-o",
        log.to_str().unwrap(),
    ]);
    let etas = efficiencies(&out);
    assert_eq!(etas.len(), 3, "{out}");
    let info = json(&ok(&["info", "--json", log.to_str().unwrap()]));
    assert_eq!(info["complete"], true);
    let count = |topic: &str| {
        info["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["topic"] == topic)
            .map(|c| c["message_count"].as_u64().unwrap())
    };
    assert_eq!(count("/period"), Some(3));
    assert_eq!(count("/snapshot"), Some(3));
    assert_eq!(count("/wall"), Some(3 * 500 + 1));
    assert_eq!(count("/particles"), Some(3 * 20 + 1));
    let scene = info["metadata"]["gdamp"]["scene"].as_str().unwrap();
    assert!(scene.contains("frequency = 50.0"), "{scene}");
    // the log refuses to be overwritten by accident
    let err = fails(&[
        "run",
        &fixture("small-fast.toml"),
        "-o",
        log.to_str().unwrap(),
    ]);
    assert!(err.contains("--force"), "{err}");
}

#[test]
fn resumed_run_continues_bit_identically() {
    let whole = temp("whole.mcap");
    let first = temp("first.mcap");
    let rest = temp("rest.mcap");
    let all = efficiencies(&ok(&[
        "run",
        &fixture("small-fast.toml"),
        "-o",
        whole.to_str().unwrap(),
    ]));
    let head = efficiencies(&ok(&[
        "run",
        &fixture("small-fast.toml"),
        "--periods",
        "2",
        "-o",
        first.to_str().unwrap(),
    ]));
    let tail = efficiencies(&ok(&[
        "run",
        "--resume",
        first.to_str().unwrap(),
        "--periods",
        "1",
        "-o",
        rest.to_str().unwrap(),
    ]));
    assert_eq!(head, all[..2]);
    assert_eq!(tail, all[2..], "resumed period differs");
}

#[test]
fn bad_input_is_named_and_explained() {
    let err = fails(&["run", "--set", "drive.amplitud=0.02"]);
    assert!(
        err.contains("drive.amplitud") && err.contains("drive.amplitude"),
        "{err}"
    );
    let err = fails(&["run", "--set", "material.restitution=2"]);
    assert!(err.contains("material.restitution"), "{err}");
    let err = fails(&["run", "/nonexistent/scene.toml"]);
    assert!(err.contains("/nonexistent/scene.toml"), "{err}");
    let err = fails(&["run", "--set", "particles.count=100000"]);
    assert!(err.contains("particles.count"), "{err}");
    let err = fails(&["collide", "--velocity", "-1"]);
    assert!(err.contains("velocity"), "{err}");
    let junk = temp("junk.mcap");
    std::fs::write(&junk, b"not a log at all").unwrap();
    let err = fails(&["info", junk.to_str().unwrap()]);
    assert!(err.to_lowercase().contains("mcap"), "{err}");
}

#[test]
fn bench_forms_for_a_simulated_time_with_overrides_of_its_own() {
    // 1 ms at a forming step of 1e-6 s is 1000 steps; the timed runs keep the scene's 2e-7 s
    let args = [
        "bench",
        &fixture("small-fast.toml"),
        "--form-time",
        "0.001",
        "--form-set",
        "time.dt=1e-6",
        "--steps",
        "100",
        "--repeat",
        "1",
    ];
    let r = json(&ok(&[&args[..], &["--json"]].concat()));
    assert_eq!(r["form_steps"], 1000, "{r}");
    assert_eq!(r["form_dt"], 1e-6, "{r}");
    assert_eq!(r["dt"], 2e-7, "{r}");
    let per_grain = r["contacts_per_grain"].as_f64().unwrap();
    let contacts = r["contacts"].as_f64().unwrap();
    assert_eq!(per_grain, 2.0 * contacts / 100.0, "{r}");
    assert!(r["wall_contacts_per_grain"].as_f64().is_some(), "{r}");
    let text = ok(&args);
    assert!(
        text.contains("contacts_per_grain=") && text.contains("form_steps=1000"),
        "{text}"
    );
    // one line per thread count, timed from the same formed state
    let lines = ok(&[&args[..], &["--threads", "1,2", "--json"]].concat());
    let runs: Vec<serde_json::Value> = lines.lines().map(json).collect();
    assert_eq!(runs.len(), 2, "{lines}");
    assert_eq!(
        (runs[0]["threads"].as_u64(), runs[1]["threads"].as_u64()),
        (Some(1), Some(2))
    );
    for key in ["contacts", "contacts_at_end", "listed_pairs"] {
        assert_eq!(runs[0][key], r[key], "{key}: {lines}");
        assert_eq!(runs[1][key], r[key], "{key}: {lines}");
    }
    // a bad time, a bad forming override and both ways of forming at once are named
    let err = fails_cleanly(&["bench", "--form-time=-1"]);
    assert!(err.contains("--form-time"), "{err}");
    let err = fails_cleanly(&["bench", "--form-set", "material.restitution=2"]);
    assert!(
        err.contains("--form-set") && err.contains("material.restitution"),
        "{err}"
    );
    let err = fails(&["bench", "--form-time", "1", "--form-periods", "1"]);
    assert!(err.contains("--form-periods"), "{err}");
    let err = fails(&["bench", "--threads", "0"]);
    assert!(err.contains("--threads"), "{err}");
}

#[test]
fn too_large_a_time_step_stops_the_run_and_keeps_the_log() {
    let log = temp("unstable.mcap");
    let err = fails(&[
        "run",
        &fixture("small-fast.toml"),
        "--set",
        "time.dt=2e-5",
        "-o",
        log.to_str().unwrap(),
    ]);
    assert!(err.contains("try time.dt"), "{err}");
    let info = json(&ok(&["info", "--json", log.to_str().unwrap()]));
    assert_eq!(
        info["complete"], true,
        "the log of a failed run is still finished"
    );
}

#[test]
fn a_reader_that_stops_early_ends_the_output_quietly() {
    // `gdamp scene | head -1`: stdout closes after the first line
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_gdamp"))
        .args(["scene"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("name = "), "{first}");
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
}

#[test]
fn scene_prints_the_resolved_seed() {
    let text = ok(&["scene"]);
    assert!(
        text.contains("count = 507") && text.contains("restitution = 0.9"),
        "{text}"
    );
    // the fixture spells out the defaults: it resolves to the same scene and time step
    let same = ok(&["scene", &fixture("seed.toml")]);
    assert_eq!(same, text);
    let step = text
        .lines()
        .find_map(|l| l.strip_prefix("# runs at dt = "))
        .unwrap_or_else(|| panic!("no time step line in {text}"));
    assert!(step.contains("tau_H/14.0 (the default"), "{step}");
}

#[test]
fn bench_forms_a_multicomponent_damper_for_part_of_a_period() {
    // after 0.3 periods the container is off the origin; the timed runs start with it at the
    // origin and every grain still in its own cavity
    let out = ok(&[
        "bench",
        &fixture("two-cavities.toml"),
        "--form-periods",
        "0.3",
        "--steps",
        "20",
        "--repeat",
        "1",
    ]);
    assert!(out.contains("particles=600"), "{out}");
}

//! End-to-end: `gdamp sweep` on the small fast scene, one or two periods per run.

use std::path::Path;

mod common;
use common::{fixture, gdamp, ok, temp};

fn scene() -> String {
    fixture("small-fast.toml")
}

/// The CSV as rows of (column, value) maps.
fn rows(dir: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            // the error column may hold commas: only the leading columns are compared
            head.iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

#[test]
fn a_two_by_two_sweep_tables_every_run_and_resumes_without_rerunning() {
    let dir = temp("grid");
    let d = dir.display().to_string();
    let s = scene();
    let args = [
        "sweep",
        s.as_str(),
        "--vary",
        "drive.amplitude=0.008,0.0128",
        "--vary",
        "material.friction=0.1,0.3",
        "--periods",
        "1",
        "--jobs",
        "2",
        "-o",
        d.as_str(),
    ];
    let out = ok(&args);
    assert!(out.contains("ran 4 runs, reused 0 finished runs"), "{out}");
    let r = rows(&dir);
    assert_eq!(r.len(), 4);
    let grid: Vec<(String, String)> = r
        .iter()
        .map(|m| (m["drive.amplitude"].clone(), m["material.friction"].clone()))
        .collect();
    assert_eq!(
        grid,
        [
            ("0.008", "0.1"),
            ("0.008", "0.3"),
            ("0.0128", "0.1"),
            ("0.0128", "0.3")
        ]
        .map(|(a, b)| (a.to_string(), b.to_string()))
    );
    for m in &r {
        assert_eq!(m["status"], "ok", "{m:?}");
        assert_eq!(m["periods"], "1");
        assert_eq!(m["steps"], "100000");
        let eta: f64 = m["eta_mean"].parse().unwrap();
        assert!(eta > 0.0 && eta < 1.2, "{m:?}");
        assert!(!m["regime"].is_empty());
        assert!(dir.join(&m["log"]).exists(), "{m:?}");
    }
    for f in ["results.parquet", "eta.svg", "eta.png"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let info = ok(&["info", dir.join(&r[0]["log"]).to_str().unwrap()]);
    assert!(
        info.contains("complete") && !info.contains("incomplete"),
        "{info}"
    );

    // restarted: nothing runs again, the logs stay as they were
    let log = dir.join(&r[3]["log"]);
    let before = std::fs::metadata(&log).unwrap().modified().unwrap();
    let out = ok(&args);
    assert!(out.contains("ran 0 runs, reused 4 finished runs"), "{out}");
    assert_eq!(std::fs::metadata(&log).unwrap().modified().unwrap(), before);
    assert_eq!(rows(&dir).len(), 4);

    // a run killed before its result was written (its log cut short) is redone, alone
    let name = log.file_stem().unwrap().to_str().unwrap().to_string();
    std::fs::remove_file(dir.join("runs").join(format!("{name}.json"))).unwrap();
    let bytes = std::fs::read(&log).unwrap();
    std::fs::write(&log, &bytes[..bytes.len() / 3]).unwrap();
    let out = ok(&args);
    assert!(out.contains("ran 1 runs, reused 3 finished runs"), "{out}");
    assert_eq!(std::fs::read(&log).unwrap().len(), bytes.len());
    assert_eq!(rows(&dir)[3]["eta_mean"], r[3]["eta_mean"]);

    // another plan is another run
    let mut two = args.to_vec();
    two[7] = "2";
    let out = ok(&two);
    assert!(out.contains("ran 4 runs, reused 0 finished runs"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failing_run_is_a_row_with_its_error_and_until_steady_stops_early() {
    let dir = temp("fail");
    let d = dir.display().to_string();
    let s = scene();
    let out = ok(&[
        "sweep",
        s.as_str(),
        "--vary",
        "time.dt=2e-7,2e-5",
        "--until-steady",
        "10",
        "--min-periods",
        "2",
        "--max-periods",
        "5",
        "-o",
        d.as_str(),
    ]);
    assert!(out.contains("ran 2 runs"), "{out}");
    let r = rows(&dir);
    assert_eq!(r.len(), 2);
    assert_eq!(r[0]["status"], "ok");
    // a tolerance every run meets: stops at the fewest steady periods trusted (3), before the max
    assert_eq!(r[0]["periods"], "3");
    assert_eq!(r[1]["status"], "failed");
    assert_eq!(r[1]["error_kind"], "overlap");
    assert!(r[1]["suggested_dt"].parse::<f64>().unwrap() > 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_vary_says_what_is_wrong() {
    let s = scene();
    for (vary, says) in [
        ("drive.amplitude", "expected KEY=LIST"),
        (
            "drive.amplitdue=0.01,0.02",
            "unknown scene key 'drive.amplitdue'",
        ),
        ("drive.amplitude=0.01..0.02:x", "N 'x'"),
        ("drive.amplitude=0..0.02:3log", "positive ends"),
        ("drive.amplitude=abc", "drive.amplitude"),
    ] {
        let out = gdamp(&["sweep", s.as_str(), "--vary", vary, "-o", "/nonexistent/x"]);
        assert!(!out.status.success(), "{vary}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{vary}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn a_study_file_gives_the_scene_the_values_and_the_run_length() {
    let dir = temp("study");
    std::fs::create_dir_all(&dir).unwrap();
    let study = dir.join("tiny.toml");
    std::fs::write(
        &study,
        format!(
            "question = \"a test\"\nscene = {:?}\nset = [\"drive.frequency=50\"]\nvary = [\"material.restitution=0.5,0.9\"]\nperiods = 1\n",
            scene()
        ),
    )
    .unwrap();
    let out_dir = dir.join("out");
    let out = ok(&[
        "sweep",
        "--study",
        study.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.contains("ran 2 runs"), "{out}");
    let r = rows(&out_dir);
    assert_eq!(r.len(), 2);
    assert_eq!(r[1]["material.restitution"], "0.9");
    assert_eq!(r[1]["periods"], "1");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_shipped_study_resolves_all_its_scenes() {
    let studies = common::root().join("fixtures/studies");
    for e in std::fs::read_dir(&studies).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let out_dir = temp(path.file_stem().unwrap().to_str().unwrap());
        let out = ok(&[
            "sweep",
            "--study",
            path.to_str().unwrap(),
            "--dry-run",
            "-o",
            out_dir.to_str().unwrap(),
        ]);
        assert!(out.contains("to run"), "{}: {out}", path.display());
    }
}

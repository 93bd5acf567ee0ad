//! End-to-end: what `gdamp run` records survives a kill, and `gdamp info` tells what a log holds.
//!
//! The crash test kills a real `gdamp run` with SIGKILL mid-run. `gdamp run` says on stderr when
//! a period has been flushed to its log (one line per period when stderr is not a terminal), so
//! the test knows, without guessing from timings, how far the run had got: after reporting n
//! periods it can have simulated at most up to the end of period n + 1 (the next flush comes
//! before the next report and before any further step).

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

mod common;
use common::*;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn info_json(log: &Path) -> serde_json::Value {
    let text = ok(&["info", "--json", s(log)]);
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

fn count(info: &serde_json::Value, topic: &str) -> u64 {
    info["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["topic"] == topic)
        .and_then(|c| c["message_count"].as_u64())
        .unwrap_or(0)
}

/// The Python interpreter with the official MCAP readers, if there is one ($GDAMP_PYTHON, else
/// python3; CI installs `mcap` and `mcap-protobuf-support` into it).
fn python_with_mcap() -> Option<String> {
    let py = std::env::var("GDAMP_PYTHON").unwrap_or_else(|_| "python3".into());
    let found = Command::new(&py)
        .args(["-c", "import mcap, mcap_protobuf"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    found.then_some(py)
}

/// `tests/conformance/check_log.py` on a log: the official reader must agree with `gdamp info`.
fn official_reader_agrees(log: &Path) {
    let Some(py) = python_with_mcap() else {
        eprintln!(
            "note: no python3 with mcap and mcap-protobuf-support; official reader check skipped"
        );
        return;
    };
    let info = log.with_extension("info.json");
    std::fs::write(&info, ok(&["info", "--json", s(log)])).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/conformance/check_log.py");
    let out = Command::new(py)
        .arg(script)
        .arg(log)
        .arg(&info)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "check_log.py on {}:\n{text}{}",
        log.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains(", 0 failed"), "{text}");
    eprint!("{text}");
}

/// `period N ends at t = T s: ...` lines of `gdamp run`'s stderr: (N, T).
fn flushed_period(line: &str) -> Option<(u32, f64)> {
    let rest = line.strip_prefix("period ")?;
    let (index, rest) = rest.split_once(" ends at t = ")?;
    let (t, rest) = rest.split_once(" s: ")?;
    rest.ends_with("(flushed to the log)")
        .then(|| Some((index.parse().ok()?, t.parse().ok()?)))?
}

#[test]
fn a_run_killed_with_sigkill_loses_at_most_one_period_and_resumes_from_its_log() {
    use std::os::unix::process::ExitStatusExt as _;

    let log = temp("killed.mcap");
    let scene = fixture("small-fast.toml");
    let period = 1.0 / 50.0; // small-fast drives at 50 Hz
    let mut child = Command::new(env!("CARGO_BIN_EXE_gdamp"))
        .args(["run", &scene, "--set", "time.periods=100000", "-o", s(&log)])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("gdamp run starts");
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = mpsc::channel();
    let lines = std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines() {
            let Ok(line) = line else { break };
            let _ = tx.send(line);
        }
    });

    // Wait (bounded) for three flushed periods, timing the last one.
    let deadline = Instant::now() + Duration::from_secs(180);
    let mut seen = Vec::new();
    let mut reported: Vec<(u32, f64, Instant)> = Vec::new();
    while reported.len() < 3 {
        let left = deadline.saturating_duration_since(Instant::now());
        match rx.recv_timeout(left) {
            Ok(line) => {
                if let Some((index, t)) = flushed_period(&line) {
                    reported.push((index, t, Instant::now()));
                }
                seen.push(line);
            }
            Err(_) => {
                let _ = child.kill();
                panic!(
                    "gdamp run did not flush 3 periods in time; stderr so far:\n{}",
                    seen.join("\n")
                );
            }
        }
    }
    // Kill it about half way through the next period.
    let wall_per_period = reported[2].2 - reported[1].2;
    std::thread::sleep(wall_per_period / 2);
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert_eq!(
        status.signal(),
        Some(9),
        "gdamp run was not killed: {status}"
    );
    lines.join().unwrap();
    // What it reported before it died (the pipe keeps what it wrote up to the kill).
    for line in rx.try_iter() {
        if let Some((index, t)) = flushed_period(&line) {
            reported.push((index, t, Instant::now()));
        }
        seen.push(line);
    }
    let all: Vec<u32> = reported.iter().map(|r| r.0).collect();
    assert_eq!(all, (0..all.len() as u32).collect::<Vec<_>>(), "{seen:?}");
    let n = reported.len() as f64;
    let (_, last_reported_t, _) = *reported.last().unwrap();
    assert!((last_reported_t - n * period).abs() < 1e-9, "{seen:?}");

    // The log is incomplete, and gdamp info says so and how much it recovered.
    let info = info_json(&log);
    assert_eq!(info["complete"], false, "{info}");
    let recovery = &info["recovery"];
    assert!(recovery.is_object(), "no recovery report: {info}");
    let recovered_messages = recovery["messages_recovered"].as_u64().unwrap();
    assert_eq!(recovered_messages, info["message_count"].as_u64().unwrap());
    let recovered_t = recovery["last_time"].as_f64().expect("a recovered time");
    assert_eq!(recovered_t, info["end_time"].as_f64().unwrap());
    let text = ok(&["info", s(&log)]);
    let status_line = text.lines().find(|l| l.starts_with("status:")).unwrap();
    assert!(
        status_line.contains("INCOMPLETE")
            && status_line.contains(&format!(
                "recovered {recovered_messages} messages up to t = {recovered_t} s"
            )),
        "{status_line}"
    );

    // Everything reported as flushed survived; the run had got at most to the end of the period
    // after the last one reported, so at most one period of simulation is lost.
    assert!(
        recovered_t >= n * period - 1e-9,
        "{n} periods were flushed but the log holds only up to t = {recovered_t} s"
    );
    let reached_at_most = (n + 1.0) * period;
    let lost = reached_at_most - recovered_t;
    assert!(
        lost <= period + 1e-9,
        "up to {lost} s lost, more than a period ({period} s)"
    );
    let recovered_periods = count(&info, "/period");
    eprintln!(
        "killed after {n} periods reported flushed; the log holds {recovered_periods} periods, \
         {recovered_messages} messages up to t = {recovered_t} s; at most {lost} s lost"
    );
    assert!(
        recovered_periods >= n as u64 && recovered_periods <= n as u64 + 1,
        "{info}"
    );
    assert_eq!(count(&info, "/snapshot"), recovered_periods);
    assert!(count(&info, "/wall") > 500 * n as u64, "{info}");
    let last_snapshot = info["last"]["snapshot"]["time"].as_f64().unwrap();
    assert!(
        (last_snapshot - recovered_periods as f64 * period).abs() < 1e-9,
        "{info}"
    );

    // The official reader reads the cut log too, as far as it goes.
    official_reader_agrees(&log);

    // Resume from the recovered log: the next period is exactly that of an uninterrupted run.
    let resumed = temp("killed-continued.mcap");
    let out = ok_output(&[
        "run",
        "--resume",
        s(&log),
        "--periods",
        "1",
        "-o",
        s(&resumed),
    ]);
    let warning = String::from_utf8_lossy(&out.stderr);
    assert!(
        warning.contains("is incomplete")
            && warning.contains(&format!("recovered {recovered_messages} messages")),
        "{warning}"
    );
    let resumed_info = info_json(&resumed);
    assert_eq!(resumed_info["complete"], true);
    assert_eq!(
        resumed_info["last"]["period"]["index"].as_u64(),
        Some(recovered_periods)
    );
    assert_eq!(
        resumed_info["metadata"]["gdamp"]["resumed_from"].as_str(),
        Some(s(&log)),
        "{resumed_info}"
    );
    let whole = temp("uninterrupted.mcap");
    let periods = (recovered_periods + 1).to_string();
    ok_output(&["run", &scene, "--periods", &periods, "-o", s(&whole)]);
    let whole_info = info_json(&whole);
    for (what, key) in [
        ("period", "work"),
        ("period", "efficiency"),
        ("wall", "work"),
        ("wall", "step"),
    ] {
        assert_eq!(
            resumed_info["last"][what][key], whole_info["last"][what][key],
            "last {what} {key}: resumed after the kill vs uninterrupted"
        );
    }
}

#[test]
fn info_text_names_every_channel_with_its_count_span_and_scene() {
    let log = temp("one-period.mcap");
    ok_output(&[
        "run",
        &fixture("small-fast.toml"),
        "--periods",
        "1",
        "-o",
        s(&log),
    ]);
    let info = info_json(&log);
    let text = ok(&["info", s(&log)]);
    assert!(text.contains("status:   complete"), "{text}");
    assert!(
        text.contains(&format!("messages: {}", info["message_count"])),
        "{text}"
    );
    let channels = info["channels"].as_array().unwrap();
    let topics: Vec<&str> = channels
        .iter()
        .map(|c| c["topic"].as_str().unwrap())
        .collect();
    assert_eq!(
        topics,
        [
            "/wall",
            "/particles",
            "/energy",
            "/period",
            "/snapshot",
            "/foxglove/scene",
            "/tf"
        ]
    );
    for c in channels {
        let topic = c["topic"].as_str().unwrap();
        let line = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(topic))
            .unwrap_or_else(|| panic!("no line for {topic}:\n{text}"));
        let words: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(words[1], c["message_count"].to_string(), "{line}");
        assert_eq!(words[2], c["schema"].as_str().unwrap(), "{line}");
    }
    // one period of small-fast at its rates: 500 wall samples, 20 frames, 50 energy samples,
    // plus the samples at t = 0
    let counts: Vec<u64> = topics.iter().map(|t| count(&info, t)).collect();
    assert_eq!(counts, [501, 21, 51, 1, 1, 21, 21]);
    assert!(
        text.contains("time:     0.000000 s to 0.020000 s"),
        "{text}"
    );
    assert!(
        text.contains("name = \"small-fast\""),
        "the scene is shown: {text}"
    );
    assert!(text.contains("particles: 100 (radius 0.002 m)"), "{text}");

    // a reader that stops early (`gdamp info LOG | head`) is no error
    for json in [false, true] {
        let mut args = vec!["info", s(&log)];
        if json {
            args.push("--json");
        }
        let mut child = Command::new(env!("CARGO_BIN_EXE_gdamp"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            out.status.success() && stderr.is_empty(),
            "gdamp {args:?} into a closed pipe: {}: {stderr}",
            out.status
        );
    }
}

#[test]
fn damaged_and_foreign_files_get_clear_errors_not_panics() {
    let log = temp("good.mcap");
    ok_output(&[
        "run",
        &fixture("small-fast.toml"),
        "--periods",
        "2",
        "-o",
        s(&log),
    ]);
    let bytes = std::fs::read(&log).unwrap();
    let write = |name: &str, data: &[u8]| {
        let p = temp(name);
        std::fs::write(&p, data).unwrap();
        p
    };

    // empty, or cut inside the header: nothing to recover
    for (name, data) in [
        ("empty.mcap", &bytes[..0]),
        ("header-only.mcap", &bytes[..20]),
    ] {
        let p = write(name, data);
        let err = fails_cleanly(&["info", s(&p)]);
        assert!(
            err.contains(s(&p)) && err.contains("nothing to recover"),
            "{err}"
        );
        let err = fails_cleanly(&[
            "run",
            "--resume",
            s(&p),
            "--periods",
            "1",
            "-o",
            s(&temp("never.mcap")),
        ]);
        assert!(err.contains("nothing to recover"), "{err}");
    }

    // a valid MCAP file of another program (its header names another profile)
    let mut foreign = bytes.clone();
    let at = foreign.windows(5).position(|w| w == b"gdamp").unwrap();
    foreign[at..at + 5].copy_from_slice(b"other");
    let p = write("foreign.mcap", &foreign);
    let err = fails_cleanly(&["info", s(&p)]);
    assert!(
        err.contains("not a gdamp log") && err.contains("'other'"),
        "{err}"
    );
    let err = fails_cleanly(&[
        "run",
        "--resume",
        s(&p),
        "--periods",
        "1",
        "-o",
        s(&temp("never.mcap")),
    ]);
    assert!(err.contains("not a gdamp log"), "{err}");

    // a bit flipped inside the first chunk: the CRC catches it and the error says where
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 4] ^= 0x40;
    let p = write("flipped.mcap", &flipped);
    let err = fails_cleanly(&["info", s(&p)]);
    assert!(err.contains("corrupt") && err.contains("offset"), "{err}");

    // cut mid-chunk: read up to the last complete chunk, with a warning
    let p = write("cut.mcap", &bytes[..bytes.len() * 3 / 4]);
    let text = ok(&["info", s(&p)]);
    assert!(
        text.contains("INCOMPLETE") && text.contains("trailing bytes are lost"),
        "{text}"
    );

    // not a file at all
    let err = fails_cleanly(&["info", s(&std::env::temp_dir())]);
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn bench_record_reports_the_overhead_and_log_size_per_period() {
    let out = ok(&[
        "bench",
        &fixture("small-fast.toml"),
        "--form-periods",
        "0",
        "--steps",
        "1000",
        "--repeat",
        "2",
        "--record",
        "--json",
    ]);
    let r: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    for key in [
        "us_per_step",
        "particle_steps_per_s",
        "contacts_at_end",
        "listed_pairs",
    ] {
        assert!(r.get(key).is_some(), "bench lost its field {key}: {r}");
    }
    let rec = &r["record"];
    assert_eq!(rec["periods"], 1);
    assert_eq!(rec["steps"], 100_000, "one period of small-fast: {rec}");
    // small-fast's rates: 500 wall samples, 20 frames (each with /tf and /foxglove/scene),
    // 50 energy samples per period and the samples at t = 0, a summary and a snapshot
    assert_eq!(rec["messages"], 501 + 3 * 21 + 51 + 2);
    assert_eq!(rec["t_plain_all"].as_array().unwrap().len(), 2);
    let ratio = rec["record_overhead"].as_f64().unwrap();
    let t = |k: &str| rec[k].as_f64().unwrap();
    assert!(
        (ratio - (t("t_recorded") / t("t_plain") - 1.0)).abs() < 1e-12,
        "{rec}"
    );
    assert!(
        t("t_in_recorder") > 0.0 && t("t_in_recorder") < t("t_recorded_wall"),
        "{rec}"
    );
    let per_period = t("bytes_per_period");
    assert!(per_period > 50e3 && per_period < 1e6, "{rec}");
    assert_eq!(per_period, t("log_bytes"));
    let text = ok(&[
        "bench",
        &fixture("small-fast.toml"),
        "--form-periods",
        "0",
        "--steps",
        "1000",
        "--repeat",
        "1",
        "--record",
    ]);
    assert!(
        text.contains("gdamp_us_per_step=")
            && text.contains("record_overhead=")
            && text.contains("bytes_per_period="),
        "{text}"
    );
}

#[test]
fn a_two_cavity_run_is_analysed_per_cavity_and_read_by_the_official_reader() {
    let dir = std::env::temp_dir().join(format!("gdamp-cavities-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("two.mcap");
    let scene = fixture("two-cavities.toml");
    let whole = ok(&["run", &scene, "--periods", "3", "-o", s(&log), "--force"]);
    official_reader_agrees(&log);
    // killed after two periods and resumed, it goes on bit for bit
    let first = dir.join("first.mcap");
    ok(&["run", &scene, "--periods", "2", "-o", s(&first), "--force"]);
    let rest = ok(&[
        "run",
        "--resume",
        s(&first),
        "--periods",
        "1",
        "-o",
        s(&dir.join("rest.mcap")),
        "--force",
    ]);
    let third = |text: &str| {
        text.lines()
            .find(|l| l.trim_start().starts_with("2 "))
            .map(str::to_string)
    };
    assert!(third(&whole).is_some(), "{whole}");
    assert_eq!(
        third(&rest),
        third(&whole),
        "the resumed third period differs"
    );
    let a: serde_json::Value = serde_json::from_str(&ok(&["analyze", "--json", s(&log)])).unwrap();
    let cavities = a["cavities"].as_array().unwrap();
    assert_eq!(cavities.len(), 2);
    assert_eq!(cavities[0]["particles"], 200);
    assert_eq!(cavities[1]["particles"], 400);
    let mass = |c: &serde_json::Value| c["mass"].as_f64().unwrap();
    let total = a["run"]["total_mass"].as_f64().unwrap();
    assert!((mass(&cavities[0]) + mass(&cavities[1]) - total).abs() < 1e-12 * total);
    // E_diss is the sum of the cavities' wall work; E_max comes from the total mass
    let work: f64 = cavities.iter().map(|c| c["work"].as_f64().unwrap()).sum();
    let eta = a["eta_mean"].as_f64().unwrap();
    let e_max = a["run"]["e_max"].as_f64().unwrap();
    assert!(
        (work / e_max - eta).abs() < 1e-6 * eta.abs(),
        "{work} / {e_max} vs {eta}"
    );
    let weighted: f64 = cavities
        .iter()
        .map(|c| mass(c) * c["eta_mean"].as_f64().unwrap())
        .sum::<f64>()
        / total;
    assert!(
        (weighted - eta).abs() < 1e-6 * eta.abs(),
        "{weighted} vs {eta}"
    );
    for c in cavities {
        assert!(c["gap_length"].as_f64().unwrap() > 0.0 && c["a0"].as_f64().unwrap() > 0.0);
        assert!(c["regime"].is_string());
    }
    // the model per cavity and combined, without simulating
    let p: serde_json::Value = serde_json::from_str(&ok(&[
        "predict",
        "--json",
        &scene,
        "--set",
        "drive.amplitude=0.04",
    ]))
    .unwrap();
    let parts = p["cavities"].as_array().unwrap();
    assert_eq!(parts.len(), 2);
    let combined: f64 = parts
        .iter()
        .map(|c| c["mass"].as_f64().unwrap() * c["prediction"]["eta_model"].as_f64().unwrap())
        .sum::<f64>()
        / total;
    assert!((p["eta_model"].as_f64().unwrap() - combined).abs() < 1e-12);
    std::fs::remove_dir_all(&dir).ok();
}

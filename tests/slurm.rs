//! End-to-end through a real Slurm (tests/slurm/start.sh starts one on this machine): a sweep
//! submitted as a job array gives the same table as the same sweep run here, bit for bit, and a
//! task killed mid-run is resubmitted, alone, by --collect.
//!
//! Skipped, with a message, where Slurm cannot start; never where GDAMP_REQUIRE_SLURM=1 (CI).

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

mod common;
use common::{fixture, ok, temp};

/// Whether a Slurm controller answers here, starting the test cluster if it can.
fn slurm_up() -> bool {
    let ping = || {
        Command::new("scontrol")
            .arg("ping")
            .output()
            .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("UP"))
    };
    if ping() {
        return true;
    }
    let start = common::root().join("tests/slurm/start.sh");
    let started = Command::new(&start).status().is_ok_and(|s| s.success());
    started && ping()
}

/// Slurm, or the reason this test cannot run (a panic where Slurm is required).
fn need_slurm(test: &str) -> bool {
    if slurm_up() {
        return true;
    }
    let why = "no Slurm here: tests/slurm/start.sh could not start one (it needs root and \
               apt-get install -y slurm-wlm munge)";
    if std::env::var("GDAMP_REQUIRE_SLURM").is_ok_and(|v| v == "1") {
        panic!("{test}: GDAMP_REQUIRE_SLURM=1 but {why}");
    }
    // past the test harness's capture, so a skip is seen
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr(), "skipping {test}: {why}");
    false
}

/// `gdamp sweep DIR --collect` until every run is done; the last output.
fn collect_until_done(dir: &Path, within: Duration) -> String {
    let d = dir.display().to_string();
    let started = Instant::now();
    loop {
        let out = ok(&["sweep", &d, "--collect"]);
        if out.contains("runs done") {
            return out;
        }
        assert!(
            started.elapsed() < within,
            "the sweep in {d} did not finish in {within:?}: {out}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
}

/// The table's rows, by column; wall time (which no two runs share) left out.
fn simulated_columns(dir: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert!(head.contains(&"wall_time_s") && head.contains(&"eta_mean"));
    lines
        .map(|l| {
            head.iter()
                .zip(l.split(','))
                .filter(|(h, _)| **h != "wall_time_s")
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

/// The job id in `submitted job ID (...)`.
fn job_id(out: &str) -> String {
    let rest = out
        .split("submitted job ")
        .nth(1)
        .unwrap_or_else(|| panic!("no job submitted: {out}"));
    rest.split_whitespace().next().unwrap().to_string()
}

#[test]
fn a_sweep_on_slurm_tables_the_same_bits_as_the_same_sweep_here() {
    if !need_slurm("a_sweep_on_slurm_tables_the_same_bits_as_the_same_sweep_here") {
        return;
    }
    let (on_slurm, here) = (temp("on-slurm"), temp("here"));
    let scene = fixture("small-fast.toml");
    let sweep = |dir: &Path, extra: &[&str]| {
        let d = dir.display().to_string();
        let mut args = vec![
            "sweep",
            scene.as_str(),
            "--vary",
            "drive.amplitude=0.008,0.0128",
            "--vary",
            "material.friction=0.1,0.3",
            "--periods",
            "2",
            "-o",
            d.as_str(),
        ];
        args.extend_from_slice(extra);
        ok(&args)
    };
    // sbatch's refusal is the error, and leaves no record of a submission
    let d = on_slurm.display().to_string();
    let err = common::fails(&[
        "sweep",
        scene.as_str(),
        "--vary",
        "drive.amplitude=0.008",
        "-o",
        d.as_str(),
        "--slurm",
        "--slurm-arg=--partition=no-such-partition",
    ]);
    assert!(
        err.contains("error: sbatch refused the job array: ") && err.contains("no-such-partition"),
        "{err}"
    );
    assert!(!on_slurm.join("slurm/submit-0.json").exists());
    // two runs per array task: a task runs its runs one after another
    let out = sweep(&on_slurm, &["--slurm", "--runs-per-task", "2"]);
    assert!(out.contains("(2 array tasks for 4 runs)"), "{out}");
    let _ = job_id(&out);
    // each task asked for the time and memory its runs' estimates give, with a margin
    let submission: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(on_slurm.join("slurm/submit-0.json")).unwrap(),
    )
    .unwrap();
    let resources: Vec<&str> = submission["resources"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let value = |prefix: &str| -> u64 {
        let r = resources
            .iter()
            .find_map(|r| r.strip_prefix(prefix))
            .unwrap();
        r.trim_end_matches('M').parse().unwrap()
    };
    assert!((5..60).contains(&value("--time=")), "{resources:?}");
    assert!((200..2000).contains(&value("--mem=")), "{resources:?}");
    let out = collect_until_done(&on_slurm, Duration::from_secs(300));
    assert!(
        out.contains("runs: 4 done, 0 running, 0 pending, 0 failed, 0 missing"),
        "{out}"
    );
    let out = sweep(&here, &["--jobs", "2"]);
    assert!(out.contains("ran 4 runs, reused 0 finished runs"), "{out}");
    let (a, b) = (simulated_columns(&on_slurm), simulated_columns(&here));
    assert_eq!(a.len(), 4);
    assert_eq!(a, b);
    assert!(a.iter().all(|r| r["status"] == "ok" && r["periods"] == "2"));

    // the same command again: nothing is submitted, the table is the same
    let out = sweep(&on_slurm, &["--slurm"]);
    assert!(!out.contains("submitted job"), "{out}");
    assert!(out.contains("all 4 runs done"), "{out}");
    assert_eq!(simulated_columns(&on_slurm), b);
    let _ = std::fs::remove_dir_all(&on_slurm);
    let _ = std::fs::remove_dir_all(&here);
}

#[test]
fn a_task_killed_mid_run_is_resubmitted_alone_by_collect() {
    if !need_slurm("a_task_killed_mid_run_is_resubmitted_alone_by_collect") {
        return;
    }
    let dir = temp("killed");
    let d = dir.display().to_string();
    let scene = fixture("small-fast.toml");
    let out = ok(&[
        "sweep",
        scene.as_str(),
        "--vary",
        "material.friction=0.1,0.2,0.3",
        "--periods",
        "40",
        "-o",
        d.as_str(),
        "--slurm",
    ]);
    let job = job_id(&out);
    let victim = "material.friction=0.2";
    let log = dir.join("runs").join(format!("{victim}.mcap"));
    let result = dir.join("runs").join(format!("{victim}.json"));
    // mid-run: its log has begun, its result is not there
    let started = Instant::now();
    while !(log.exists() && std::fs::metadata(&log).unwrap().len() > 0) {
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "task 1 never started"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        !result.exists(),
        "the run finished before it could be killed"
    );
    let cancel = Command::new("scancel")
        .arg(format!("{job}_1"))
        .status()
        .unwrap();
    assert!(cancel.success());

    // once the others end: one failed, resubmitted alone
    let started = Instant::now();
    let (out, err) = loop {
        let o = common::ok_output(&["sweep", &d, "--collect"]);
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        if out.contains("submitted job") {
            break (out, String::from_utf8_lossy(&o.stderr).into_owned());
        }
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "no resubmission: {out}"
        );
        std::thread::sleep(Duration::from_millis(500));
    };
    assert!(out.contains("1 failed"), "{out}");
    // why, and where the task's output is
    assert!(
        err.contains(&format!(
            "failed {victim}: CANCELLED (job {job}, task 1; its output: "
        )) && err.contains("slurm/0_1.out"),
        "{err}"
    );
    assert!(out.contains("(1 array tasks for 1 runs)"), "{out}");
    assert_ne!(job_id(&out), job);
    let resubmitted: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("slurm/submit-1.json")).unwrap())
            .unwrap();
    assert_eq!(resubmitted["tasks"], serde_json::json!([[victim]]));

    let out = collect_until_done(&dir, Duration::from_secs(300));
    assert!(out.contains("runs: 3 done"), "{out}");
    let rows = simulated_columns(&dir);
    assert_eq!(rows.len(), 3);
    assert!(
        rows.iter()
            .all(|r| r["status"] == "ok" && r["periods"] == "40"),
        "{rows:?}"
    );
    // nothing else was submitted, the resubmitted task ran the victim alone
    assert!(!dir.join("slurm/submit-2.json").exists());
    let task_out = std::fs::read_to_string(dir.join("slurm/1_0.out")).unwrap();
    assert!(task_out.contains(&format!("done {victim}:")), "{task_out}");
    assert!(task_out.contains("ran 1 runs"), "{task_out}");
    let info = ok(&["info", log.to_str().unwrap()]);
    assert!(
        info.contains("complete") && !info.contains("incomplete"),
        "{info}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

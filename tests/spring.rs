//! A damper on a spring through the real program: a free decay and a forced run from scene
//! files, their analysis, and the physics check that a heavy container's free decay gives the
//! prescribed drive's eta at the amplitudes it passes through.

mod common;
use common::*;

use gdamp_record::LogReader;

fn cycles(report: &serde_json::Value) -> &Vec<serde_json::Value> {
    report["decay"]["cycles"]
        .as_array()
        .expect("decay.cycles[]")
}

#[test]
fn a_heavy_containers_free_decay_gives_the_prescribed_drives_eta() {
    // the seed damper on a container 100 times the grains' mass, from 20 mm: the amplitude falls
    // about 3% a cycle, slowly enough for each cycle to be a prescribed run at its amplitude
    let log = temp("decay.mcap");
    ok(&[
        "run",
        &fixture("free-decay.toml"),
        "--set",
        "drive.amplitude=0.02",
        "--periods",
        "7",
        "-o",
        log.to_str().unwrap(),
    ]);
    let report = json(&ok(&["analyze", "--json", log.to_str().unwrap()]));
    let cycles = cycles(&report);
    assert!(cycles.len() >= 6, "{report}");
    for c in cycles {
        for key in ["amplitude", "energy_lost", "eta", "regime", "log_decrement"] {
            assert!(c.get(key).is_some(), "missing {key}: {c}");
        }
    }
    let f = |c: &serde_json::Value, k: &str| c[k].as_f64().unwrap();
    // the envelope falls, and what the container lost went to the grains
    for c in cycles {
        assert!(f(c, "amplitude_end") < f(c, "amplitude_start"), "{c}");
        let (lost, drop) = (f(c, "energy_lost"), f(c, "container_energy_drop"));
        assert!((lost - drop).abs() < 0.02 * drop, "{c}");
    }
    // the first two cycles form the lump (the grains start at rest, at random); then each
    // cycle against prescribed runs at the amplitudes the decay passes through
    let later = &cycles[2..];
    let mean_amplitude = later.iter().map(|c| f(c, "amplitude")).sum::<f64>() / later.len() as f64;
    // eta rises as the amplitude falls towards the optimum: the noise is the scatter about a
    // straight line in A, and the line's value at the mean amplitude is the decay's eta there
    let (amps, etas): (Vec<f64>, Vec<f64>) = later
        .iter()
        .map(|c| (f(c, "amplitude"), f(c, "eta")))
        .unzip();
    let n = etas.len() as f64;
    let mean_decay = etas.iter().sum::<f64>() / n;
    let slope = amps
        .iter()
        .zip(&etas)
        .map(|(a, e)| (a - mean_amplitude) * (e - mean_decay))
        .sum::<f64>()
        / amps
            .iter()
            .map(|a| (a - mean_amplitude).powi(2))
            .sum::<f64>();
    let noise_decay = (amps
        .iter()
        .zip(&etas)
        .map(|(a, e)| (e - mean_decay - slope * (a - mean_amplitude)).powi(2))
        .sum::<f64>()
        / (n - 2.0))
        .sqrt();
    for c in later {
        assert_eq!(c["regime"], "collect-and-collide", "{c}");
    }
    let prescribed = temp("prescribed.mcap");
    ok(&[
        "run",
        "--set",
        &format!("drive.amplitude={mean_amplitude}"),
        "--set",
        "contact.reference_velocity=0.80425",
        "--periods",
        "6",
        "-o",
        prescribed.to_str().unwrap(),
    ]);
    let sine = json(&ok(&["analyze", "--json", prescribed.to_str().unwrap()]));
    assert!(
        sine.get("decay").is_none(),
        "a sine log has no decay: {sine}"
    );
    let eta = sine["eta_mean"].as_f64().unwrap();
    let std = sine["eta_std"].as_f64().unwrap();
    eprintln!(
        "decay {mean_decay:.4} +- {noise_decay:.4} against prescribed {eta:.4} +- {std:.4} at A = {:.2} mm",
        mean_amplitude * 1e3
    );
    // within the period-to-period noise of either (measured: README, "A damper on a spring")
    let noise = std.max(noise_decay).max(0.003);
    assert!(
        (mean_decay - eta).abs() < 3.0 * noise,
        "decay {mean_decay:.4} +- {noise_decay:.4} against prescribed {eta:.4} +- {std:.4} at A = {:.2} mm",
        mean_amplitude * 1e3
    );
}

#[test]
fn a_forced_run_reports_its_steady_response_and_a_sine_log_refuses_compare() {
    let log = temp("forced.mcap");
    ok(&[
        "run",
        &fixture("forced.toml"),
        "--set",
        "drive.mass=2.0",
        "--set",
        "particles.count=100",
        "--set",
        "drive.forcing_frequency=2.5",
        "--set",
        "drive.damping_ratio=0.2",
        "--periods",
        "8",
        "-o",
        log.to_str().unwrap(),
    ]);
    let report = json(&ok(&["analyze", "--json", log.to_str().unwrap()]));
    let forced = &report["decay"]["forced"];
    let amplitude = forced["amplitude"].as_f64().unwrap();
    let lag = forced["phase_lag_deg"].as_f64().unwrap();
    // below resonance (r = 0.5): close to the empty container's F/k / |1 - r^2 + 2 i zeta r|
    let k = 2.0 * (2.0 * std::f64::consts::PI * 5.0_f64).powi(2);
    let (r, zeta) = (0.5_f64, 0.2_f64);
    let empty = 30.0 / k / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt();
    assert!(
        amplitude > 0.5 * empty && amplitude < 1.1 * empty,
        "{forced} (empty {empty})"
    );
    assert!(lag > 0.0 && lag < 90.0, "{forced}");
    let text = ok(&["analyze", log.to_str().unwrap()]);
    assert!(text.contains("forced: 30 N at 2.5 Hz"), "{text}");
    // the frames (and Foxglove's /tf, written from the same centre) follow the container
    let reader = LogReader::open(&log).unwrap();
    let walls: std::collections::BTreeMap<u64, f64> = reader
        .wall(..)
        .map(|w| w.unwrap())
        .map(|w| (w.step, w.position))
        .collect();
    // (the two rates' step grids differ: interpolate the wall samples, 1000 a period, to each frame)
    let mut seen = 0;
    for frame in reader.frames(..) {
        let frame = frame.unwrap();
        let (Some((&s0, &x0)), Some((&s1, &x1))) = (
            walls.range(..=frame.step).next_back(),
            walls.range(frame.step..).next(),
        ) else {
            continue;
        };
        let x = if s1 == s0 {
            x0
        } else {
            x0 + (x1 - x0) * (frame.step - s0) as f64 / (s1 - s0) as f64
        };
        assert!(
            (frame.box_centre[0] - x).abs() < 1e-6,
            "step {}: {} against {x}",
            frame.step,
            frame.box_centre[0]
        );
        seen += 1;
    }
    assert!(
        seen > 100 && walls.values().any(|x| x.abs() > 0.005),
        "{seen} frames"
    );
    // --compare needs a spring log and a sweep's table
    let sine = temp("sine.mcap");
    ok(&[
        "run",
        &fixture("small-fast.toml"),
        "--periods",
        "1",
        "-o",
        sine.to_str().unwrap(),
    ]);
    let err = fails_cleanly(&[
        "analyze",
        sine.to_str().unwrap(),
        "--compare",
        "nothing.csv",
    ]);
    assert!(err.contains("spring"), "{err}");
    let err = fails_cleanly(&[
        "analyze",
        log.to_str().unwrap(),
        "--compare",
        "/nonexistent/results.csv",
    ]);
    assert!(err.contains("/nonexistent/results.csv"), "{err}");
}

#[test]
fn bad_spring_values_are_named() {
    for (set, key) in [
        ("drive.mass=-1", "drive.mass"),
        ("drive.mass=0", "drive.mass"),
        ("drive.frequency=0", "drive.frequency"),
        ("drive.damping_ratio=-0.5", "drive.damping_ratio"),
        ("drive.forcing_frequency=-2", "drive.forcing_frequency"),
    ] {
        let err = fails_cleanly(&["run", &fixture("free-decay.toml"), "--set", set]);
        assert!(err.contains(key), "{set}: {err}");
    }
    let err = fails_cleanly(&["run", "--set", "drive.kind=spring"]);
    assert!(err.contains("drive.mass"), "{err}");
}

#[test]
fn a_resumed_spring_run_ends_where_the_unbroken_one_does() {
    let small = [
        "--set",
        "particles.count=100",
        "--set",
        "drive.mass=2.0",
        "--set",
        "drive.amplitude=0.015",
        "--set",
        "output.frames_per_period=10",
    ];
    let (whole, first, rest) = (temp("whole.mcap"), temp("first.mcap"), temp("rest.mcap"));
    let scene = fixture("free-decay.toml");
    let run = |periods: &str, out: &std::path::Path| {
        let mut args = vec!["run", scene.as_str(), "--periods", periods];
        args.extend(small);
        args.extend(["-o", out.to_str().unwrap()]);
        ok(&args);
    };
    run("3", &whole);
    run("2", &first);
    ok(&[
        "run",
        "--resume",
        first.to_str().unwrap(),
        "--periods",
        "1",
        "-o",
        rest.to_str().unwrap(),
    ]);
    let last = |log: &std::path::Path| {
        LogReader::open(log)
            .unwrap()
            .last_snapshot()
            .unwrap()
            .unwrap()
    };
    let (a, b) = (last(&whole), last(&rest));
    assert!(
        a.arrays.contains_key("container"),
        "a spring snapshot holds the container"
    );
    assert_eq!(a, b);
}

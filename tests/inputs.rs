//! Every numeric scene key at the values a slip of the finger gives (0, the smallest positive
//! float, 1e-30, 1e30, +-inf, NaN and a random log-uniform value), each through the real
//! `gdamp run --periods 1` under a memory limit: the answer is a run, or an error that names a
//! key; never an abort, a panic or a hang.

mod common;

use std::io::Read as _;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The scene every value is tried on: a small fast damper at its default time step.
const BASE: &str = "name = \"inputs\"\n[drive]\nfrequency = 50.0\n[particles]\ncount = 60\n\
                    [time]\nperiods = 1\n[output]\nwall_per_period = 200\nframes_per_period = 5\n\
                    energy_per_period = 20\n";
/// A spring drive, for the keys only a spring reads.
const SPRING: &[&str] = &["drive.kind=spring", "drive.mass=0.5"];
/// Each run's address space, KiB (`ulimit -v`): far below this machine's memory.
const MEMORY_LIMIT_KIB: u64 = 3 << 20;
/// A run that has not answered by then hangs.
const TIMEOUT: Duration = Duration::from_secs(90);

/// The numeric keys, each with the overrides it needs to be read and whether it is a vector.
fn numeric_keys() -> Vec<(&'static str, &'static [&'static str], bool)> {
    const NONE: &[&str] = &[];
    vec![
        ("seed", NONE, false),
        ("container.size", NONE, true),
        ("container.wall_thickness", NONE, false),
        ("drive.amplitude", NONE, false),
        ("drive.frequency", NONE, false),
        ("drive.mass", &["drive.kind=spring"], false),
        ("drive.damping_ratio", SPRING, false),
        (
            "drive.force",
            &[
                "drive.kind=spring",
                "drive.mass=0.5",
                "drive.forcing_frequency=50",
            ],
            false,
        ),
        (
            "drive.forcing_frequency",
            &["drive.kind=spring", "drive.mass=0.5", "drive.force=1"],
            false,
        ),
        ("particles.count", NONE, false),
        ("particles.radius", NONE, false),
        ("particles.density", NONE, false),
        ("material.youngs_modulus", NONE, false),
        ("material.poisson_ratio", NONE, false),
        ("material.restitution", NONE, false),
        ("material.wall_restitution", NONE, false),
        ("material.friction", NONE, false),
        ("contact.reference_velocity", NONE, false),
        ("contact.skin", NONE, false),
        ("time.dt", NONE, false),
        ("time.dt_fraction", NONE, false),
        ("time.periods", NONE, false),
        ("time.gravity", NONE, true),
        ("output.wall_per_period", NONE, false),
        ("output.frames_per_period", NONE, false),
        ("output.energy_per_period", NONE, false),
        ("output.snapshots_per_period", NONE, false),
        ("limits.max_overlap", NONE, false),
        ("limits.energy_tolerance", NONE, false),
        ("limits.check_every", NONE, false),
    ]
}

/// SplitMix64, so the random values are the same on every run (and printed when one fails).
fn random_values(n: usize) -> Vec<f64> {
    let mut state: u64 = 0x0005_eed0_f1a9_u64;
    (0..n)
        .map(|_| {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            let u = ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64;
            // log-uniform over 1e-12 .. 1e12
            10f64.powf(-12.0 + 24.0 * u)
        })
        .collect()
}

/// A value as TOML: floats always with a point or exponent, inf and nan as TOML spells them.
fn toml_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else {
        format!("{v:e}")
    }
}

/// What one run said: its exit code (None: killed by a signal), stderr, and how long it took.
struct Answer {
    code: Option<i32>,
    stderr: String,
    took: Duration,
}

fn run(dir: &std::path::Path, set: &[String]) -> Answer {
    let mut args = vec![
        "run".to_string(),
        dir.join("base.toml").display().to_string(),
        "--periods".into(),
        "1".into(),
        "--force".into(),
        "-o".into(),
        dir.join("run.mcap").display().to_string(),
        // a mistyped value must be refused by its estimate, not run for hours
        "--max-time".into(),
        "20s".into(),
    ];
    for s in set {
        args.push("--set".into());
        args.push(s.clone());
    }
    let script = format!("ulimit -v {MEMORY_LIMIT_KIB} && exec \"$0\" \"$@\"");
    let started = Instant::now();
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_gdamp"))
        .args(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sh runs");
    let mut stderr = child.stderr.take().expect("piped");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stderr.read_to_string(&mut s);
        s
    });
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break Some(status);
        }
        if started.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Answer {
        code: status.and_then(|s| s.code()),
        stderr: reader.join().unwrap_or_default(),
        took: started.elapsed(),
    }
}

/// A dotted scene key in an error message.
fn names_a_key(message: &str) -> bool {
    let keys = gdamp_sim::scene::known_keys();
    keys.iter().any(|k| message.contains(k.as_str()))
}

#[test]
fn no_value_a_user_can_type_aborts_panics_or_hangs() {
    let dir = common::temp("inputs");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    let keys = numeric_keys();
    let randoms = random_values(keys.len());
    let mut cases = Vec::new();
    for ((key, needs, vector), random) in keys.iter().zip(randoms) {
        for v in [
            0.0,
            f64::from_bits(1),
            1e-30,
            1e30,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            random,
        ] {
            let value = if *vector {
                let x = toml_float(v);
                format!("[{x}, {x}, {x}]")
            } else {
                toml_float(v)
            };
            let mut set: Vec<String> = needs.iter().map(|s| s.to_string()).collect();
            set.push(format!("{key}={value}"));
            cases.push(set);
        }
    }
    // two at a time: the machine has two cores
    let mut failures = Vec::new();
    let (mut runs, mut refused) = (0, 0);
    let chunks: Vec<&[Vec<String>]> = cases.chunks(cases.len().div_ceil(2)).collect();
    let answers: Vec<Vec<(Vec<String>, Answer)>> = std::thread::scope(|scope| {
        let handles: Vec<_> = chunks
            .iter()
            .enumerate()
            .map(|(k, chunk)| {
                let dir = dir.join(format!("worker-{k}"));
                std::fs::create_dir_all(&dir).unwrap();
                std::fs::write(dir.join("base.toml"), BASE).unwrap();
                scope.spawn(move || {
                    chunk
                        .iter()
                        .map(|set| (set.clone(), run(&dir, set)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (set, a) in answers.into_iter().flatten() {
        let why = match a.code {
            None => Some(format!(
                "no answer after {:?} (hung, or killed by a signal)",
                a.took
            )),
            Some(0) => {
                runs += 1;
                None
            }
            Some(1) if a.stderr.contains("panicked") => Some("panicked".into()),
            Some(1) if !names_a_key(&a.stderr) => Some("an error that names no scene key".into()),
            Some(1) => {
                refused += 1;
                None
            }
            Some(c) => Some(format!("exit code {c}")),
        };
        if let Some(why) = why {
            failures.push(format!(
                "--set {}: {why}\n{}",
                set.join(" --set "),
                a.stderr
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    // the sweep means something only if both answers occur
    assert!(
        runs >= 20 && refused >= 100,
        "{runs} runs, {refused} refusals"
    );
}

/// The six values the issue met, one exponent or one unit off on the seed scene: each is
/// answered within seconds by an error that names the key to change.
#[test]
fn the_mistyped_values_of_the_seed_are_refused_in_seconds_naming_their_key() {
    let dir = common::temp("six");
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("six.mcap").display().to_string();
    for (set, key) in [
        (vec!["drive.frequency=1e9"], "drive.frequency"),
        (vec!["particles.radius=1e-7"], "particles.radius"),
        (
            vec!["particles.count=100000000", "container.size=[5.0,5.0,5.0]"],
            "particles.count",
        ),
        (vec!["material.friction=1e30"], "material.friction"),
        (vec!["particles.density=1e-30"], "particles.density"),
        (vec!["time.dt=1e-15"], "time.dt"),
    ] {
        let mut args = vec!["run", "--periods", "1", "-o", log.as_str()];
        for s in &set {
            args.extend(["--set", s]);
        }
        let started = Instant::now();
        let err = common::fails_cleanly(&args);
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "{set:?} took {:?}",
            started.elapsed()
        );
        assert!(err.contains(key), "{set:?}: {err}");
        assert!(!std::path::Path::new(&log).exists(), "{set:?} wrote a log");
    }
}

/// The estimate says which key drives each figure, and a run long past its limit runs when
/// the user says so.
#[test]
fn the_estimate_names_the_key_that_drives_it_and_a_long_run_needs_allow_long() {
    let out = common::ok(&["scene", "--set", "time.dt=1e-9", "--periods", "2"]);
    let steps = out.lines().find(|l| l.contains("steps  ")).unwrap();
    assert!(
        steps.contains("time.dt = 1e-9") && steps.contains("x what it is"),
        "{out}"
    );
    assert!(out.contains("# estimate for 2 periods"), "{out}");
    let err = common::fails_cleanly(&["run", "--set", "time.dt=1e-9", "--max-time", "30s"]);
    assert!(
        err.contains("--allow-long") && err.contains("time.dt"),
        "{err}"
    );
    let err = common::fails(&["run", "--max-time", "soon"]);
    assert!(err.contains("soon"), "{err}");
}

/// A dense fill as a user writes it (`fixtures/scenes/dense.toml`) runs from the jittered lattice
/// without an overlap or an energy error (in a smaller box here, so the test stays short).
#[test]
fn a_dense_fill_given_by_its_solid_fraction_runs() {
    let scene = common::fixture("dense.toml");
    let out = common::ok(&["scene", scene.as_str()]);
    assert!(out.contains("count = 1865"), "{out}");
    let log = common::temp("dense.mcap");
    let log = log.to_str().unwrap();
    let out = common::ok(&[
        "run",
        scene.as_str(),
        "--set",
        "container.size=[0.03,0.03,0.03]",
        "--periods",
        "1",
        "-o",
        log,
    ]);
    assert!(out.contains("mean eta"), "{out}");
}

/// The polydisperse and two-species fixtures as a user runs them: resolved, run, analysed (each
/// species, the dissipation by contact type summing to the books' whole) and exported with a
/// species per point; a bad distribution and a species without a count are named by key.
#[test]
fn grains_that_differ_run_analyse_and_export_from_their_fixtures() {
    let poly = common::fixture("polydisperse.toml");
    let out = common::ok(&["scene", poly.as_str()]);
    assert!(out.contains("distribution = \"lognormal\""), "{out}");
    let two = common::fixture("two-species.toml");
    let out = common::ok(&["scene", two.as_str()]);
    assert!(
        out.contains("count = 355") && out.contains("count = 152"),
        "{out}"
    );
    let log = common::temp("two-species.mcap");
    let log = log.to_str().unwrap();
    common::ok(&["run", two.as_str(), "--periods", "2", "-o", log]);
    let json: serde_json::Value =
        serde_json::from_str(&common::ok(&["analyze", log, "--json"])).unwrap();
    let species = &json["species"];
    let names: Vec<&str> = species["species"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["steel", "glass"]);
    let contacts = species["contacts"].as_array().unwrap();
    assert_eq!(contacts.len(), 5, "{species}");
    assert!(
        species["parts_mismatch"].as_f64().unwrap().abs() < 1e-9,
        "{species}"
    );
    let text = common::ok(&["analyze", log]);
    assert!(
        text.contains("dissipated by contact type") && text.contains("steel-glass"),
        "{text}"
    );
    let vtk = common::temp("two-species-vtk");
    common::ok(&["export", log, "--vtk", vtk.to_str().unwrap(), "--force"]);
    let first = std::fs::read_to_string(vtk.join("particles_000000.vtu")).unwrap();
    assert!(first.contains("Name=\"species\""), "no species array");
    let err = common::fails(&[
        "scene",
        "--set",
        "particles.radius={distribution=\"uniform\",min=0.003,max=0.002}",
    ]);
    assert!(err.contains("particles.radius.min"), "{err}");
    let err = common::fails(&["scene", "--set", "species=[{name=\"a\"}]"]);
    assert!(err.contains("species[0].count"), "{err}");
}

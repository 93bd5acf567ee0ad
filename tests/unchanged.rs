//! Results unchanged to the bit: fresh runs of the reference scenes (every message of the log,
//! its metadata, its `analyze --json`), a sweep's table, and the analysis of the committed logs,
//! against what was recorded in `fixtures/golden/`. A change that means to move results
//! regenerates them with `GDAMP_BLESS=1 cargo test --test unchanged` and says why in its commit.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod common;
use common::{ok, root, temp};

/// Each reference run: a name, a scene and its overrides. Two periods each, the scene's own step
/// where it has one and the default step where not (the defaults are what users run).
const RUNS: &[(&str, &str, &[&str])] = &[
    ("small-fast", "fixtures/scenes/small-fast.toml", &[]),
    (
        "seed-default-step",
        "fixtures/scenes/seed.toml",
        &["particles.count=120"],
    ),
    ("gaseous", "fixtures/scenes/gaseous.toml", &[]),
    (
        "collect-and-collide",
        "fixtures/scenes/collect-and-collide.toml",
        &[],
    ),
    ("clumped", "fixtures/scenes/clumped.toml", &[]),
    (
        "two-cavities",
        "fixtures/scenes/two-cavities.toml",
        &["particles.count=120"],
    ),
    (
        "free-decay",
        "fixtures/scenes/free-decay.toml",
        &["particles.count=120"],
    ),
    (
        "forced",
        "fixtures/scenes/forced.toml",
        &["particles.count=120"],
    ),
    (
        "hexagon-mesh",
        "fixtures/scenes/small-fast.toml",
        &["container.mesh=fixtures/meshes/hexagon.stl"],
    ),
    (
        "box-and-post",
        "fixtures/scenes/small-fast.toml",
        &["container.obstacles=[{mesh=\"fixtures/meshes/obstacle-post.stl\"}]"],
    ),
    (
        "dense-lattice",
        "fixtures/scenes/dense.toml",
        &["particles.radius=0.004"],
    ),
    (
        "settled",
        "fixtures/scenes/settled.toml",
        &["particles.count=120"],
    ),
];

const LOGS: &[&str] = &[
    "before-generated-schema",
    "clumped",
    "collect-and-collide",
    "gaseous",
    "seed-e0.1-clump",
];

fn golden(name: &str) -> PathBuf {
    root().join("fixtures/golden").join(name)
}

/// Compares `text` with the golden file, or writes it there under GDAMP_BLESS=1.
fn check(name: &str, text: &str) -> Option<String> {
    let path = golden(name);
    if std::env::var_os("GDAMP_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
        return None;
    }
    let want = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (GDAMP_BLESS=1 writes it)", path.display()));
    (want != text).then(|| {
        let line = want
            .lines()
            .zip(text.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(want.lines().count().min(text.lines().count()));
        format!(
            "{name} moved: first at line {}: want {:?}, got {:?}",
            line + 1,
            want.lines().nth(line),
            text.lines().nth(line)
        )
    })
}

fn fnv(h: &mut u64, bytes: &[u8]) {
    for &b in bytes {
        *h ^= b as u64;
        *h = h.wrapping_mul(0x0100_0000_01b3);
    }
}

/// A log's content, one line per channel (messages, a digest of their times and bytes) and
/// its metadata records in full, less the two values that are the clock's: the start time and
/// the wall seconds the run took.
fn log_digest(log: &Path) -> String {
    let bytes = std::fs::read(log).unwrap();
    let mut channels: BTreeMap<String, (u64, u64)> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let e = channels
            .entry(m.channel.topic.clone())
            .or_insert((0, 0xcbf2_9ce4_8422_2325));
        e.0 += 1;
        fnv(&mut e.1, &m.log_time.to_le_bytes());
        fnv(&mut e.1, &m.publish_time.to_le_bytes());
        fnv(&mut e.1, &m.sequence.to_le_bytes());
        fnv(&mut e.1, &m.data);
    }
    let mut out = String::new();
    for (topic, (n, h)) in &channels {
        out += &format!("channel {topic}: {n} messages, {h:016x}\n");
    }
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    for index in &summary.metadata_indexes {
        let meta = mcap::read::metadata(&bytes, index).unwrap();
        for (k, v) in &meta.metadata {
            let v = match (meta.name.as_str(), k.as_str()) {
                (_, "start_unix_time") => "<clock>".to_string(),
                ("gdamp.cost", "wall_seconds") => "<clock>".to_string(),
                _ => v.clone(),
            };
            out += &format!("metadata {} {k} = {v}\n", meta.name);
        }
    }
    out
}

/// `analyze --json` with the clock's values and the file size masked and the scratch path named.
fn analysis(log: &Path) -> String {
    let path = log.display().to_string();
    let text = ok(&["analyze", path.as_str(), "--json"]);
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    if let Some(cost) = v.get_mut("cost").and_then(|c| c.as_object_mut()) {
        cost.insert("wall_time_ratio".into(), "<clock>".into());
        // the file's size holds the checkout's path (a mesh's): its content is digested above
        cost.insert("log_bytes".into(), "<size>".into());
        cost.insert("log_bytes_ratio".into(), "<size>".into());
        if let Some(a) = cost.get_mut("actual").and_then(|a| a.as_object_mut()) {
            a.insert("wall_seconds".into(), "<clock>".into());
        }
    }
    let dir = log.parent().unwrap().display().to_string();
    serde_json::to_string_pretty(&v)
        .unwrap()
        .replace(&dir, "<dir>")
        + "\n"
}

#[test]
fn reference_runs_keep_every_bit() {
    let mut moved = Vec::new();
    for (name, scene, sets) in RUNS {
        let log = temp(&format!("{name}.mcap"));
        let scene = root().join(scene).display().to_string();
        let l = log.display().to_string();
        let mut args = vec!["run", scene.as_str(), "--periods", "2", "-o", l.as_str()];
        let sets: Vec<String> = sets
            .iter()
            .map(|s| s.replace("fixtures/", &format!("{}/fixtures/", root().display())))
            .collect();
        for s in &sets {
            args.extend(["--set", s.as_str()]);
        }
        ok(&args);
        let digest = log_digest(&log).replace(&root().display().to_string(), "<root>");
        moved.extend(check(&format!("{name}.log.txt"), &digest));
        moved.extend(check(&format!("{name}.analyze.json"), &analysis(&log)));
    }
    assert!(moved.is_empty(), "{}", moved.join("\n"));
}

#[test]
fn committed_logs_analyse_as_before() {
    let moved: Vec<String> = LOGS
        .iter()
        .filter_map(|name| {
            let log = root().join("fixtures/logs").join(format!("{name}.mcap"));
            check(&format!("log-{name}.analyze.json"), &analysis(&log))
        })
        .collect();
    assert!(moved.is_empty(), "{}", moved.join("\n"));
}

#[test]
fn a_sweep_tables_as_before() {
    let dir = temp("sweep");
    let d = dir.display().to_string();
    let scene = root().join("fixtures/scenes/small-fast.toml");
    let s = scene.display().to_string();
    ok(&[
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
    ]);
    let table = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    // the wall-time column is the clock's
    let mut lines = table.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let clock: Vec<usize> = head
        .iter()
        .enumerate()
        .filter(|(_, h)| h.contains("wall_time") || h.contains("seconds"))
        .map(|(i, _)| i)
        .collect();
    let mut out = head.join(",") + "\n";
    for l in lines {
        let cells: Vec<String> = l
            .split(',')
            .enumerate()
            .map(|(i, c)| {
                if clock.contains(&i) {
                    "<clock>".into()
                } else {
                    c.replace(&d, "<dir>")
                }
            })
            .collect();
        out += &(cells.join(",") + "\n");
    }
    if let Some(m) = check("sweep-results.csv", &out) {
        panic!("{m}");
    }
}

//! End-to-end: `gdamp mesh` writes the thesis's chapter-4.2 shapes as STL that reads back closed,
//! outward and at the seed cube's volume, and regenerates `fixtures/meshes/` byte for byte.

mod common;
use common::*;

use gdamp_sim::shapes::{check_closed, normal, volume, ObstacleBox, Triangle, DEPTH, VOLUME};

/// A binary STL read back by hand: header, count, triangles (f32 widened) and stored normals.
struct Stl {
    header: Vec<u8>,
    triangles: Vec<Triangle>,
    normals: Vec<[f64; 3]>,
}

fn read_binary(bytes: &[u8]) -> Stl {
    assert!(bytes.len() >= 84, "{} bytes", bytes.len());
    let count = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    assert_eq!(
        bytes.len(),
        84 + 50 * count,
        "size against the count {count}"
    );
    let f = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()) as f64;
    let v = |o: usize| [f(o), f(o + 4), f(o + 8)];
    let (mut triangles, mut normals) = (Vec::new(), Vec::new());
    for i in 0..count {
        let o = 84 + 50 * i;
        normals.push(v(o));
        triangles.push([v(o + 12), v(o + 24), v(o + 36)]);
        assert_eq!(&bytes[o + 48..o + 50], &[0, 0], "attribute of triangle {i}");
    }
    Stl {
        header: bytes[..80].to_vec(),
        triangles,
        normals,
    }
}

/// The fixture files and the arguments that make them (as fixtures/meshes/regenerate.sh).
const FIXTURES: [(&str, &[&str], usize); 10] = [
    ("cube", &["cube"], 12),
    (
        "cube-subdivided",
        &["cube-subdivided", "--subdivisions", "8"],
        768,
    ),
    ("hourglass-1", &["hourglass", "--d1-over-d3", "1"], 20),
    ("hourglass-2", &["hourglass", "--d1-over-d3", "2"], 20),
    ("sphere", &["sphere", "--subdivisions", "3"], 1280),
    ("hexagon", &["hexagon"], 20),
    ("obstacle", &["obstacle"], 12),
    ("triangle", &["triangle"], 8),
    ("wedge", &["wedge"], 12),
    ("stadium", &["stadium"], 100),
];

fn check_file(path: &std::path::Path, triangles: usize, volume_m3: f64) {
    let bytes = std::fs::read(path).unwrap();
    let stl = read_binary(&bytes);
    assert!(!stl.header.starts_with(b"solid"), "{}", path.display());
    assert!(stl.header.starts_with(b"gdamp mesh"), "{}", path.display());
    assert_eq!(stl.triangles.len(), triangles, "{}", path.display());
    // f32 keeps equal vertices equal: still closed and consistently oriented
    check_closed(&stl.triangles).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let v = volume(&stl.triangles);
    assert!(
        (v - volume_m3).abs() < 1e-6 * volume_m3,
        "{}: {v} m^3",
        path.display()
    );
    for (t, n) in stl.triangles.iter().zip(&stl.normals) {
        let m = normal(t);
        let d: f64 = (0..3).map(|k| m[k] * n[k]).sum();
        assert!(
            d > 1.0 - 1e-5,
            "{}: stored normal {n:?} for {t:?}",
            path.display()
        );
    }
}

#[test]
fn mesh_writes_every_shape_closed_and_at_the_cube_volume() {
    for (name, args, triangles) in FIXTURES {
        let out = temp(&format!("{name}.stl"));
        let mut a = vec!["mesh"];
        a.extend_from_slice(args);
        a.extend(["--out", out.to_str().unwrap()]);
        let stdout = ok(&a);
        assert!(
            stdout.contains(&format!("{triangles} triangles")),
            "{stdout}"
        );
        assert!(stdout.contains("bounding box"), "{stdout}");
        if name == "obstacle" {
            // temp() would clear them: the names beside `out`
            let (b, p) = (
                out.with_file_name("obstacle-box.stl"),
                out.with_file_name("obstacle-post.stl"),
            );
            assert!(!out.exists());
            check_file(&b, 12, ObstacleBox::side().powi(2) * DEPTH);
            check_file(&p, 12, 0.01 * 0.01 * 0.05);
            assert!(stdout.contains("125000.0 mm^3 free"), "{stdout}");
            let free = volume(&read_binary(&std::fs::read(&b).unwrap()).triangles)
                - volume(&read_binary(&std::fs::read(&p).unwrap()).triangles);
            assert!((free - VOLUME).abs() < 1e-6 * VOLUME, "{free}");
        } else {
            assert!(stdout.contains("volume 125000.000 mm^3"), "{stdout}");
            check_file(&out, triangles, VOLUME);
        }
    }
}

#[test]
fn mesh_regenerates_the_fixtures_byte_for_byte() {
    let dir = root().join("fixtures/meshes");
    for (name, args, _) in FIXTURES {
        let out = temp(&format!("fixture-{name}.stl"));
        let mut a = vec!["mesh"];
        a.extend_from_slice(args);
        a.extend(["--out", out.to_str().unwrap()]);
        ok(&a);
        let pairs = if name == "obstacle" {
            vec![
                (
                    out.with_file_name("fixture-obstacle-box.stl"),
                    "obstacle-box.stl",
                ),
                (
                    out.with_file_name("fixture-obstacle-post.stl"),
                    "obstacle-post.stl",
                ),
            ]
        } else {
            vec![(out, "")]
        };
        for (made, fixture) in pairs {
            let fixture = if fixture.is_empty() {
                format!("{name}.stl")
            } else {
                fixture.to_string()
            };
            assert!(
                std::fs::read(&made).unwrap() == std::fs::read(dir.join(&fixture)).unwrap(),
                "fixtures/meshes/{fixture} differs from what gdamp mesh writes now: run \
                 fixtures/meshes/regenerate.sh"
            );
        }
    }
}

#[test]
fn mesh_ascii_reads_back_exactly() {
    let out = temp("hexagon-ascii.stl");
    ok(&["mesh", "hexagon", "--ascii", "--out", out.to_str().unwrap()]);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("solid hexagon\n") && text.ends_with("endsolid hexagon\n"));
    let numbers: Vec<f64> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("vertex "))
        .flat_map(|l| l.split_whitespace().map(|x| x.parse::<f64>().unwrap()))
        .collect();
    let tris: Vec<Triangle> = numbers
        .chunks(9)
        .map(|c| [[c[0], c[1], c[2]], [c[3], c[4], c[5]], [c[6], c[7], c[8]]])
        .collect();
    assert_eq!(tris.len(), 20);
    check_closed(&tris).unwrap();
    assert!((volume(&tris) - VOLUME).abs() < 1e-12 * VOLUME);
}

#[test]
fn mesh_svg_and_refusing_to_overwrite() {
    let out = temp("sphere.stl");
    let svg = temp("sphere.svg");
    let (o, s) = (out.to_str().unwrap(), svg.to_str().unwrap());
    ok(&[
        "mesh",
        "sphere",
        "--subdivisions",
        "1",
        "--out",
        o,
        "--svg",
        s,
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("<polygon"));
    let e = fails_cleanly(&["mesh", "sphere", "--out", o]);
    assert!(e.contains("exists") && e.contains("--force"), "{e}");
    ok(&["mesh", "sphere", "--out", o, "--force"]);
    assert_eq!(std::fs::metadata(&out).unwrap().len(), 84 + 50 * 1280);
}

#[test]
fn mesh_rejects_bad_values_with_a_message() {
    let out = temp("bad.stl");
    let o = out.to_str().unwrap();
    for (args, says) in [
        (&["hourglass", "--d1-over-d3", "0"][..], "d1/d3"),
        (&["hourglass", "--d1-over-d3", "-2"], "d1/d3"),
        (
            &["hourglass", "--d1-over-d3", "2", "--d2-over-d3", "0"],
            "d2/d3",
        ),
        (&["hourglass", "--d1-over-d3", "nan"], "d1/d3"),
        (&["hourglass"], "--d1-over-d3"),
        (&["cube-subdivided", "--subdivisions", "0"], "at least 1"),
        (&["sphere", "--subdivisions", "12"], "subdivisions"),
        (&["cube", "--subdivisions", "3"], "--subdivisions"),
        (&["sphere", "--d1-over-d3", "2"], "hourglass"),
    ] {
        let mut a = vec!["mesh"];
        a.extend_from_slice(args);
        a.extend(["--out", o]);
        let e = fails_cleanly(&a);
        assert!(e.contains(says), "{args:?}: {e}");
        assert!(!out.exists(), "{args:?} wrote a file");
    }
}

/// A scene file beside its mesh, naming it by a relative path: the run finds it, the log
/// names it, draws it, and its analysis takes the mesh's free length for the model.
#[test]
fn a_scene_runs_in_a_mesh_cavity_named_relative_to_the_scene_file() {
    let dir = temp("hexagon-run");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(
        root().join("fixtures/meshes/hexagon.stl"),
        dir.join("cavity.stl"),
    )
    .unwrap();
    let scene = dir.join("scene.toml");
    let text = std::fs::read_to_string(fixture("small-fast.toml")).unwrap()
        + "\n[container]\nmesh = \"cavity.stl\"\n";
    std::fs::write(&scene, text).unwrap();
    let log = dir.join("run.mcap");
    ok(&[
        "run",
        scene.to_str().unwrap(),
        "--set",
        "time.periods=2",
        "-o",
        log.to_str().unwrap(),
    ]);
    let info = json(&ok(&["info", "--json", log.to_str().unwrap()]));
    let meshes: serde_json::Value =
        serde_json::from_str(info["metadata"]["gdamp"]["meshes"].as_str().unwrap()).unwrap();
    assert_eq!(meshes[0]["triangles"], 20);
    assert_eq!(meshes[0]["side"], "inside");
    let report = json(&ok(&["analyze", "--json", log.to_str().unwrap()]));
    // the packing estimate: the free length across the hexagon's flats (not its bounding box)
    // minus the grains' volume at solid fraction 0.6 over the mean cross-section V / L
    let (length, volume) = (0.0537285, 1.25e-4);
    let grains = 100.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.002f64.powi(3);
    let gap = length - grains / (0.6 * volume / length);
    let estimate = report["quasi_particle"]["gap_packing_estimate"]
        .as_f64()
        .unwrap_or(f64::NAN);
    assert!(
        (estimate - gap).abs() < 2e-6,
        "{estimate} against {gap}: {report}"
    );
}

#[test]
fn a_broken_mesh_says_what_is_wrong_and_where() {
    let dir = temp("broken-mesh");
    std::fs::create_dir_all(&dir).unwrap();
    // the cube with one triangle gone, in mm
    let mut tris = gdamp_sim::shapes::cube();
    tris.remove(3);
    let mm: Vec<Triangle> = tris.iter().map(|t| t.map(|p| p.map(|x| x * 1e3))).collect();
    let mut bytes = Vec::new();
    gdamp_sim::shapes::write_ascii_stl(&mut bytes, "holed", &mm).unwrap();
    std::fs::write(dir.join("holed.stl"), bytes).unwrap();
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, "[container]\nmesh = \"holed.stl\"\nscale = 0.001\n").unwrap();
    let err = fails_cleanly(&[
        "run",
        scene.to_str().unwrap(),
        "-o",
        dir.join("x.mcap").to_str().unwrap(),
    ]);
    assert!(
        err.contains("container.mesh")
            && err.contains("holed.stl")
            && err.contains("is not closed")
            && err.contains("25"),
        "{err}"
    );
    std::fs::write(dir.join("holed.stl"), b"not an stl at all").unwrap();
    let err = fails_cleanly(&[
        "run",
        scene.to_str().unwrap(),
        "-o",
        dir.join("x.mcap").to_str().unwrap(),
    ]);
    assert!(err.contains("is not a readable STL"), "{err}");
    std::fs::write(&scene, "[container]\nmesh = \"missing.stl\"\n").unwrap();
    let err = fails_cleanly(&["predict", scene.to_str().unwrap()]);
    assert!(
        err.contains("missing.stl") && err.contains("cannot be read"),
        "{err}"
    );
}

//! End-to-end: `gdamp export LOG --vtk DIR` writes a .vtu per frame of grains and of the
//! container (moved with the drive) and a .pvd index; CI reads them with meshio
//! (tests/conformance/check_vtk.py). Here: the counts, the positions against the log's frames,
//! the container following the box, and refusing to overwrite.

mod common;
use common::*;

fn numbers(xml: &str, name: &str) -> Vec<f64> {
    let start = xml
        .find(&format!("Name=\"{name}\""))
        .unwrap_or_else(|| panic!("no {name}"));
    let body = &xml[start..];
    let open = body.find('>').unwrap() + 1;
    let close = body.find("</DataArray>").unwrap();
    body[open..close]
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

#[test]
fn a_log_exports_for_paraview_frame_by_frame() {
    let log = temp("export.mcap");
    let l = log.to_str().unwrap();
    ok(&[
        "run",
        &fixture("small-fast.toml"),
        "--set",
        "time.periods=1",
        "-o",
        l,
    ]);
    let dir = temp("vtk");
    let d = dir.to_str().unwrap();
    let said = ok(&["export", l, "--vtk", d]);
    assert!(
        said.contains("frames of 100 grains") && said.contains("12 triangles"),
        "{said}"
    );
    let pvd = std::fs::read_to_string(dir.join("run.pvd")).unwrap();
    let frames = pvd.matches("part=\"0\"").count();
    assert_eq!(frames, pvd.matches("part=\"1\"").count());
    let reader = gdamp_record::LogReader::open(&log).unwrap();
    assert_eq!(frames as u64, reader.message_count("/particles"));
    // the last frame's grains are the log's last frame's, f32 as logged
    let last =
        std::fs::read_to_string(dir.join(format!("particles_{:06}.vtu", frames - 1))).unwrap();
    assert!(last.contains("NumberOfPoints=\"100\" NumberOfCells=\"100\""));
    let points = numbers(&last, "points");
    let logged: gdamp_record::messages::ParticleFrame = reader.last().unwrap().unwrap();
    assert_eq!(points.len(), logged.positions.len());
    for (a, b) in points.iter().zip(&logged.positions) {
        assert_eq!(*a as f32, *b);
    }
    assert_eq!(numbers(&last, "radius").len(), 100);
    assert_eq!(numbers(&last, "velocity").len(), 300);
    // the container moves with the box: its x extent is centred on the box's position
    let walls =
        std::fs::read_to_string(dir.join(format!("container_{:06}.vtu", frames / 4))).unwrap();
    let xs: Vec<f64> = numbers(&walls, "points").chunks(3).map(|p| p[0]).collect();
    let mid = 0.5
        * (xs.iter().cloned().fold(f64::INFINITY, f64::min)
            + xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
    assert!(
        mid.abs() > 1e-4,
        "the container does not move: centre {mid} a quarter period in"
    );
    let again = fails_cleanly(&["export", l, "--vtk", d]);
    assert!(again.contains("--force"), "{again}");
}

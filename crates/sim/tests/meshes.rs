//! Mesh walls against the analytic box: the seed cube as 12 and as 768 triangles gives the
//! box's results, an impact on a face, on an edge between coplanar triangles, on a corner where
//! coplanar triangles meet and on a convex edge each rebounds as from a plane (one contact), a
//! sheet keeps grains on its two sides apart, and broken meshes say what is wrong and where.

use gdamp_sim::engine::State;
use gdamp_sim::shapes::{self, Triangle};
use gdamp_sim::{Scene, Simulation, Vec3};

/// A scene whose meshes are the given triangle sets, by name, served from memory as binary STL.
fn with_meshes(mut scene: Scene, meshes: &[(&str, Vec<Triangle>)]) -> Scene {
    let files: Vec<(String, Vec<u8>)> = meshes
        .iter()
        .map(|(name, tris)| {
            let mut bytes = Vec::new();
            shapes::write_binary_stl(&mut bytes, "test", tris).unwrap();
            (name.to_string(), bytes)
        })
        .collect();
    scene
        .load_meshes(&mut |path| {
            files
                .iter()
                .find(|(n, _)| n == path)
                .map(|(_, b)| b.clone())
                .ok_or_else(|| format!("no file {path}"))
        })
        .unwrap();
    scene
}

fn scene(overrides: &[&str]) -> Scene {
    Scene::seed_with(&overrides.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
}

fn period_etas(scene: &Scene, periods: u64) -> Vec<f64> {
    let mut sim = Simulation::new(scene).unwrap();
    let sampling = gdamp_sim::Sampling::default();
    let mut etas = Vec::new();
    struct Periods<'a>(&'a mut Vec<f64>);
    impl gdamp_sim::Observer for Periods<'_> {
        fn period(
            &mut self,
            p: &gdamp_sim::observer::PeriodSummary,
        ) -> Result<(), gdamp_sim::observer::ObserverError> {
            self.0.push(p.efficiency);
            Ok(())
        }
    }
    sim.run_periods(periods, &sampling, &mut Periods(&mut etas))
        .unwrap();
    etas
}

#[test]
fn the_seed_cube_as_a_mesh_gives_the_box_results() {
    let box_etas = period_etas(&scene(&[]), 2);
    for (name, tris) in [
        ("cube.stl", shapes::cube()),
        ("fine.stl", shapes::cube_subdivided(8).unwrap()),
    ] {
        let s = with_meshes(
            scene(&[&format!("container.mesh=\"{name}\"")]),
            &[(name, tris)],
        );
        let etas = period_etas(&s, 2);
        // the meshes' corners are f32 (STL): the runs part within the period noise, no more
        for (a, b) in etas.iter().zip(&box_etas) {
            assert!(
                (a - b).abs() < 0.05,
                "{name}: eta {etas:?} against the box's {box_etas:?}"
            );
        }
    }
}

/// One grain flying at `velocity` from `start` into the walls, with the container still: its
/// speed after over before, and the most wall contacts it had at once.
fn rebound(scene: &Scene, start: Vec3, velocity: Vec3) -> (f64, u32) {
    let mut sim = Simulation::with_state(
        scene,
        State {
            positions: vec![start],
            velocities: vec![velocity],
            ..State::default()
        },
    )
    .unwrap();
    let mut most = 0;
    let mut touched = false;
    for _ in 0..200_000 {
        sim.step().unwrap();
        let contacts = sim.wall_sample().contacts;
        most = most.max(contacts);
        touched |= contacts > 0;
        if touched && contacts == 0 {
            break;
        }
    }
    assert!(touched, "the grain never reached a wall");
    (sim.velocities()[0].norm() / velocity.norm(), most)
}

fn still(extra: &[&str]) -> Scene {
    let mut o = vec![
        "particles.count=1",
        "drive.amplitude=0",
        "contact.reference_velocity=0.5",
        "material.friction=0.3",
    ];
    o.extend_from_slice(extra);
    scene(&o)
}

#[test]
fn impacts_on_a_face_a_flat_edge_and_a_flat_corner_rebound_as_from_the_plane() {
    let plane = still(&[]);
    let fine = with_meshes(
        still(&["container.mesh=\"fine.stl\""]),
        &[("fine.stl", shapes::cube_subdivided(8).unwrap())],
    );
    let r = plane.particles.radius;
    let wall = 0.025;
    // the -z face's grid: squares of 6.25 mm, each split along a diagonal
    let cell = 0.05 / 8.0;
    let v = Vec3::new(0.0, 0.05, -0.4);
    for (what, at) in [
        ("a face", Vec3::new(0.3 * cell, 0.6 * cell, 0.0)),
        ("a flat edge", Vec3::new(0.0, 0.5 * cell, 0.0)),
        ("a flat corner", Vec3::new(0.0, 0.0, 0.0)),
        ("a diagonal", Vec3::new(0.5 * cell, 0.5 * cell, 0.0)),
    ] {
        // aim so that the grain meets the floor with its centre over `at`
        let fall = 3.0 * r;
        let steps = fall / -v[2];
        let start = Vec3::new(at[0], at[1] - v[1] * steps, -wall + r + fall);
        let (e_plane, n_plane) = rebound(&plane, start, v);
        let (e_mesh, n_mesh) = rebound(&fine, start, v);
        assert_eq!((n_plane, n_mesh), (1, 1), "{what}: contacts at once");
        // the mesh's corners are f32 (STL): its floor is 0.4 nm off the plane's
        assert!(
            (e_mesh - e_plane).abs() < 1e-4 * e_plane,
            "{what}: the mesh gives {e_mesh}, the plane {e_plane}"
        );
        assert!(e_plane > 0.3 && e_plane < 1.0);
    }
}

#[test]
fn a_convex_edge_of_an_obstacle_is_one_contact_along_its_bisector() {
    // a post 10 mm square along z at the centre; a grain flies at its +x+y edge along the bisector
    let post = shapes::obstacle_box().post;
    let s = with_meshes(
        still(&["container.obstacles=[{mesh=\"post.stl\"}]"]),
        &[("post.stl", post)],
    );
    let r = s.particles.radius;
    let diagonal = Vec3::new(1.0, 1.0, 0.0).normalize();
    let start = Vec3::new(0.005, 0.005, 0.0) + diagonal * (r + 0.004);
    let (e_edge, n) = rebound(&s, start, -diagonal * 0.4);
    assert_eq!(n, 1, "one contact with the edge");
    let plane = still(&[]);
    let (e_face, _) = rebound(
        &plane,
        Vec3::new(0.0, 0.0, -0.025 + r + 0.004),
        Vec3::new(0.0, 0.0, -0.4),
    );
    assert!(
        (e_edge - e_face).abs() < 1e-3 * e_face,
        "edge {e_edge}, face {e_face}"
    );
}

#[test]
fn grains_on_the_two_sides_of_a_sheet_never_touch() {
    // a zero-thickness wall across the box at x = 0, two grains flying at it from each side, so
    // close that without it they would collide
    let s = scene(&[
        "particles.count=2",
        "drive.amplitude=0",
        "contact.reference_velocity=0.5",
        "container.obstacles=[{mesh=\"sheet.stl\"}]",
    ]);
    let h = 0.025;
    let sheet = vec![
        [[0.0, -h, -h], [0.0, h, -h], [0.0, h, h]],
        [[0.0, -h, -h], [0.0, h, h], [0.0, -h, h]],
    ];
    let s = with_meshes(s, &[("sheet.stl", sheet)]);
    let r = s.particles.radius;
    let mut sim = Simulation::with_state(
        &s,
        State {
            positions: vec![
                Vec3::new(-1.2 * r, 0.001, 0.0),
                Vec3::new(1.2 * r, 0.0, 0.0),
            ],
            velocities: vec![Vec3::new(0.3, 0.0, 0.0), Vec3::new(-0.3, 0.0, 0.0)],
            ..State::default()
        },
    )
    .unwrap();
    let mut most = 0;
    // 50 ms: both bounce off the sheet and are still on their way back to the box's walls
    for _ in 0..(0.05 / sim.dt()).round() as u64 {
        sim.step().unwrap();
        most = most.max(sim.wall_sample().contacts);
        let p = sim.positions();
        assert!(p[0][0] < 0.0 && p[1][0] > 0.0, "a grain crossed the sheet");
        assert!(
            sim.neighbour_pairs().is_empty(),
            "a pair listed across the sheet"
        );
    }
    assert_eq!(most, 2, "each grain met the sheet");
    let v = sim.velocities();
    assert!(v[0][0] < 0.0 && v[1][0] > 0.0, "both bounced back: {v:?}");
}

#[test]
fn broken_meshes_name_the_problem_and_where() {
    let mut holed = shapes::cube();
    holed.pop();
    let mut s = scene(&["container.mesh=\"holed.stl\"", "container.scale=0.001"]);
    let mut bytes = Vec::new();
    let mm: Vec<Triangle> = holed
        .iter()
        .map(|t| t.map(|p| p.map(|x| x * 1e3)))
        .collect();
    shapes::write_binary_stl(&mut bytes, "test", &mm).unwrap();
    let err = s
        .load_meshes(&mut |_| Ok(bytes.clone()))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("container.mesh")
            && err.contains("holed.stl")
            && err.contains("is not closed")
            && err.contains("25"),
        "{err}"
    );
    let err = s
        .load_meshes(&mut |_| Ok(b"solid nothing\n facet oops".to_vec()))
        .unwrap_err()
        .to_string();
    assert!(err.contains("is not a readable STL"), "{err}");
    let err = s
        .load_meshes(&mut |_| Err("No such file".into()))
        .unwrap_err()
        .to_string();
    assert!(err.contains("cannot be read: No such file"), "{err}");
    // a mesh too small for the grains
    let mut tiny = scene(&["container.mesh=\"tiny.stl\"", "container.scale=0.0002"]);
    tiny.load_meshes(&mut |_| {
        Ok(bytes_of(
            &shapes::cube()
                .iter()
                .map(|t| t.map(|p| p.map(|x| x * 1e3)))
                .collect::<Vec<_>>(),
        ))
    })
    .unwrap();
    let err = Simulation::new(&tiny)
        .err()
        .expect("cannot fit")
        .to_string();
    assert!(
        err.contains("free volume") && err.contains("container.scale"),
        "{err}"
    );
}

fn bytes_of(tris: &[Triangle]) -> Vec<u8> {
    let mut bytes = Vec::new();
    shapes::write_binary_stl(&mut bytes, "test", tris).unwrap();
    bytes
}

#[test]
fn a_grain_sliding_over_a_bent_edge_keeps_its_friction_history() {
    // a closed box whose floor is two planes meeting at a ridge along y at x = 0, bent 0.005
    // degrees each way; a grain hits the floor just before the ridge, sliding towards it slowly
    // (a step's slip is a twentieth of the spring), so its contact goes face, edge, face while
    // loaded, and each needs the spring of the one before
    let angle = 0.005f64.to_radians();
    let (h, rise) = (0.025, 0.025 * angle.tan());
    let p = |x: f64, y: f64, z: f64| [x, y, z];
    let (a0, a1, b0, b1) = (p(-h, -h, -h), p(-h, h, -h), p(h, -h, -h), p(h, h, -h));
    let (m0, m1) = (p(0.0, -h, -h + rise), p(0.0, h, -h + rise));
    let (t0, t1, t2, t3) = (p(-h, -h, h), p(-h, h, h), p(h, -h, h), p(h, h, h));
    let tris: Vec<Triangle> = vec![
        // the floor's two patches
        [a0, m0, m1],
        [a0, m1, a1],
        [m0, b0, b1],
        [m0, b1, m1],
        // roof, -x and +x walls
        [t0, t1, t3],
        [t0, t3, t2],
        [a0, a1, t1],
        [a0, t1, t0],
        [b0, t2, t3],
        [b0, t3, b1],
        // -y and +y walls, fanned from the ridge's ends
        [a0, t0, m0],
        [m0, t0, t2],
        [m0, t2, b0],
        [a1, m1, t1],
        [m1, t3, t1],
        [m1, b1, t3],
    ];
    let s = with_meshes(
        still(&["container.mesh=\"ridge.stl\""]),
        &[("ridge.stl", tris)],
    );
    let r = s.particles.radius;
    let v = Vec3::new(0.05, 0.0, -0.5);
    // where the floor under x = -0.1 um is, and a start 1 um above it
    let x_touch = -2.5e-7;
    let floor = -h + rise * (1.0 + x_touch / h);
    let lead = 1e-6;
    let start = Vec3::new(
        x_touch - v[0] * lead / -v[2],
        0.0,
        floor + r / angle.cos() + lead,
    );
    let mut sim = Simulation::with_state(
        &s,
        State {
            positions: vec![start],
            velocities: vec![v],
            ..State::default()
        },
    )
    .unwrap();
    let (mut key, mut spring_before, mut switched, mut touched) = (None, 0.0, 0, false);
    for _ in 0..100_000 {
        sim.step().unwrap();
        let snap = sim.snapshot();
        if snap.wall_contact_ids.len() != 1 {
            if touched {
                break;
            }
            continue;
        }
        touched = true;
        let k = snap.wall_contact_ids[0][1];
        let w = snap.wall_history[0];
        let spring = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        if key.is_some_and(|old| old != k) {
            assert!(
                spring > 0.5 * spring_before && spring_before > 0.0,
                "the history restarted on the new feature: {spring} after {spring_before}"
            );
            switched += 1;
        }
        key = Some(k);
        spring_before = spring;
    }
    assert!(touched);
    assert!(
        switched >= 2,
        "the contact went over {switched} feature boundaries, not face-edge-face (at {:?})",
        sim.positions()[0]
    );
}

#[test]
fn a_sheet_lying_on_the_box_floor_adds_no_second_contact() {
    // the same wall twice, from two sources: the box's floor plane and a sheet on it
    let h = 0.025;
    let sheet = vec![
        [[-h, -h, -h], [h, -h, -h], [h, h, -h]],
        [[-h, -h, -h], [h, h, -h], [-h, h, -h]],
    ];
    let doubled = with_meshes(
        still(&["container.obstacles=[{mesh=\"floor.stl\"}]"]),
        &[("floor.stl", sheet)],
    );
    let plane = still(&[]);
    let r = plane.particles.radius;
    let start = Vec3::new(0.003, 0.001, -h + r + 0.002);
    let v = Vec3::new(0.0, 0.05, -0.4);
    let (e_plane, _) = rebound(&plane, start, v);
    let (e_doubled, n) = rebound(&doubled, start, v);
    assert_eq!(n, 1, "one contact for the two coincident walls");
    assert!(
        (e_doubled - e_plane).abs() < 1e-4 * e_plane,
        "{e_doubled} against {e_plane}"
    );
}

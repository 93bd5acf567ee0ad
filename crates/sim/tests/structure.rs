//! A container carried by a structure of several modes (`drive.kind = "structure"`): one mode is
//! the spring to the bit, the empty structure answers as its modal equations do, and the books
//! of grains and structure close together, with an applied force and with the ground shaking.

mod common;
use common::empty;
use gdamp_sim::{Scene, Simulation};
use std::f64::consts::PI;

fn scene(extra: &[&str]) -> Scene {
    let o: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    Scene::seed_with(&o).unwrap()
}

fn structure(modes: &str, extra: &[&str]) -> Scene {
    let mut o = vec!["drive.kind=structure".to_string()];
    o.extend(modes.split(';').map(|s| s.trim().to_string()));
    o.extend(extra.iter().map(|s| s.to_string()));
    Scene::seed_with(&o).unwrap()
}

/// The structure's own books, and the system's (grains + structure).
fn books_close(sim: &Simulation, own: f64) {
    let e = sim.energy();
    let c = e
        .container
        .expect("a carried container books its structure");
    let error =
        c.stored() - c.initial_energy - (-e.wall_work + c.forcing_work - c.dissipated_viscous);
    let scale =
        c.initial_energy.abs() + c.stored().abs() + e.wall_work.abs() + c.forcing_work.abs();
    assert!(error.abs() < own * scale, "structure: {error} of {scale}");
    assert!(
        e.balance_error().abs() < 1e-3 * e.scale(),
        "system: {} of {}",
        e.balance_error(),
        e.scale()
    );
}

#[test]
fn a_one_mode_structure_is_the_spring_to_the_bit() {
    // the seed damper, forced near resonance, with grains in contact from the start
    let common = [
        "drive.amplitude=0.015",
        "drive.force=30.0",
        "drive.forcing_frequency=4.75",
        "contact.reference_velocity=0.80425",
    ];
    let mut spring_keys = vec![
        "drive.kind=spring",
        "drive.mass=13.252",
        "drive.damping_ratio=0.05",
    ];
    spring_keys.extend(common);
    let spring = scene(&spring_keys);
    let one = structure(
        "structure.masses=[13.252]; structure.frequencies=[5.0]; structure.damping_ratios=[0.05]; structure.mounting=[1.0]",
        &common,
    );
    let (mut a, mut b) = (
        Simulation::new(&spring).unwrap(),
        Simulation::new(&one).unwrap(),
    );
    assert_eq!(a.dt(), b.dt());
    for _ in 0..4 {
        a.steps(5_000).unwrap();
        b.steps(5_000).unwrap();
        assert_eq!(a.snapshot(), b.snapshot());
        assert_eq!(a.energy(), b.energy());
        assert_eq!(a.wall_sample(), b.wall_sample());
    }
    assert!(a.energy().wall_work != 0.0);
}

#[test]
fn the_empty_structure_s_modes_answer_a_force_and_a_shaking_ground_as_their_equations() {
    // two modes off resonance, damped (zeta = 0.2) so that the transient is gone in 10 periods
    let modes = "structure.masses=[2.0, 3.0]; structure.frequencies=[5.0, 8.0]; \
                 structure.damping_ratios=[0.2, 0.25]; structure.mounting=[1.0, -0.6]";
    for base in [false, true] {
        let mut extra = vec![
            "drive.amplitude=0.0",
            "contact.reference_velocity=0.8",
            "drive.forcing_frequency=3.0",
            // no contact to resolve: the step only has to follow the modes (w dt = 4e-4); 400
            // samples of 100 steps span one forcing period exactly
            "time.dt=8.333333333333333e-6",
        ];
        if base {
            extra.extend([
                "structure.base_amplitude=0.002",
                "structure.participation=[1.2, 0.4]",
            ]);
        } else {
            extra.push("drive.force=3.0");
        }
        let s = structure(modes, &extra);
        let d = s.structure().unwrap();
        let mut sim = empty(&s);
        let dt = sim.dt();
        sim.steps((10.0 * s.period() / dt) as u64).unwrap();
        // one forcing period, sampled: x = X sin(wf t - lag)
        let wf = d.forcing_omega;
        let n = 400;
        let every = ((2.0 * PI / wf) / dt / n as f64).round() as u64;
        let (mut re, mut im) = (0.0, 0.0);
        for _ in 0..n {
            sim.steps(every).unwrap();
            let (t, x) = (sim.time(), sim.wall_sample().position);
            re += x * (wf * t).sin();
            im += x * (wf * t).cos();
        }
        let (re, im) = (2.0 * re / n as f64, 2.0 * im / n as f64);
        let (amplitude, lag) = (re.hypot(im), (-im.atan2(re)).to_degrees().rem_euclid(360.0));
        let want = d.empty_response(wf).container;
        assert!(
            (amplitude / want.0 - 1.0).abs() < 2e-3,
            "base {base}: {amplitude} against {}",
            want.0
        );
        assert!(
            (lag - want.1).abs() < 0.3,
            "base {base}: {lag} against {}",
            want.1
        );
        books_close(&sim, 1e-10);
        let c = sim.energy().container.unwrap();
        assert!(c.forcing_work > 0.0 && c.dissipated_viscous > 0.0, "{c:?}");
    }
}

#[test]
fn the_grains_on_two_modes_with_the_ground_shaking_keep_the_books_and_resume_bit_identically() {
    let s = structure(
        "structure.masses=[13.252, 8.0]; structure.frequencies=[5.0, 11.0]; \
         structure.damping_ratios=[0.02, 0.03]; structure.mounting=[1.0, 0.7]",
        &[
            "drive.amplitude=0.01",
            "drive.force=10.0",
            "drive.forcing_frequency=5.0",
            "structure.base_amplitude=0.003",
            "structure.participation=[1.1, 0.5]",
            "contact.reference_velocity=0.80425",
            "time.dt=6e-7",
        ],
    );
    let mut whole = Simulation::new(&s).unwrap();
    whole.steps(60_000).unwrap();
    whole.check_health().unwrap();
    let e = whole.energy();
    assert!(e.wall_work != 0.0 && e.dissipated() > 0.0, "{e:?}");
    books_close(&whole, 1e-9);
    let mut first = Simulation::new(&s).unwrap();
    first.steps(35_000).unwrap();
    let snapshot = first.snapshot();
    assert_eq!(snapshot.container.as_ref().unwrap().modes.len(), 2);
    let mut second = Simulation::resume(&s, &snapshot).unwrap();
    second.steps(25_000).unwrap();
    assert_eq!(second.snapshot(), whole.snapshot());
    // a snapshot of two modes does not resume a spring
    let spring = scene(&["drive.kind=spring", "drive.mass=13.252", "time.dt=6e-7"]);
    let err = match Simulation::resume(&spring, &snapshot) {
        Ok(_) => panic!("a two-mode snapshot resumed a spring"),
        Err(e) => e.to_string(),
    };
    assert!(err.contains("modes"), "{err}");
}

#[test]
fn a_damper_at_a_node_of_a_mode_leaves_that_mode_untouched() {
    // the ground shakes both modes; the container sits at the second mode's node
    let s = structure(
        "structure.masses=[13.252, 8.0]; structure.frequencies=[5.0, 7.0]; \
         structure.damping_ratios=[0.02, 0.02]; structure.mounting=[1.0, 0.0]",
        &[
            "drive.amplitude=0.0",
            "drive.forcing_frequency=5.0",
            "structure.base_amplitude=0.004",
            "structure.participation=[1.0, 0.8]",
            "contact.reference_velocity=0.80425",
        ],
    );
    let mut with_grains = Simulation::new(&s).unwrap();
    let mut alone = empty(&s);
    assert_eq!(with_grains.dt(), alone.dt());
    // two periods, the grains hitting the walls from the first
    for _ in 0..5 {
        with_grains.steps(90_000).unwrap();
        alone.steps(90_000).unwrap();
        let (a, b) = (with_grains.snapshot(), alone.snapshot());
        let (a, b) = (a.container.unwrap(), b.container.unwrap());
        // the node's mode to the bit
        assert_eq!(a.modes[1], b.modes[1]);
    }
    // the other one felt the grains
    let (a, b) = (with_grains.snapshot(), alone.snapshot());
    let (a, b) = (a.container.unwrap(), b.container.unwrap());
    assert!(
        (a.modes[0].position - b.modes[0].position).abs() > 1e-6,
        "{a:?} {b:?}"
    );
    assert!(with_grains.energy().wall_work.abs() > 0.0);
    books_close(&with_grains, 1e-9);
}

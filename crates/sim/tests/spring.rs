//! A container of its own mass on a spring (`drive.kind = "spring"`): it swings as a mass on a
//! spring should, the grains push it, and the books of grains and container close together.

mod common;
use common::empty;
use gdamp_sim::{Scene, Simulation};
use std::f64::consts::PI;

fn scene(extra: &[&str]) -> Scene {
    let mut o: Vec<String> = vec!["drive.kind=spring".into()];
    o.extend(extra.iter().map(|s| s.to_string()));
    Scene::seed_with(&o).unwrap()
}

/// The container's own books: what it holds now minus at the start, against the work done on
/// it (by the grains: minus the walls' work on them; by the forcing; by the damper).
fn container_imbalance(sim: &Simulation) -> (f64, f64) {
    let e = sim.energy();
    let c = e.container.expect("a spring run books its container");
    let error =
        c.stored() - c.initial_energy - (-e.wall_work + c.forcing_work - c.dissipated_viscous);
    (
        error,
        c.initial_energy.abs() + c.stored().abs() + e.wall_work.abs(),
    )
}

/// With grains: the container's books close to rounding (its staggering matches the walls'
/// work), and the system's (grains + container) as the grains' do under a prescribed drive.
fn books_close(sim: &Simulation) {
    let (error, scale) = container_imbalance(sim);
    assert!(error.abs() < 1e-10 * scale, "{error} of {scale}");
    let e = sim.energy();
    assert!(
        e.balance_error().abs() < 1e-3 * e.scale(),
        "{} of {}",
        e.balance_error(),
        e.scale()
    );
}

#[test]
fn an_empty_container_swings_at_its_natural_frequency_and_keeps_its_energy() {
    let s = scene(&["drive.mass=2.0", "drive.amplitude=0.01"]);
    let mut sim = empty(&s);
    let w = 2.0 * PI * s.drive.frequency;
    let dt = sim.dt();
    let steps = (2.0 * s.period() / dt).round() as u64;
    let k = s.spring().unwrap().stiffness;
    for _ in 0..8 {
        sim.steps(steps / 8).unwrap();
        let t = sim.time();
        let wall = sim.wall_sample();
        // leapfrog's phase error is (w dt)^2 / 24 per radian: negligible at w dt ~ 2e-5
        assert!(
            (wall.position - 0.01 * (w * t).cos()).abs() < 1e-9,
            "{t}: {}",
            wall.position
        );
        assert!(
            (wall.velocity + 0.01 * w * (w * t).sin()).abs() < 1e-7,
            "{t}: {}",
            wall.velocity
        );
        let c = sim.energy().container.unwrap();
        assert!(
            (c.stored() - 0.5 * k * 1e-4).abs() < 1e-9 * c.stored(),
            "{c:?}"
        );
        // the walls never touched the grain
        assert_eq!(sim.energy().wall_work, 0.0);
    }
    sim.check_health().unwrap();
}

#[test]
fn a_viscous_damper_takes_what_the_amplitude_loses() {
    let zeta: f64 = 0.02;
    let s = scene(&[
        "drive.mass=2.0",
        "drive.amplitude=0.01",
        &format!("drive.damping_ratio={zeta}"),
    ]);
    let mut sim = empty(&s);
    let w = 2.0 * PI * s.drive.frequency;
    let wd = w * (1.0 - zeta * zeta).sqrt();
    sim.steps((1.5 * s.period() / sim.dt()) as u64).unwrap();
    let t = sim.time();
    // x = A e^(-zeta w t) (cos wd t + zeta w / wd sin wd t), released at rest
    let x = 0.01 * (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin());
    let got = sim.wall_sample().position;
    assert!((got - x).abs() < 1e-7 * 0.01, "{got} against {x}");
    let (error, scale) = container_imbalance(&sim);
    assert!(error.abs() < 1e-12 * scale, "{error} of {scale}");
    let c = sim.energy().container.unwrap();
    assert!(c.dissipated_viscous > 0.3 * c.initial_energy, "{c:?}");
}

#[test]
fn a_forced_container_settles_on_the_textbook_response() {
    // off resonance (r = 0.5), damped enough (zeta = 0.2) that the transient is e^-12 after 10 periods
    let (zeta, force): (f64, f64) = (0.2, 3.0);
    let s = scene(&[
        "drive.mass=2.0",
        "drive.amplitude=0.0",
        "contact.reference_velocity=0.8",
        &format!("drive.damping_ratio={zeta}"),
        &format!("drive.force={force}"),
        "drive.forcing_frequency=2.5",
    ]);
    let mut sim = empty(&s);
    let sd = s.spring().unwrap();
    let r: f64 = 0.5;
    let want_amplitude =
        force / sd.stiffness / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt();
    let want_lag = (2.0 * zeta * r).atan2(1.0 - r * r);
    let dt = sim.dt();
    sim.steps((10.0 * s.period() / dt) as u64).unwrap();
    // one forcing period, sampled: x = X sin(wf t - lag)
    let wf = sd.forcing_omega;
    let n = 400;
    let every = ((2.0 * PI / wf) / dt / n as f64).round() as u64;
    let (mut a, mut b) = (0.0, 0.0);
    for _ in 0..n {
        sim.steps(every).unwrap();
        let (t, x) = (sim.time(), sim.wall_sample().position);
        a += x * (wf * t).sin();
        b += x * (wf * t).cos();
    }
    let (a, b) = (2.0 * a / n as f64, 2.0 * b / n as f64);
    let amplitude = a.hypot(b);
    let lag = (-b).atan2(a);
    assert!(
        (amplitude / want_amplitude - 1.0).abs() < 2e-3,
        "{amplitude} against {want_amplitude}"
    );
    assert!((lag - want_lag).abs() < 5e-3, "{lag} against {want_lag}");
    // rounding over 3e6 steps
    let (error, scale) = container_imbalance(&sim);
    assert!(error.abs() < 1e-10 * scale, "{error} of {scale}");
    let c = sim.energy().container.unwrap();
    assert!(c.forcing_work > 0.0 && c.dissipated_viscous > 0.0, "{c:?}");
}

#[test]
fn the_grains_push_the_container_and_the_books_of_both_close() {
    // the seed damper on a container 100 times the grains' mass, from A = 20 mm
    let s = scene(&["drive.mass=13.252", "drive.amplitude=0.02"]);
    let mut sim = Simulation::new(&s).unwrap();
    let steps = (0.75 * s.period() / sim.dt()) as u64;
    sim.steps(steps).unwrap();
    sim.check_health().unwrap();
    let e = sim.energy();
    // the grains took energy from the container
    assert!(e.wall_work > 0.0 && e.dissipated() > 0.0, "{e:?}");
    books_close(&sim);
    let c = e.container.unwrap();
    assert!(c.stored() < c.initial_energy, "{c:?}");
}

#[test]
fn a_spring_run_resumes_bit_identically() {
    let s = scene(&["drive.mass=13.252", "drive.amplitude=0.02", "time.dt=6e-7"]);
    let mut whole = Simulation::new(&s).unwrap();
    whole.steps(60_000).unwrap();
    let mut first = Simulation::new(&s).unwrap();
    first.steps(35_000).unwrap();
    let snapshot = first.snapshot();
    assert!(snapshot.container.is_some());
    let mut second = Simulation::resume(&s, &snapshot).unwrap();
    second.steps(25_000).unwrap();
    assert_eq!(second.snapshot(), whole.snapshot());
    // a spring snapshot does not resume a sine scene, nor the reverse
    let sine = Scene::seed_with(&["drive.amplitude=0.02".into(), "time.dt=6e-7".into()]).unwrap();
    let err = match Simulation::resume(&sine, &snapshot) {
        Ok(_) => panic!("a spring snapshot resumed a sine scene"),
        Err(e) => e.to_string(),
    };
    assert!(err.contains("spring"), "{err}");
}

#[test]
fn a_two_cavity_container_moves_as_one_body_and_its_books_close() {
    let s = scene(&[
        "container.cavities=[{size=[0.03,0.05,0.05]},{size=[0.05,0.05,0.05]}]",
        "particles.count=300",
        "drive.mass=7.8",
        "drive.amplitude=0.015",
    ]);
    let mut sim = Simulation::new(&s).unwrap();
    assert_eq!(sim.cavities().len(), 2);
    sim.steps((0.75 * s.period() / sim.dt()) as u64).unwrap();
    sim.check_health().unwrap();
    let e = sim.energy();
    assert!(e.wall_work > 0.0, "{e:?}");
    books_close(&sim);
    // every wall moved with the container: each cavity's walls did work on its grains
    let walls = sim.walls();
    let work = sim.wall_sample().wall_work;
    for cavity in 0..2 {
        let w: f64 = walls
            .iter()
            .zip(&work)
            .filter(|(info, _)| info.region == cavity)
            .map(|(_, w)| *w)
            .sum();
        assert!(w > 0.0, "cavity {cavity}: {w}");
    }
}

//! Many-particle runs: energy bookkeeping, conservation laws, neighbour search, determinism.

mod common;
use common::impact_keeps_momenta;
use gdamp_sim::engine::State;
use gdamp_sim::neighbor::brute_force_pairs;
use gdamp_sim::observer::{NoObserver, Observer, PeriodSummary};
use gdamp_sim::{Scene, Simulation, Vec3};

fn scene(extra: &[&str]) -> Scene {
    Scene::seed_with(&extra.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
}

/// Runs the seed scene for `steps` at `dt`; returns (balance error / wall work, wall work).
fn seed_balance(dt: f64, steps: u64) -> (f64, f64) {
    let s = scene(&[&format!("time.dt={dt}")]);
    let mut sim = Simulation::new(&s).unwrap();
    sim.steps(steps).unwrap();
    let e = sim.energy();
    assert!(e.wall_work > 0.0 && e.dissipated_normal > 0.0 && e.dissipated_sliding > 0.0);
    (e.balance_error() / e.wall_work, e.wall_work)
}

#[test]
fn energy_balance_of_driven_seed_run_closes_to_the_integration_error() {
    // Every term is booked exactly over the discrete trajectory (energy.rs); what is left is
    // Verlet's own energy error at contact onset and release, where Hertz's xi^(3/2) is not
    // smooth. It must be small and fall at second order with dt (measured: 8.8e-5 -> 2.2e-5
    // of the wall work); a bookkeeping slip would be first order or not fall at all.
    let coarse = seed_balance(2e-7, 400_000);
    let fine = seed_balance(1e-7, 800_000);
    assert!(
        (coarse.1 - fine.1).abs() < 0.05 * fine.1,
        "work {coarse:?} vs {fine:?}"
    );
    assert!(
        fine.0.abs() < 5e-5,
        "balance off by {:.2e} of the work at dt = 1e-7",
        fine.0
    );
    assert!(
        fine.0.abs() < coarse.0.abs() / 3.0,
        "error does not converge: {:.2e} -> {:.2e}",
        coarse.0,
        fine.0
    );
}

#[test]
fn period_summaries_are_the_wall_work_between_period_boundaries() {
    let s = scene(&["time.dt=4e-7", "drive.frequency=20"]);
    let mut sim = Simulation::new(&s).unwrap();
    let mut periods = Vec::new();
    struct Collect<'a>(&'a mut Vec<PeriodSummary>);
    impl Observer for Collect<'_> {
        fn period(&mut self, p: &PeriodSummary) -> Result<(), gdamp_sim::observer::ObserverError> {
            self.0.push(*p);
            Ok(())
        }
    }
    sim.run_periods(2, &sim.sampling(), &mut Collect(&mut periods))
        .unwrap();
    let e = sim.energy();
    assert_eq!(periods.len(), 2);
    assert_eq!(periods[1].step_end, 250_000);
    assert!((periods[0].work + periods[1].work - e.wall_work).abs() < 1e-15);
    assert!((periods[1].efficiency - periods[1].work / s.e_max()).abs() < 1e-15);
}

#[test]
fn elastic_grains_in_a_box_at_rest_keep_their_kinetic_energy() {
    // 1e-6 over hundreds of collisions needs the thesis's step; the default keeps each to 0.5%
    let s = scene(&[
        "time.dt=1e-7",
        "material.restitution=1",
        "material.friction=0",
        "drive.amplitude=0",
        "contact.reference_velocity=1",
    ]);
    let mut state = State {
        positions: gdamp_sim::insert::random_positions(&s).unwrap(),
        ..State::default()
    };
    // random velocities of about 0.5 m/s
    let mut rng = gdamp_sim::insert::Rng::new(7);
    state.velocities = (0..state.positions.len())
        .map(|_| {
            Vec3::new(
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
            )
        })
        .collect();
    let mut sim = Simulation::with_state(&s, state).unwrap();
    let e0 = sim.energy().kinetic_translational;
    let mut last_kinetic = e0;
    for _ in 0..20 {
        sim.steps(10_000).unwrap();
        let e = sim.energy();
        // between samples some energy is in contacts; their sum must hold
        let total = e.kinetic_translational + e.elastic_normal;
        assert!(
            (total - e0).abs() / e0 < 1e-6,
            "energy drifted by {:.2e}",
            (total - e0) / e0
        );
        last_kinetic = e.kinetic_translational;
    }
    assert!(
        sim.list_builds() > 1,
        "the grains should have moved through the list"
    );
    assert!(last_kinetic > 0.99 * e0);
}

#[test]
fn frictional_pair_contacts_conserve_linear_and_angular_momentum() {
    let s = scene(&[
        "drive.amplitude=0",
        "contact.reference_velocity=1",
        "container.size=[0.2, 0.2, 0.2]",
    ]);
    let r = s.particles.radius;
    // an oblique, spinning impact so friction acts
    let state = State {
        positions: vec![
            Vec3::new(-r * 1.01, -0.8 * r, 0.0),
            Vec3::new(r * 1.01, 0.8 * r, 0.0),
        ],
        velocities: vec![Vec3::new(0.5, 0.1, 0.05), Vec3::new(-0.5, 0.0, -0.1)],
        angular_velocities: vec![Vec3::new(10.0, -40.0, 90.0), Vec3::new(0.0, 30.0, -20.0)],
    };
    let m = s.particle_mass();
    let mut sim = Simulation::with_state(&s, state).unwrap();
    impact_keeps_momenta(&mut sim, &[m, m], &[r, r], 30_000);
}

#[test]
fn sphere_sliding_on_a_plane_rolls_at_five_sevenths() {
    let s = scene(&[
        "drive.amplitude=0",
        "contact.reference_velocity=1",
        "time.gravity=[0.0, 0.0, -9.81]",
        "material.friction=0.3",
        "container.size=[0.5, 0.05, 0.05]",
    ]);
    let r = s.particles.radius;
    let floor = -0.025;
    // resting on the floor (static Hertz overlap under its weight) with speed v0 and no spin
    let m = s.particle_mass();
    let rho_h = gdamp_sim::material::Contacts::of(&s).wall.rho_h;
    let sag = (m * 9.81 / rho_h).powf(2.0 / 3.0);
    let v0 = 0.5;
    let state = State {
        positions: vec![Vec3::new(-0.2, 0.0, floor + r - sag)],
        velocities: vec![Vec3::new(v0, 0.0, 0.0)],
        angular_velocities: vec![],
    };
    let mut sim = Simulation::with_state(&s, state).unwrap();
    // sliding ends after v0 * 2 / (7 mu g) ~ 49 ms; run 80 ms
    sim.steps(800_000).unwrap();
    let v = sim.velocities()[0][0];
    let w = sim.angular_velocities()[0][1];
    assert!(
        (v / v0 - 5.0 / 7.0).abs() < 2e-3,
        "rolls at {} of v0",
        v / v0
    );
    assert!(
        (w * r - v).abs() / v < 2e-3,
        "not rolling: w r = {}, v = {v}",
        w * r
    );
    // the energy lost is the sliding friction's work, m v0^2 / 2 * 2/7, plus what the Mindlin
    // spring's damping takes at the stick transition and in the first bounces on the floor
    let e = sim.energy();
    let lost = 0.5 * m * v0 * v0 * (2.0 / 7.0);
    assert!(
        (e.dissipated_sliding - lost).abs() / lost < 0.02,
        "sliding took {} vs {lost}",
        e.dissipated_sliding
    );
    assert!(
        (e.dissipated() - lost).abs() / lost < 0.02,
        "dissipated {} vs {lost}",
        e.dissipated()
    );
}

#[test]
fn neighbour_list_finds_every_contact_over_a_long_run() {
    let s = scene(&["time.dt=2e-7"]);
    let mut sim = Simulation::new(&s).unwrap();
    let r = s.particles.radius;
    for _ in 0..100 {
        sim.steps(5_000).unwrap();
        let touching = brute_force_pairs(sim.positions(), 2.0 * r);
        let listed = sim.neighbour_pairs();
        for p in &touching {
            assert!(
                listed.binary_search(p).is_ok(),
                "pair {p:?} in contact but not listed at step {}",
                sim.step_index()
            );
        }
    }
    assert!(sim.list_builds() > 2);
}

/// Particle-face overlaps of the seed's cube (driven along x) now, counted from scratch.
fn brute_wall_contacts(sim: &Simulation, s: &Scene) -> u32 {
    let (r, half) = (s.particles.radius, 0.5 * s.container.size[0]);
    let box_x = s.drive.amplitude * (s.omega() * sim.time()).sin();
    sim.positions()
        .iter()
        .map(|p| {
            let rel = [p[0] - box_x, p[1], p[2]];
            rel.iter()
                .map(|x| (x + half < r) as u32 + (half - x < r) as u32)
                .sum::<u32>()
        })
        .sum()
}

#[test]
fn wall_contacts_equal_brute_force_over_a_long_run() {
    // the wall loop only visits particles listed near a wall at the last rebuild
    let s = scene(&["time.dt=2e-7"]);
    let mut sim = Simulation::new(&s).unwrap();
    let mut seen = 0;
    for _ in 0..100 {
        sim.steps(5_000).unwrap();
        let brute = brute_wall_contacts(&sim, &s);
        assert_eq!(
            sim.energy().wall_contacts,
            brute,
            "at step {}",
            sim.step_index()
        );
        seen += brute;
    }
    assert!(seen > 0, "no wall contact was ever checked");
}

#[test]
fn same_seed_gives_bit_identical_states() {
    let s = scene(&["time.dt=2e-7"]);
    let run = || {
        let mut sim = Simulation::new(&s).unwrap();
        sim.steps(50_000).unwrap();
        sim.snapshot()
    };
    let (a, b) = (run(), run());
    assert_eq!(a, b);
    let other = Scene {
        seed: 2,
        ..s.clone()
    };
    let mut sim = Simulation::new(&other).unwrap();
    sim.steps(10).unwrap();
    assert_ne!(sim.snapshot().positions, a.positions);
}

#[test]
fn resumed_run_is_bit_identical_to_an_unbroken_one() {
    let s = scene(&["time.dt=2e-7"]);
    let mut whole = Simulation::new(&s).unwrap();
    whole.steps(40_000).unwrap();
    let mut first = Simulation::new(&s).unwrap();
    first.steps(25_000).unwrap();
    let mut second = Simulation::resume(&s, &first.snapshot()).unwrap();
    second.steps(15_000).unwrap();
    assert_eq!(second.snapshot(), whole.snapshot());
    let _ = NoObserver;
}

#[test]
fn a_snapshot_whose_pair_list_the_engine_did_not_build_is_refused() {
    let s = scene(&["time.dt=2e-7"]);
    let mut first = Simulation::new(&s).unwrap();
    first.steps(2_000).unwrap();
    let good = first.snapshot();
    assert!(good.pairs.len() > 2, "too few pairs to reorder");
    let mut swapped = good.clone();
    swapped.pairs.swap(0, 1);
    swapped.pair_history.swap(0, 1);
    let mut reversed = good.clone();
    reversed.pairs[0].reverse();
    let mut outside = good.clone();
    outside.pairs.last_mut().unwrap()[1] = good.positions.len() as u32;
    for bad in [swapped, reversed, outside] {
        match Simulation::resume(&s, &bad) {
            Ok(_) => panic!("a snapshot with pairs out of order resumed"),
            Err(e) => assert!(e.to_string().contains("pair list"), "{e}"),
        }
    }
    assert!(Simulation::resume(&s, &good).is_ok());
}

#[test]
fn kicking_only_touched_grains_matches_kicking_all() {
    // Without gravity the engine kicks only grains that touched something; a vanishing gravity
    // (1e-300 m/s^2, far below any value it could change) makes it take the dense path instead.
    let run = |gravity: &str| {
        let s = scene(&["time.dt=2e-7", gravity]);
        let mut sim = Simulation::new(&s).unwrap();
        sim.steps(60_000).unwrap();
        sim.snapshot()
    };
    let sparse = run("time.gravity=[0.0, 0.0, 0.0]");
    let dense = run("time.gravity=[0.0, 0.0, -1e-300]");
    assert!(sparse.contacts + sparse.wall_contacts > 0 || sparse.accumulators.wall_work > 0.0);
    assert_eq!(sparse.positions, dense.positions);
    // components no force ever acted on are 0 in one and ~1e-300 in the other
    for (a, b) in sparse.velocities.iter().zip(&dense.velocities) {
        for k in 0..3 {
            if a[k].abs() > 1e-200 || b[k].abs() > 1e-200 {
                assert_eq!(a[k], b[k]);
            }
        }
    }
    assert_eq!(sparse.accumulators.wall_work, dense.accumulators.wall_work);
}

#[test]
fn at_the_default_step_no_contact_is_missed_at_any_step() {
    // the lists are rebuilt on displacements relative to the container and the wall stage
    // visits only particles within r + skin/2 of a wall: check every step of a formed run
    let s = Scene::default();
    let mut sim = Simulation::new(&s).unwrap();
    let steps_per_period = sim.constants().steps_per_period;
    sim.steps(steps_per_period as u64).unwrap();
    let r = s.particles.radius;
    let (mut wall_seen, mut pair_seen) = (0, 0);
    for k in 0..(0.25 * steps_per_period) as u64 {
        sim.step().unwrap();
        let brute = brute_wall_contacts(&sim, &s);
        assert_eq!(
            sim.energy().wall_contacts,
            brute,
            "at step {}",
            sim.step_index()
        );
        wall_seen += brute;
        if k % 16 == 0 {
            let listed = sim.neighbour_pairs();
            for p in brute_force_pairs(sim.positions(), 2.0 * r) {
                assert!(
                    listed.binary_search(&p).is_ok(),
                    "{p:?} unlisted at step {}",
                    sim.step_index()
                );
                pair_seen += 1;
            }
        }
    }
    assert!(
        wall_seen > 100 && pair_seen > 100,
        "{wall_seen} wall and {pair_seen} pair contacts checked"
    );
}

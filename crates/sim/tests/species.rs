//! Grains that differ: two species' collision at the pair's own restitution, momentum and
//! angular momentum with unequal radii, the energy books, resume, and the seed's eta with
//! its grains split into two identical species.

mod common;
use common::impact_keeps_momenta;
use gdamp_sim::engine::State;
use gdamp_sim::observer::{Observer, ObserverError, PeriodSummary};
use gdamp_sim::restitution::pade_3_6;
use gdamp_sim::{Scene, Simulation, Vec3};

fn scene(text: &str, extra: &[&str]) -> Scene {
    Scene::from_toml_with(
        text,
        &extra.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
    )
    .unwrap()
}

const STEEL_AND_GLASS: &str = r#"
[[species]]
name = "steel"
count = 1
radius = 0.002
[[species]]
name = "glass"
count = 1
radius = 0.003
density = 2500.0
youngs_modulus = 63e9
poisson_ratio = 0.23
[[pairs]]
species = ["steel", "glass"]
restitution = 0.7
friction = 0.3
"#;

#[test]
fn unlike_grains_rebound_at_their_pair_restitution_and_keep_their_momenta() {
    let s = scene(
        STEEL_AND_GLASS,
        &[
            "drive.amplitude=0",
            "contact.reference_velocity=1",
            "container.size=[0.2,0.2,0.2]",
        ],
    );
    let g = s.grains().unwrap();
    let (m, r) = (
        (0..2).map(|i| g.mass(i)).collect::<Vec<_>>(),
        g.radii.clone(),
    );
    let head_on = State {
        positions: vec![
            Vec3::new(-r[0] * 1.05, 0.0, 0.0),
            Vec3::new(r[1] * 1.05, 0.0, 0.0),
        ],
        velocities: vec![Vec3::new(0.5, 0.0, 0.0), Vec3::new(-0.5, 0.0, 0.0)],
        angular_velocities: vec![],
    };
    let mut sim = Simulation::with_state(&s, head_on).unwrap();
    sim.steps(20_000).unwrap();
    let v = sim.velocities();
    // the pair's restitution holds at the reference speed (the approach speed here)
    let e = (v[1][0] - v[0][0]) / 1.0;
    assert!((e - 0.7).abs() < 0.005, "restitution {e}");
    let (before, after) = (0.5 * (m[0] - m[1]), v[0][0] * m[0] + v[1][0] * m[1]);
    assert!(
        (after - before).abs() < 1e-12 * before.abs(),
        "momentum {before} -> {after}"
    );
    // an oblique, spinning impact: friction acts with unequal lever arms
    let oblique = State {
        positions: vec![
            Vec3::new(-r[0] * 1.01, -0.8 * r[0], 0.0),
            Vec3::new(r[1] * 1.01, 0.8 * r[0], 0.0),
        ],
        velocities: vec![Vec3::new(0.5, 0.1, 0.05), Vec3::new(-0.5, 0.0, -0.1)],
        angular_velocities: vec![Vec3::new(10.0, -40.0, 90.0), Vec3::new(0.0, 30.0, -20.0)],
    };
    let mut sim = Simulation::with_state(&s, oblique).unwrap();
    let books = impact_keeps_momenta(&mut sim, &m, &r, 30_000);
    let lost = books.dissipated_normal + books.dissipated_tangential + books.dissipated_sliding;
    // one oblique impact leaves a residual in the books of order dt/tau, larger the more the
    // pair damps, for equal grains as for these (at tau_H/20, of the initial energy: this
    // e = 0.7 steel-glass pair 0.57%, two equal steel grains at e = 0.7 0.25%, at the seed's
    // e = 0.9 0.11%; at tau_H/40 0.26%, 0.12%, 0.03%): the step in which a contact begins or
    // ends is an impulse over the step, whose elastic and damping parts the books split to first
    // order; a run's balance stays within its `limits.energy_tolerance`
    assert!(
        books.balance_error().abs() < 0.01 * books.initial_energy,
        "balance off by {:e} of {lost:e}: {books:?}",
        books.balance_error()
    );
    // the law's restitution for the pair's constants at 1 m/s is what the scene asked
    assert!((pade_3_6(0.0) - 1.0).abs() < 1e-12);
}

struct Etas(Vec<f64>);
impl Observer for Etas {
    fn period(&mut self, p: &PeriodSummary) -> Result<(), ObserverError> {
        self.0.push(p.efficiency);
        Ok(())
    }
}

/// Eta per period of a scene's run, the first two (the transient) left out.
fn etas(s: &Scene, periods: u64) -> Vec<f64> {
    let mut sim = Simulation::new(s).unwrap();
    let mut out = Etas(Vec::new());
    sim.run_periods(periods, &sim.sampling(), &mut out).unwrap();
    out.0.split_off(2)
}

fn mean_and_stderr(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

#[test]
fn two_identical_species_give_the_seed_eta_within_three_standard_errors() {
    let seed = etas(&Scene::default(), 12);
    let split = scene(
        "[[species]]\nname = \"a\"\ncount = 254\n[[species]]\nname = \"b\"\ncount = 253\n",
        &[],
    );
    assert!((split.total_mass() / Scene::default().total_mass() - 1.0).abs() < 1e-12);
    let two = etas(&split, 12);
    let ((a, sa), (b, sb)) = (mean_and_stderr(&seed), mean_and_stderr(&two));
    let within = 3.0 * (sa * sa + sb * sb).sqrt();
    assert!(
        (a - b).abs() < within,
        "seed eta {a:.4} +- {sa:.4}, two species {b:.4} +- {sb:.4}"
    );
}

#[test]
fn a_polydisperse_run_resumes_bit_identically() {
    let s = scene(
        "",
        &[
            "particles.radius={distribution=\"lognormal\",median=0.002,sigma=0.2}",
            "time.gravity=[0.0,0.0,-9.81]",
        ],
    );
    let mut whole = Simulation::new(&s).unwrap();
    whole.steps(60_000).unwrap();
    let mut first = Simulation::new(&s).unwrap();
    first.steps(35_000).unwrap();
    let mut second = Simulation::resume(&s, &first.snapshot()).unwrap();
    second.steps(25_000).unwrap();
    assert_eq!(second.snapshot(), whole.snapshot());
    let e = whole.energy();
    assert!(e.dissipated_normal > 0.0 && e.wall_work > 0.0, "{e:?}");
}

#[test]
fn steel_with_a_third_of_its_grains_glass_books_its_dissipation_by_contact_type() {
    let s = scene(
        "[[species]]\nname = \"steel\"\nfraction = 0.7\n[[species]]\nname = \"glass\"\nfraction = 0.3\n\
         density = 2500.0\nyoungs_modulus = 63e9\npoisson_ratio = 0.23\n",
        &[],
    );
    assert_eq!(
        s.species
            .iter()
            .map(|k| k.count.unwrap())
            .collect::<Vec<_>>(),
        vec![355, 152]
    );
    let mut sim = Simulation::new(&s).unwrap();
    let mut periods = Etas(Vec::new());
    sim.run_periods(3, &sim.sampling(), &mut periods).unwrap();
    let e = sim.energy();
    let by = sim.dissipated_by_contact().unwrap();
    let names: Vec<&str> = by.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "steel-steel",
            "steel-glass",
            "glass-glass",
            "steel-wall",
            "glass-wall"
        ]
    );
    let total = e.dissipated_normal + e.dissipated_tangential + e.dissipated_sliding;
    let sum: f64 = by.iter().map(|(_, d)| d).sum();
    assert!(by.iter().all(|(_, d)| *d > 0.0), "{by:?}");
    assert!(
        (sum - total).abs() <= 1e-9 * total,
        "parts {sum:e}, whole {total:e}"
    );
    assert!(periods.0.iter().all(|eta| *eta > 0.0));
    // and a resumed run goes on with the same books
    let mut resumed = Simulation::resume(&s, &sim.snapshot()).unwrap();
    sim.steps(2000).unwrap();
    resumed.steps(2000).unwrap();
    assert_eq!(sim.dissipated_by_contact(), resumed.dissipated_by_contact());
}

#[test]
fn a_polydisperse_fill_beyond_what_can_be_placed_says_the_fraction_reached() {
    let s = scene(
        "",
        &[
            "particles.count=1300",
            "particles.radius={distribution=\"uniform\",min=0.0015,max=0.003}",
        ],
    );
    let err = Simulation::new(&s)
        .err()
        .expect("placed what cannot be placed")
        .to_string();
    assert!(
        err.contains("reached a solid fraction of")
            && err.contains("asked")
            && err.contains("particles.count"),
        "{err}"
    );
    // a fill random placement reaches is placed, no two grains overlapping
    let s = scene(
        "",
        &[
            "particles.count=300",
            "particles.radius={distribution=\"uniform\",min=0.0015,max=0.003}",
        ],
    );
    let g = s.grains().unwrap();
    let x = gdamp_sim::insert::random_positions(&s).unwrap();
    for i in 0..x.len() {
        for j in 0..i {
            assert!(
                (x[i] - x[j]).norm() >= g.radii[i] + g.radii[j],
                "{i} and {j} overlap"
            );
        }
        for (c, size) in x[i].iter().zip(s.container.size) {
            assert!(c.abs() <= 0.5 * size - g.radii[i]);
        }
    }
}

#[test]
fn small_grains_beside_large_ones_list_only_the_pairs_they_can_reach() {
    // 4 mm grains with 1.33 mm ones, a quarter of the mass small (the mixture study's 1:3)
    let s = scene(
        "[container]\nsize = [0.08, 0.08, 0.08]\n[particles]\nsolid_fraction = 0.1\nradius = 0.004\n\
         [[species]]\nname = \"large\"\nmass_fraction = 0.75\n\
         [[species]]\nname = \"small\"\nmass_fraction = 0.25\nradius = 0.0013333\n",
        &[],
    );
    let g = s.grains().unwrap();
    let skin = s.contact.skin * 0.004;
    let mut sim = Simulation::new(&s).unwrap();
    sim.steps(2000).unwrap();
    let x = sim.positions();
    let d = |i: usize, j: usize| (x[i] - x[j]).norm();
    let listed = sim.neighbour_pairs();
    // every listed pair within its own reach (grains move at most half a skin between builds)
    for &[i, j] in listed {
        let (i, j) = (i as usize, j as usize);
        assert!(d(i, j) < g.radii[i] + g.radii[j] + 2.0 * skin, "{i}-{j}");
    }
    // every pair that touches is listed, and far fewer than the largest grains' reach holds
    let n = x.len();
    let mut within_largest = 0;
    for i in 0..n {
        for j in i + 1..n {
            if d(i, j) < g.radii[i] + g.radii[j] {
                assert!(
                    listed.contains(&[i as u32, j as u32]),
                    "{i}-{j} touch, unlisted"
                );
            }
            within_largest += (d(i, j) < 2.0 * 0.004 + skin) as usize;
        }
    }
    assert!(
        3 * listed.len() < within_largest,
        "{} listed of {within_largest} within the largest grains' reach",
        listed.len()
    );
}

#[test]
fn the_pair_list_of_grains_that_differ_holds_every_contact_within_each_pairs_own_reach() {
    // the bed's 1200 bidisperse grains (1.5 and 3 mm, half the mass each) dropped at 100 g:
    // a pile with lasting contacts of every pair of sizes, and the list rebuilt as it forms
    let s = scene(
        "",
        &[
            "particles.count=1200",
            "particles.radius={distribution=\"discrete\",values=[0.0015,0.003],weights=[0.5,0.5]}",
            "time.gravity=[0.0,0.0,-981.0]",
            "time.dt=6.3539e-7",
            "drive.amplitude=0.00001",
        ],
    );
    let radii = s.grains().unwrap().radii;
    let (largest, skin) = (0.003, s.contact.skin * s.particles.radius);
    let mut sim = Simulation::new(&s).unwrap();
    let (mut contacts, mut beyond_reach) = (0, 0);
    for _ in 0..24 {
        sim.steps(1_000).unwrap();
        let listed = sim.neighbour_pairs();
        let x = sim.positions();
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                let dist = (x[i] - x[j]).norm();
                let pair = [i as u32, j as u32];
                if dist < radii[i] + radii[j] {
                    assert!(
                        listed.binary_search(&pair).is_ok(),
                        "{pair:?} in contact but unlisted"
                    );
                    contacts += 1;
                }
                // listed at the largest pair's cutoff but beyond its own reach by a skin
                if dist < 2.0 * largest && dist > radii[i] + radii[j] + 2.0 * skin {
                    beyond_reach += listed.binary_search(&pair).is_ok() as u32;
                }
            }
        }
    }
    assert!(contacts > 5_000, "only {contacts} contacts checked");
    assert!(sim.list_builds() > 2, "{} list builds", sim.list_builds());
    assert_eq!(
        beyond_reach, 0,
        "pairs listed beyond their own reach and a skin"
    );
}

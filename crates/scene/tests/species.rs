//! Species and size distributions as a user writes them: counts from fractions, the mixing
//! rule, radii fixed by the seed, bad values named by key.

use gdamp_scene::Scene;

const TWO: &str = r#"
[particles]
count = 400
[[species]]
name = "steel"
mass_fraction = 0.5
radius = 0.0015
[[species]]
name = "big"
mass_fraction = 0.5
radius = 0.003
[[pairs]]
species = ["steel", "wall"]
restitution = 0.8
"#;

#[test]
fn mass_fractions_become_counts_and_the_resolved_scene_reads_back_the_same() {
    let s = Scene::from_toml(TWO).unwrap();
    let counts: Vec<usize> = s.species.iter().map(|s| s.count.unwrap()).collect();
    // equal masses of r and 2r: eight small grains to one large
    assert_eq!(counts, vec![356, 44]);
    assert_eq!(s.particles.count, 400);
    assert_eq!(s.particles.radius, 0.003);
    // every pair spelled out: steel-steel, steel-big, big-big, then each with the wall
    assert_eq!(s.pairs.len(), 5);
    assert_eq!(s.pairs[3].restitution, Some(0.8));
    let again = Scene::from_toml(&s.to_toml()).unwrap();
    assert_eq!(again, s);
    let g = s.grains().unwrap();
    assert_eq!(g.radii.len(), 400);
    assert_eq!(g.wall_restitution, vec![0.8, 0.9]);
    assert_eq!(s.grains(), again.grains());
}

#[test]
fn unlike_species_mix_by_the_documented_rule() {
    let s = Scene::from_toml(
        "[[species]]\nname = \"a\"\ncount = 10\nrestitution = 0.9\nfriction = 0.1\n\
         [[species]]\nname = \"b\"\ncount = 10\nrestitution = 0.4\nfriction = 0.3\n",
    )
    .unwrap();
    let g = s.grains().unwrap();
    assert!((g.restitution[1] - 0.6).abs() < 1e-15 && g.restitution[2] == g.restitution[1]);
    assert!((g.friction[1] - 0.2).abs() < 1e-15);
    assert_eq!(g.wall_restitution, vec![0.9, 0.4]);
    assert_eq!(s.particles.count, 20);
    // a scene without the new keys resolves as it always did
    assert!(Scene::default().grains().is_none());
    assert!(!Scene::default().to_toml().contains("species"));
}

#[test]
fn a_distribution_from_set_draws_the_same_radii_for_a_seed() {
    let set = |seed: u64| {
        Scene::seed_with(&[
            "particles.radius={distribution=\"uniform\",min=0.0015,max=0.0025}".into(),
            format!("seed={seed}"),
        ])
        .unwrap()
    };
    let (a, b) = (set(3).grains().unwrap(), set(3).grains().unwrap());
    assert_eq!(a.radii, b.radii);
    assert_ne!(a.radii, set(4).grains().unwrap().radii);
    assert_eq!(set(3).particles.radius, 0.0025);
    let mean = a.total_mass() / 507.0;
    assert!((set(3).particle_mass() - mean).abs() < 1e-15);
}

#[test]
fn bad_species_are_named_by_key() {
    let err = |t: &str| Scene::from_toml(t).unwrap_err().to_string();
    let e = err("[[species]]\nname = \"a\"\ncount = 10\n[[species]]\nname = \"b\"\n");
    assert!(
        e.contains("species[1].count") && e.contains("no count"),
        "{e}"
    );
    let e = err(
        "[[species]]\nname = \"a\"\nfraction = 0.5\n[[species]]\nname = \"b\"\nfraction = 0.4\n",
    );
    assert!(
        e.contains("species[0].fraction") && e.contains("sum to 0.9"),
        "{e}"
    );
    let e = err("[[species]]\nname = \"a\"\ncount = 10\n[[pairs]]\nspecies = [\"a\", \"c\"]\nrestitution = 0.5\n");
    assert!(e.contains("pairs[0].species") && e.contains("'c'"), "{e}");
    let e = err("[[species]]\nname = \"a\"\ncount = 10\ndensity = 1e6\n");
    assert!(e.contains("species[0].density"), "{e}");
    let e = err("[[species]]\nname = \"a\"\ncount = 10\nradius = { distribution = \"uniform\", min = 0.003, max = 0.001 }\n");
    assert!(e.contains("species[0].radius.min"), "{e}");
    let e = err("[particles]\ncount = 11\n[[species]]\nname = \"a\"\ncount = 10\n");
    assert!(e.contains("particles.count"), "{e}");
}

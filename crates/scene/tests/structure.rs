//! A structure's modes as a scene gives them: read, resolved, round-tripped, and bad ones named.

use gdamp_scene::scene::DriveKind;
use gdamp_scene::{Scene, SceneError};

const TWO_MODES: &str = r#"
[drive]
kind = "structure"
amplitude = 0.0
force = 30.0
forcing_frequency = 5.0
[contact]
reference_velocity = 0.80425
[structure]
masses = [13.252, 20.0]
frequencies = [5.0, 12.0]
damping_ratios = [0.05, 0.02]
mounting = [1.0, 0.5]
"#;

fn two_modes(set: &[&str]) -> Result<Scene, SceneError> {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    Scene::from_toml_with(TWO_MODES, &set)
}

#[test]
fn a_structure_is_read_resolved_and_round_trips() {
    let s = two_modes(&[]).unwrap();
    assert_eq!(s.drive.kind, DriveKind::Structure);
    // periods are counted at the first mode's frequency
    assert_eq!(s.drive.frequency, 5.0);
    let d = s.structure().unwrap();
    assert_eq!(d.modes.len(), 2);
    let w2 = 2.0 * std::f64::consts::PI * 12.0;
    assert!((d.modes[1].stiffness - 20.0 * w2 * w2).abs() < 1e-9);
    assert!((d.modes[1].damping_ratio() - 0.02).abs() < 1e-15);
    assert_eq!(d.modes[1].mounting, 0.5);
    assert_eq!(d.force, 30.0);
    let again = Scene::from_toml(&s.to_toml()).unwrap();
    assert_eq!(again, s);
    let f = two_modes(&["structure.frequencies=[7.0, 12.0]"]).unwrap();
    assert_eq!(f.drive.frequency, 7.0);
}

#[test]
fn a_one_mode_structure_resolves_to_the_spring_s_constants() {
    let spring = Scene::seed_with(&[
        "drive.kind=spring".into(),
        "drive.mass=13.252".into(),
        "drive.damping_ratio=0.05".into(),
    ])
    .unwrap();
    let one = Scene::seed_with(&[
        "drive.kind=structure".into(),
        "structure.masses=[13.252]".into(),
        "structure.frequencies=[5.0]".into(),
        "structure.damping_ratios=[0.05]".into(),
        "structure.mounting=[1.0]".into(),
    ])
    .unwrap();
    assert_eq!(spring.structure(), one.structure());
}

#[test]
fn bad_structures_are_named_by_key() {
    let cases: &[(&[&str], &str, &str)] = &[
        (
            &["structure.masses=[13.0, 0.0]"],
            "structure.masses",
            "mode 2",
        ),
        (
            &["structure.damping_ratios=[0.05, -0.1]"],
            "structure.damping_ratios",
            ">= 0",
        ),
        (
            &["structure.mounting=[1.0]"],
            "structure.mounting",
            "1 entries",
        ),
        (
            &["structure.mounting=[1.0, 0.5, 0.2]"],
            "structure.mounting",
            "3 entries",
        ),
        (
            &["structure.frequencies=[5.0, -1.0]"],
            "structure.frequencies",
            "positive",
        ),
        (
            &["structure.mounting=[0.0, 0.0]"],
            "structure.mounting",
            "node",
        ),
        (&["drive.mass=3.0"], "drive.mass", "structure.masses"),
        (&["drive.frequency=6.0"], "drive.frequency", "first mode"),
        (
            &["structure.base_amplitude=0.001"],
            "structure.participation",
            "participation",
        ),
        (
            &["structure.participation=[1.0, 0.3]"],
            "structure.participation",
            "base_amplitude",
        ),
        (
            &[
                "structure.base_amplitude=-0.001",
                "structure.participation=[1.0, 0.3]",
            ],
            "structure.base_amplitude",
            "positive",
        ),
        (
            &["structure.frequencies=[]"],
            "structure.frequencies",
            "at least one mode",
        ),
    ];
    for (set, key, why) in cases {
        let err = two_modes(set).unwrap_err().to_string();
        assert!(err.contains(key) && err.contains(why), "{set:?}: {err}");
    }
    let err = Scene::seed_with(&["structure.masses=[1.0]".into()])
        .unwrap_err()
        .to_string();
    assert!(err.contains("drive.kind"), "{err}");
    let err = Scene::seed_with(&["drive.kind=structure".into()])
        .unwrap_err()
        .to_string();
    assert!(err.contains("[structure]"), "{err}");
}

#[test]
fn the_empty_structure_s_response_is_the_textbook_one() {
    let s = two_modes(&["structure.mounting=[1.0, 0.0]"]).unwrap();
    let d = s.structure().unwrap();
    let m = d.modes[0];
    for r in [0.5, 1.0, 1.5] {
        let w = r * m.omega();
        let got = d.empty_response(w);
        let zeta = 0.05;
        let x = 30.0 / m.stiffness / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt();
        let lag = (2.0 * zeta * r).atan2(1.0 - r * r).to_degrees();
        assert!((got.container.0 - x).abs() < 1e-12 * x, "{r}");
        assert!((got.container.1 - lag).abs() < 1e-9, "{r}");
        // the mode at a node is not excited by a force at the mounting point
        assert_eq!(got.modes[1].0, 0.0);
    }
}

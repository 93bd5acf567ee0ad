//! End-to-end: the effective-gap model (docs/model.md) through `gdamp predict`, and the
//! committed comparison with the simulations (docs/studies/model.csv) kept true to the model as
//! it is now.

mod common;
use common::*;

fn predict(set: &[&str]) -> serde_json::Value {
    let mut args = vec!["predict", "--json"];
    for s in set {
        args.extend(["--set", s]);
    }
    json(&ok(&args))["effective_gap"].clone()
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn mesh(name: &str) -> String {
    format!(
        "container.mesh={}",
        root().join("fixtures/meshes").join(name).display()
    )
}

#[test]
fn a_box_gap_is_its_length_less_the_lump_and_a_wedge_is_lopsided() {
    let seed = predict(&["drive.amplitude=0.03"]);
    let c = &seed["cavities"][0];
    // the box: the lump's centre half its thickness from each wall
    let thickness = f(&c["lump_volume"]) / (0.05 * 0.05);
    assert!(
        (f(&c["effective_gap"]) - (0.05 - thickness)).abs() < 1e-9,
        "{c}"
    );
    assert!(
        (f(&c["lump_centre"][0]) + 0.025 - thickness / 2.0).abs() < 1e-9,
        "{c}"
    );
    assert_eq!(c["side"], "collect-and-collide");
    assert!(f(&seed["uncertainty"]) > 0.0);

    // the wedge (25 mm wide at -x, 75 mm at +x): the lump is thinner at the wide end
    let wedge = predict(&[&mesh("wedge.stl"), "drive.amplitude=0.03"]);
    let w = &wedge["cavities"][0];
    let from_low = f(&w["lump_centre"][0]) + 0.025;
    let from_high = 0.025 - f(&w["lump_centre"][1]);
    assert!(from_high < 0.9 * from_low, "{w}");
    // the cube as a mesh is the box (to the f32 of STL coordinates)
    let cube = predict(&[&mesh("cube.stl"), "drive.amplitude=0.03"]);
    assert!(
        (f(&cube["eta"]) - f(&seed["eta"])).abs() < 1e-6,
        "{cube} {seed}"
    );
}

#[test]
fn a_damper_of_two_cavities_weighs_them_by_mass() {
    let p = predict(&[
        "container.cavities=[{size=[0.05,0.05,0.05]},{size=[0.05,0.03,0.03]}]",
        "drive.amplitude=0.03",
    ]);
    let c = p["cavities"].as_array().unwrap();
    assert_eq!(c.len(), 2);
    let (v0, v1) = (f(&c[0]["grains_volume"]), f(&c[1]["grains_volume"]));
    let expected = (v0 * f(&c[0]["eta"]) + v1 * f(&c[1]["eta"])) / (v0 + v1);
    assert!((f(&p["eta"]) - expected).abs() < 1e-12, "{p}");
    // the narrow cavity's grains pack deeper: a shorter gap
    assert!(f(&c[1]["effective_gap"]) < f(&c[0]["effective_gap"]), "{p}");
}

#[test]
fn friction_and_fill_move_the_gap_as_the_simulations_do() {
    let gap = |set: &[&str]| f(&predict(set)["cavities"][0]["effective_gap"]);
    // frictionless grains leave a deeper cloud (docs/studies/amplitude.csv: the peak moves down)
    assert!(gap(&["material.friction=0.0"]) < gap(&["material.friction=0.4"]));
    // past the cloud, more grains mean a thicker lump
    assert!(gap(&["particles.solid_fraction=0.4"]) < gap(&["particles.solid_fraction=0.2"]));
    // grains that packed would not fit leave no gap: an error, not a number
    let err = fails(&["predict", "--set", "particles.count=3500"]);
    assert!(err.contains("no gap"), "{err}");
    // a container on a structure has no prescribed amplitude: no number, a reason, the rest kept
    let structure = root()
        .join("fixtures/scenes/two-modes.toml")
        .display()
        .to_string();
    let v = json(&ok(&["predict", &structure, "--json"]));
    let reason = v["effective_gap"]["reason"].as_str().unwrap();
    assert!(
        reason.contains("prescribed drive") && v["effective_gap"]["eta"].is_null(),
        "{v}"
    );
}

/// The key that puts the 10 mm post of fixtures/meshes/obstacle-*.stl in its box.
fn post() -> String {
    format!(
        "container.obstacles=[{{mesh=\"{}\"}}]",
        root().join("fixtures/meshes/obstacle-post.stl").display()
    )
}

/// The scene keys of a row of docs/studies/model.csv, from its study and case.
fn overrides(study: &str, case: &str, amplitude_mm: f64) -> Option<Vec<String>> {
    let mut set = vec![format!("drive.amplitude={}", amplitude_mm / 1e3)];
    match study {
        "shapes" | "model-unseen" if case == "obstacle" => {
            set.push(mesh("obstacle-box.stl"));
            set.push(post());
        }
        "shapes" | "model-unseen" => set.push(mesh(&format!("{case}.stl"))),
        "amplitude" => set.push(format!(
            "material.friction={}",
            case.strip_prefix("seed box friction ")?
        )),
        "fill" | "model-fill" => set.push(format!(
            "particles.solid_fraction={}",
            case.strip_prefix("box fill ")?
        )),
        "model-two-cavities" => {
            set.push("container.cavities=[{size=[0.05,0.05,0.05]},{size=[0.05,0.03,0.03]}]".into())
        }
        _ => return None,
    }
    Some(set)
}

#[test]
fn the_committed_comparison_is_the_model_as_it_is_now() {
    let text = std::fs::read_to_string(root().join("docs/studies/model.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (study, case, amp, model) = (
        col("study"),
        col("case"),
        col("amplitude_mm"),
        col("eta_model"),
    );
    let mut checked = std::collections::BTreeSet::new();
    for line in lines {
        let row: Vec<&str> = line.split(',').collect();
        // one amplitude of every case: predict runs the real program each time
        if !checked.insert((row[study].to_string(), row[case].to_string())) {
            continue;
        }
        let a: f64 = row[amp].parse().unwrap();
        let set = overrides(row[study], row[case], a)
            .unwrap_or_else(|| panic!("no scene for {} / {}", row[study], row[case]));
        let set: Vec<&str> = set.iter().map(String::as_str).collect();
        let now = f(&predict(&set)["eta"]);
        let table: f64 = row[model].parse().unwrap();
        assert!(
            (now - table).abs() <= 1e-5 * table.abs().max(1e-3),
            "{} / {} at {a} mm: the table says {table}, the model now {now}: \
             rerun python3 docs/studies/model.py",
            row[study],
            row[case]
        );
    }
    assert!(checked.len() >= 10, "{checked:?}");
}

#[test]
fn with_an_obstacle_the_measured_gap_is_the_centre_of_mass_s_travel() {
    // the box with a post (fixtures/meshes/obstacle-*.stl) past its peak: the post splits the
    // lump, so the thinnest slab holding the grains spans the post (37 mm of the box's 51) and a
    // gap read from it (4 mm) made the model's eta 0.05 against the simulated 0.58
    let out = temp("obstacle-measured-gap.mcap");
    let post = post();
    let box_mesh = mesh("obstacle-box.stl");
    ok(&[
        "run",
        "--set",
        &box_mesh,
        "--set",
        &post,
        "--set",
        "drive.amplitude=0.0175",
        "--periods",
        "4",
        "-o",
        out.to_str().unwrap(),
    ]);
    let a = json(&ok(&["analyze", out.to_str().unwrap(), "--json"]));
    let q = &a["quasi_particle"];
    assert_eq!(a["regime"], "collect-and-collide", "{q}");
    assert_eq!(q["gap_source"], "centre-of-mass range", "{q}");
    let (gap, range) = (f(&q["gap_length"]), f(&q["com_range"]));
    assert_eq!(gap, range, "{q}");
    // the lump's centre travels less than the ends' 32 mm apart and far more than the slab's 4 mm
    assert!((0.018..0.030).contains(&gap), "{q}");
    let (model, measured) = (f(&q["eta_model"]), f(&q["eta_measured"]));
    assert!((model - measured).abs() < 0.15, "{q}");
    assert!(q["notes"].to_string().contains("obstacles"), "{q}");
    let _ = std::fs::remove_file(&out);
}

#[test]
fn where_the_lump_must_change_shape_predict_gives_both_limits_and_lies_between() {
    let post = post();
    let p = predict(&[&mesh("obstacle-box.stl"), &post, "drive.amplitude=0.02"]);
    let c = &p["cavities"][0];
    let (conforming, columns) = (f(&c["eta_conforming"]), f(&c["eta_columns"]));
    // the grains behind the post stop at its face: their lines' limit is well below the lump's
    // that conforms to each end (simulated 0.542 at 20 mm, docs/studies/model.csv)
    assert!(columns < conforming - 0.1, "{c}");
    assert!(f(&p["uncertainty"]) >= 0.5 * (conforming - columns), "{p}");
    // the model lies between them, half way at and below the peak (13 mm), nearer the
    // conforming lump the harder the drive throws it
    let share = |p: &serde_json::Value| {
        let c = &p["cavities"][0];
        let (conforming, columns) = (f(&c["eta_conforming"]), f(&c["eta_columns"]));
        (conforming - f(&p["eta"])) / (conforming - columns)
    };
    let at = |a: &str| {
        let amplitude = format!("drive.amplitude={a}");
        predict(&[&mesh("obstacle-box.stl"), &post, &amplitude])
    };
    let (peak, twenty, sixty) = (share(&at("0.012")), share(&p), share(&at("0.06")));
    assert!((peak - 0.5).abs() < 1e-9, "{peak}");
    assert!(
        0.3 < twenty && twenty < 0.5 && 0.0 < sixty && sixty < twenty,
        "{twenty} {sixty}"
    );
    let caveat = p["caveat"]
        .as_str()
        .unwrap_or_else(|| panic!("no caveat: {p}"));
    assert!(
        caveat.contains("change its shape") && caveat.contains(&format!("{columns:.3}")),
        "{caveat}"
    );
    // a neck in the lump's path (the hour-glass of d1/d3 = 2), never flagged before, is too
    let neck = predict(&[&mesh("hourglass-2.stl"), "drive.amplitude=0.02"]);
    let n = &neck["cavities"][0];
    assert!(f(&n["eta_columns"]) < f(&n["eta_conforming"]) - 0.2, "{n}");
    assert!(neck["caveat"].as_str().is_some(), "{neck}");
    // the box without its post, the cube and the sphere carry their lump unchanged along their
    // lines: both limits agree, no caveat, the model as before
    for m in ["obstacle-box.stl", "cube.stl", "sphere.stl"] {
        let plain = predict(&[&mesh(m), "drive.amplitude=0.02"]);
        let c = &plain["cavities"][0];
        assert!(
            (f(&c["eta_columns"]) - f(&c["eta_conforming"])).abs() < 1e-3,
            "{m}: {c}"
        );
        assert!(plain.get("caveat").is_none(), "{m}: {plain}");
    }
    // and the text says it too
    let text = ok(&[
        "predict",
        "--set",
        &mesh("obstacle-box.stl"),
        "--set",
        &post,
        "--set",
        "drive.amplitude=0.02",
    ]);
    assert!(
        text.contains("keeping their lines along the drive"),
        "{text}"
    );
}

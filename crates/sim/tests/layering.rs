//! The crate's layers: the engine and the single-collision rig never reach up to the
//! default-step calibration (`timestep`) or to `setup`, which chooses the step above them; so
//! collide -> engine -> timestep -> collide cannot close into a cycle again.

use std::path::Path;

/// `use` paths and qualified names in `text` that reach `crate::<module>`.
fn reaches(text: &str, module: &str) -> Vec<String> {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.starts_with("//"))
        .filter(|l| {
            l.contains(&format!("crate::{module}"))
                || l.contains(&format!("super::{module}"))
                || l.contains(&format!("gdamp_sim::{module}"))
        })
        .map(str::to_string)
        .collect()
}

fn sources(dir: &Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(sources(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push((
                path.display().to_string(),
                std::fs::read_to_string(&path).unwrap(),
            ));
        }
    }
    out
}

#[test]
fn the_engine_and_the_collision_rig_stay_below_the_step_calibration() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut below = sources(&src.join("engine"));
    below.extend(sources(&src.join("walls")));
    for file in ["collide.rs", "neighbor.rs", "contact/mod.rs"] {
        let path = src.join(file);
        below.push((
            path.display().to_string(),
            std::fs::read_to_string(&path).unwrap(),
        ));
    }
    assert!(below.len() > 10, "found only {} files", below.len());
    for (path, text) in &below {
        for module in ["timestep", "setup"] {
            let hits = reaches(text, module);
            assert!(hits.is_empty(), "{path} reaches {module}: {hits:?}");
        }
    }
}

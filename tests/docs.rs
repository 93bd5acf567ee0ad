//! docs/physics.md names, for each equation, the function that computes it as a link to its
//! file: every such function must still be in that file, so the page stays true to the code.

use std::path::Path;

#[test]
fn every_function_the_physics_page_names_is_where_it_says() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let page = std::fs::read_to_string(root.join("docs/physics.md")).unwrap();
    let mut checked = 0;
    let mut missing = Vec::new();
    // [`name`](../path/file.rs)
    for link in page.split("[`").skip(1) {
        let Some((name, rest)) = link.split_once("`](../") else {
            continue;
        };
        let Some((path, _)) = rest.split_once(')') else {
            continue;
        };
        let source = std::fs::read_to_string(root.join(path))
            .unwrap_or_else(|e| panic!("docs/physics.md links {path}: {e}"));
        if !source.contains(&format!("fn {name}(")) && !source.contains(&format!("fn {name}<")) {
            missing.push(format!("{name} in {path}"));
        }
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} functions named");
    assert!(
        missing.is_empty(),
        "docs/physics.md names functions that are gone: {missing:?}"
    );
}

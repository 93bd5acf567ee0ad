//! docs/physics.md names, for each equation, the function that computes it as a link to its
//! file (docs/model.md too, for the effective-gap model): every such function must still be in
//! that file, so the pages stay true to the code.

use std::path::Path;

#[test]
fn every_function_the_physics_page_names_is_where_it_says() {
    let checked = check_links("docs/physics.md");
    assert!(checked >= 20, "only {checked} functions named");
}

#[test]
fn every_item_the_model_page_names_is_where_it_says() {
    let checked = check_links("docs/model.md");
    assert!(checked >= 5, "only {checked} items named");
}

/// Checks every [`name`](../path) link of `page`; the number checked.
fn check_links(page_path: &str) -> usize {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let page = std::fs::read_to_string(root.join(page_path)).unwrap();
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
            .unwrap_or_else(|e| panic!("{page_path} links {path}: {e}"));
        let defines = ["fn {}(", "fn {}<", "struct {} ", "mod {} "]
            .iter()
            .any(|form| source.contains(&form.replace("{}", name)));
        if !defines {
            missing.push(format!("{name} in {path}"));
        }
        checked += 1;
    }
    assert!(
        missing.is_empty(),
        "{page_path} names functions that are gone: {missing:?}"
    );
    checked
}

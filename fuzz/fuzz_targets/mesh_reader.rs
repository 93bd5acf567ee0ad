//! Any bytes as the container's STL file (ASCII or binary): the scene loads it, checks it
//! (closed, oriented, no degenerate triangles) and sizes the cavity, or says why not; no panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(mut scene) =
        gdamp_sim::Scene::seed_with(&["container.mesh=\"fuzzed.stl\"".to_string()])
    else {
        panic!("the seed scene with a mesh container parses");
    };
    let _ = scene.load_meshes(&mut |_| Ok(data.to_vec()));
});

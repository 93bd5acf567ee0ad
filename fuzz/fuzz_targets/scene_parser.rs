//! Any text as a scene file, and as a `--set` override of the seed scene: a scene or a
//! `SceneError`, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = gdamp_sim::Scene::from_toml(text);
    if text.len() < 200 && !text.contains('\n') {
        let _ = gdamp_sim::Scene::seed_with(&[text.to_string()]);
    }
});

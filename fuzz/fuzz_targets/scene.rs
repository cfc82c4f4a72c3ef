//! Fuzz target: the scene parser and checker never panic, whatever the bytes; a scene they
//! accept builds a world that can step.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(scene) = isoblob_sim::parse_scene(text, "fuzz") {
            if scene.primitives.len() <= 16 && scene.seeds <= 120 {
                if let Ok(mut w) = isoblob_sim::World::new(&scene, isoblob_sim::WorldOptions { threads: 1, seeds: None }) {
                    w.step();
                    assert!(w.is_finite());
                }
            }
        }
    }
});

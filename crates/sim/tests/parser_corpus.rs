//! The fuzz corpus as a regression test: the scene parser and checker never panic on any of
//! its files, nor on many mutations of them (a cheap deterministic fuzzer that runs in CI; the
//! coverage-guided one is `cargo +nightly fuzz run scene` in `fuzz/`).

use std::panic::{catch_unwind, AssertUnwindSafe};

use isoblob_sim::{parse_scene, World, WorldOptions};

fn corpus() -> Vec<(String, Vec<u8>)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/scene");
    let mut files: Vec<_> = std::fs::read_dir(&dir).expect("the fuzz corpus").filter_map(|e| e.ok()).map(|e| e.path()).collect();
    files.sort();
    files.into_iter().map(|p| (p.display().to_string(), std::fs::read(&p).unwrap())).collect()
}

fn check(bytes: &[u8]) {
    if let Ok(text) = std::str::from_utf8(bytes) {
        if let Ok(scene) = parse_scene(text, "corpus") {
            if scene.primitives.len() <= 16 && scene.seeds <= 120 {
                let mut w = World::new(&scene, WorldOptions { threads: 1, seeds: None }).expect("a checked scene builds");
                w.step();
                assert!(w.is_finite());
            }
        }
    }
}

#[test]
fn every_corpus_file_parses_or_fails_cleanly() {
    let files = corpus();
    assert!(files.len() >= 15, "{} corpus files", files.len());
    for (name, bytes) in &files {
        assert!(catch_unwind(AssertUnwindSafe(|| check(bytes))).is_ok(), "{name} panicked");
    }
}

#[test]
fn mutations_of_the_corpus_never_panic() {
    let files = corpus();
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let alphabet = b"()[],:.-+0123456789eEinfNaSomeBxFuelSgtpr \"\n";
    for round in 0..4000 {
        let (name, base) = &files[(next() % files.len() as u64) as usize];
        let mut bytes = base.clone();
        for _ in 0..1 + next() % 4 {
            if bytes.is_empty() {
                break;
            }
            let at = (next() % bytes.len() as u64) as usize;
            match next() % 3 {
                0 => bytes[at] = alphabet[(next() % alphabet.len() as u64) as usize],
                1 => {
                    bytes.remove(at);
                }
                _ => bytes.insert(at, alphabet[(next() % alphabet.len() as u64) as usize]),
            }
        }
        assert!(catch_unwind(AssertUnwindSafe(|| check(&bytes))).is_ok(), "round {round}: a mutation of {name} panicked: {:?}", String::from_utf8_lossy(&bytes));
    }
}

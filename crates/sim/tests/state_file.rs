//! Saving and continuing: a saved world continues with the same bits; a crash mid-save leaves
//! the previous file whole; bad state files are refused with the field named.

use isoblob_sim::scene::VolumeMode;
use isoblob_sim::state_file::{load_state_file, save_state_file, write_atomically, SavedState};
use isoblob_sim::{World, WorldOptions};

fn scene(name: &str, mode: VolumeMode) -> isoblob_sim::Scene {
    let mut s = isoblob_sim::embedded::embedded(name).unwrap().unwrap();
    s.volume.mode = mode;
    s
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("isoblob-state-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_saved_world_continues_with_the_same_bits() {
    for (name, mode) in [("drop-blob", VolumeMode::Off), ("funnel-18-high", VolumeMode::Controlled), ("funnel-18-medium", VolumeMode::Paper)] {
        let s = scene(name, mode);
        let mut straight = World::new(&s, WorldOptions::default()).unwrap();
        for _ in 0..160 {
            straight.step();
        }
        let mut first = World::new(&s, WorldOptions::default()).unwrap();
        for _ in 0..80 {
            first.step();
        }
        let dir = tmp(name);
        let path = dir.join("s.json");
        save_state_file(&path, &first.save_state()).unwrap();
        let mut resumed = load_state_file(&path).unwrap();
        assert_eq!(resumed.state_hash(), first.state_hash(), "{name}: the loaded state is the saved one");
        for _ in 0..80 {
            resumed.step();
        }
        assert_eq!(resumed.state_hash(), straight.state_hash(), "{name} ({mode:?}): continued run differs");
        assert_eq!(resumed.step_count(), 160);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn a_save_that_dies_midway_leaves_the_previous_file_intact() {
    let dir = tmp("crash");
    let path = dir.join("s.json");
    let mut w = World::new(&scene("drop-blob", VolumeMode::Off), WorldOptions::default()).unwrap();
    save_state_file(&path, &w.save_state()).unwrap();
    let before = std::fs::read(&path).unwrap();
    w.step();
    // the writer fails halfway through the new content
    let err = write_atomically(&path, |f| {
        use std::io::Write;
        let text = serde_json::to_vec(&w.save_state()).unwrap();
        f.write_all(&text[..text.len() / 2])?;
        Err(std::io::Error::other("killed midway"))
    });
    assert!(err.is_err());
    assert_eq!(std::fs::read(&path).unwrap(), before, "the previous file is intact");
    let leftovers: Vec<_> = std::fs::read_dir(&dir).unwrap().filter_map(|e| e.ok()).filter(|e| e.file_name() != "s.json").collect();
    assert!(leftovers.is_empty(), "no temporary file is left: {leftovers:?}");
    assert!(load_state_file(&path).is_ok());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_state_files_are_refused_naming_the_field() {
    let w = World::new(&scene("funnel-4-high", VolumeMode::Controlled), WorldOptions::default()).unwrap();
    let good = w.save_state();
    type Mutation = Box<dyn Fn(&mut SavedState)>;
    let cases: Vec<(&str, Mutation)> = vec![
        ("format", Box::new(|s| s.format = "something".into())),
        ("primitives[1].x", Box::new(|s| s.primitives[1].x = f64::NAN)),
        ("primitives[0].material", Box::new(|s| s.primitives[0].material = "lava".into())),
        ("seeds[2]", Box::new(|s| s.seeds[2].t.pop().map(|_| ()).unwrap_or(()))),
        ("seeds[0]", Box::new(|s| s.seeds[0].t[3] = 1e9)),
        ("fade_paper", Box::new(|s| s.fade_paper = 2.0)),
        ("solver.cfl", Box::new(|s| s.scene.solver.cfl = 1.5)),
        ("solver.cfl_obstacle", Box::new(|s| s.scene.solver.cfl_obstacle = 0.0)),
    ];
    for (field, spoil) in cases {
        let mut s = good.clone();
        spoil(&mut s);
        let e = World::from_state(&s, "s.json", WorldOptions::default()).err().unwrap_or_else(|| panic!("{field}: accepted"));
        let msg = e.to_string();
        assert!(msg.starts_with("s.json: ") && msg.contains(field), "{field}: {msg}");
    }
}

/// A resting pile holds its bulges against the goals of its last bulge update, which the state
/// file keeps (a fused object's goal is not its rest area): the resumed run holds the same
/// steps and ends on the same bits.
#[test]
fn a_saved_resting_pile_holds_the_same_steps() {
    let s = scene("funnel-18-medium", VolumeMode::Controlled);
    let mut first = World::new(&s, WorldOptions::default()).unwrap();
    // at rest from about step 270 (held steps 268-583 in session 13)
    for _ in 0..400 {
        first.step();
    }
    let dir = tmp("resting");
    let path = dir.join("s.json");
    save_state_file(&path, &first.save_state()).unwrap();
    let mut resumed = load_state_file(&path).unwrap();
    let (mut held, mut held_resumed) = (Vec::new(), Vec::new());
    for _ in 0..60 {
        held.push(first.step().bulges_held);
        held_resumed.push(resumed.step().bulges_held);
    }
    assert!(held.iter().filter(|&&h| h).count() >= 20, "the pile holds: {held:?}");
    assert_eq!(held_resumed, held);
    assert_eq!(resumed.state_hash(), first.state_hash());
    let _ = std::fs::remove_dir_all(&dir);
}

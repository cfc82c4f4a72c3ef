//! The side panel driven headless with egui_kittest: each test clicks a widget by its label
//! and checks the world (or the clock) behind it.

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use glam::DVec2;
use isoblob_app::app::{self, AppState, WorldArea};
use isoblob_sim::scene::VolumeMode;
use isoblob_sim::WorldOptions;

/// Real seconds each harness step hands the clock: one scene step (1/60 s) at speed 1.
const FRAME_S: f64 = 1.0 / 60.0;

/// The app and where the last frame put the world.
struct Ui {
    app: AppState,
    area: Option<WorldArea>,
}

impl Ui {
    /// Window point (egui points, one pixel each here) of world point `w`.
    fn point(&self, w: DVec2) -> egui::Pos2 {
        let p = self.area.expect("a frame has run").letterbox.to_px(w);
        egui::pos2(p.x as f32, p.y as f32)
    }
}

/// A harness running the whole UI (keys, panel, world area) and then the clock, as the window
/// does each frame.
fn harness(scene: &str) -> Harness<'static, Ui> {
    let app = AppState::new(scene, WorldOptions { threads: 1, ..Default::default() }).expect("embedded scene");
    Harness::builder().with_size(egui::vec2(1400.0, 900.0)).build_ui_state(
        |ui, s: &mut Ui| {
            s.area = Some(app::show(ui, &mut s.app));
            s.app.advance(FRAME_S);
        },
        Ui { app, area: None },
    )
}

#[test]
fn clicking_a_volume_mode_switches_the_world() {
    let mut h = harness("drop-blob");
    assert_eq!(h.state().app.world().volume_mode(), VolumeMode::Off);
    h.get_by_label("controlled").click();
    h.run_steps(2);
    assert_eq!(h.state().app.world().volume_mode(), VolumeMode::Controlled);
    h.get_by_label("paper").click();
    h.run_steps(2);
    assert_eq!(h.state().app.world().volume_mode(), VolumeMode::Paper);
    h.get_by_label("off").click();
    h.run_steps(2);
    assert_eq!(h.state().app.world().volume_mode(), VolumeMode::Off);
}

#[test]
fn spawn_blob_adds_a_primitive() {
    let mut h = harness("funnel-18-medium");
    h.run_steps(1);
    let before = h.state().app.world().frame().bodies;
    h.get_by_label("Spawn blob").click();
    h.run_steps(2);
    assert_eq!(h.state().app.world().frame().bodies, before + 1);
    // Another material: choose oil, spawn, and the new primitive is oil.
    h.get_by_label("oil").click();
    h.run_steps(1);
    assert_eq!(h.state().app.material(), "oil");
    h.get_by_label("Spawn blob").click();
    h.run_steps(2);
    let f = h.state().app.world().frame();
    assert_eq!(f.bodies, before + 2);
    assert_eq!(f.materials[f.primitives.material[before + 1] as usize].name, "oil");
}

#[test]
fn pause_stops_the_step_count() {
    let mut h = harness("drop-blob");
    h.run_steps(5);
    let running = h.state().app.steps();
    assert!(running >= 4, "the clock runs before the pause: {running} steps");
    h.get_by_label("Pause").click();
    h.run_steps(1);
    assert!(h.state().app.paused());
    let paused_at = h.state().app.steps();
    h.run_steps(20);
    assert_eq!(h.state().app.steps(), paused_at, "no step while paused");
    // Step runs exactly one; unpausing lets the clock run again.
    h.get_by_label("Step").click();
    h.run_steps(3);
    assert_eq!(h.state().app.steps(), paused_at + 1);
    h.get_by_label("Pause").click();
    h.run_steps(10);
    assert!(h.state().app.steps() > paused_at + 5);
}

#[test]
fn keys_pause_step_cycle_and_pick_scenes() {
    let mut h = harness("drop-blob");
    h.run_steps(1);
    h.key_press(egui::Key::Space);
    h.run_steps(1);
    assert!(h.state().app.paused());
    let at = h.state().app.steps();
    h.key_press(egui::Key::S);
    h.run_steps(2);
    assert_eq!(h.state().app.steps(), at + 1);
    h.key_press(egui::Key::V);
    h.run_steps(1);
    assert_eq!(h.state().app.world().volume_mode(), VolumeMode::Paper);
    h.key_press(egui::Key::Num3);
    h.run_steps(1);
    assert_eq!(h.state().app.source(), "clay");
}

#[test]
fn a_bad_scene_file_shows_its_error_and_the_scene_keeps_running() {
    let dir = std::env::temp_dir().join(format!("isoblob-panel-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("broken.ron");
    std::fs::write(&bad, "Scene(primitives: [(pos: (10, 20), radius: -3)])").unwrap();
    let mut h = harness("drop-blob");
    h.get_by_label("Open file...").click();
    h.run_steps(2);
    h.state_mut().app.open_path = bad.display().to_string();
    h.get_by_label("Open").click();
    h.run_steps(2);
    assert!(h.query_by_label_contains("primitives[0].radius").is_some(), "the error is shown in the panel");
    assert_eq!(h.state().app.source(), "drop-blob");
    let at = h.state().app.steps();
    h.run_steps(3);
    assert!(h.state().app.steps() > at);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn dragging_a_blob_moves_it_and_a_right_click_removes_it() {
    let mut h = harness("drop-blob");
    h.run_steps(120);
    let rest = h.state().app.world().frame().primitives.pos[0];
    let goal = DVec2::new(150.0, 400.0);
    let (from, to) = (h.state().point(rest), h.state().point(goal));
    h.drag_at(from);
    h.run_steps(1);
    assert!(h.state().app.grab().is_some(), "a press on the blob grabs it");
    for k in 1..=10 {
        h.hover_at(from + (to - from) * (k as f32 / 10.0));
        h.run_steps(1);
    }
    h.run_steps(40);
    let held = h.state().app.world().frame().primitives.pos[0];
    assert!((held - goal).length() < 10.0, "held at {held}, cursor at {goal}");
    h.drop_at(to);
    h.run_steps(1);
    assert!(h.state().app.grab().is_none(), "released");
    h.run_steps(150);
    let fallen = h.state().app.world().frame().primitives.pos[0];
    assert!((fallen.x - goal.x).abs() < 20.0 && fallen.y < 100.0, "dropped and fell: {fallen}");

    h.get_by_label("Spawn blob").click();
    h.run_steps(2);
    assert_eq!(h.state().app.world().frame().bodies, 2);
    let p = h.state().point(fallen);
    h.hover_at(p);
    h.run_steps(1);
    h.event(egui::Event::PointerButton { pos: p, button: egui::PointerButton::Secondary, pressed: true, modifiers: egui::Modifiers::NONE });
    h.event(egui::Event::PointerButton { pos: p, button: egui::PointerButton::Secondary, pressed: false, modifiers: egui::Modifiers::NONE });
    h.run_steps(2);
    assert_eq!(h.state().app.world().frame().bodies, 1, "the right-clicked blob is gone");
}

#[test]
fn a_material_dragged_into_the_box_spawns_there() {
    let mut h = harness("drop-blob");
    h.run_steps(2);
    let oil = h.get_by_label("oil").rect().center();
    let goal = DVec2::new(500.0, 500.0);
    let to = h.state().point(goal);
    h.hover_at(oil);
    h.run_steps(1);
    h.drag_at(oil);
    h.run_steps(1);
    for k in 1..=10 {
        h.hover_at(oil + (to - oil) * (k as f32 / 10.0));
        h.run_steps(1);
    }
    h.drop_at(to);
    h.run_steps(2);
    let f = h.state().app.world().frame();
    assert_eq!(f.bodies, 2, "a blob was dropped in");
    assert_eq!(f.materials[f.primitives.material[1] as usize].name, "oil");
    assert!((f.primitives.pos[1] - goal).length() < 30.0, "at {}", f.primitives.pos[1]);
}

#[test]
fn the_statistics_show_what_each_stability_bound_asked() {
    let mut h = harness("drop-blob");
    h.run_steps(5);
    h.get_by_label("Pause").click();
    h.run_steps(2);
    // paused, the readout shows the last step's figures
    let b = h.state().app.world().frame().metrics.bounds;
    assert!(b.stiffness >= 2, "drop-blob's contact stiffness asks for substeps: {b:?}");
    let text = format!("stiffness {}, damping {}, CFL {}", b.stiffness, b.damping, b.cfl);
    assert!(h.query_by_label(&text).is_some(), "no {text:?} in the statistics");
    assert!(h.query_by_label("substeps asked").is_some());
    // the rain takes the implicit solve: the CFL bound alone, and the solve's iterations
    let mut h = harness("rain-250");
    h.run_steps(3);
    h.get_by_label("Pause").click();
    h.run_steps(2);
    let m = h.state().app.world().frame().metrics;
    assert_eq!((m.bounds.stiffness, m.bounds.damping), (0, 0));
    assert!(m.solve_iterations >= 1, "the solve ran: {m:?}");
    let text = format!("CFL {}, stiff forces implicit ({} iterations)", m.bounds.cfl, m.solve_iterations);
    assert!(h.query_by_label(&text).is_some(), "no {text:?} in the statistics");
}

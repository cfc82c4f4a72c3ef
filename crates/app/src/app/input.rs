//! Mouse and keyboard to actions. The world is drawn under egui (the window renders it into
//! the area this module reports), so the world area is an egui widget: a press on a blob grabs
//! it, dragging pulls it, releasing drops or throws it, a right click removes it, and a
//! material dragged from the palette and dropped here spawns a blob there. The keys work
//! wherever the pointer is, unless a text field has the keyboard.

use egui::{Color32, CursorIcon, Key, Modifiers, Pos2, Sense, Stroke};
use glam::DVec2;
use isoblob_render::{palette, Letterbox, PxRect};

use super::e2e;
use super::snapshot::SPAWN_RADIUS;
use super::state::AppState;

/// What a palette entry carries while it is dragged: the material's name.
#[derive(Clone, Debug, PartialEq)]
pub struct SpawnPayload(pub String);

/// The world area of this frame: where the world is drawn, in physical pixels of the window,
/// and its letterbox (world units to those pixels).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldArea {
    pub px: PxRect,
    pub letterbox: Letterbox,
}

/// Space pause, S step, R reset, V cycle volume mode, 1-9 pick a scene. The keys are consumed,
/// so a focused button does not also take a space.
pub fn shortcuts(ui: &mut egui::Ui, state: &mut AppState) {
    if ui.ctx().egui_wants_keyboard_input() {
        return;
    }
    let pressed = |ui: &mut egui::Ui, key: Key| ui.input_mut(|i| i.consume_key(Modifiers::NONE, key));
    if pressed(ui, Key::Space) {
        state.toggle_pause();
    }
    if pressed(ui, Key::S) {
        state.single_step();
    }
    if pressed(ui, Key::R) {
        state.request_reset();
    }
    if pressed(ui, Key::V) {
        state.cycle_volume_mode();
    }
    const SCENE_KEYS: [Key; 9] = [Key::Num1, Key::Num2, Key::Num3, Key::Num4, Key::Num5, Key::Num6, Key::Num7, Key::Num8, Key::Num9];
    for (k, key) in SCENE_KEYS.into_iter().enumerate() {
        if pressed(ui, key) {
            if let Some(name) = isoblob_sim::embedded::names().nth(k) {
                state.request_load(name);
            }
        }
    }
}

/// The rest of the window after the panel: the world's area. Handles the mouse there and
/// draws the drag feedback (the grab's spring, the blob about to be dropped).
pub fn world_area(ui: &mut egui::Ui, state: &mut AppState) -> WorldArea {
    egui::CentralPanel::no_frame().show(ui, |ui| world_area_inside(ui, state)).inner
}

fn world_area_inside(ui: &mut egui::Ui, state: &mut AppState) -> WorldArea {
    let rect = ui.max_rect();
    let response = ui.allocate_rect(rect, Sense::click_and_drag());
    let ppp = ui.ctx().pixels_per_point();
    let px = PxRect { x: rect.min.x * ppp, y: rect.min.y * ppp, w: rect.width() * ppp, h: rect.height() * ppp };
    let letterbox = Letterbox::fit(state.world().frame().size, px);
    let area = WorldArea { px, letterbox };
    if e2e::enabled() {
        log_letterbox(ui, area);
    }
    let to_world = |p: Pos2| letterbox.to_world(DVec2::new(p.x as f64, p.y as f64) * ppp as f64);
    let to_points = |w: DVec2| {
        let p = letterbox.to_px(w) / ppp as f64;
        Pos2::new(p.x as f32, p.y as f32)
    };

    let (pressed, down, origin, latest) =
        ui.input(|i| (i.pointer.primary_pressed(), i.pointer.primary_down(), i.pointer.press_origin(), i.pointer.latest_pos()));
    if pressed && state.grab().is_none() && response.contains_pointer() {
        if let Some(p) = origin {
            state.grab_at(to_world(p));
        }
    }
    if state.grab().is_some() {
        match (down, latest) {
            (true, Some(p)) => state.drag_to(to_world(p)),
            (true, None) => {}
            (false, _) => state.release(),
        }
    }
    if response.secondary_clicked() {
        if let Some(p) = response.interact_pointer_pos() {
            state.remove_at(to_world(p));
        }
    }
    if let (Some(payload), Some(p)) = (response.dnd_release_payload::<SpawnPayload>(), latest) {
        state.spawn_material(&payload.0, Some(to_world(p)));
    }

    let painter = ui.painter_at(rect);
    if let Some(g) = state.grab() {
        ui.ctx().set_cursor_icon(CursorIcon::Grabbing);
        let centre = state.world().frame().primitives.pos[g.index];
        painter.line_segment([to_points(centre), to_points(g.target)], Stroke::new(1.5, Color32::from_rgb(200, 40, 40)));
        painter.circle_filled(to_points(g.target), 3.0, Color32::from_rgb(200, 40, 40));
    } else if let Some(payload) = response.dnd_hover_payload::<SpawnPayload>() {
        ui.ctx().set_cursor_icon(CursorIcon::Grabbing);
        if let (Some(p), Some(m)) = (latest, state.palette().iter().find(|m| m.name == payload.0)) {
            let r = (0.5 * SPAWN_RADIUS * letterbox.scale) as f32 / ppp;
            let [cr, cg, cb] = palette::object_shade(m.color, 0).map(|c| (c * 255.0) as u8);
            painter.circle(p, r, Color32::from_rgba_unmultiplied(cr, cg, cb, 110), Stroke::new(1.5, Color32::from_rgb(cr / 2, cg / 2, cb / 2)));
        }
    } else if response.hovered() && latest.is_some_and(|p| state.primitive_at(to_world(p)).is_some()) {
        ui.ctx().set_cursor_icon(CursorIcon::Grab);
    }
    area
}

/// Logs the letterbox when it changes (the end-to-end script maps world points to window
/// pixels with it).
fn log_letterbox(ui: &egui::Ui, area: WorldArea) {
    let id = egui::Id::unique("isoblob e2e letterbox");
    let key = [area.letterbox.scale, area.letterbox.offset.x, area.letterbox.offset.y];
    let last = ui.ctx().data(|d| d.get_temp::<[f64; 3]>(id));
    if last != Some(key) {
        ui.ctx().data_mut(|d| d.insert_temp(id, key));
        e2e::log(format_args!("letterbox scale {:.6} offset {:.3} {:.3} height {}", key[0], key[1], key[2], area.letterbox.world.y));
    }
}

//! The egui side panel: scene picker and file opener, simulation controls, volume mode, spawn
//! palette, overlay switches, statistics, the live area plot, and "Save scene".

use egui::{Button, Color32, RichText, Sense};
use egui_plot::{HLine, Line, LineStyle, Plot};
use isoblob_render::palette;
use isoblob_sim::scene::VolumeMode;

use super::history::SPAN_S;
use super::input::SpawnPayload;
use super::state::{AppState, Message, SPEED_RANGE};

/// Width of the panel in points.
pub const PANEL_WIDTH: f32 = 300.0;
/// Points the area plot draws over all its lines (a software rasteriser pays for each
/// triangle; 36 objects at every step would be 40,000 of them).
const PLOT_POINTS: usize = 600;
/// Area fractions closer than this to the line through their neighbours are not drawn (about
/// half a pixel of the plot).
const PLOT_TOLERANCE: f64 = 0.001;

/// Shows the panel at the window's left edge. It paints no background of its own: the world
/// renderer's letterbox colour fills the window around the box, under the panel too, and a
/// software rasteriser (lavapipe) would spend more on egui's textured fill of the whole panel
/// than on the rest of the frame.
pub fn show(ui: &mut egui::Ui, state: &mut AppState) {
    confirm(ui, state);
    let frame = egui::Frame::side_top_panel(ui.style()).fill(Color32::TRANSPARENT);
    egui::Panel::left("isoblob panel").resizable(false).exact_size(PANEL_WIDTH).frame(frame).show(ui, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| {
            ui.heading("isoblob");
            scene(ui, state);
            ui.separator();
            simulation(ui, state);
            ui.separator();
            volume(ui, state);
            ui.separator();
            spawn(ui, state);
            ui.separator();
            overlays(ui, state);
            ui.separator();
            readout(ui, state);
            ui.separator();
            save(ui, state);
            ui.separator();
            ui.label(
                RichText::new(
                    "Mouse: press on a blob and drag to move it, release to drop or throw it; right-click removes it; \
                     drag a material into the box to drop a blob there.\n\
                     Keys: space pause, S step, R reset, V volume mode, 1-9 scenes.",
                )
                .small()
                .weak(),
            );
        });
    });
}

/// Color32 of an sRGB colour in 0..1.
fn color(rgb: [f32; 3]) -> Color32 {
    let [r, g, b] = rgb.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
    Color32::from_rgb(r, g, b)
}

fn scene(ui: &mut egui::Ui, state: &mut AppState) {
    let mut chosen = None;
    egui::ComboBox::from_label("scene").selected_text(state.source().to_string()).width(200.0).show_ui(ui, |ui| {
        for (k, name) in isoblob_sim::embedded::names().enumerate() {
            let text = if k < 9 { format!("{}  {name}", k + 1) } else { format!("    {name}") };
            if ui.selectable_label(state.source() == name, text).clicked() {
                chosen = Some(name);
            }
        }
    });
    if let Some(name) = chosen {
        state.request_load(name);
    }
    let description = &state.world().scene().description;
    if !description.is_empty() {
        ui.label(RichText::new(description.as_str()).italics().weak());
    }
    ui.collapsing("Open file...", |ui| {
        let mut open = false;
        ui.horizontal(|ui| {
            let field = ui.add(egui::TextEdit::singleline(&mut state.open_path).hint_text("path/to/scene.ron").desired_width(190.0));
            open = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            open |= ui.button("Open").clicked();
        });
        if open {
            let path = state.open_path.clone();
            state.request_load(&path);
        }
    });
    match state.message() {
        Some(Message::Error(e)) => {
            ui.colored_label(Color32::from_rgb(220, 50, 50), e.as_str());
        }
        Some(Message::Info(m)) => {
            ui.label(RichText::new(m.as_str()).weak());
        }
        None => {}
    }
}

fn simulation(ui: &mut egui::Ui, state: &mut AppState) {
    ui.horizontal(|ui| {
        let mut paused = state.paused();
        if ui.toggle_value(&mut paused, "Pause").on_hover_text("space").changed() {
            state.set_paused(paused);
        }
        if ui.button("Step").on_hover_text("S: pause and run one step").clicked() {
            state.single_step();
        }
        if ui.button("Reset").on_hover_text("R: start the scene again").clicked() {
            state.request_reset();
        }
    });
    let mut speed = state.speed();
    let slider = egui::Slider::new(&mut speed, SPEED_RANGE).logarithmic(true).fixed_decimals(2).suffix("x").text("speed");
    if ui.add(slider).changed() {
        state.set_speed(speed);
    }
}

fn volume(ui: &mut egui::Ui, state: &mut AppState) {
    ui.label("Volume preservation (V)");
    let mut mode = state.world().volume_mode();
    ui.horizontal(|ui| {
        for m in VolumeMode::ALL {
            ui.radio_value(&mut mode, m, m.name());
        }
    });
    if mode != state.world().volume_mode() {
        state.set_volume_mode(mode);
    }
}

fn spawn(ui: &mut egui::Ui, state: &mut AppState) {
    ui.label("Materials: click to choose, drag into the box to drop a blob");
    let mut chosen = None;
    ui.horizontal_wrapped(|ui| {
        for m in state.palette() {
            let fill = color(palette::object_shade(m.color, 0));
            let text = RichText::new(m.name.as_str()).color(if state.material() == m.name { Color32::WHITE } else { fill });
            let button = Button::selectable(state.material() == m.name, text).sense(Sense::click_and_drag());
            let button = if state.material() == m.name { button.fill(fill) } else { button };
            let r = ui.add(button);
            r.dnd_set_drag_payload(SpawnPayload(m.name.clone()));
            if r.clicked() {
                chosen = Some(m.name.clone());
            }
        }
    });
    if let Some(name) = chosen {
        state.set_material(&name);
    }
    if ui.button("Spawn blob").clicked() {
        state.spawn(None);
    }
}

fn overlays(ui: &mut egui::Ui, state: &mut AppState) {
    ui.label("Overlays");
    let o = &mut state.overlays;
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(&mut o.seeds, "seeds");
        ui.checkbox(&mut o.axes, "axes");
        ui.checkbox(&mut o.bulges, "bulges");
        ui.checkbox(&mut o.graph, "influence graph");
        ui.add_enabled(state.heat_supported, egui::Checkbox::new(&mut o.heat, "heat map"))
            .on_disabled_hover_text("this GPU cannot read a storage buffer in a fragment shader");
    });
}

/// The statistics rows and the area plot's lines as last refreshed: they change every frame,
/// and redrawing them at the frame rate would make the panel's texture (see `ui_layer`) change
/// every frame too, for figures nobody can read at 60 Hz.
#[derive(Default)]
pub struct Readout {
    /// egui time of the last refresh.
    at: Option<f64>,
    rows: Vec<(&'static str, String)>,
    lines: Vec<(u32, Color32, Vec<[f64; 2]>)>,
}

/// Seconds between refreshes of the readout.
pub const READOUT_PERIOD_S: f64 = 0.25;

impl Readout {
    /// Refreshes from the state when `READOUT_PERIOD_S` has passed since the last time (or
    /// never was), or when `force`.
    fn refresh(&mut self, state: &AppState, now: f64, force: bool) {
        if !force && self.at.is_some_and(|t| now - t < READOUT_PERIOD_S && now >= t) {
            return;
        }
        self.at = Some(now);
        self.rows = statistics_rows(state);
        let materials = state.world().frame().materials;
        self.lines = state
            .history()
            .thinned(PLOT_POINTS, PLOT_TOLERANCE)
            .map(|(id, material, points)| {
                let base = materials.get(material as usize).map_or((0.5, 0.5, 0.5), |m| m.color);
                (id, color(palette::object_shade(base, id)), points)
            })
            .collect();
    }
}

fn statistics_rows(state: &AppState) -> Vec<(&'static str, String)> {
    let s = &state.stats;
    let m = &s.last;
    let f = state.world().frame();
    let frame_ms = s.frame_ms.mean();
    vec![
        ("frame", format!("{frame_ms:.1} ms ({:.0} fps)", if frame_ms > 0.0 { 1e3 / frame_ms } else { 0.0 })),
        ("simulation", format!("{:.2} ms/step, {:.1} steps/frame", s.step_ms.mean(), s.steps_per_frame.mean())),
        ("rendering (CPU)", format!("{:.2} ms world, {:.2} ms UI", s.prepare_ms.mean(), s.ui_ms.mean())),
        ("step", format!("{} ({:.1} s), {} substeps", state.scene_steps(), state.time(), m.substeps)),
        ("substeps asked", substeps_asked(state.world().scene(), m)),
        ("primitives", format!("{} + {} bulges", f.bodies, f.primitives.len() - f.bodies)),
        ("objects", f.objects.len().to_string()),
        ("field evals/seed", format!("{:.2} mean, {} max", m.evals_per_seed_mean, m.evals_per_seed_max)),
        ("area error", format!("{:.2}% now, {:.2}% largest", 100.0 * m.area_error_max, 100.0 * s.area_error_seen)),
        ("triangles", s.triangles.to_string()),
    ]
}

/// What each stability bound asked of the last step (the step takes the largest), unless the
/// scene fixes the count; under the implicit solve only the CFL bound is left, and the solve's
/// iterations show instead.
fn substeps_asked(scene: &isoblob_sim::Scene, m: &isoblob_sim::StepMetrics) -> String {
    let b = &m.bounds;
    if scene.substeps.is_some() {
        "fixed by the scene".to_string()
    } else if scene.solver.implicit {
        format!("CFL {}, stiff forces implicit ({} iterations)", b.cfl, m.solve_iterations)
    } else {
        format!("stiffness {}, damping {}, CFL {}", b.stiffness, b.damping, b.cfl)
    }
}

/// The statistics and the area plot, from the readout (refreshed first when it is due; at
/// once while paused, so a single step shows its figures).
fn readout(ui: &mut egui::Ui, state: &mut AppState) {
    let now = ui.input(|i| i.time);
    let mut r = std::mem::take(&mut state.readout);
    r.refresh(state, now, state.paused());
    egui::Grid::new("isoblob stats").num_columns(2).striped(true).show(ui, |ui| {
        for (name, value) in &r.rows {
            ui.label(*name);
            ui.label(value.as_str());
            ui.end_row();
        }
    });
    ui.separator();
    ui.label(format!("Area / rest area, last {SPAN_S:.0} s"));
    Plot::new("isoblob area")
        .height(150.0)
        .allow_zoom(false)
        .allow_drag(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .include_y(0.95)
        .include_y(1.05)
        .show(ui, |plot| {
            plot.hline(HLine::new("rest", 1.0).color(Color32::GRAY).style(LineStyle::dashed_loose()));
            for (id, c, points) in &r.lines {
                // no min/max band: the thinned lines have too few points per column for it,
                // and its fill between columns would paint a dip as a solid wedge
                plot.line(Line::new(format!("object {id}"), points.clone()).color(*c).allow_band(false));
            }
        });
    state.readout = r;
}

fn save(ui: &mut egui::Ui, state: &mut AppState) {
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut state.save_path).hint_text("my-scene.ron").desired_width(170.0));
        if ui.button("Save scene").clicked() {
            let path = state.save_path.clone();
            state.save(&path);
        }
    });
}

/// "Discard unsaved changes?" when a reset, a scene switch or quitting would lose hand-made
/// changes.
fn confirm(ui: &mut egui::Ui, state: &mut AppState) {
    let Some(pending) = state.pending().cloned() else { return };
    let what = match &pending {
        crate::app::state::Pending::Reset => "Reset".to_string(),
        crate::app::state::Pending::Load(s) => format!("Open {s}"),
        crate::app::state::Pending::Quit => "Quit".to_string(),
    };
    egui::Window::new("Unsaved changes").collapsible(false).resizable(false).anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0]).show(ui.ctx(), |ui| {
        ui.label(format!("The scene was changed by hand and not saved. {what} and discard the changes?"));
        ui.horizontal(|ui| {
            if ui.button("Discard").clicked() && state.confirm_discard() {
                state.quit_now();
            }
            if ui.button("Cancel").clicked() {
                state.cancel_discard();
            }
        });
    });
}

//! The desktop app: a winit window with the wgpu world renderer and an egui side panel.
//!
//! The UI logic lives in [`AppState`] (no window: the kittest tests in `tests/panel.rs` drive
//! it through [`show`]); [`input`] maps the mouse and keys to its actions, [`panel`] is the
//! side panel, and the window module only plumbs winit, wgpu and egui together.

mod e2e;
mod gpu;
pub mod history;
pub mod input;
mod materials;
pub mod panel;
mod snapshot;
pub mod state;
pub mod stats;
mod ui_layer;
mod window;

pub use input::WorldArea;
pub use state::{AppState, DEFAULT_SCENE};

/// One frame of UI: the keyboard shortcuts, the side panel, and the world area (mouse). Returns
/// where the window should draw the world.
pub fn show(ui: &mut egui::Ui, state: &mut AppState) -> WorldArea {
    input::shortcuts(ui, state);
    panel::show(ui, state);
    input::world_area(ui, state)
}

/// Opens the window on scene `source` (an embedded name or a `.ron` path) with `overlays` on,
/// and runs until it is closed.
pub fn launch(source: &str, overlays: isoblob_render::Overlays) -> anyhow::Result<()> {
    window::run(source, overlays)
}

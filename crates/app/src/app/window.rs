//! The window: a winit 0.30 `ApplicationHandler` that opens it on the first `resumed`, feeds
//! its events to egui-winit, and draws continuously (vsync paces the frames). Each frame runs
//! the UI, advances the simulation's fixed-rate clock by the real time since the last frame,
//! and draws the world and the UI through [`Gpu`].

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result};
use isoblob_render::View;
use isoblob_sim::WorldOptions;
use winit::application::ApplicationHandler;
use winit::dpi::LogicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

use super::e2e;
use super::gpu::{Gpu, UiPaint};
use super::state::AppState;
use super::stats::RenderTimes;

/// The window's size when it opens, in logical points.
const INITIAL_SIZE: LogicalSize<f64> = LogicalSize::new(1400.0, 900.0);
/// Seconds between the frame-rate lines of the end-to-end log.
const E2E_FPS_EVERY_S: f64 = 2.0;

/// Opens the window on scene `source` with `overlays` on and runs until it is closed.
pub fn run(source: &str, overlays: isoblob_render::Overlays) -> Result<()> {
    let mut state = AppState::new(source, WorldOptions::default())?;
    state.overlays = overlays;
    let event_loop = EventLoop::new().context("cannot open a window (no display? set DISPLAY, or run under Xvfb)")?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App { state, running: None, error: None };
    event_loop.run_app(&mut app).context("the window's event loop failed")?;
    match app.error {
        Some(e) => Err(e),
        None => {
            e2e::log(format_args!("exit"));
            Ok(())
        }
    }
}

/// The app before and after its window exists.
struct App {
    state: AppState,
    running: Option<Running>,
    /// Why the window could not be opened (reported once the event loop has returned).
    error: Option<anyhow::Error>,
}

/// What the last UI run produced.
struct LastUi {
    at: Instant,
    jobs: Vec<egui::ClippedPrimitive>,
    area: Option<super::WorldArea>,
    pixels_per_point: f32,
    /// When egui asked to run again (an animation, a tooltip's delay).
    repaint_at: Instant,
}

/// The open window, its GPU side and egui.
struct Running {
    // Dropped in this order: the surface (in `gpu`) before the window it draws into.
    gpu: Gpu,
    egui: egui_winit::State,
    window: Arc<Window>,
    last_frame: Instant,
    /// The scene the title names.
    title_source: String,
    /// The last UI run's output, drawn again on frames that skip the UI (see [`Running::frame`]).
    last_ui: Option<LastUi>,
    /// An input event arrived since the last UI run.
    ui_dirty: bool,
    /// Frames and time since the last frame-rate line of the end-to-end log.
    e2e_frames: u32,
    e2e_since: Instant,
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_some() {
            return;
        }
        match Running::open(event_loop, &mut self.state) {
            Ok(r) => self.running = Some(r),
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(r) = self.running.as_mut() else { return };
        let response = r.egui.on_window_event(&r.window, &event);
        // egui-winit asks to repaint for every RedrawRequested, which this loop sends itself
        r.ui_dirty |= response.repaint && !matches!(event, WindowEvent::RedrawRequested);
        match event {
            WindowEvent::CloseRequested if self.state.request_quit() => event_loop.exit(),
            WindowEvent::Destroyed => event_loop.exit(),
            WindowEvent::Resized(size) => r.gpu.resize(size.width, size.height),
            WindowEvent::RedrawRequested => r.frame(&mut self.state),
            _ => {}
        }
        if response.repaint {
            r.window.request_redraw();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        if self.state.should_quit() {
            event_loop.exit();
            return;
        }
        if let Some(r) = &self.running {
            r.window.request_redraw();
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        self.running = None;
    }
}

impl Running {
    fn open(event_loop: &ActiveEventLoop, state: &mut AppState) -> Result<Running> {
        let attrs = Window::default_attributes()
            .with_title(format!("isoblob - {}", state.source()))
            .with_inner_size(INITIAL_SIZE)
            .with_min_inner_size(LogicalSize::new(480.0, 360.0));
        let window = Arc::new(event_loop.create_window(attrs).context("cannot create the window")?);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(
            event_loop.owned_display_handle(),
        )));
        let gpu = Gpu::new(&instance, window.clone())?;
        state.heat_supported = gpu.heat_supported();
        let info = gpu.adapter();
        eprintln!("isoblob: drawing with {} ({:?}, {:?}), {}x MSAA", info.name, info.backend, info.device_type, gpu.samples());
        let ctx = egui::Context::default();
        let egui = egui_winit::State::new(
            ctx,
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            window.theme(),
            Some(gpu.max_texture_side()),
        );
        e2e::log(format_args!("window {} {} scale {} scene {}", gpu.size()[0], gpu.size()[1], window.scale_factor(), state.source()));
        let now = Instant::now();
        Ok(Running { gpu, egui, window, last_frame: now, title_source: state.source().to_string(), last_ui: None, ui_dirty: true, e2e_frames: 0, e2e_since: now })
    }

    /// One frame: UI, simulation, drawing.
    fn frame(&mut self, state: &mut AppState) {
        let now = Instant::now();
        let real_s = (now - self.last_frame).as_secs_f64();
        self.last_frame = now;

        // The UI runs when an input event arrived, when egui asked for it, or when the panel's
        // readout is due; otherwise its last output is drawn again (egui's layout and
        // tessellation take 2-4 ms a frame, for a panel that did not change).
        let due = self.last_ui.as_ref().is_none_or(|l| {
            now >= l.repaint_at || (now - l.at).as_secs_f64() >= super::panel::READOUT_PERIOD_S
        });
        let mut textures = egui::TexturesDelta::default();
        let mut ui_ms = None;
        if self.ui_dirty || due {
            let ui_start = Instant::now();
            let input = self.egui.take_egui_input(&self.window);
            let ctx = self.egui.egui_ctx().clone();
            let mut area = None;
            let output = ctx.run_ui(input, |ui| area = Some(super::show(ui, state)));
            self.egui.handle_platform_output(&self.window, output.platform_output);
            let jobs = ctx.tessellate(output.shapes, output.pixels_per_point);
            let delay = output.viewport_output.get(&egui::ViewportId::ROOT).map_or(std::time::Duration::ZERO, |v| v.repaint_delay);
            let repaint_at = now.checked_add(delay).unwrap_or(now + std::time::Duration::from_secs(3600));
            textures = output.textures_delta;
            self.last_ui = Some(LastUi { at: now, jobs, area, pixels_per_point: output.pixels_per_point, repaint_at });
            self.ui_dirty = false;
            ui_ms = Some(ui_start.elapsed().as_secs_f64() * 1e3);
        }
        let last = self.last_ui.as_ref().expect("the UI ran at least once");

        if self.title_source != state.source() {
            self.title_source = state.source().to_string();
            self.window.set_title(&format!("isoblob - {}", self.title_source));
        }
        // Drawn before the simulation advances: the rasteriser (on a software adapter, threads
        // of this process) draws this frame while the next steps run.
        let view = View { size_px: self.gpu.size(), area: last.area.map(|a| a.px), overlays: state.overlays };
        let ui = UiPaint {
            jobs: &last.jobs,
            fresh: ui_ms.is_some(),
            textures: &textures,
            pixels_per_point: last.pixels_per_point,
            panel_width: super::panel::PANEL_WIDTH,
        };
        if let Some(stats) = self.gpu.draw(&self.window, &state.world().frame(), &view, ui) {
            state.record_render(RenderTimes { prepare_ms: stats.cpu_ms, ui_ms: ui_ms.unwrap_or(0.0), triangles: stats.indices / 3 });
        }
        let steps = state.advance(real_s);
        state.record_frame(real_s * 1e3, steps);
        self.log_rate(state);
    }

    /// With the end-to-end log on: the frame rate and the mean times, every few seconds.
    fn log_rate(&mut self, state: &AppState) {
        if !e2e::enabled() {
            return;
        }
        self.e2e_frames += 1;
        let elapsed = self.e2e_since.elapsed().as_secs_f64();
        if elapsed >= E2E_FPS_EVERY_S {
            let s = &state.stats;
            e2e::log(format_args!(
                "fps {:.1} step_ms {:.3} prepare_ms {:.3} ui_ms {:.3} panel_redraws {}",
                self.e2e_frames as f64 / elapsed,
                s.step_ms.mean(),
                s.prepare_ms.mean(),
                s.ui_ms.mean(),
                self.gpu.panel_redraws()
            ));
            self.e2e_frames = 0;
            self.e2e_since = Instant::now();
        }
    }
}

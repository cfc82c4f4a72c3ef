//! isoblob-render: draws a simulation [`Frame`](isoblob_sim::Frame) with wgpu into any
//! `wgpu::TextureView`, so the window, screenshots and tests share one code path.
//!
//! Per object, its boundary loops (the seed polygons, paper section 2.2) are filled and
//! outlined (lyon), coloured by material with a shade per object id ([`palette`]); then the
//! box walls and funnel segments, and the overlays the [`Overlays`] switch on. MSAA 4x.
//!
//! ```no_run
//! use isoblob_render::{Renderer, View};
//!
//! // Once: a renderer for the surface's format. Each frame: prepare, then record the pass.
//! fn draw(device: &wgpu::Device, queue: &wgpu::Queue, frame: &isoblob_sim::Frame, target: &wgpu::TextureView) {
//!     let mut renderer = Renderer::new(device, wgpu::TextureFormat::Bgra8UnormSrgb);
//!     renderer.prepare(device, queue, frame, &View::new([1400, 900]));
//!     let mut encoder = device.create_command_encoder(&Default::default());
//!     renderer.render(&mut encoder, target);
//!     queue.submit([encoder.finish()]);
//! }
//! ```
//! Headless: [`render_to_rgba`] or [`Offscreen`].

mod geometry;
mod gpu;
mod heatmap;
mod mesh;
pub mod offscreen;
mod overlays;
pub mod palette;
pub mod renderer;
pub mod view;

pub use offscreen::{render_to_rgba, Offscreen, RenderError, OFFSCREEN_FORMAT};
pub use renderer::{PrepareStats, Renderer, SAMPLES};
pub use view::{Letterbox, Overlays, PxRect, View};

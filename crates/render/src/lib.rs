//! isoblob-render: draws a simulation [`Frame`](isoblob_sim::Frame) with wgpu into any
//! `wgpu::TextureView`, so the window, screenshots and tests share one code path.
//!
//! Per object, its boundary loops (the seed polygons, paper section 2.2) are filled and
//! outlined (lyon), coloured by material with a shade per object id ([`palette`]); then the
//! box walls and funnel segments, and the overlays the [`Overlays`] switch on. MSAA 4x.
//!
//! ```ignore
//! let mut renderer = Renderer::new(&device, surface_format);
//! renderer.prepare(&device, &queue, &world.frame(), &View::new([width, height]));
//! renderer.render(&mut encoder, &surface_view);
//! ```
//! Headless: [`render_to_rgba`] or [`Offscreen`].

pub mod geometry;
pub mod gpu;
pub mod heatmap;
pub mod mesh;
pub mod offscreen;
mod overlays;
pub mod palette;
pub mod renderer;
pub mod view;

pub use offscreen::{render_to_rgba, Offscreen, RenderError, OFFSCREEN_FORMAT};
pub use renderer::{PrepareStats, Renderer, SAMPLES};
pub use view::{Letterbox, Overlays, PxRect, View};

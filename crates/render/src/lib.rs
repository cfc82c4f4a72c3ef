//! isoblob-render: draws a simulation `Frame`. This crate grows into the wgpu renderer; it
//! starts with the colour scheme the renderer and the UI share.

pub mod palette;

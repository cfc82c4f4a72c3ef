//! The `isoblob` package's library: the desktop app, kept out of the binary so that its panel
//! can be tested headless (`tests/panel.rs`). The binary (`main.rs`) holds the subcommands.

pub mod app;

//! Lines for the windowed end-to-end script (`scripts/e2e-window.sh`): with
//! `ISOBLOB_E2E_LOG=1` the app prints what it did (scene loaded, letterbox, grab, release,
//! primitive positions) as `e2e ...` lines on stdout, flushed at once.

use std::io::Write;
use std::sync::OnceLock;

/// Whether `ISOBLOB_E2E_LOG=1` is set (read once).
pub fn enabled() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| std::env::var("ISOBLOB_E2E_LOG").is_ok_and(|v| v == "1"))
}

/// Prints `e2e <args>` when enabled.
pub fn log(args: std::fmt::Arguments) {
    if enabled() {
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "e2e {args}");
        let _ = out.flush();
    }
}

//! The log: `tracing` events to stderr with timestamps and levels, filtered by `RUST_LOG`
//! (tracing-subscriber's env-filter syntax, e.g. `RUST_LOG=debug` or
//! `RUST_LOG=info,tower_http=debug`); `info` when it is unset. What a command prints as its result (the
//! summary line of `run`, the report of `analyze`, `error: ...` on failure) is its output, not log.

use std::io::IsTerminal;
use tracing_subscriber::EnvFilter;

/// Installs the subscriber once, at start-up. A `RUST_LOG` that does not parse falls back to
/// `info` with a warning naming it, rather than silencing the log.
pub fn init() {
    let (filter, bad) = match std::env::var("RUST_LOG") {
        Ok(v) if !v.trim().is_empty() => match EnvFilter::try_new(&v) {
            Ok(f) => (f, None),
            Err(e) => (EnvFilter::new("info"), Some(format!("{v:?}: {e}"))),
        },
        _ => (EnvFilter::new("info"), None),
    };
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .init();
    if let Some(b) = bad {
        tracing::warn!("RUST_LOG={b}; logging at level info");
    }
}

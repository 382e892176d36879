//! Removing finished runs: one on request (`DELETE` of a finished run), and the oldest ones
//! when the finished runs' files exceed `--max-data-bytes`. A queued or running run is never
//! removed: its files are still being written.

use crate::registry::App;
use crate::run::Run;
use crate::sync::lock;
use std::path::Path;
use std::sync::{Arc, Mutex};

/// One removal pass at a time (the workers end runs concurrently).
static PASS: Mutex<()> = Mutex::new(());

/// Why a run could not be removed.
#[derive(Debug)]
pub enum RemoveError {
    /// The run is queued or running.
    Active,
    /// The run left the list but its directory could not be removed (entirely).
    Io(String),
}

impl std::fmt::Display for RemoveError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RemoveError::Active => f.write_str("the run is still queued or running"),
            RemoveError::Io(m) => f.write_str(m),
        }
    }
}

/// Removes a finished run from the list, then its directory.
pub fn remove_finished(app: &App, run: &Arc<Run>) -> Result<(), RemoveError> {
    if !run.state().is_terminal() {
        return Err(RemoveError::Active);
    }
    app.forget(&run.id);
    match std::fs::remove_dir_all(&run.dir) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(RemoveError::Io(format!(
            "run {} is removed from the list but its directory {} is not: {e}",
            run.id,
            run.dir.display()
        ))),
    }
}

/// Bytes of the files under `dir` (recursively; what cannot be read counts 0).
pub fn dir_bytes(dir: &Path) -> u64 {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .filter_map(|e| e.ok())
        .map(|e| match e.file_type() {
            Ok(t) if t.is_dir() => dir_bytes(&e.path()),
            Ok(_) => e.metadata().map(|m| m.len()).unwrap_or(0),
            Err(_) => 0,
        })
        .sum()
}

/// Enforces `--max-data-bytes`: while the finished runs' files add up to more than the limit,
/// removes the run that finished first (ties by id, i.e. by creation). Returns the ids removed.
pub fn enforce_limit(app: &App) -> Vec<String> {
    let Some(max) = app.settings.max_data_bytes else {
        return Vec::new();
    };
    let _pass = lock(&PASS);
    let mut finished: Vec<(f64, Arc<Run>, u64)> = app
        .list()
        .into_iter()
        .filter(|r| r.state().is_terminal())
        .map(|r| {
            let s = r.snapshot();
            let at = s.finished_at.unwrap_or(s.created_at);
            let bytes = dir_bytes(&r.dir);
            (at, r, bytes)
        })
        .collect();
    finished.sort_by(|a, b| a.0.total_cmp(&b.0).then_with(|| a.1.id.cmp(&b.1.id)));
    let mut total: u64 = finished.iter().map(|f| f.2).sum();
    let mut removed = Vec::new();
    for (_, run, bytes) in finished {
        if total <= max {
            break;
        }
        match remove_finished(app, &run) {
            Ok(()) => tracing::info!(
                run = %run.id,
                "removed ({bytes} bytes): finished runs took {total} bytes, over --max-data-bytes {max}"
            ),
            Err(e) => tracing::error!(run = %run.id, "removing it for --max-data-bytes: {e}"),
        }
        total -= bytes;
        removed.push(run.id.clone());
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dir_bytes_counts_nested_files() {
        let dir = std::env::temp_dir().join(format!("shellfrag-bytes-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(dir.join("a"), [0u8; 100]).unwrap();
        std::fs::write(dir.join("sub").join("b"), [0u8; 23]).unwrap();
        assert_eq!(dir_bytes(&dir), 123);
        assert_eq!(dir_bytes(&dir.join("missing")), 0);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! The data directory's own housekeeping: the lock that keeps a second server off it, and
//! the removal of what a crash left half-written.

use std::fs::File;
use std::path::Path;

/// Name of the lock file in the data directory.
pub const LOCK_FILE: &str = "lock";

/// Takes the data directory's lock (an advisory lock on `<data-dir>/lock`, held as long as
/// the returned file is open, released by the kernel even after `kill -9`). A second server
/// on the same directory is refused before it reads or rewrites any run.
pub fn lock(dir: &Path) -> std::io::Result<File> {
    let path = dir.join(LOCK_FILE);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)?;
    match file.try_lock() {
        Ok(()) => {
            let _ = file.set_len(0);
            let _ = std::io::Write::write_all(
                &mut &file,
                format!("{}\n", std::process::id()).as_bytes(),
            );
            Ok(file)
        }
        Err(std::fs::TryLockError::WouldBlock) => {
            let holder = std::fs::read_to_string(&path).unwrap_or_default();
            Err(std::io::Error::other(format!(
                "another shellfrag server (pid {}) uses this data directory",
                holder.trim()
            )))
        }
        Err(std::fs::TryLockError::Error(e)) => Err(e),
    }
}

/// Whether a file of a run directory is left over from an interrupted write: a temporary
/// file of an atomic write (`.NAME.tmpPID`) or an unfinished recording.
fn is_leftover(name: &str) -> bool {
    (name.starts_with('.') && name.contains(".tmp")) || name == "recording.rrd.partial"
}

/// Removes the leftovers of interrupted writes from a run directory (at start-up, when no
/// run is writing); returns their names.
pub fn remove_leftovers(run_dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(run_dir) else {
        return Vec::new();
    };
    entries
        .filter_map(|e| e.ok())
        .filter(|e| is_leftover(&e.file_name().to_string_lossy()))
        .filter(|e| std::fs::remove_file(e.path()).is_ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_and_leftovers_are_removed() {
        let dir = std::env::temp_dir().join(format!("shellfrag-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let held = lock(&dir).unwrap();
        let e = lock(&dir).unwrap_err();
        assert!(e.to_string().contains("another shellfrag server"), "{e}");
        drop(held);
        let again = lock(&dir).unwrap();
        for name in [".state.json.tmp123", "recording.rrd.partial", "state.json"] {
            std::fs::write(dir.join(name), b"x").unwrap();
        }
        assert_eq!(remove_leftovers(&dir).len(), 2);
        assert!(dir.join("state.json").is_file());
        drop(again);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

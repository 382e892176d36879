//! What a start finds damaged in a run directory (a file cut short by a crash or a full
//! disk, garbled by hand): repaired where the run's state can be rebuilt, otherwise set
//! aside as `NAME.damaged` beside it (a run whose config is unreadable: its whole directory,
//! to `<data-dir>/damaged/<id>`), one log line each, so that no damaged file is ever served
//! as a complete one.

use std::path::{Path, PathBuf};

/// Where run directories that cannot be loaded are moved, under the data directory.
pub const DAMAGED_DIR: &str = "damaged";

/// Renames `dir/name` to `dir/name.damaged` (replacing an older one); logs it with `why`.
pub fn set_aside(dir: &Path, id: &str, name: &str, why: &str) {
    let to = dir.join(format!("{name}.damaged"));
    match std::fs::rename(dir.join(name), &to) {
        Ok(()) => tracing::warn!(run = %id, "{name} set aside as {name}.damaged: {why}"),
        Err(e) => {
            tracing::warn!(run = %id, "{name} is damaged ({why}) and could not be set aside: {e}")
        }
    }
}

/// Moves the directory of a run that cannot be loaded to `<data-dir>/damaged/<id>`.
pub fn set_aside_run(data_dir: &Path, run_dir: &Path, id: &str, why: &str) {
    let target: PathBuf = data_dir.join(DAMAGED_DIR).join(id);
    let moved = std::fs::create_dir_all(data_dir.join(DAMAGED_DIR))
        .and_then(|()| std::fs::rename(run_dir, &target));
    match moved {
        Ok(()) => tracing::warn!(run = %id, "not loaded, moved to {}: {why}", target.display()),
        Err(e) => tracing::warn!(run = %id, "not loaded ({why}); could not move it aside: {e}"),
    }
}

/// Whether a JSON result file is damaged: present but not JSON. A damaged one is set aside.
pub fn json_damaged(dir: &Path, id: &str, name: &str) -> bool {
    let Ok(bytes) = std::fs::read(dir.join(name)) else {
        return false;
    };
    match serde_json::from_slice::<serde_json::Value>(&bytes) {
        Ok(_) => false,
        Err(e) => {
            set_aside(dir, id, name, &format!("not JSON ({e})"));
            true
        }
    }
}

/// Checks the replay frames: an index that does not parse, or names bytes past the end of
/// frames.bin (or frames.bin missing), sets both files aside. Returns whether it did.
pub fn frames_damaged(dir: &Path, id: &str) -> bool {
    let Ok(index) = std::fs::read(dir.join("frames.json")) else {
        return false;
    };
    let data_len = std::fs::metadata(dir.join("frames.bin")).map(|m| m.len());
    let why = match (
        serde_json::from_slice::<serde_json::Value>(&index),
        data_len,
    ) {
        (Err(e), _) => format!("frames.json is not JSON ({e})"),
        (Ok(_), Err(e)) => format!("frames.bin: {e}"),
        (Ok(v), Ok(len)) => match frames_end(&v) {
            None => "frames.json has no list of {offset, bytes} entries".into(),
            Some(end) if end > len => {
                format!("frames.json names {end} bytes, frames.bin has {len}")
            }
            Some(_) => return false,
        },
    };
    for name in ["frames.json", "frames.bin"] {
        if dir.join(name).exists() {
            set_aside(dir, id, name, &why);
        }
    }
    true
}

/// The end of the last byte the index names, if it is a list of `{offset, bytes}`.
fn frames_end(index: &serde_json::Value) -> Option<u64> {
    index["frames"].as_array()?.iter().try_fold(0u64, |end, f| {
        let o = f["offset"].as_u64()?;
        let b = f["bytes"].as_u64()?;
        Some(end.max(o.checked_add(b)?))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_past_the_end_of_their_data_are_set_aside() {
        let dir = std::env::temp_dir().join(format!("shellfrag-recovery-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let index = r#"{"frames": [{"offset": 0, "bytes": 6}, {"offset": 6, "bytes": 6}]}"#;
        std::fs::write(dir.join("frames.json"), index).unwrap();
        std::fs::write(dir.join("frames.bin"), [0u8; 12]).unwrap();
        assert!(!frames_damaged(&dir, "x"));
        std::fs::write(dir.join("frames.bin"), [0u8; 11]).unwrap();
        assert!(frames_damaged(&dir, "x"));
        assert!(!dir.join("frames.json").exists());
        assert!(dir.join("frames.json.damaged").is_file());
        assert!(dir.join("frames.bin.damaged").is_file());
        std::fs::write(dir.join("summary.json"), "{\"a\": ").unwrap();
        assert!(json_damaged(&dir, "x", "summary.json"));
        assert!(
            !json_damaged(&dir, "x", "summary.json"),
            "set aside: no longer there"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

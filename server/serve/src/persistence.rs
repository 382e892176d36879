//! The runs on disk, `<data-dir>/runs/<id>/`: a new run's directory (config.json, then
//! state.json), and at start-up the runs of the servers before this one. A run that was not
//! terminal when its server stopped (even by `kill -9`) is marked failed ("server stopped").
//! The data directory's lock ([`crate::data_dir`]) is held as long as the store lives.
//! Damaged files are repaired or set aside first ([`crate::recovery`]).

use crate::data_dir;
use crate::recovery::{frames_damaged, json_damaged, set_aside, set_aside_run};
use crate::run::{now_s, valid_id, Run};
use crate::status::{RunState, Status};
use shellfrag_files::output::write_atomic;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub struct RunStore {
    runs_dir: PathBuf,
    /// The data directory's lock, held while the server runs.
    _lock: std::fs::File,
}

impl RunStore {
    /// Opens the data directory and loads the persisted runs (by id). Refuses a directory
    /// another server holds, and removes what interrupted writes left.
    pub fn open(data_dir: &Path) -> std::io::Result<(RunStore, BTreeMap<String, Arc<Run>>)> {
        let runs_dir = data_dir.join("runs");
        std::fs::create_dir_all(&runs_dir)?;
        let lock = data_dir::lock(data_dir)?;
        let mut runs = BTreeMap::new();
        for entry in std::fs::read_dir(&runs_dir)? {
            let entry = entry?;
            let name = entry.file_name().to_string_lossy().to_string();
            if !valid_id(&name) || !entry.path().is_dir() {
                continue;
            }
            for file in data_dir::remove_leftovers(&entry.path()) {
                tracing::info!(run = %name, "removed half-written {file}");
            }
            match load_run(&entry.path(), &name) {
                Ok(r) => {
                    runs.insert(name, Arc::new(r));
                }
                Err(e) => set_aside_run(data_dir, &entry.path(), &name, &e),
            }
        }
        if !runs.is_empty() {
            tracing::info!("{} persisted run(s) loaded", runs.len());
        }
        let store = RunStore {
            runs_dir,
            _lock: lock,
        };
        Ok((store, runs))
    }

    /// The directory of run `id`.
    pub fn run_dir(&self, id: &str) -> PathBuf {
        self.runs_dir.join(id)
    }

    /// Writes a new run's directory: config.json, then state.json. On failure nothing of it
    /// is left.
    pub fn create(&self, run: &Run) -> std::io::Result<()> {
        let write = || -> std::io::Result<()> {
            std::fs::create_dir_all(&run.dir)?;
            let c = serde_json::to_vec_pretty(&run.config).map_err(std::io::Error::other)?;
            write_atomic(&run.dir.join("config.json"), &c)?;
            run.write_status(&run.snapshot())
        };
        write().inspect_err(|_| Self::discard(run))
    }

    /// Removes the directory of a run that never joined the queue.
    pub fn discard(run: &Run) {
        let _ = std::fs::remove_dir_all(&run.dir);
    }
}

/// Loads a persisted run; one that was not terminal is marked failed ("server stopped"), and
/// so is one whose state.json or results are damaged. An unreadable config.json is an error
/// (the run is set aside whole).
fn load_run(dir: &Path, id: &str) -> Result<Run, String> {
    let config: serde_json::Value = std::fs::read(dir.join("config.json"))
        .map_err(|e| format!("config.json: {e}"))
        .and_then(|b| serde_json::from_slice(&b).map_err(|e| format!("config.json: {e}")))?;
    let mut saved_damaged = false;
    let saved: Option<Status> = match std::fs::read(dir.join("state.json")) {
        Ok(b) => match serde_json::from_slice(&b) {
            Ok(s) => Some(s),
            Err(e) => {
                set_aside(dir, id, "state.json", &format!("not a run state ({e})"));
                saved_damaged = true;
                None
            }
        },
        Err(_) => None,
    };
    let mut status: Status = match saved {
        Some(s) => s,
        None => Status {
            id: id.to_string(),
            state: RunState::Failed,
            progress: 0.0,
            created_at: 0.0,
            started_at: None,
            finished_at: None,
            error: None,
            nodes: config.get("nodes").and_then(|n| n.as_u64()).unwrap_or(0) as usize,
            record: false,
            result: None,
            has_recording: false,
        },
    };
    status.id = id.to_string();
    // A replay whose frames are damaged is set aside; the run keeps its results.
    frames_damaged(dir, id);
    let mut damaged: Vec<&str> = ["summary.json", "fragments.json"]
        .into_iter()
        .filter(|name| json_damaged(dir, id, name))
        .collect();
    if saved_damaged {
        damaged.push("state.json");
    }
    let rewrite = !status.state.is_terminal() || !damaged.is_empty();
    if !damaged.is_empty() {
        status.state = RunState::Failed;
        status.error = Some(format!(
            "damaged on disk, set aside at start: {}",
            damaged.join(", ")
        ));
        status.finished_at.get_or_insert_with(now_s);
    } else if rewrite {
        status.state = RunState::Failed;
        status.error = Some(if dir.join("summary.json").is_file() {
            "server stopped before the run's end state was saved (its results are on disk)".into()
        } else {
            "server stopped".into()
        });
        status.finished_at.get_or_insert_with(now_s);
    }
    status.has_recording = dir.join("recording.rrd").is_file();
    let run = Run::persisted(id.to_string(), dir.to_path_buf(), config, status);
    if rewrite {
        run.write_state();
    }
    Ok(run)
}

//! The run registry: every run of this server and of the ones before it, the FIFO queue of
//! runs waiting for a worker ([`crate::worker`]), and persistence.
//!
//! At most `max_concurrent` simulations run at once; further runs wait in the queue; when
//! `max_concurrent + queue_len` runs are active, new ones are refused (503). Every state
//! transition is written to
//! `<data-dir>/runs/<id>/state.json` atomically, so that after a crash (even `kill -9`) the
//! next start finds every run, and marks the ones that were queued or running as failed with
//! the reason "server stopped". A lock file keeps a second server off the data directory.

use crate::data_dir;
use crate::live::Live;
use crate::settings::Settings;
use crate::status::{end_message, RunState, Status};
use crate::sync::lock;
use shellfrag_files::output::write_atomic;
use sim_core::RunConfig;
use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{SystemTime, UNIX_EPOCH};

/// Results of a finished run kept in memory until they are on disk.
pub struct Artifacts {
    pub summary: Vec<u8>,
    pub fragments: Vec<u8>,
    /// series.csv text.
    pub series: Vec<u8>,
    /// figure3.svg text.
    pub figure3: Vec<u8>,
}

pub struct Run {
    pub id: String,
    pub dir: PathBuf,
    /// The run config as JSON (config.json).
    pub config: serde_json::Value,
    pub status: Mutex<Status>,
    pub cancel: Arc<AtomicBool>,
    progress: AtomicU64,
    /// The live stream state while the run is active (and until its files are written).
    pub(crate) live: Mutex<Option<Arc<Live>>>,
    pub(crate) artifacts: Mutex<Option<Arc<Artifacts>>>,
    /// Why a cancel was asked for ("cancelled by request" or "server shutting down").
    cancel_reason: Mutex<Option<String>>,
    /// The config to run (`None` for a run loaded from disk).
    pub(crate) parsed: Option<RunConfig>,
}

impl Run {
    pub fn progress(&self) -> f64 {
        f64::from_bits(self.progress.load(Ordering::Relaxed))
    }
    pub(crate) fn set_progress(&self, p: f64) {
        self.progress.store(p.to_bits(), Ordering::Relaxed);
    }
    pub fn live(&self) -> Option<Arc<Live>> {
        lock(&self.live).clone()
    }
    pub fn artifacts(&self) -> Option<Arc<Artifacts>> {
        lock(&self.artifacts).clone()
    }
    pub fn snapshot(&self) -> Status {
        let mut s = lock(&self.status).clone();
        if s.state == RunState::Running {
            s.progress = self.progress();
        }
        s
    }
    pub fn state(&self) -> RunState {
        lock(&self.status).state
    }
    /// Why the run was cancelled: the reason given with the cancel.
    pub(crate) fn cancel_reason(&self) -> String {
        lock(&self.cancel_reason)
            .clone()
            .unwrap_or_else(|| "cancelled by request".into())
    }
    /// Writes the current state to state.json (a failure is logged).
    pub(crate) fn write_state(&self) {
        if let Err(e) = self.write_status(&self.snapshot()) {
            tracing::error!(run = %self.id, "writing state.json: {e}");
        }
    }
    /// Writes `status` to state.json atomically.
    pub(crate) fn write_status(&self, status: &Status) -> std::io::Result<()> {
        let b = serde_json::to_vec_pretty(status).map_err(std::io::Error::other)?;
        write_atomic(&self.dir.join("state.json"), &b)
    }
}

pub fn now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// Run ids: 13-digit Unix milliseconds, a dash and 6 hex digits; they sort by creation time.
fn new_id() -> String {
    use std::hash::{BuildHasher, Hasher};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let ms = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_millis())
        .unwrap_or(0);
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
    h.write_u128(ms);
    h.write_u32(std::process::id());
    format!("{ms:013}-{:06x}", h.finish() & 0xff_ffff)
}

/// Ids a client may name: what [`new_id`] produces (checked before touching the disk).
pub fn valid_id(id: &str) -> bool {
    !id.is_empty()
        && id.len() <= 64
        && id
            .bytes()
            .all(|c| c.is_ascii_alphanumeric() || c == b'-' || c == b'_')
}

/// Why a new run was refused.
pub enum SubmitError {
    QueueFull,
    ShuttingDown,
    Io(String),
}

pub struct App {
    pub settings: Settings,
    /// The data directory's lock, held while the server runs.
    _lock: std::fs::File,
    runs: Mutex<BTreeMap<String, Arc<Run>>>,
    queue: Mutex<Queue>,
    queue_cv: Condvar,
    shutdown: AtomicBool,
    shutdown_tx: tokio::sync::watch::Sender<bool>,
    ws_sessions: AtomicUsize,
    ws_done: tokio::sync::Notify,
}

#[derive(Default)]
struct Queue {
    waiting: VecDeque<Arc<Run>>,
    /// Queued + running runs.
    active: usize,
    running: usize,
}

impl App {
    /// Opens the data directory and loads the persisted runs.
    /// Refuses a directory another server holds, and removes what interrupted writes left.
    pub fn open(settings: Settings) -> std::io::Result<Arc<App>> {
        let runs_dir = settings.data_dir.join("runs");
        std::fs::create_dir_all(&runs_dir)?;
        let dir_lock = data_dir::lock(&settings.data_dir)?;
        let mut runs = BTreeMap::new();
        for entry in std::fs::read_dir(&runs_dir)? {
            let entry = entry?;
            let name = entry.file_name().to_string_lossy().to_string();
            if !valid_id(&name) || !entry.path().is_dir() {
                continue;
            }
            let removed = data_dir::remove_leftovers(&entry.path());
            if removed > 0 {
                tracing::info!(run = %name, "removed {removed} half-written file(s)");
            }
            match load_run(&entry.path(), &name) {
                Ok(r) => {
                    runs.insert(name, Arc::new(r));
                }
                Err(e) => tracing::warn!("skipping {}: {e}", entry.path().display()),
            }
        }
        if !runs.is_empty() {
            tracing::info!("{} persisted run(s) loaded", runs.len());
        }
        Ok(Arc::new(App {
            settings,
            _lock: dir_lock,
            runs: Mutex::new(runs),
            queue: Mutex::new(Queue::default()),
            queue_cv: Condvar::new(),
            shutdown: AtomicBool::new(false),
            shutdown_tx: tokio::sync::watch::channel(false).0,
            ws_sessions: AtomicUsize::new(0),
            ws_done: tokio::sync::Notify::new(),
        }))
    }

    pub fn get(&self, id: &str) -> Option<Arc<Run>> {
        lock(&self.runs).get(id).cloned()
    }

    /// Drops a run from the list (its files are the caller's: [`crate::retention`]).
    pub(crate) fn forget(&self, id: &str) {
        lock(&self.runs).remove(id);
    }

    /// All runs, newest first.
    pub fn list(&self) -> Vec<Arc<Run>> {
        lock(&self.runs).values().rev().cloned().collect()
    }

    pub fn is_shutting_down(&self) -> bool {
        self.shutdown.load(Ordering::Acquire)
    }

    pub fn shutdown_signal(&self) -> tokio::sync::watch::Receiver<bool> {
        self.shutdown_tx.subscribe()
    }

    /// (running, queued).
    pub fn load(&self) -> (usize, usize) {
        let q = lock(&self.queue);
        (q.running, q.waiting.len())
    }

    /// Position in the queue (0 = next), if the run is waiting.
    pub fn queue_position(&self, id: &str) -> Option<usize> {
        lock(&self.queue).waiting.iter().position(|r| r.id == id)
    }

    /// Creates a run (files first, then the queue entry).
    pub fn submit(&self, cfg: RunConfig) -> Result<Arc<Run>, SubmitError> {
        if self.is_shutting_down() {
            return Err(SubmitError::ShuttingDown);
        }
        {
            let q = lock(&self.queue);
            if q.active >= self.settings.max_concurrent + self.settings.queue_len {
                return Err(SubmitError::QueueFull);
            }
        }
        let id = new_id();
        let dir = self.settings.data_dir.join("runs").join(&id);
        let config = serde_json::to_value(&cfg).map_err(|e| SubmitError::Io(e.to_string()))?;
        let run = Arc::new(Run {
            id: id.clone(),
            dir: dir.clone(),
            status: Mutex::new(Status {
                id: id.clone(),
                state: RunState::Queued,
                progress: 0.0,
                created_at: now_s(),
                started_at: None,
                finished_at: None,
                error: None,
                nodes: cfg.nodes,
                record: cfg.record,
                result: None,
                has_recording: false,
            }),
            config,
            cancel: Arc::new(AtomicBool::new(false)),
            progress: AtomicU64::new(0f64.to_bits()),
            live: Mutex::new(Some(Arc::new(Live::default()))),
            artifacts: Mutex::new(None),
            cancel_reason: Mutex::new(None),
            parsed: Some(cfg),
        });
        let write = || -> std::io::Result<()> {
            std::fs::create_dir_all(&dir)?;
            let c = serde_json::to_vec_pretty(&run.config).map_err(std::io::Error::other)?;
            write_atomic(&dir.join("config.json"), &c)?;
            run.write_state();
            Ok(())
        };
        if let Err(e) = write() {
            let _ = std::fs::remove_dir_all(&dir);
            return Err(SubmitError::Io(format!(
                "cannot write the run directory: {e}"
            )));
        }
        let mut q = lock(&self.queue);
        if self.is_shutting_down()
            || q.active >= self.settings.max_concurrent + self.settings.queue_len
        {
            drop(q);
            let _ = std::fs::remove_dir_all(&dir);
            return Err(if self.is_shutting_down() {
                SubmitError::ShuttingDown
            } else {
                SubmitError::QueueFull
            });
        }
        lock(&self.runs).insert(id, run.clone());
        q.active += 1;
        q.waiting.push_back(run.clone());
        drop(q);
        self.queue_cv.notify_one();
        Ok(run)
    }

    /// Cancels a run. Returns the state it was in (a terminal state means nothing was done).
    pub fn cancel(&self, run: &Arc<Run>, reason: &str) -> RunState {
        let mut q = lock(&self.queue);
        let state = run.state();
        match state {
            RunState::Queued => {
                if let Some(pos) = q.waiting.iter().position(|r| r.id == run.id) {
                    q.waiting.remove(pos);
                    q.active -= 1;
                    drop(q);
                    run.cancel.store(true, Ordering::Release);
                    self.finish_without_result(run, RunState::Cancelled, reason.to_string());
                } else {
                    // Just taken by a worker: it sees the flag before starting.
                    *lock(&run.cancel_reason) = Some(reason.to_string());
                    run.cancel.store(true, Ordering::Release);
                }
            }
            RunState::Running => {
                lock(&run.cancel_reason).get_or_insert_with(|| reason.to_string());
                run.cancel.store(true, Ordering::Release);
            }
            _ => {}
        }
        state
    }

    /// Stops accepting runs, cancels every queued and running one and wakes the workers.
    pub fn begin_shutdown(&self) {
        self.shutdown.store(true, Ordering::Release);
        self.shutdown_tx.send_replace(true);
        let runs = self.list();
        for r in runs.iter().rev() {
            if !r.state().is_terminal() {
                self.cancel(r, "server shutting down");
            }
        }
        self.queue_cv.notify_all();
    }

    /// Rewrites the state file of every run (after the workers stopped).
    pub fn flush_state_files(&self) {
        for r in self.list() {
            if !r.state().is_terminal() {
                lock(&r.status).state = RunState::Cancelled;
                lock(&r.status).error = Some("server shutting down".into());
                r.write_state();
            }
        }
    }

    pub fn ws_session_started(&self) {
        self.ws_sessions.fetch_add(1, Ordering::AcqRel);
    }

    pub fn ws_session_ended(&self) {
        if self.ws_sessions.fetch_sub(1, Ordering::AcqRel) == 1 {
            self.ws_done.notify_waiters();
        }
    }

    pub fn ws_session_count(&self) -> usize {
        self.ws_sessions.load(Ordering::Acquire)
    }

    /// Resolves when no WebSocket session is left.
    pub async fn ws_sessions_done(&self) {
        loop {
            let n = self.ws_done.notified();
            if self.ws_sessions.load(Ordering::Acquire) == 0 {
                return;
            }
            n.await;
        }
    }

    /// The next queued run, marked running in the queue's count; waits for one, `None` once
    /// the server shuts down.
    pub(crate) fn next_run(&self) -> Option<Arc<Run>> {
        let mut q = lock(&self.queue);
        loop {
            if let Some(r) = q.waiting.pop_front() {
                q.running += 1;
                return Some(r);
            }
            if self.is_shutting_down() {
                return None;
            }
            q = self.queue_cv.wait(q).unwrap_or_else(|e| e.into_inner());
        }
    }

    /// A run taken by [`App::next_run`] has ended.
    pub(crate) fn run_done(&self) {
        let mut q = lock(&self.queue);
        q.running -= 1;
        q.active -= 1;
    }

    /// Ends a run that has no results (cancelled in the queue, failed in setup, panicked).
    pub(crate) fn finish_without_result(&self, run: &Run, state: RunState, error: String) {
        {
            let mut s = lock(&run.status);
            if s.state.is_terminal() {
                return;
            }
            s.state = state;
            s.error = Some(error.clone());
            s.finished_at = Some(now_s());
        }
        run.write_state();
        if let Some(live) = run.live() {
            live.set_end(end_message(state, &error, None));
        }
        *lock(&run.live) = None;
        tracing::info!(run = %run.id, "{} ({error})", state.as_str());
    }
}

/// Loads a persisted run; one that was not terminal is marked failed ("server stopped").
fn load_run(dir: &Path, id: &str) -> Result<Run, String> {
    let config: serde_json::Value = std::fs::read(dir.join("config.json"))
        .map_err(|e| format!("config.json: {e}"))
        .and_then(|b| serde_json::from_slice(&b).map_err(|e| format!("config.json: {e}")))?;
    let mut status: Status = match std::fs::read(dir.join("state.json")) {
        Ok(b) => serde_json::from_slice(&b).map_err(|e| format!("state.json: {e}"))?,
        Err(_) => Status {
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
    let rewrite = !status.state.is_terminal();
    if rewrite {
        status.state = RunState::Failed;
        status.error = Some(if dir.join("summary.json").is_file() {
            "server stopped before the run's end state was saved (its results are on disk)".into()
        } else {
            "server stopped".into()
        });
        status.finished_at.get_or_insert_with(now_s);
    }
    status.has_recording = dir.join("recording.rrd").is_file();
    let run = Run {
        id: id.to_string(),
        dir: dir.to_path_buf(),
        config,
        progress: AtomicU64::new(status.progress.to_bits()),
        status: Mutex::new(status),
        cancel: Arc::new(AtomicBool::new(false)),
        live: Mutex::new(None),
        artifacts: Mutex::new(None),
        cancel_reason: Mutex::new(None),
        parsed: None,
    };
    if rewrite {
        run.write_state();
    }
    Ok(run)
}

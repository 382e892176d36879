//! One run of the server: its id and directory, its config, its state (saved to state.json at
//! every transition), its live stream state while it is active and its result files until
//! they are on disk.

use crate::live::Live;
use crate::status::{RunState, Status};
use crate::sync::lock;
use shellfrag_files::output::{write_atomic, RunFiles};
use sim_core::RunConfig;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{SystemTime, UNIX_EPOCH};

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
    /// The result files, in memory until they are on disk.
    pub(crate) artifacts: Mutex<Option<Arc<RunFiles>>>,
    /// Why a cancel was asked for ("cancelled by request" or "server shutting down").
    pub(crate) cancel_reason: Mutex<Option<String>>,
    /// The config to run (`None` for a run loaded from disk).
    pub(crate) parsed: Option<RunConfig>,
    /// Whether the run stores frames for its replay (a sweep's runs do not, unless asked: a
    /// sweep of hundreds of runs stays small on disk).
    pub(crate) replay_frames: bool,
}

impl Run {
    /// A new run of `cfg`, queued, with its live stream state.
    pub fn queued(id: String, dir: PathBuf, cfg: RunConfig) -> serde_json::Result<Run> {
        let status = Status {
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
        };
        let mut run = Run::persisted(id, dir, serde_json::to_value(&cfg)?, status);
        run.live = Mutex::new(Some(Arc::new(Live::default())));
        run.parsed = Some(cfg);
        Ok(run)
    }

    /// A run of an earlier server, as its config.json and state.json describe it.
    pub fn persisted(id: String, dir: PathBuf, config: serde_json::Value, status: Status) -> Run {
        Run {
            id,
            dir,
            config,
            progress: AtomicU64::new(status.progress.to_bits()),
            status: Mutex::new(status),
            cancel: Arc::new(AtomicBool::new(false)),
            live: Mutex::new(None),
            artifacts: Mutex::new(None),
            cancel_reason: Mutex::new(None),
            parsed: None,
            replay_frames: true,
        }
    }

    pub fn progress(&self) -> f64 {
        f64::from_bits(self.progress.load(Ordering::Relaxed))
    }
    pub(crate) fn set_progress(&self, p: f64) {
        self.progress.store(p.to_bits(), Ordering::Relaxed);
    }
    pub fn live(&self) -> Option<Arc<Live>> {
        lock(&self.live).clone()
    }
    pub fn artifacts(&self) -> Option<Arc<RunFiles>> {
        lock(&self.artifacts).clone()
    }
    /// A result file (summary.json, fragments.json, events.json, series.csv, figure3.svg):
    /// from memory until written, then from disk.
    pub fn read_result(&self, name: &str) -> Option<Vec<u8>> {
        if let Some(files) = self.artifacts() {
            return files.file(name).map(<[u8]>::to_vec);
        }
        std::fs::read(self.dir.join(name)).ok()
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
pub(crate) fn new_id() -> String {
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

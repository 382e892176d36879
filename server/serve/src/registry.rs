//! The run registry: every run of this server and of the ones before it, by id, and the
//! life cycle that joins the parts: a new run is written to disk ([`crate::persistence`])
//! before it joins the queue ([`crate::queue`]); a cancel takes a queued run out of the queue
//! or flags a running one; the shutdown closes the queue and cancels every active run. The
//! WebSocket sessions are counted in [`crate::sessions`].
//!
//! Every state transition is written to `<data-dir>/runs/<id>/state.json` atomically, so that
//! after a crash the next start finds every run.

use crate::persistence::RunStore;
use crate::queue::{Queue, Refused};
use crate::run::{new_id, now_s, Run};
use crate::sessions::Sessions;
use crate::settings::Settings;
use crate::status::{end_message, RunState};
use crate::sweep_book::SweepBook;
use crate::sync::lock;
use shellfrag_files::config::Limits;
use sim_core::RunConfig;
use std::collections::BTreeMap;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};

/// Why a new run was refused.
pub enum SubmitError {
    QueueFull,
    ShuttingDown,
    Io(String),
}

impl From<Refused> for SubmitError {
    fn from(r: Refused) -> SubmitError {
        match r {
            Refused::Full => SubmitError::QueueFull,
            Refused::Closed => SubmitError::ShuttingDown,
        }
    }
}

pub struct App {
    pub settings: Settings,
    store: RunStore,
    runs: Mutex<BTreeMap<String, Arc<Run>>>,
    queue: Queue,
    pub sessions: Arc<Sessions>,
    /// The sweeps, whose runs are ordinary runs of this registry ([`crate::sweep_feed`]).
    pub sweeps: SweepBook,
    /// `true` once the server shuts down (the stream sessions watch it).
    shutdown: tokio::sync::watch::Sender<bool>,
}

impl App {
    /// Opens the data directory and loads the persisted runs.
    pub fn open(settings: Settings) -> std::io::Result<Arc<App>> {
        let (store, runs) = RunStore::open(&settings.data_dir)?;
        let queue = Queue::new(settings.max_concurrent + settings.queue_len);
        let sweeps = SweepBook::open(&settings.data_dir)?;
        Ok(Arc::new(App {
            settings,
            store,
            runs: Mutex::new(runs),
            queue,
            sessions: Arc::default(),
            sweeps,
            shutdown: tokio::sync::watch::channel(false).0,
        }))
    }

    /// The limits a config must pass here (`--max-nodes`, `--max-time`, the cost limits).
    pub fn limits(&self) -> Limits {
        Limits {
            max_nodes: Some(self.settings.max_nodes),
            max_time: Some(self.settings.max_time),
            cost: Some(self.settings.cost),
        }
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
        *self.shutdown.borrow()
    }

    pub fn shutdown_signal(&self) -> tokio::sync::watch::Receiver<bool> {
        self.shutdown.subscribe()
    }

    /// (running, queued).
    pub fn load(&self) -> (usize, usize) {
        self.queue.load()
    }

    /// Position in the queue (0 = next), if the run is waiting.
    pub fn queue_position(&self, id: &str) -> Option<usize> {
        self.queue.position(id)
    }

    /// Creates a run: its files first, then its place in the list and in the queue.
    pub fn submit(&self, cfg: RunConfig) -> Result<Arc<Run>, SubmitError> {
        self.submit_with(cfg, true)
    }

    /// [`App::submit`], storing the replay's frames only if `replay_frames`.
    pub fn submit_with(
        &self,
        cfg: RunConfig,
        replay_frames: bool,
    ) -> Result<Arc<Run>, SubmitError> {
        if let Some(refused) = self.queue.refusal() {
            return Err(refused.into());
        }
        let id = new_id();
        let mut run = Run::queued(id.clone(), self.store.run_dir(&id), cfg)
            .map_err(|e| SubmitError::Io(e.to_string()))?;
        run.replay_frames = replay_frames;
        let run = Arc::new(run);
        self.store
            .create(&run)
            .map_err(|e| SubmitError::Io(format!("cannot write the run directory: {e}")))?;
        // Listed before it is queued, so that a shutdown that closes the queue after the
        // push finds it in the list and cancels it.
        lock(&self.runs).insert(id.clone(), run.clone());
        if let Err(refused) = self.queue.push(run.clone()) {
            self.forget(&id);
            RunStore::discard(&run);
            return Err(refused.into());
        }
        Ok(run)
    }

    /// Cancels a run. Returns the state it was in (a terminal state means nothing was done).
    pub fn cancel(&self, run: &Arc<Run>, reason: &str) -> RunState {
        let state = run.state();
        match state {
            RunState::Queued if self.queue.remove(&run.id) => {
                run.cancel.store(true, Ordering::Release);
                self.finish_without_result(run, RunState::Cancelled, reason.to_string());
            }
            RunState::Queued => {
                // Just taken by a worker: it sees the flag before starting.
                *lock(&run.cancel_reason) = Some(reason.to_string());
                run.cancel.store(true, Ordering::Release);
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
        self.shutdown.send_replace(true);
        self.queue.close();
        let runs = self.list();
        for r in runs.iter().rev() {
            if !r.state().is_terminal() {
                self.cancel(r, "server shutting down");
            }
        }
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

    /// The next queued run for a worker; waits for one, `None` once the server shuts down.
    pub(crate) fn next_run(&self) -> Option<Arc<Run>> {
        self.queue.next()
    }

    /// A run taken by [`App::next_run`] has ended.
    pub(crate) fn run_done(&self) {
        self.queue.done();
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
            live.set_end(end_message(state, &error, None, None));
        }
        *lock(&run.live) = None;
        tracing::info!(run = %run.id, "{} ({error})", state.as_str());
    }
}

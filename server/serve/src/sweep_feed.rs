//! Feeding a sweep's points to the run queue: a sweep keeps at most `--max-concurrent` of its
//! runs queued or running, so that single runs still find room in the queue and a sweep of
//! hundreds of runs never asks for hundreds of places at once. It is topped up when it is
//! created, whenever a run ends, and at start, where a point whose run the last server
//! stopped (or never finished) gets a new run: that is how a sweep resumes.

use crate::registry::{App, SubmitError};
use crate::run::Run;
use crate::status::RunState;
use crate::sweep_book::Sweep;
use crate::sync::lock;
use std::sync::atomic::Ordering;
use std::sync::Arc;

/// Errors of runs that ended because their server stopped, not because of the run itself.
const STOPPED_BY_THE_SERVER: &[&str] = &["server stopped", "server shutting down"];

/// The run of a point, if it has one that this server knows.
fn run_of(app: &App, run: &Option<String>) -> Option<Arc<Run>> {
    run.as_deref().and_then(|id| app.get(id))
}

/// Submits points of `sweep` that have no run yet, while fewer than `--max-concurrent` of its
/// runs are active; stops at the first refusal (a full queue: the next run's end tops it up).
pub fn top_up(app: &App, sweep: &Sweep) {
    if sweep.is_cancelled() || app.is_shutting_down() || sweep.dir.is_none() {
        return;
    }
    let limits = app.limits();
    let mut changed = false;
    {
        let mut points = lock(&sweep.points);
        let active = points
            .iter()
            .filter(|p| run_of(app, &p.run).is_some_and(|r| !r.state().is_terminal()))
            .count();
        let mut room = app.settings.max_concurrent.saturating_sub(active);
        for p in points.iter_mut() {
            if room == 0 {
                break;
            }
            if p.run.is_some() || p.error.is_some() {
                continue;
            }
            let cfg = match sweep.plan.point_config(p.value, p.seed, &limits) {
                Ok(c) => c,
                Err(e) => {
                    p.error = Some(e.to_string());
                    changed = true;
                    continue;
                }
            };
            match app.submit_with(cfg, sweep.plan.replay_frames) {
                Ok(run) => {
                    p.run = Some(run.id.clone());
                    room -= 1;
                    changed = true;
                }
                Err(SubmitError::QueueFull | SubmitError::ShuttingDown) => break,
                Err(SubmitError::Io(m)) => {
                    tracing::error!(sweep = %sweep.id, "submitting a run: {m}");
                    break;
                }
            }
        }
    }
    if changed {
        sweep.save_logged();
    }
}

/// Tops up every sweep (after a run ended: there may be room now).
pub fn top_up_all(app: &App) {
    for sweep in app.sweeps.list() {
        top_up(app, &sweep);
    }
}

/// At start: the points whose run the last server stopped get a new run, then every sweep is
/// topped up.
pub fn resume(app: &App) {
    for sweep in app.sweeps.list() {
        if sweep.is_cancelled() {
            continue;
        }
        let mut again = 0;
        for p in lock(&sweep.points).iter_mut() {
            let stopped = run_of(app, &p.run).is_some_and(|r| {
                let s = r.snapshot();
                s.state != RunState::Completed
                    && s.error
                        .as_deref()
                        .is_some_and(|e| STOPPED_BY_THE_SERVER.iter().any(|m| e.starts_with(m)))
            });
            if stopped {
                p.run = None;
                again += 1;
            }
        }
        if again > 0 {
            tracing::info!(sweep = %sweep.id, "resuming: {again} point(s) to run again");
            sweep.save_logged();
        }
    }
    top_up_all(app);
}

/// Cancels a sweep: no further point is submitted, and its queued and running runs are
/// cancelled (finished ones stay).
pub fn cancel(app: &App, sweep: &Sweep) {
    sweep.cancelled.store(true, Ordering::Release);
    sweep.save_logged();
    let runs: Vec<Arc<Run>> = lock(&sweep.points)
        .iter()
        .filter_map(|p| run_of(app, &p.run))
        .collect();
    for run in runs {
        app.cancel(&run, "cancelled by request");
    }
}

/// Whether any run of the sweep is still queued or running.
pub fn is_active(app: &App, sweep: &Sweep) -> bool {
    lock(&sweep.points)
        .iter()
        .any(|p| run_of(app, &p.run).is_some_and(|r| !r.state().is_terminal()))
}

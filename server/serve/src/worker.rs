//! The simulation threads: each takes the next queued run from the registry and runs it with
//! the live sink (and the recorder), never on the async workers. A run's results are in memory
//! before its files are written, state.json last; only then is the run terminal.

use crate::live::{Live, LiveSink};
use crate::registry::App;
use crate::replay::{ReplayFrames, ReplaySink};
use crate::run::{now_s, Run};
use crate::status::{end_message, Brief, RunState};
use crate::sync::lock;
use shellfrag_files::cost::RunCost;
use shellfrag_files::output::{write_atomic, RunFiles};
use sim_core::{RunControl, RunSummary, Simulation, Sink, StopReason};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How often a running run's progress is written to its state.json.
const PROGRESS_SAVE_INTERVAL: Duration = Duration::from_secs(2);

/// Starts `max_concurrent` worker threads; they return once the server shuts down.
pub fn start_workers(app: &Arc<App>) -> Vec<std::thread::JoinHandle<()>> {
    (0..app.settings.max_concurrent)
        .map(|k| {
            let app = app.clone();
            std::thread::Builder::new()
                .name(format!("sim-worker-{k}"))
                .spawn(move || {
                    while let Some(run) = app.next_run() {
                        execute(&app, &run);
                        app.run_done();
                        crate::retention::enforce_limit(&app);
                        // A sweep may have room for its next run now.
                        crate::sweep_feed::top_up_all(&app);
                    }
                })
                .expect("spawn a worker thread")
        })
        .collect()
}

fn execute(app: &App, run: &Arc<Run>) {
    if run.cancel.load(Ordering::Acquire) {
        app.finish_without_result(run, RunState::Cancelled, run.cancel_reason());
        return;
    }
    {
        let mut s = lock(&run.status);
        s.state = RunState::Running;
        s.started_at = Some(now_s());
    }
    run.write_state();
    tracing::info!(run = %run.id, "running");
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| simulate(app, run)));
    match outcome {
        Ok(Ok(())) => {}
        Ok(Err(e)) => app.finish_without_result(run, RunState::Failed, e),
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            app.finish_without_result(
                run,
                RunState::Failed,
                format!("internal error: the simulation panicked: {msg}"),
            );
        }
    }
}

/// The simulation thread's body: setup, run with the live sink (and the recorder), then
/// results in memory (the run becomes terminal), then files.
fn simulate(app: &App, run: &Arc<Run>) -> Result<(), String> {
    let cfg = match &run.parsed {
        Some(c) => c.clone(),
        None => return Err("the run has no configuration".into()),
    };
    let live = run.live().unwrap_or_default();
    let mut sim = Simulation::new(&cfg).map_err(|e| format!("setup: {e}"))?;
    // The POST checked an estimate; the mesh gives the real step, so check it exactly.
    RunCost::with_step(&cfg, sim.dt(), sim.mesh().n_nodes())
        .check(&cfg, &app.settings.cost)
        .map_err(|e| format!("{e}"))?;
    if run.cancel.load(Ordering::Acquire) {
        app.finish_without_result(run, RunState::Cancelled, run.cancel_reason());
        return Ok(());
    }
    let partial = run.dir.join("recording.rrd.partial");
    let mut recorder = if cfg.record {
        let r = shellfrag_record::recorder_sink(&partial, &cfg);
        Some(r.map_err(|e| format!("recording: {e}"))?)
    } else {
        None
    };
    let mut live_sink = LiveSink::new(live.clone());
    let mut replay = run
        .replay_frames
        .then(|| ReplaySink::new(cfg.max_time, cfg.natural_units().transit_time));
    let control = RunControl {
        cancel: run.cancel.clone(),
    };
    let summary = {
        let mut sinks: Vec<&mut dyn Sink> = vec![&mut live_sink];
        if let Some(r) = replay.as_mut() {
            sinks.push(r);
        }
        if let Some(r) = recorder.as_mut() {
            sinks.push(r.as_mut());
        }
        let mut saved_at = Instant::now();
        sim.run_with_progress(&mut sinks, &control, &mut |f| {
            run.set_progress(f);
            // Now and then on disk too, so that a run killed mid-way shows how far it got.
            if saved_at.elapsed() >= PROGRESS_SAVE_INTERVAL {
                saved_at = Instant::now();
                run.write_state();
            }
        })
    };
    drop(recorder);
    let has_recording =
        cfg.record && std::fs::rename(&partial, run.dir.join("recording.rrd")).is_ok();
    let files = RunFiles::of(&mut sim, &summary).map_err(|e| format!("summary.json: {e}"))?;
    let files = Arc::new(files);
    *lock(&run.artifacts) = Some(files.clone());
    // Files first, then state.json, and only then is the run finished for the API: a state
    // reported is a state saved, and a failed write fails the run with its reason.
    let frames = replay.take().and_then(|r| r.files());
    let saved = save_files(run, &live, &files, frames);
    let (state, error, state_saved) = save_end_state(run, &summary, &saved, has_recording);
    live.set_end(end_message(
        state,
        error.as_deref().unwrap_or(""),
        Some(&files.summary),
        Some(&files.events),
    ));
    tracing::info!(
        run = %run.id,
        "{} ({:?}, {} steps, {:.2} s){}",
        state.as_str(),
        summary.stop_reason,
        summary.steps,
        summary.wall_s,
        error.map(|e| format!(": {e}")).unwrap_or_default()
    );
    if saved.is_ok() && state_saved {
        // On disk now: served from there (stream clients keep their `Arc` of the live state).
        *lock(&run.artifacts) = None;
        *lock(&run.live) = None;
    }
    Ok(())
}

/// Writes the run's end state to state.json and only then makes it the run's state in
/// memory; a failed write of the results or of state.json fails the run with the reason.
/// Returns the state, its error and whether state.json was written.
fn save_end_state(
    run: &Run,
    summary: &RunSummary,
    saved: &Result<(), String>,
    has_recording: bool,
) -> (RunState, Option<String>, bool) {
    let (state, error) = match saved {
        Ok(()) => end_state(run, summary),
        Err(e) => (
            RunState::Failed,
            Some(format!("the results could not be saved: {e}")),
        ),
    };
    let mut status = lock(&run.status).clone();
    status.state = state;
    status.error = error;
    status.progress = if state == RunState::Completed {
        1.0
    } else {
        run.progress()
    };
    status.finished_at = Some(now_s());
    status.has_recording = has_recording;
    status.result = Some(Brief::of(summary));
    let state_saved = run.write_status(&status);
    if let Err(e) = &state_saved {
        let unsaved = format!("state.json could not be written: {}", io_reason(e));
        status.error = Some(match (status.state, status.error.take()) {
            (RunState::Failed, Some(first)) => format!("{first}; {unsaved}"),
            _ => unsaved,
        });
        status.state = RunState::Failed;
    }
    let end = (status.state, status.error.clone(), state_saved.is_ok());
    *lock(&run.status) = status;
    end
}

/// The terminal state of a run that stopped with `summary`, and its error.
fn end_state(run: &Run, summary: &RunSummary) -> (RunState, Option<String>) {
    match summary.stop_reason {
        StopReason::Cancelled => (RunState::Cancelled, Some(run.cancel_reason())),
        StopReason::Diverged => (
            RunState::Failed,
            Some(summary.failure.clone().unwrap_or_else(|| "diverged".into())),
        ),
        _ => (RunState::Completed, None),
    }
}

/// An I/O error as a run's error: a full disk says so first, as its OS words it vary.
fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::StorageFull => format!("disk full ({e})"),
        _ => e.to_string(),
    }
}

/// Writes the run's result files (summary.json, series.csv, fragments.json, events.json,
/// figure3.svg, the stream's topology and last frame, the replay frames); the first failure is
/// returned, naming the file.
fn save_files(
    run: &Run,
    live: &Live,
    files: &RunFiles,
    frames: Option<ReplayFrames>,
) -> Result<(), String> {
    let named =
        |what: &str, r: std::io::Result<()>| r.map_err(|e| format!("{what}: {}", io_reason(&e)));
    files.write(&run.dir).map_err(|e| io_reason(&e))?;
    if let Some((topology, last)) = live.final_messages() {
        named(
            "topology.bin",
            write_atomic(&run.dir.join("topology.bin"), &topology),
        )?;
        named(
            "final_frame.bin",
            write_atomic(&run.dir.join("final_frame.bin"), &last),
        )?;
    }
    if let Some(f) = frames {
        // The data before its index: an index on disk always describes a whole file.
        named(
            "frames.bin",
            write_atomic(&run.dir.join("frames.bin"), &f.data),
        )?;
        named(
            "frames.json",
            write_atomic(&run.dir.join("frames.json"), &f.index),
        )?;
    }
    Ok(())
}

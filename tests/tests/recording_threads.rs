//! Recorded runs leave no threads behind: every Rerun SDK thread (its recording streams'
//! forwarding and batching threads) ends with the run that started it, so a long-lived server
//! does not gain two threads per recording.

use serde_json::json;
use shellfrag_e2e::server::small_run;
use shellfrag_e2e::{Server, TempDir};
use std::time::{Duration, Instant};

const T: Duration = Duration::from_secs(60);

/// Names of the server's threads (as /proc shows them: at most 15 bytes).
fn thread_names(s: &Server) -> Vec<String> {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{}/task", s.pid())) else {
        return Vec::new();
    };
    tasks
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("comm")).ok())
        .map(|c| c.trim().to_string())
        .collect()
}

/// The server's threads started by the Rerun SDK (`RecordingStream::…`, `ChunkBatcher::…`).
fn rerun_threads(s: &Server) -> Vec<String> {
    thread_names(s)
        .into_iter()
        .filter(|n| n.starts_with("RecordingStrea") || n.starts_with("ChunkBatcher"))
        .collect()
}

#[test]
fn recorded_runs_leave_no_rerun_threads() {
    let dir = TempDir::new("recthreads");
    let s = Server::start(dir.path(), &[]);
    let before = rerun_threads(&s);
    assert!(
        before.is_empty(),
        "Rerun threads before any run: {before:?}"
    );
    let mut cfg = small_run(500, 0.5, 1.0);
    cfg["record"] = json!(true);
    for k in 0..3 {
        let id = s.submit(&cfg);
        let done = s.wait_done(&id, T);
        if done["state"] != "completed" {
            // Built without the recorder: nothing to check.
            assert!(
                done["error"].as_str().unwrap().contains("recording"),
                "{done}"
            );
            eprintln!("built without the recorder: skipped");
            return;
        }
        // The run is reported completed after its sink finished; allow the stream's own
        // shutdown a moment.
        let t0 = Instant::now();
        let mut left = rerun_threads(&s);
        while !left.is_empty() && t0.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(50));
            left = rerun_threads(&s);
        }
        eprintln!(
            "after recorded run {}: {} threads, Rerun's: {left:?}",
            k + 1,
            s.thread_count()
        );
        assert!(
            left.is_empty(),
            "after recorded run {} the server still has Rerun threads {left:?}",
            k + 1
        );
    }
}

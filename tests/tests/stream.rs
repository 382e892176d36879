//! The live stream: 50 concurrent clients, one of which never reads. Every reading client
//! receives the final summary, and the fragment ids and broken bonds it reconstructs byte by
//! byte equal GET /api/runs/{id}/fragments; the server's memory stays bounded.

use shellfrag_e2e::client::{compare_with_fragments, connect, watch};
use shellfrag_e2e::http::get;
use shellfrag_e2e::{Server, TempDir};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[test]
fn fifty_clients_one_stalled() {
    let dir = TempDir::new("stream");
    let s = Server::start(dir.path(), &[]);
    // A few seconds of fragmentation at N = 5000.
    let cfg = serde_json::json!({
        "nodes": 5000,
        "seed": 3,
        "max_time": 120,
        "quiet_time": 120,
        "loading": {"kind": "impact", "energy_ratio": 1.0},
    });
    let rss0 = s.rss_kib();
    let id = s.submit(&cfg);

    // The stalled client: upgrades, then never reads a byte.
    let stalled = connect(s.addr, &id, "fps=60").unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let peak = Arc::new(AtomicU64::new(0));
    let sampler = {
        let (stop, peak, pid) = (stop.clone(), peak.clone(), s.pid());
        std::thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                let st = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
                if let Some(kb) = st
                    .lines()
                    .find(|l| l.starts_with("VmRSS:"))
                    .and_then(|l| l.split_whitespace().nth(1))
                    .and_then(|v| v.parse::<u64>().ok())
                {
                    peak.fetch_max(kb, Ordering::Relaxed);
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        })
    };
    let t0 = Instant::now();
    let clients: Vec<_> = (0..49)
        .map(|k| {
            let (addr, id) = (s.addr, id.clone());
            // Different rates, and some clients join late.
            let fps = [1, 5, 10, 30, 60, 120][k % 6];
            std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(40 * (k as u64 % 10)));
                watch(addr, &id, fps)
            })
        })
        .collect();
    let logs: Vec<_> = clients.into_iter().map(|c| c.join().unwrap()).collect();
    let wall = t0.elapsed();
    let status = s.wait_done(&id, Duration::from_secs(60));
    assert_eq!(status["state"], "completed", "{status}");
    let fragments = get(s.addr, &format!("/api/runs/{id}/fragments")).json();
    let mut total_frames = 0;
    for (k, log) in logs.iter().enumerate() {
        log.assert_clean();
        assert_eq!(log.close_code, Some(1000), "client {k}");
        let end = log
            .end
            .as_ref()
            .unwrap_or_else(|| panic!("client {k}: no summary"));
        assert_eq!(end["type"], "summary", "client {k}");
        assert_eq!(
            end["summary"]["broken_bonds"],
            status["summary"]["broken_bonds"]
        );
        assert_eq!(log.key_frames, 1, "client {k}");
        assert!(log.final_frame.is_some(), "client {k}");
        compare_with_fragments(log, &fragments).unwrap_or_else(|e| panic!("client {k}: {e}"));
        total_frames += log.frames;
    }
    // The run is over: the stalled client is still connected, and the server still answers.
    s.assert_healthy();
    stop.store(true, Ordering::Relaxed);
    sampler.join().unwrap();
    let peak_kib = peak.load(Ordering::Relaxed);
    let summary = &status["summary"];
    eprintln!(
        "50 clients: wall {wall:?}, run wall_s {}, steps {}, broken {}, frames received {total_frames}, \
         RSS before {rss0} KiB, peak {peak_kib} KiB",
        summary["wall_s"], summary["steps"], summary["broken_bonds"]
    );
    assert!(
        summary["broken_bonds"].as_u64().unwrap() > 100,
        "the run should fragment"
    );
    // Bounded: a few messages per client (one in flight each), not the whole history.
    assert!(
        peak_kib < rss0 + 256 * 1024,
        "server RSS grew from {rss0} KiB to {peak_kib} KiB"
    );
    drop(stalled);
    // Another client joining now gets the final state once.
    let late = watch(s.addr, &id, 30);
    late.assert_clean();
    assert_eq!(late.frames, 1);
    compare_with_fragments(&late, &fragments).unwrap();
}

#[test]
fn no_client_no_frames_and_fps_is_respected() {
    let dir = TempDir::new("fps");
    let s = Server::start(dir.path(), &[]);
    // Without a client no frame is built (the sink asks for none): sinks_s stays 0.
    let id = s.submit(
        &serde_json::json!({"nodes": 3000, "max_time": 20, "quiet_time": 20,
        "loading": {"kind": "impact", "energy_ratio": 1.5}}),
    );
    let st = s.wait_done(&id, Duration::from_secs(60));
    assert_eq!(st["state"], "completed");
    assert_eq!(
        st["summary"]["counters"]["sinks_s"], 0.0,
        "{}",
        st["summary"]["counters"]
    );

    // A client at 5 fps on a run of known wall time receives about 5 frames per second.
    let id = s.submit(&shellfrag_e2e::server::endless_run(3000));
    s.wait_running(&id, Duration::from_secs(60));
    let addr = s.addr;
    let id2 = id.clone();
    let t = std::thread::spawn(move || watch(addr, &id2, 5));
    std::thread::sleep(Duration::from_millis(2000));
    let r = shellfrag_e2e::http::request(s.addr, "DELETE", &format!("/api/runs/{id}"), None);
    assert_eq!(r.status, 200);
    let log = t.join().unwrap();
    log.assert_clean();
    assert_eq!(log.end.as_ref().unwrap()["state"], "cancelled");
    assert!(
        (5..=14).contains(&log.frames),
        "{} frames in about 2 s at 5 fps",
        log.frames
    );
}

//! The live stream: 50 concurrent clients, one of which never reads. Every reading client
//! receives the final summary, and the fragment ids and broken bonds it reconstructs byte by
//! byte equal GET /api/runs/{id}/fragments; the server's memory stays bounded. The compact
//! encodings (q16 positions, fragment-id deltas) reconstruct the same run, within the
//! documented quantisation error.

use shellfrag_e2e::client::{compare_with_fragments, connect, watch, watch_query, StreamLog};
use shellfrag_e2e::http::get;
use shellfrag_e2e::protocol::Topology;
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
    let id = s.submit_springs(&cfg);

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
    // Without a client the stream builds no frame: the only frames are the replay's stored key
    // frames (at most 128 whatever the run's length), so the sinks cost a small share of the
    // kernel's time.
    let id = s.submit_springs(
        &serde_json::json!({"nodes": 3000, "max_time": 20, "quiet_time": 20,
        "loading": {"kind": "impact", "energy_ratio": 1.5}}),
    );
    let st = s.wait_done(&id, Duration::from_secs(60));
    assert_eq!(st["state"], "completed");
    let counters = &st["summary"]["counters"];
    let (sinks, kernel) = (counters["sinks_s"].as_f64(), counters["kernel_s"].as_f64());
    assert!(sinks.unwrap() < 0.2 * kernel.unwrap(), "{counters}");
    let index =
        shellfrag_e2e::http::request(s.addr, "GET", &format!("/api/runs/{id}/frames"), None);
    assert_eq!(index.status, 200);
    let stored = index.json()["frames"].as_array().unwrap().len();
    assert!((1..=128).contains(&stored), "{stored} stored frames");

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

/// Largest |q16 - f32| over the frames both logs have, in units of the q16 step per axis.
fn q16_error_in_steps(f32_log: &StreamLog, q16_log: &StreamLog) -> (f64, usize) {
    let mut worst = 0.0f64;
    let mut common = 0;
    for (step, q, bx) in &q16_log.positions {
        let bx = bx.expect("a q16 frame has a box");
        let Some((_, p, _)) = f32_log.positions.iter().find(|(s, _, _)| s == step) else {
            continue;
        };
        common += 1;
        for (k, (a, b)) in p.iter().zip(q).enumerate() {
            let unit = bx.step[k % 3] as f64;
            let err = (a - b).abs();
            worst = worst.max(if unit > 0.0 {
                err / unit
            } else {
                err * f64::INFINITY
            });
        }
    }
    (worst, common)
}

/// Submits `cfg` and follows its stream with one client per query (positions kept); returns
/// the run id, the logs and the run's fragments once it completed.
fn run_watched_by(
    s: &Server,
    cfg: &serde_json::Value,
    queries: &[&str],
) -> (String, Vec<StreamLog>, serde_json::Value) {
    let id = s.submit_springs(cfg);
    let clients: Vec<_> = queries
        .iter()
        .map(|q| {
            let (addr, id, q) = (s.addr, id.clone(), q.to_string());
            std::thread::spawn(move || watch_query(addr, &id, &q, true))
        })
        .collect();
    let logs: Vec<StreamLog> = clients.into_iter().map(|c| c.join().unwrap()).collect();
    let status = s.wait_done(&id, Duration::from_secs(60));
    assert_eq!(status["state"], "completed", "{status}");
    let fragments = get(s.addr, &format!("/api/runs/{id}/fragments")).json();
    (id, logs, fragments)
}

#[test]
fn compact_encodings_reconstruct_the_same_run() {
    let dir = TempDir::new("compact");
    let s = Server::start(dir.path(), &[]);
    let cfg = serde_json::json!({
        "nodes": 5000,
        "seed": 5,
        "max_time": 60,
        "quiet_time": 60,
        "loading": {"kind": "impact", "energy_ratio": 1.0},
    });
    let queries = [
        "fps=30",
        "fps=30&positions=q16&ids=delta",
        "fps=30&positions=q16",
        "fps=7&ids=delta&positions=f32",
        "fps=30&positions=q16changes&ids=delta",
        // Slower than the frames are published: it skips some, so it must get the whole codes
        // after a skip (changes are against the frame the client got last).
        "fps=7&positions=q16changes",
        // What the page asks for.
        "fps=30&positions=q16changes&ids=delta&topology=compact",
    ];
    let (id, logs, fragments) = run_watched_by(&s, &cfg, &queries);
    for (q, log) in queries.iter().zip(&logs) {
        log.assert_clean();
        assert_eq!(log.close_code, Some(1000), "{q}");
        assert_eq!(log.end.as_ref().unwrap()["type"], "summary", "{q}");
        compare_with_fragments(log, &fragments).unwrap_or_else(|e| panic!("{q}: {e}"));
        let q16 = q.contains("q16");
        assert_eq!(log.q16_frames, if q16 { log.frames } else { 0 }, "{q}");
        if !q.contains("delta") {
            assert_eq!(log.delta_frames, 0, "{q}");
        }
    }
    // The ids changed while the run fragmented: deltas were sent.
    assert!(logs[1].delta_frames > 0 && logs[3].delta_frames > 0);
    // The slow client got the whole codes after its skips (this small shell moves fast, so
    // changes may not pay at all: q16_changes_follow_a_gently_loaded_shell has them).
    assert!(logs[5].q16_change_frames < logs[5].frames);
    eprintln!(
        "impact: c {} r {} f {}",
        logs[4].q16_change_frames, logs[4].q16_residual_frames, logs[4].frames
    );
    // Same frames (at least the final one) in both layouts: within half a step per axis (the
    // changes rebuild the codes exactly).
    for q16_log in [&logs[1], &logs[2], &logs[4], &logs[5]] {
        let (worst, common) = q16_error_in_steps(&logs[0], q16_log);
        assert!(common >= 1, "no frame in common");
        assert!(worst <= 0.5 + 1e-6, "q16 error {worst} steps");
    }
    let bytes = |l: &StreamLog| l.bytes as f64 / l.frames as f64;
    eprintln!(
        "bytes per frame: f32 {:.0}, q16 + delta {:.0}, q16 changes + delta {:.0}",
        bytes(&logs[0]),
        bytes(&logs[1]),
        bytes(&logs[4])
    );
    // Changes only where they are smaller than the codes (this small shell moves fast: many
    // nodes move by more than 127 codes between frames).
    assert!(bytes(&logs[4]) <= bytes(&logs[1]) * 1.01);
    // A client of a finished run gets its final state once (from disk: in the f32 layout).
    let late = watch_query(s.addr, &id, "positions=q16&ids=delta", false);
    late.assert_clean();
    assert_eq!(late.frames, 1);
    compare_with_fragments(&late, &fragments).unwrap();
    // The compact topology, live and from disk, derives the same mesh as the full one.
    let late_compact = watch_query(s.addr, &id, "topology=compact", false);
    late_compact.assert_clean();
    compare_with_fragments(&late_compact, &fragments).unwrap();
    for compact in [&logs[6], &late_compact] {
        same_mesh(
            logs[0].topology.as_ref().unwrap(),
            compact.topology.as_ref().unwrap(),
        );
        // 16 N + 12 T bytes against 16 N + 32 B + 12 T (B = 3 T / 2, T = 2 N - 4): under a third.
        assert!(
            compact.topology_bytes * 3 < logs[0].topology_bytes,
            "{} against {} bytes",
            compact.topology_bytes,
            logs[0].topology_bytes
        );
    }
}

/// A compact topology's derived bonds and crack segments against the full topology's: the
/// same bonds in the same order, the segments within f32 rounding of the corners (the client
/// takes the circumcentres from f32 positions, the server from f64).
fn same_mesh(full: &Topology, compact: &Topology) {
    assert_eq!(compact.n, full.n);
    assert_eq!(compact.triangles, full.triangles);
    assert_eq!(compact.positions, full.positions);
    assert_eq!(compact.masses, full.masses);
    assert!(compact.bonds == full.bonds, "the derived bonds differ");
    assert_eq!(compact.cracks.len(), full.cracks.len());
    let worst = compact
        .cracks
        .iter()
        .zip(&full.cracks)
        .map(|(a, b)| (a - b).abs() as f64)
        .fold(0.0, f64::max);
    eprintln!("compact topology: crack segments within {worst:e} R");
    assert!(worst < 1e-6 * full.radius, "crack segments off by {worst}");
}

/// Under a pressure below the threshold the shell only breathes: from frame to frame (at 120
/// frames per second) its nodes move by a few q16 codes, and the change from one frame to the
/// next is nearly the one before (constant velocity), so after the key frame and one frame of
/// changes most frames go as 4-bit residuals, at a fraction of the bytes, and rebuild the
/// positions exactly as the codes do.
#[test]
fn q16_changes_follow_a_gently_loaded_shell() {
    let dir = TempDir::new("changes");
    let s = Server::start(dir.path(), &[]);
    let cfg = serde_json::json!({
        "nodes": 4000,
        "seed": 3,
        "max_time": 30,
        "quiet_time": 30,
        "loading": {"kind": "pressure", "pressure_ratio": 0.3},
    });
    let (_, logs, fragments) = run_watched_by(
        &s,
        &cfg,
        &["fps=120", "fps=120&positions=q16changes&topology=compact"],
    );
    for log in &logs {
        log.assert_clean();
        compare_with_fragments(log, &fragments).unwrap();
    }
    let (f32_log, changes) = (&logs[0], &logs[1]);
    assert!(changes.frames >= 10, "{} frames", changes.frames);
    // After the key frame: changes once, then residuals against them (nearly every frame).
    assert!(changes.q16_change_frames >= 1);
    assert!(
        changes.q16_change_frames + changes.q16_residual_frames >= changes.frames * 3 / 4,
        "{} changes and {} residuals frames of {}",
        changes.q16_change_frames,
        changes.q16_residual_frames,
        changes.frames
    );
    // A client that takes every snapshot (its frame times on a schedule that does not drift)
    // stays in step: 206 of 215 frames as residuals (with the send-timed schedule it skipped a
    // snapshot now and then and got 168-174 of 217-235).
    assert!(
        changes.q16_residual_frames >= changes.frames * 4 / 5,
        "{} residuals frames of {}",
        changes.q16_residual_frames,
        changes.frames
    );
    let (worst, common) = q16_error_in_steps(f32_log, changes);
    assert!(
        common >= 1 && worst <= 0.5 + 1e-6,
        "q16 error {worst} steps"
    );
    // 1.5 bytes per node (residuals) or 3 (changes) instead of 6 (and 12 for f32): the frames
    // (all bytes but the topology's) take well under a quarter of the f32 ones.
    let frames = |l: &StreamLog| (l.bytes - l.topology_bytes) as f64 / l.frames as f64;
    assert!(
        frames(changes) < 0.2 * frames(f32_log),
        "{} against {} bytes per frame",
        frames(changes),
        frames(f32_log)
    );
    page_decoder_agrees(&dir, f32_log, changes);
}

/// The page's decoder (web/protocol.js, in node) rebuilds the compact stream's positions within
/// half a q16 step of the f32 stream's, changes and residuals included. Needs node (installed
/// for the browser test); skipped without it unless CI is set.
fn page_decoder_agrees(dir: &TempDir, reference: &StreamLog, compact: &StreamLog) {
    let save = |name: &str, log: &StreamLog| {
        let mut bytes = Vec::new();
        for m in &log.messages {
            bytes.extend_from_slice(&(m.len() as u32).to_le_bytes());
            bytes.extend_from_slice(m);
        }
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    };
    let (a, b) = (save("f32.bin", reference), save("compact.bin", compact));
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/browser/decode_check.mjs");
    let out = match std::process::Command::new("node")
        .arg(script)
        .arg(&a)
        .arg(&b)
        .output()
    {
        Ok(o) => o,
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("skipped the page decoder check: node: {e}");
            return;
        }
        Err(e) => panic!("node: {e}"),
    };
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    assert_eq!(r["frames"], compact.frames, "{r}");
    assert_eq!(r["residuals"], compact.q16_residual_frames, "{r}");
    assert!(r["common"].as_u64().unwrap() >= 10, "{r}");
    // Half a step, plus the f32 rounding of lo + k q in a Float32Array.
    assert!(r["worstSteps"].as_f64().unwrap() <= 0.5 + 1e-3, "{r}");
    // The page derives the bonds and crack segments of a compact topology as the server has them.
    assert_eq!(r["topologyCompact"], true, "{r}");
    assert_eq!(r["sameBonds"], true, "{r}");
    assert!(r["crackWorst"].as_f64().unwrap() < 1e-6, "{r}");
}

#[test]
fn bad_stream_options_are_rejected_before_the_upgrade() {
    let dir = TempDir::new("opts");
    let s = Server::start(dir.path(), &[]);
    let id = s.submit_springs(&serde_json::json!({"nodes": 300, "max_time": 1}));
    for (q, field) in [
        ("positions=f16", "positions"),
        ("ids=diff", "ids"),
        ("topology=small", "topology"),
    ] {
        let r = get(s.addr, &format!("/api/runs/{id}/stream?{q}"));
        assert_eq!(r.status, 400, "{q}");
        assert_eq!(r.json()["field"], field, "{q}");
    }
}

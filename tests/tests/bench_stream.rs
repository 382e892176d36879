//! Benchmark (not a test; `#[ignore]`): the wall time of a 10^5-node run with 10 stream
//! clients at 30 fps against the same run with no client, as a ratio (target: within 10 %).
//!
//! Run: `tests/bench_stream.sh` or
//! `cargo test --release -p shellfrag-e2e --test bench_stream -- --ignored --nocapture`.
//! Environment: `BENCH_NODES` (default 100000), `BENCH_MAX_TIME` (R/c, default 4),
//! `BENCH_CLIENTS` (10), `BENCH_FPS` (30), `BENCH_REPEAT` (2 pairs, alternating order),
//! `BENCH_QUERY` (the clients' stream options, default `positions=q16&ids=delta` as the viewer
//! page asks; `BENCH_QUERY=` streams the f32 default layout).
//! The clients run in this process on the same machine and only read and count the bytes, so
//! the ratio includes their share of the CPU (a pessimistic figure on a small machine).

use shellfrag_e2e::client::connect;
use shellfrag_e2e::{Server, TempDir};
use std::time::{Duration, Instant};
use tungstenite::Message;

fn env_or<T: std::str::FromStr>(k: &str, d: T) -> T {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

/// Runs one simulation; returns (the run's own wall_s, POST-to-done wall time, bytes received).
fn one_run(s: &Server, cfg: &serde_json::Value, clients: usize, query: &str) -> (f64, f64, u64) {
    let t0 = Instant::now();
    let id = s.submit(cfg);
    let threads: Vec<_> = (0..clients)
        .map(|_| {
            let (addr, id, query) = (s.addr, id.clone(), query.to_string());
            std::thread::spawn(move || {
                let mut ws = connect(addr, &id, &query).expect("connect");
                let mut bytes = 0u64;
                let mut frames = 0u64;
                loop {
                    match ws.read() {
                        Ok(Message::Binary(b)) => {
                            bytes += b.len() as u64;
                            frames += 1;
                        }
                        Ok(Message::Close(_)) | Err(_) => break,
                        Ok(_) => {}
                    }
                }
                (bytes, frames)
            })
        })
        .collect();
    let st = s.wait_done(&id, Duration::from_secs(1800));
    let wall = t0.elapsed().as_secs_f64();
    let mut bytes = 0;
    let mut frames = 0;
    for t in threads {
        let (b, f) = t.join().unwrap();
        bytes += b;
        frames += f;
    }
    assert_eq!(st["state"], "completed", "{st}");
    let wall_s = st["summary"]["wall_s"].as_f64().unwrap();
    let c = &st["summary"]["counters"];
    eprintln!(
        "  {clients:2} clients: run wall_s {wall_s:.3} s (POST to done {wall:.3} s), steps {}, \
         frames received {frames}, {:.1} MB; kernel {:.3} s, labelling {:.3} s ({} times), \
         sinks {:.3} s, diagnostic steps {}",
        st["summary"]["steps"],
        bytes as f64 / 1e6,
        c["kernel_s"].as_f64().unwrap_or(0.0),
        c["labelling_s"].as_f64().unwrap_or(0.0),
        c["labellings"],
        c["sinks_s"].as_f64().unwrap_or(0.0),
        c["diagnostic_steps"],
    );
    (wall_s, wall, bytes)
}

#[test]
#[ignore]
fn bench_stream_overhead() {
    let nodes: usize = env_or("BENCH_NODES", 100_000);
    let max_time: f64 = env_or("BENCH_MAX_TIME", 4.0);
    let clients: usize = env_or("BENCH_CLIENTS", 10);
    let fps: u32 = env_or("BENCH_FPS", 30);
    let repeat: usize = env_or("BENCH_REPEAT", 2);
    let options: String = env_or("BENCH_QUERY", "positions=q16&ids=delta".to_string());
    let query = format!("fps={fps}&{options}");
    let dir = TempDir::new("bench");
    let s = Server::start(dir.path(), &["--max-concurrent", "1"]);
    let cfg = serde_json::json!({
        "nodes": nodes,
        "seed": 11,
        "max_time": max_time,
        "quiet_time": max_time,
        "loading": {"kind": "impact", "energy_ratio": 1.0},
    });
    eprintln!("bench: N = {nodes}, max_time = {max_time} R/c, {clients} clients at ?{query}");
    let (mut none, mut with) = (Vec::new(), Vec::new());
    for k in 0..repeat {
        if k % 2 == 0 {
            none.push(one_run(&s, &cfg, 0, &query).0);
            with.push(one_run(&s, &cfg, clients, &query).0);
        } else {
            with.push(one_run(&s, &cfg, clients, &query).0);
            none.push(one_run(&s, &cfg, 0, &query).0);
        }
    }
    // Sorted, so [0] is the best and [len / 2] the median.
    for v in [&mut none, &mut with] {
        v.sort_by(|a, b| a.total_cmp(b));
    }
    let (a, b) = (none[none.len() / 2], with[with.len() / 2]);
    eprintln!(
        "bench: median run wall time: no client {a:.3} s, {clients} clients at {fps} fps {b:.3} s: \
         ratio {:.3} (best of {repeat}: {:.3} s, {:.3} s, ratio {:.3})",
        b / a,
        none[0],
        with[0],
        with[0] / none[0]
    );
}

//! Benchmark (not a test; `#[ignore]`): the wall time of a 10^5-node run with 10 stream
//! clients at 30 fps against the same run with no client, as a ratio (target: within 10 %).
//!
//! Run: `tests/bench_stream.sh` or
//! `cargo test --release -p shellfrag-e2e --test bench_stream -- --ignored --nocapture`.
//! Environment: `BENCH_NODES` (default 100000), `BENCH_MAX_TIME` (R/c, default 4),
//! `BENCH_CLIENTS` (10), `BENCH_FPS` (30), `BENCH_REPEAT` (2 pairs, alternating order),
//! `BENCH_QUERY` (the clients' stream options, default
//! `positions=q16changes&ids=delta&topology=compact` as the viewer page asks; `BENCH_QUERY=`
//! streams the f32 default layout and the full topology).
//! The clients run in this process on the same machine and only read and count the bytes, so
//! the ratio includes their share of the CPU (a pessimistic figure on a small machine).

use shellfrag_e2e::client::connect;
use shellfrag_e2e::protocol::{
    FLAG_IDS, FLAG_IDS_DELTA, FLAG_Q16, FLAG_Q16_CHANGES, FLAG_Q16_RESIDUALS,
};
use shellfrag_e2e::{Server, TempDir};
use std::time::{Duration, Instant};
use tungstenite::Message;

fn env_or<T: std::str::FromStr>(k: &str, d: T) -> T {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

/// CPU seconds (user + system) a process has used so far (/proc/PID/stat, USER_HZ = 100).
fn cpu_s(pid: &str) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    // Fields after the command name (which may hold spaces): utime and stime are 14 and 15.
    let rest = stat.rsplit_once(')').map_or("", |r| r.1);
    let f: Vec<f64> = rest
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|v| v.parse().ok())
        .collect();
    f.iter().sum::<f64>() / 100.0
}

/// CPU seconds per thread name of a process (the simulation's threads are `sim-worker-*`, its
/// rayon pool's inherit the name; tokio's are `tokio-runtime-w*`).
fn cpu_by_thread(pid: &str) -> std::collections::BTreeMap<String, f64> {
    let mut out = std::collections::BTreeMap::new();
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return out;
    };
    for t in tasks.flatten() {
        let tid = t.file_name().to_string_lossy().to_string();
        let comm =
            std::fs::read_to_string(format!("/proc/{pid}/task/{tid}/comm")).unwrap_or_default();
        let kind = if comm.starts_with("sim-worker") {
            "simulation"
        } else if comm.starts_with("tokio") {
            "tokio"
        } else {
            "other"
        };
        *out.entry(kind.to_string()).or_insert(0.0) += cpu_s(&format!("{pid}/task/{tid}"));
    }
    out
}

/// Runs one simulation; returns (the run's own wall_s, CPU seconds of the server and of this
/// process, whose only busy threads are the clients, from POST to done).
fn one_run(s: &Server, cfg: &serde_json::Value, clients: usize, query: &str) -> (f64, f64) {
    let pid = s.pid().to_string();
    let (cpu0_server, cpu0_self) = (cpu_s(&pid), cpu_s("self"));
    let threads0 = cpu_by_thread(&pid);
    let t0 = Instant::now();
    let id = s.submit_springs(cfg);
    let threads: Vec<_> = (0..clients)
        .map(|_| {
            let (addr, id, query) = (s.addr, id.clone(), query.to_string());
            std::thread::spawn(move || {
                let mut ws = connect(addr, &id, &query).expect("connect");
                let mut bytes = 0u64;
                let mut frames = 0u64;
                // Frames by positions layout (flag bits 4, 6, 7): codes, changes, residuals.
                let mut layouts = [0u64; 3];
                let mut id_bytes = 0u64;
                let mut whole = 0u64;
                loop {
                    match ws.read() {
                        Ok(Message::Binary(b)) => {
                            bytes += b.len() as u64;
                            frames += 1;
                            // Only the header fields (docs/protocol.md): the frame's flags,
                            // F (offset 28) and the positions section's E (24 bytes into
                            // it, after the header of 40 + 8 S bytes, S at offset 32).
                            let u32_at =
                                |o: usize| u32::from_le_bytes(b[o..o + 4].try_into().unwrap());
                            let frame = b[0] == 2;
                            let flags = u16::from_le_bytes([b[2], b[3]]);
                            if frame && flags & FLAG_IDS != 0 {
                                let per_id = if flags & FLAG_IDS_DELTA != 0 { 8 } else { 4 };
                                id_bytes += u32_at(28) as u64 * per_id;
                            }
                            if frame && flags & FLAG_Q16 != 0 {
                                if flags & (FLAG_Q16_CHANGES | FLAG_Q16_RESIDUALS) != 0 {
                                    let positions = 40 + 8 * u32_at(32) as usize;
                                    whole += u32_at(positions + 24) as u64;
                                }
                                layouts[match flags {
                                    f if f & FLAG_Q16_RESIDUALS != 0 => 2,
                                    f if f & FLAG_Q16_CHANGES != 0 => 1,
                                    _ => 0,
                                }] += 1;
                            }
                        }
                        Ok(Message::Close(_)) | Err(_) => break,
                        Ok(_) => {}
                    }
                }
                (bytes, frames, layouts, id_bytes, whole)
            })
        })
        .collect();
    let st = s.wait_done(&id, Duration::from_secs(1800));
    let wall = t0.elapsed().as_secs_f64();
    let server_cpu = cpu_s(&pid);
    let by_thread: Vec<String> = cpu_by_thread(&pid)
        .into_iter()
        .map(|(k, v)| format!("{k} {:.2} s", v - threads0.get(&k).copied().unwrap_or(0.0)))
        .collect();
    let mut bytes = 0;
    let mut frames = 0;
    let mut layouts = [0u64; 3];
    let mut id_bytes = 0;
    let mut whole = 0;
    for t in threads {
        let (b, f, l, i, w) = t.join().unwrap();
        whole += w;
        id_bytes += i;
        bytes += b;
        frames += f;
        for (sum, n) in layouts.iter_mut().zip(l) {
            *sum += n;
        }
    }
    assert_eq!(st["state"], "completed", "{st}");
    let client_cpu = cpu_s("self") - cpu0_self;
    let cpu = server_cpu - cpu0_server + client_cpu;
    let wall_s = st["summary"]["wall_s"].as_f64().unwrap();
    let c = &st["summary"]["counters"];
    eprintln!(
        "  {clients:2} clients: run wall_s {wall_s:.3} s (POST to done {wall:.3} s), steps {}, \
         frames received {frames} (q16 codes/changes/residuals {}/{}/{}), {:.1} MB (fragment ids {:.1} MB, nodes sent whole {:.1} MB), CPU {cpu:.2} s (clients {client_cpu:.2} s, server: {});  kernel {:.3} s, labelling {:.3} s ({} times), \
         sinks {:.3} s, diagnostic steps {}",
        st["summary"]["steps"],
        layouts[0],
        layouts[1],
        layouts[2],
        bytes as f64 / 1e6,
        id_bytes as f64 / 1e6,
        whole as f64 * 12e-6,
        by_thread.join(", "),
        c["kernel_s"].as_f64().unwrap_or(0.0),
        c["labelling_s"].as_f64().unwrap_or(0.0),
        c["labellings"],
        c["sinks_s"].as_f64().unwrap_or(0.0),
        c["diagnostic_steps"],
    );
    (wall_s, cpu)
}

#[test]
#[ignore]
fn bench_stream_overhead() {
    let nodes: usize = env_or("BENCH_NODES", 100_000);
    let max_time: f64 = env_or("BENCH_MAX_TIME", 4.0);
    let clients: usize = env_or("BENCH_CLIENTS", 10);
    let fps: u32 = env_or("BENCH_FPS", 30);
    let repeat: usize = env_or("BENCH_REPEAT", 2);
    let options: String = env_or(
        "BENCH_QUERY",
        "positions=q16changes&ids=delta&topology=compact".to_string(),
    );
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
            none.push(one_run(&s, &cfg, 0, &query));
            with.push(one_run(&s, &cfg, clients, &query));
        } else {
            with.push(one_run(&s, &cfg, clients, &query));
            none.push(one_run(&s, &cfg, 0, &query));
        }
    }
    // Wall time (what the target is about) and CPU time (what the clients cost; it depends
    // far less on other load on the machine).
    let (wall, cpu) = (|m: &(f64, f64)| m.0, |m: &(f64, f64)| m.1);
    report(
        "wall time",
        none.iter().map(wall),
        with.iter().map(wall),
        repeat,
    );
    report(
        "CPU time",
        none.iter().map(cpu),
        with.iter().map(cpu),
        repeat,
    );
}

/// Medians and bests of runs without and with clients, and their ratios.
fn report(what: &str, none: impl Iterator<Item = f64>, with: impl Iterator<Item = f64>, n: usize) {
    let sorted = |v: Vec<f64>| {
        let mut v = v;
        v.sort_by(f64::total_cmp);
        v
    };
    let (a, b) = (sorted(none.collect()), sorted(with.collect()));
    let (ma, mb) = (a[a.len() / 2], b[b.len() / 2]);
    eprintln!(
        "bench: {what}: no client {ma:.3} s, with clients {mb:.3} s (medians): ratio {:.3}; \
         best of {n}: {:.3} s, {:.3} s, ratio {:.3}",
        mb / ma,
        a[0],
        b[0],
        b[0] / a[0]
    );
}

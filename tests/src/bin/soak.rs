//! The soak test: for `--seconds S` (default 1800) a mixed load on a real server on
//! 127.0.0.1, killed with `kill -9` and restarted every `--restart-every R` seconds (default
//! 240): valid and invalid runs of every loading kind, cancels and deletes at random moments,
//! 50 stream clients joining and leaving (some never read), replays and downloads with Range.
//! Then it checks that every run reported completed reads back with the checksums it had when
//! it finished, that no answer was a 5xx, that the server's RSS stayed under `--max-rss-mib`
//! (default 1024), that its file descriptors and threads are back at their baseline (a warm,
//! idle server's) within 30 s of the load stopping, and that the queue drained; it prints the figures and exits 1 on a
//! failed check. Every count is bounded: runs by the server's queue, clients by their number.
//!
//!   soak [--seconds S] [--restart-every R] [--max-rss-mib M] [--seed N]

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde_json::{json, Value};
use shellfrag_e2e::client::connect_with;
use shellfrag_e2e::http::try_request_with;
use shellfrag_e2e::server::{small_run, springs};
use shellfrag_e2e::{Server, TempDir};
use std::collections::hash_map::DefaultHasher;
use std::collections::BTreeMap;
use std::hash::Hasher;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, RwLock};
use std::time::{Duration, Instant};

/// Stream clients at once.
const STREAM_CLIENTS: usize = 50;
/// How long the server has after the load stops to be back at its baseline.
const SETTLE: Duration = Duration::from_secs(30);
/// The files of a completed run whose checksums must survive everything.
const CHECKED_FILES: [&str; 4] = ["summary.json", "fragments.json", "series.csv", "frames"];

struct Options {
    seconds: u64,
    restart_every: u64,
    max_rss_mib: u64,
    seed: u64,
}

fn options() -> Options {
    let mut o = Options {
        seconds: 1800,
        restart_every: 240,
        max_rss_mib: 1024,
        seed: 1,
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    for pair in args.chunks(2) {
        let value = |name: &str| -> u64 {
            let v = pair.get(1).and_then(|v| v.parse().ok()).filter(|&v| v > 0);
            v.unwrap_or_else(|| {
                eprintln!("soak: {name} needs a positive integer");
                std::process::exit(2)
            })
        };
        match pair[0].as_str() {
            "--seconds" => o.seconds = value("--seconds"),
            "--restart-every" => o.restart_every = value("--restart-every"),
            "--max-rss-mib" => o.max_rss_mib = value("--max-rss-mib"),
            "--seed" => o.seed = value("--seed"),
            other => {
                eprintln!(
                    "soak: unknown option {other}; see the doc comment of tests/src/bin/soak.rs"
                );
                std::process::exit(2)
            }
        }
    }
    o
}

/// What the load saw, shared by its threads.
#[derive(Default)]
struct Tally {
    requests: AtomicU64,
    server_errors: Mutex<Vec<String>>,
    refused_connections: AtomicU64,
    submitted: AtomicU64,
    invalid_refused: AtomicU64,
    queue_full: AtomicU64,
    cancels: AtomicU64,
    deletes: AtomicU64,
    stream_sessions: AtomicU64,
    silent_sessions: AtomicU64,
    bytes: AtomicU64,
    range_requests: AtomicU64,
    /// Completed runs and the checksums of their files when first seen completed.
    completed: Mutex<BTreeMap<String, Vec<u64>>>,
    /// Every run id the server gave.
    ids: Mutex<Vec<String>>,
}

/// The load's view of the server: its address (new after each restart) and the tally.
struct Load {
    addr: RwLock<SocketAddr>,
    stop: AtomicBool,
    tally: Tally,
}

impl Load {
    fn addr(&self) -> SocketAddr {
        *self.addr.read().unwrap()
    }

    /// One request; a 5xx is noted, a refused connection (a restart) is counted.
    fn call(
        &self,
        method: &str,
        path: &str,
        headers: &[(&str, &str)],
        body: Option<&str>,
    ) -> Option<shellfrag_e2e::Resp> {
        let t = &self.tally;
        match try_request_with(self.addr(), method, path, headers, body.map(str::as_bytes)) {
            Ok(r) => {
                t.requests.fetch_add(1, Ordering::Relaxed);
                t.bytes.fetch_add(r.body.len() as u64, Ordering::Relaxed);
                if r.status >= 500 {
                    let e = format!("{method} {path}: {} {:.200}", r.status, r.text());
                    t.server_errors.lock().unwrap().push(e);
                }
                Some(r)
            }
            Err(_) => {
                t.refused_connections.fetch_add(1, Ordering::Relaxed);
                std::thread::sleep(Duration::from_millis(50));
                None
            }
        }
    }

    fn running(&self) -> bool {
        !self.stop.load(Ordering::Relaxed)
    }

    fn random_id(&self, rng: &mut Pcg64) -> Option<String> {
        let ids = self.tally.ids.lock().unwrap();
        (!ids.is_empty()).then(|| ids[rng.random_range(0..ids.len())].clone())
    }
}

/// A small valid run of a random loading kind, sometimes recorded.
fn valid_run(rng: &mut Pcg64) -> Value {
    let nodes = rng.random_range(200..900);
    let mut cfg = match rng.random_range(0..3) {
        0 => small_run(
            nodes,
            rng.random_range(0.5..2.0),
            rng.random_range(0.3..1.5),
        ),
        1 => springs(&json!({"nodes": nodes, "max_time": 1.5,
            "loading": {"kind": "pressure", "pressure_ratio": rng.random_range(0.5..2.0)}})),
        _ => springs(&json!({"nodes": nodes, "max_time": 1.5,
            "loading": {"kind": "plate", "energy_ratio": rng.random_range(0.2..1.5), "gap": 0.01,
                        "contact_stiffness": 1, "friction": 0}})),
    };
    cfg["seed"] = json!(rng.random_range(0..1000));
    cfg["record"] = json!(rng.random_range(0..4) == 0);
    cfg
}

/// A config the server must refuse (400 or 422), of a random loading kind.
fn invalid_run(rng: &mut Pcg64) -> String {
    match rng.random_range(0..6) {
        0 => r#"{"nodes": -1}"#.into(),
        1 => r#"{"loading": {"kind": "pressure", "pressure_ratio": -3}}"#.into(),
        2 => r#"{"loading": {"kind": "plate", "energy_ratio": 1, "friction": 2}}"#.into(),
        3 => r#"{"loading": {"kind": "meteor"}}"#.into(),
        4 => r#"{"nodes": 500, "max_time": NaN}"#.into(),
        _ => "not json at all".into(),
    }
}

fn submitter(load: &Load, seed: u64) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let t = &load.tally;
    while load.running() {
        if rng.random_range(0..4) == 0 {
            let body = invalid_run(&mut rng);
            if let Some(r) = load.call("POST", "/api/runs", &[], Some(&body)) {
                if r.status == 400 || r.status == 422 {
                    t.invalid_refused.fetch_add(1, Ordering::Relaxed);
                } else {
                    t.server_errors
                        .lock()
                        .unwrap()
                        .push(format!("invalid config answered {}: {body}", r.status));
                }
            }
        } else if let Some(r) = load.call(
            "POST",
            "/api/runs",
            &[],
            Some(&valid_run(&mut rng).to_string()),
        ) {
            match r.status {
                201 => {
                    t.submitted.fetch_add(1, Ordering::Relaxed);
                    let id = r.json()["id"].as_str().unwrap_or_default().to_string();
                    t.ids.lock().unwrap().push(id);
                }
                503 => {
                    t.queue_full.fetch_add(1, Ordering::Relaxed);
                    std::thread::sleep(Duration::from_millis(500));
                }
                s => t
                    .server_errors
                    .lock()
                    .unwrap()
                    .push(format!("valid config answered {s}: {}", r.text())),
            }
        }
        std::thread::sleep(Duration::from_millis(rng.random_range(50..400)));
    }
}

/// Checksums of a completed run's files, as served (None if one could not be read).
fn checksums(load: &Load, id: &str) -> Option<Vec<u64>> {
    CHECKED_FILES
        .iter()
        .map(|f| {
            let r = load.call("GET", &format!("/api/runs/{id}/{f}"), &[], None)?;
            (r.status == 200).then(|| {
                let mut h = DefaultHasher::new();
                h.write(&r.body);
                h.finish()
            })
        })
        .collect()
}

/// Polls runs: notes the checksums of each run first seen completed; cancels and deletes at
/// random moments; downloads with Range and reads replay frames.
fn prodder(load: &Load, seed: u64) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let t = &load.tally;
    while load.running() {
        std::thread::sleep(Duration::from_millis(rng.random_range(20..200)));
        let Some(id) = load.random_id(&mut rng) else {
            continue;
        };
        let Some(r) = load.call("GET", &format!("/api/runs/{id}"), &[], None) else {
            continue;
        };
        if r.status != 200 {
            continue;
        }
        let st = r.json();
        let known = t.completed.lock().unwrap().contains_key(&id);
        if st["state"] == "completed" && !known {
            if let Some(sums) = checksums(load, &id) {
                t.completed.lock().unwrap().insert(id.clone(), sums);
            }
        }
        match rng.random_range(0..20) {
            0..=3
                if !st["state"]
                    .as_str()
                    .is_some_and(|s| ["completed", "failed", "cancelled"].contains(&s)) =>
            {
                load.call("DELETE", &format!("/api/runs/{id}"), &[], None);
                t.cancels.fetch_add(1, Ordering::Relaxed);
            }
            1 if st["state"] == "completed" || st["state"] == "failed" => {
                let r = load.call("DELETE", &format!("/api/runs/{id}"), &[], None);
                // Removed: its checksums are no longer owed.
                if r.is_some_and(|r| r.status == 204) {
                    t.deletes.fetch_add(1, Ordering::Relaxed);
                    t.completed.lock().unwrap().remove(&id);
                }
            }
            2..=6 if st["has_recording"] == true => {
                let a = rng.random_range(0..4096);
                let range = format!("bytes={a}-{}", a + rng.random_range(0..65536));
                load.call(
                    "GET",
                    &format!("/api/runs/{id}/recording.rrd"),
                    &[("Range", &range)],
                    None,
                );
                t.range_requests.fetch_add(1, Ordering::Relaxed);
            }
            7..=10 if st["state"] == "completed" => {
                let k = rng.random_range(0..8);
                load.call("GET", &format!("/api/runs/{id}/frames/{k}"), &[], None);
                load.call("GET", &format!("/api/runs/{id}/series.csv"), &[], None);
            }
            _ => {}
        }
    }
}

/// One stream client: joins a random run's stream, reads for a while (or, one time in five,
/// never reads), leaves, again.
fn stream_client(load: &Load, seed: u64) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let t = &load.tally;
    while load.running() {
        std::thread::sleep(Duration::from_millis(rng.random_range(100..2000)));
        let Some(id) = load.random_id(&mut rng) else {
            continue;
        };
        let query = [
            "fps=30",
            "fps=10&positions=q16changes&ids=delta&topology=compact",
            "fps=120&positions=q16",
        ][rng.random_range(0..3)];
        let Ok(mut ws) = connect_with(load.addr(), &id, query, &[]) else {
            continue;
        };
        t.stream_sessions.fetch_add(1, Ordering::Relaxed);
        let stay = Instant::now() + Duration::from_millis(rng.random_range(200..6000));
        if rng.random_range(0..5) == 0 {
            t.silent_sessions.fetch_add(1, Ordering::Relaxed);
            while Instant::now() < stay && load.running() {
                std::thread::sleep(Duration::from_millis(100));
            }
            continue;
        }
        let _ = ws
            .get_mut()
            .set_read_timeout(Some(Duration::from_millis(500)));
        while Instant::now() < stay && load.running() {
            match ws.read() {
                Ok(m) => {
                    t.bytes.fetch_add(m.len() as u64, Ordering::Relaxed);
                }
                Err(tungstenite::Error::Io(e))
                    if e.kind() == std::io::ErrorKind::WouldBlock
                        || e.kind() == std::io::ErrorKind::TimedOut => {}
                Err(_) => break,
            }
        }
        let _ = ws.close(None);
    }
}

/// The server's open file descriptors and threads.
#[derive(Default, Clone, Copy)]
struct Sample {
    fds: usize,
    threads: usize,
}

fn sample(s: &Server) -> Sample {
    Sample {
        fds: s.fd_count(),
        threads: s.thread_count(),
    }
}

fn health(load: &Load) -> Option<Value> {
    load.call("GET", "/api/health", &[], None)
        .filter(|r| r.status == 200)
        .map(|r| r.json())
}

fn main() {
    let o = options();
    let data = TempDir::new("soak");
    let args = [
        "--max-concurrent",
        "2",
        "--queue-len",
        "16",
        "--max-clients",
        "64",
    ];
    let mut server = Server::start(data.path(), &args);
    let baseline = warm_baseline(&server);
    let load = Arc::new(Load {
        addr: RwLock::new(server.addr),
        stop: AtomicBool::new(false),
        tally: Tally::default(),
    });
    let mut threads = Vec::new();
    for k in 0..(STREAM_CLIENTS + 3) as u64 {
        let l = load.clone();
        let seed = o.seed * 1000 + k;
        threads.push(std::thread::spawn(move || match k {
            0 => submitter(&l, seed),
            1 | 2 => prodder(&l, seed),
            _ => stream_client(&l, seed),
        }));
    }
    let t0 = Instant::now();
    let (mut restarts, mut peak_rss) = (0u64, 0u64);
    let mut last_restart = Instant::now();
    while t0.elapsed() < Duration::from_secs(o.seconds) {
        std::thread::sleep(Duration::from_secs(1));
        peak_rss = peak_rss.max(server.rss_kib());
        // No restart in the last half interval: the last server must have carried load.
        let late = t0.elapsed() + Duration::from_secs(o.restart_every / 2)
            > Duration::from_secs(o.seconds);
        if last_restart.elapsed() >= Duration::from_secs(o.restart_every) && !late {
            server.signal_and_wait("KILL", Duration::from_secs(10));
            server = Server::start(data.path(), &args);
            *load.addr.write().unwrap() = server.addr;
            restarts += 1;
            last_restart = Instant::now();
            eprintln!(
                "soak: {:>5} s: restart {restarts} after kill -9",
                t0.elapsed().as_secs()
            );
        }
    }
    load.stop.store(true, Ordering::Relaxed);
    for th in threads {
        th.join().expect("a load thread panicked");
    }
    let stopped = Instant::now();
    let mut failures = check_end(&load, &server, baseline, stopped);
    let t = &load.tally;
    if peak_rss > o.max_rss_mib * 1024 {
        failures.push(format!(
            "peak RSS {} MiB over the bound of {} MiB",
            peak_rss / 1024,
            o.max_rss_mib
        ));
    }
    failures.extend(
        t.server_errors
            .lock()
            .unwrap()
            .iter()
            .take(20)
            .map(|e| format!("5xx: {e}")),
    );
    report(&load, &o, restarts, peak_rss, t0.elapsed());
    drop(server);
    if failures.is_empty() {
        println!("soak: all checks passed");
    } else {
        for f in &failures {
            println!("soak: FAILED: {f}");
        }
        std::process::exit(1);
    }
}

/// The descriptors and threads of a warm, idle server: after one run (the simulation's thread
/// pool exists then) and past tokio's keep-alive of idle blocking threads (10 s). Every
/// instance after a restart has the same settings, so the same idle figures.
fn warm_baseline(server: &Server) -> Sample {
    let id = server.submit(&small_run(300, 0.5, 1.0));
    server.wait_done(&id, Duration::from_secs(60));
    std::thread::sleep(Duration::from_secs(12));
    let b = sample(server);
    println!(
        "soak: warm idle baseline {} fds, {} threads",
        b.fds, b.threads
    );
    b
}

/// The checks after the load: the queue drains, descriptors and threads return to their
/// baseline within [`SETTLE`], and every completed run reads back with its checksums.
fn check_end(load: &Load, server: &Server, baseline: Sample, stopped: Instant) -> Vec<String> {
    let mut failures = Vec::new();
    let drained = loop {
        let h = health(load);
        if h.as_ref()
            .is_some_and(|h| h["running"] == 0 && h["queued"] == 0 && h["stream_clients"] == 0)
        {
            break true;
        }
        if stopped.elapsed() > Duration::from_secs(120) {
            break false;
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    if !drained {
        failures.push(format!(
            "the queue did not drain within 120 s: {:?}",
            health(load)
        ));
    }
    let settle_from = Instant::now();
    let settled = loop {
        let now = sample(server);
        if now.fds <= baseline.fds && now.threads <= baseline.threads {
            break Ok(settle_from.elapsed());
        }
        if settle_from.elapsed() > SETTLE {
            break Err(now);
        }
        std::thread::sleep(Duration::from_millis(250));
    };
    match settled {
        Ok(d) => println!(
            "soak: back at the baseline ({} fds, {} threads) {:.1} s after the queue drained",
            baseline.fds,
            baseline.threads,
            d.as_secs_f64()
        ),
        Err(now) => failures.push(format!(
            "{} fds and {} threads {} s after the load, baseline {} and {}",
            now.fds,
            now.threads,
            SETTLE.as_secs(),
            baseline.fds,
            baseline.threads
        )),
    }
    let completed = load.tally.completed.lock().unwrap().clone();
    for (id, sums) in &completed {
        match checksums(load, id) {
            Some(now) if &now == sums => {}
            Some(_) => failures.push(format!("run {id}: its files changed since it completed")),
            None => failures.push(format!("run {id}: completed, but its files cannot be read")),
        }
    }
    failures
}

fn report(load: &Load, o: &Options, restarts: u64, peak_rss_kib: u64, took: Duration) {
    let t = &load.tally;
    let n = |a: &AtomicU64| a.load(Ordering::Relaxed);
    let states = load
        .call("GET", "/api/runs", &[], None)
        .map(|r| r.json())
        .unwrap_or(Value::Null);
    let mut by_state: BTreeMap<String, usize> = BTreeMap::new();
    for r in states["runs"].as_array().into_iter().flatten() {
        *by_state
            .entry(r["state"].as_str().unwrap_or("?").to_string())
            .or_default() += 1;
    }
    println!(
        "soak: {} s (asked {} s), seed {}",
        took.as_secs(),
        o.seconds,
        o.seed
    );
    println!(
        "soak: requests {} (5xx: {}), connections refused during restarts {}",
        n(&t.requests),
        t.server_errors.lock().unwrap().len(),
        n(&t.refused_connections)
    );
    println!(
        "soak: runs submitted {}, invalid refused {}, queue full (503) {}, cancels {}, deletes {}",
        n(&t.submitted),
        n(&t.invalid_refused),
        n(&t.queue_full),
        n(&t.cancels),
        n(&t.deletes)
    );
    println!(
        "soak: runs at the end by state {by_state:?}; completed runs checked {}",
        t.completed.lock().unwrap().len()
    );
    println!(
        "soak: stream sessions {} ({} never read), Range requests {}",
        n(&t.stream_sessions),
        n(&t.silent_sessions),
        n(&t.range_requests)
    );
    println!(
        "soak: restarts (kill -9) {restarts}, bytes received {} MB, peak RSS {} MiB",
        n(&t.bytes) / 1_000_000,
        peak_rss_kib / 1024
    );
}

//! The reliability cases of issue 16, replayed: no request or command line can hang the
//! server or the CLI, fill memory or the disk, or get an answer that is not JSON; every case
//! is bounded in time and sent to 127.0.0.1 only.

use serde_json::json;
use shellfrag_e2e::http::{get, post_json, raw_request};
use shellfrag_e2e::server::{binary, endless_run};
use shellfrag_e2e::{Server, TempDir};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs the CLI with `args`; panics if it has not exited within `limit`.
fn cli(args: &[&str], limit: Duration) -> (Output, Duration) {
    let t0 = Instant::now();
    let mut child = Command::new(binary())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn shellfrag");
    loop {
        if child.try_wait().expect("wait").is_some() {
            return (child.wait_with_output().expect("output"), t0.elapsed());
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("shellfrag {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// POSTs `cfg`, expects `status` and the error naming `field`; returns the message.
fn refused(s: &Server, cfg: serde_json::Value, status: u16, field: &str) -> String {
    let r = post_json(s.addr, "/api/runs", &cfg);
    assert_eq!(r.status, status, "{cfg} -> {}", r.text());
    let v = r.json();
    assert_eq!(v["field"], field, "{cfg} -> {v}");
    v["error"].as_str().unwrap().to_string()
}

#[test]
fn a_wave_speed_that_overflows_is_refused_at_once_not_run_for_ever() {
    // It used to spin at 100 % CPU with progress 0 for ever: `timeout 15` exited 124.
    let out = TempDir::new("hang");
    let dir = out.path().join("o");
    // With --force: the cost bound (an unbounded number of steps) is not what stops it.
    let (o, took) = cli(
        &[
            "run",
            "-q",
            "--force",
            "--set",
            "nodes=100",
            "--set",
            "young=1e15",
            "--set",
            "density=1e-320",
            "--out",
            dir.to_str().unwrap(),
        ],
        Duration::from_secs(15),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("density: young / density"),
        "{}",
        stderr(&o)
    );
    assert!(took < Duration::from_secs(5), "{took:?}");
    let data = TempDir::new("hang-serve");
    let s = Server::start(data.path(), &[]);
    let m = refused(
        &s,
        json!({"nodes": 100, "young": 1e15, "density": 1e-320}),
        422,
        "density",
    );
    assert!(m.len() < 160, "{m}");
    s.assert_healthy();
}

#[test]
fn runs_that_would_fill_memory_or_the_disk_or_never_end_are_refused_naming_the_field() {
    let data = TempDir::new("cost");
    let s = Server::start(data.path(), &[]);
    // A series row per step: 1.5 GB of RSS in 9.5 s before.
    let m = refused(
        &s,
        json!({"nodes": 4, "dt_fraction": 1e-9, "sample_interval": 1e-12,
               "loading": {"kind": "impact", "energy_ratio": 0}}),
        422,
        "dt_fraction",
    );
    assert!(m.contains("--max-steps"), "{m}");
    // 653k steps in 15 s to reach progress 9e-318.
    refused(
        &s,
        json!({"nodes": 100, "dt_fraction": 1e-320}),
        422,
        "dt_fraction",
    );
    // A recording of 245 GB at the server's max_time.
    let m = refused(
        &s,
        json!({"nodes": 20000, "max_time": 1000, "record": true, "record_interval": 1e-9}),
        422,
        "record_interval",
    );
    assert!(m.contains("--max-recording-bytes"), "{m}");
    let m = refused(
        &s,
        // (A row per step at most: 1000 R/c is about 3.8 x 10^5 steps at 4 x 10^4 nodes.)
        json!({"nodes": 40000, "max_time": 1000, "sample_interval": 1e-5}),
        422,
        "sample_interval",
    );
    assert!(m.contains("--max-series-rows"), "{m}");
    // The defaults and a README-sized run pass.
    s.submit_springs(&json!({"nodes": 500, "max_time": 0.5}));
    let health = get(s.addr, "/api/health").json();
    assert_eq!(health["limits"]["max_steps"], 10_000_000);
    assert_eq!(health["limits"]["max_series_rows"], 200_000);
    assert_eq!(health["limits"]["max_recording_bytes"], 4u64 << 30);
}

#[test]
fn a_run_over_the_bound_once_its_mesh_is_built_fails_before_its_first_step() {
    // Uniform placement has short bonds: the real step is about 4x below the estimate, so
    // the POST passes (about 900 steps estimated) and the exact check refuses (about 3700).
    let data = TempDir::new("exact");
    let s = Server::start(data.path(), &["--max-steps", "2000"]);
    let id = s.submit_springs(
        &json!({"nodes": 1000, "placement": "uniform", "max_time": 5,
                              "loading": {"kind": "impact", "energy_ratio": 0}}),
    );
    let st = s.wait_done(&id, Duration::from_secs(60));
    assert_eq!(st["state"], "failed", "{st}");
    let e = st["error"].as_str().unwrap();
    assert!(
        e.starts_with("max_time: ") && e.contains("--max-steps"),
        "{e}"
    );
    assert!(st["result"].is_null(), "{st}");
}

#[test]
fn the_cli_checks_out_and_the_cost_before_it_simulates() {
    let tmp = TempDir::new("cli");
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    // A run of hours: refused at once, before any step.
    let (o, took) = cli(
        &[
            "run",
            "-q",
            "--set",
            "nodes=200000",
            "--set",
            "max_time=1000",
            "--out",
            file.to_str().unwrap(),
        ],
        Duration::from_secs(20),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--out"), "{}", stderr(&o));
    assert!(took < Duration::from_secs(5), "{took:?}");
    let out = tmp.path().join("o");
    // A bound of about 250k series rows (one per step of the paper's springs), over the
    // default 200k; with --force it runs, and its quiet stop ends it long before max_time.
    let springs = shellfrag_e2e::server::springs_config_path();
    let args = [
        "run",
        "-q",
        "--config",
        springs.to_str().unwrap(),
        "--set",
        "nodes=50",
        "--set",
        "max_time=6000",
        "--set",
        "sample_interval=1e-7",
        "--out",
        out.to_str().unwrap(),
    ];
    let (o, _) = cli(&args, Duration::from_secs(20));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("pass --force"), "{}", stderr(&o));
    assert!(!out.join("summary.json").exists());
    let mut forced = args.to_vec();
    forced.push("--force");
    let (o, _) = cli(&forced, Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(out.join("summary.json").is_file());
}

#[test]
fn every_error_is_json_and_numbers_are_short() {
    let data = TempDir::new("json");
    let s = Server::start(data.path(), &[]);
    for path in [
        "/api/runs/%ff",
        "/api/",
        "/api/runs/%ff/series",
        "/api/nope",
    ] {
        let r = get(s.addr, path);
        assert_eq!(r.status, 404, "{path}");
        assert_eq!(r.header("content-type"), Some("application/json"), "{path}");
        assert!(r.json()["error"].is_string(), "{path}");
    }
    let r = raw_request(
        s.addr,
        b"POST /api/runs HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Length: 29\r\n\r\n{\"nodes\": 10, \"nodes\": 4000000}",
    );
    assert_eq!(r.status, 400, "{}", r.text());
    assert!(r.json()["error"]
        .as_str()
        .unwrap()
        .contains("duplicate key `nodes`"));
    let m = refused(&s, json!({"radius": 1e300}), 422, "radius");
    assert_eq!(m, "must be in (0, 1000000000], got 1e300");
    let m = refused(&s, json!({"damping": -1e-300}), 422, "damping");
    assert_eq!(m, "must be in [0, 1], got -1e-300");
    let (o, _) = cli(&["serve", "--max-clients", "0"], Duration::from_secs(10));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--max-clients: must be at least 1"));
}

#[test]
fn a_cancelled_run_reports_how_far_it_got() {
    let data = TempDir::new("progress");
    let s = Server::start(data.path(), &[]);
    let id = s.submit(&endless_run(2000));
    s.wait_running(&id, Duration::from_secs(30));
    std::thread::sleep(Duration::from_millis(300));
    let r = shellfrag_e2e::request(s.addr, "DELETE", &format!("/api/runs/{id}"), None);
    assert_eq!(r.status, 200, "{}", r.text());
    let st = s.wait_done(&id, Duration::from_secs(10));
    assert_eq!(st["state"], "cancelled");
    let p = st["progress"].as_f64().unwrap();
    assert!(p > 0.0 && p < 0.5, "progress {p}");
}

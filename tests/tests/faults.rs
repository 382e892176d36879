//! Faults: kill -9 mid-run and mid-recording then a restart, a second server on the same
//! data directory, signals during a run, slow and idle connections, and random bytes from
//! stream clients. Each case is bounded in time and sent to 127.0.0.1 only.

use serde_json::json;
use shellfrag_e2e::client::connect;
use shellfrag_e2e::http::get;
use shellfrag_e2e::server::{binary, endless_run, half_written_files, small_run};
use shellfrag_e2e::{Server, TempDir};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::Command;
use std::time::{Duration, Instant};
use tungstenite::Message;

#[test]
fn kill_9_mid_run_and_mid_recording_loses_nothing_finished_and_serves_nothing_half_written() {
    let data = TempDir::new("kill9");
    let mut s = Server::start(data.path(), &["--max-concurrent", "2"]);
    let done = s.submit(&small_run(800, 3.0, 1.2));
    assert_eq!(
        s.wait_done(&done, Duration::from_secs(60))["state"],
        "completed"
    );
    let before: Vec<_> = ["", "/fragments", "/series"]
        .iter()
        .map(|p| get(s.addr, &format!("/api/runs/{done}{p}")))
        .collect();
    let mut recording = endless_run(3000);
    recording["record"] = json!(true);
    let recording = s.submit(&recording);
    let plain = s.submit(&endless_run(3000));
    s.wait_running(&recording, Duration::from_secs(30));
    s.wait_running(&plain, Duration::from_secs(30));
    // Past one progress save (every 2 s).
    std::thread::sleep(Duration::from_millis(2600));
    let run_dir = |id: &str| data.path().join("runs").join(id);
    s.signal_and_wait("KILL", Duration::from_secs(10));
    assert!(run_dir(&recording).join("recording.rrd.partial").is_file());
    // As if the kill had come in the middle of an atomic write.
    std::fs::write(run_dir(&done).join(".state.json.tmp4242"), b"{\"id\": ").unwrap();

    let s = Server::start(data.path(), &[]);
    for (k, p) in ["", "/fragments", "/series"].iter().enumerate() {
        let r = get(s.addr, &format!("/api/runs/{done}{p}"));
        assert_eq!(r.status, 200, "{p}: {}", r.text());
        if k > 0 {
            assert_eq!(r.body, before[k].body, "{p} changed across the restart");
        }
    }
    assert_eq!(s.run_status(&done)["state"], "completed");
    for id in [&recording, &plain] {
        let st = s.run_status(id);
        assert_eq!(st["state"], "failed", "{st}");
        assert_eq!(st["error"], "server stopped", "{st}");
        let p = st["progress"].as_f64().unwrap();
        assert!(p > 0.0 && p < 1.0, "progress {p} of a run killed mid-way");
        assert_eq!(st["has_recording"], false, "{st}");
        let r = get(s.addr, &format!("/api/runs/{id}/recording.rrd"));
        assert_eq!(r.status, 404, "a half-written recording was served");
    }
    for id in [&done, &recording, &plain] {
        assert_eq!(
            half_written_files(&run_dir(id)),
            Vec::<String>::new(),
            "{id}"
        );
    }
}

#[test]
fn a_second_server_on_the_same_data_directory_is_refused_and_changes_nothing() {
    let data = TempDir::new("lock");
    let s = Server::start(data.path(), &[]);
    let id = s.submit(&endless_run(2000));
    s.wait_running(&id, Duration::from_secs(30));
    let t0 = Instant::now();
    let o = Command::new(binary())
        .args([
            "serve",
            "--addr",
            "127.0.0.1:0",
            "--no-npm-install",
            "--data-dir",
        ])
        .arg(data.path())
        .arg("--web-dir")
        .arg(data.path())
        .output()
        .expect("run a second server");
    assert!(t0.elapsed() < Duration::from_secs(10));
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("another shellfrag server"), "{err}");
    assert_eq!(s.run_status(&id)["state"], "running");
    let state: serde_json::Value = serde_json::from_slice(
        &std::fs::read(data.path().join("runs").join(&id).join("state.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        state["state"], "running",
        "the second server rewrote {state}"
    );
}

#[test]
fn sigterm_ends_a_running_server_and_a_second_signal_ends_it_at_once() {
    let data = TempDir::new("term");
    let mut s = Server::start(data.path(), &[]);
    let id = s.submit(&endless_run(2000));
    s.wait_running(&id, Duration::from_secs(30));
    let t0 = Instant::now();
    let st = s.signal_and_wait("TERM", Duration::from_secs(25));
    assert!(st.success(), "{st:?}");
    assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
    let state = std::fs::read_to_string(data.path().join("runs").join(&id).join("state.json"));
    assert!(state.unwrap().contains("\"cancelled\""));

    // While a large mesh is being built (seconds) the first signal waits for it; the second
    // exits at once.
    let mut s = Server::start(data.path(), &["--max-nodes", "400000"]);
    let big = s.submit_springs(&json!({"nodes": 400000, "max_time": 1}));
    let t0 = Instant::now();
    while s.run_status(&big)["state"] != "running" {
        assert!(t0.elapsed() < Duration::from_secs(30));
        std::thread::sleep(Duration::from_millis(10));
    }
    let pid = s.pid().to_string();
    Command::new("kill").args(["-TERM", &pid]).status().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let t1 = Instant::now();
    let st = s.signal_and_wait("TERM", Duration::from_secs(25));
    assert!(t1.elapsed() < Duration::from_secs(2), "{:?}", t1.elapsed());
    assert_eq!(st.code(), Some(130), "{}", s.log());
}

/// Whether the server closed `c` within `limit` (reads until EOF or an error).
fn closed_within(mut c: &TcpStream, limit: Duration) -> bool {
    c.set_read_timeout(Some(limit)).unwrap();
    let mut buf = [0u8; 4096];
    loop {
        match c.read(&mut buf) {
            Ok(0) => return true,
            Ok(_) => continue,
            Err(e) => return e.kind() == std::io::ErrorKind::ConnectionReset,
        }
    }
}

#[test]
fn slow_and_idle_connections_are_closed_and_open_ones_are_bounded() {
    let data = TempDir::new("conn");
    let s = Server::start(
        data.path(),
        &["--header-timeout", "1", "--max-connections", "20"],
    );
    let open = || TcpStream::connect(s.addr).unwrap();
    let mut half = open();
    half.write_all(b"GET /api/health HTTP/1.1\r\nHost: x\r\n")
        .unwrap();
    let mut idle = open();
    idle.write_all(b"GET /api/health HTTP/1.1\r\nHost: x\r\n\r\n")
        .unwrap();
    let t0 = Instant::now();
    assert!(closed_within(&half, Duration::from_secs(5)));
    assert!(closed_within(&idle, Duration::from_secs(5)));
    assert!(t0.elapsed() < Duration::from_secs(4), "{:?}", t0.elapsed());

    // 30 at once: 20 are kept (for the header timeout), 10 closed at once.
    let many: Vec<TcpStream> = (0..30).map(|_| open()).collect();
    std::thread::sleep(Duration::from_millis(300));
    let closed = many
        .iter()
        .filter(|c| closed_within(c, Duration::from_millis(20)))
        .count();
    assert_eq!(closed, 10);
    drop(many);
    std::thread::sleep(Duration::from_millis(200));
    s.assert_healthy();
}

/// xorshift64*: reproducible random bytes without a dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next() as u8).collect()
    }
}

/// Random text messages (JSON-like and not), binary messages and raw bytes after the
/// handshake, for a bounded time: every session ends with a close or an error reply, and the
/// server keeps streaming and answering.
#[test]
fn random_bytes_from_stream_clients_never_hurt_the_server() {
    let data = TempDir::new("wsfuzz");
    let s = Server::start(data.path(), &[]);
    let id = s.submit(&endless_run(1000));
    s.wait_running(&id, Duration::from_secs(30));
    let seed = 0x5eed_0016_u64;
    let mut rng = Rng(seed);
    let pieces = [
        "{", "}", "\"fps\"", ":", "30", "-1", "1e400", "[", "]", ",", "null", "\"x\"",
    ];
    let t0 = Instant::now();
    let mut sessions = 0;
    while t0.elapsed() < Duration::from_secs(8) && sessions < 40 {
        sessions += 1;
        let mut ws = connect(s.addr, &id, "fps=5").expect("connect");
        for _ in 0..(rng.next() % 20) {
            let msg = match rng.next() % 4 {
                0 => Message::text(
                    (0..rng.next() % 12)
                        .map(|_| pieces[(rng.next() % pieces.len() as u64) as usize])
                        .collect::<String>(),
                ),
                1 => Message::text(String::from_utf8_lossy(&rng.bytes(64)).to_string()),
                2 => {
                    let n = (rng.next() % 256) as usize;
                    Message::Binary(rng.bytes(n).into())
                }
                _ => Message::Ping(rng.bytes(8).into()),
            };
            if ws.send(msg).is_err() {
                break;
            }
        }
        let _ = ws.close(None);
        // Raw garbage where frames should be.
        let mut raw = TcpStream::connect(s.addr).unwrap();
        let key = "dGhlIHNhbXBsZSBub25jZQ==";
        let head = format!(
            "GET /api/runs/{id}/stream HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n"
        );
        raw.write_all(head.as_bytes()).unwrap();
        // Reserved bits set in the first frame: a protocol error whatever follows.
        let n = 16 + (rng.next() % 4096) as usize;
        let mut garbage = rng.bytes(n);
        garbage[0] |= 0x70;
        let _ = raw.write_all(&garbage);
        assert!(
            closed_within(&raw, Duration::from_secs(35)),
            "seed {seed:#x}"
        );
    }
    s.assert_healthy();
    assert_eq!(s.run_status(&id)["state"], "running", "seed {seed:#x}");
    let mut ws = connect(s.addr, &id, "fps=5").expect("connect after the fuzzing");
    assert!(matches!(ws.read(), Ok(Message::Text(_))), "no hello");
}

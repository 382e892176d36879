//! Bad input of every kind gets its documented status or close code, and the server keeps
//! serving (docs/api.md, docs/protocol.md).

use serde_json::json;
use shellfrag_e2e::client::{connect, follow};
use shellfrag_e2e::http::{get, raw_request, request};
use shellfrag_e2e::server::{endless_run, small_run};
use shellfrag_e2e::{Server, TempDir};
use std::io::{Read, Write};
use std::time::Duration;
use tungstenite::Message;

fn post_raw(s: &Server, body: &[u8]) -> shellfrag_e2e::Resp {
    request(s.addr, "POST", "/api/runs", Some(body))
}

fn expect(s: &Server, body: &[u8], status: u16, field: Option<&str>) {
    let r = post_raw(s, body);
    assert_eq!(
        r.status,
        status,
        "body {:?} -> {}",
        String::from_utf8_lossy(&body[..body.len().min(120)]),
        r.text()
    );
    let v = r.json();
    assert!(v["error"].is_string(), "{v}");
    if let Some(f) = field {
        assert_eq!(
            v["field"],
            f,
            "body {:?}: {v}",
            String::from_utf8_lossy(body)
        );
    }
}

#[test]
fn bad_configs_get_400_422_413() {
    let dir = TempDir::new("bad");
    let s = Server::start(
        dir.path(),
        &["--max-body-bytes", "4096", "--max-nodes", "50000"],
    );
    // Malformed JSON, NaN / Infinity (not JSON), wrong top-level shapes: 400.
    for body in [
        &b"{"[..],
        b"",
        b"{\"nodes\": 3000,}",
        b"{\"radius\": NaN}",
        b"{\"radius\": Infinity}",
        b"{\"radius\": -Infinity}",
        b"nul",
        b"\xff\xfe\x00garbage",
    ] {
        expect(&s, body, 400, Some("config"));
    }
    for body in [&b"[]"[..], b"3", b"\"x\"", b"null"] {
        expect(&s, body, 400, Some("config"));
    }
    // Wrong types, unknown fields, values that do not fit the type: 400 naming the field.
    expect(&s, br#"{"nodes": "3000"}"#, 400, Some("nodes"));
    expect(&s, br#"{"nodes": 3000.5}"#, 400, Some("nodes"));
    expect(&s, br#"{"nodes": -5}"#, 400, Some("nodes"));
    expect(&s, br#"{"nodes": 1e400}"#, 400, None);
    expect(&s, br#"{"radius": "big"}"#, 400, Some("radius"));
    expect(&s, br#"{"record": 1}"#, 400, Some("record"));
    expect(&s, br#"{"nodez": 3000}"#, 400, Some("nodez"));
    expect(
        &s,
        br#"{"loading": {"kind": "explode"}}"#,
        400,
        Some("loading.kind"),
    );
    expect(&s, br#"{"loading": 5}"#, 400, Some("loading"));
    // Out of range (the config's own ranges and this server's limits): 422 naming the field.
    expect(&s, br#"{"radius": -1}"#, 422, Some("radius"));
    expect(&s, br#"{"radius": 1e300}"#, 422, Some("radius"));
    expect(&s, br#"{"nodes": 2}"#, 422, Some("nodes"));
    expect(&s, br#"{"nodes": 60000}"#, 422, Some("nodes"));
    expect(
        &s,
        br#"{"nodes": 18446744073709551615}"#,
        422,
        Some("nodes"),
    );
    expect(&s, br#"{"max_time": 5000}"#, 422, Some("max_time"));
    expect(&s, br#"{"max_time": 0}"#, 422, Some("max_time"));
    expect(&s, br#"{"dt_fraction": -0.1}"#, 422, Some("dt_fraction"));
    expect(
        &s,
        br#"{"breaking_strain": 2}"#,
        422,
        Some("breaking_strain"),
    );
    expect(
        &s,
        br#"{"loading": {"kind": "impact", "velocity": -3}}"#,
        422,
        Some("loading.velocity"),
    );
    expect(
        &s,
        br#"{"loading": {"kind": "pressure", "pressure": 1, "pressure_ratio": 1}}"#,
        422,
        Some("loading"),
    );
    // Oversize body: 413 (with and without a Content-Length that announces it).
    let big = format!("{{\"nodes\": 3000, \"pad\": \"{}\"}}", "x".repeat(10_000));
    expect(&s, big.as_bytes(), 413, None);
    let chunked = {
        let mut raw = b"POST /api/runs HTTP/1.1\r\nHost: x\r\nConnection: close\r\nTransfer-Encoding: chunked\r\n\r\n".to_vec();
        for _ in 0..4 {
            raw.extend_from_slice(b"800\r\n");
            raw.extend_from_slice(&[b' '; 0x800]);
            raw.extend_from_slice(b"\r\n");
        }
        raw.extend_from_slice(b"0\r\n\r\n");
        raw
    };
    let r = raw_request(s.addr, &chunked);
    assert_eq!(r.status, 413, "{}", r.text());
    // No run was created by any of this.
    assert_eq!(
        get(s.addr, "/api/runs").json()["runs"]
            .as_array()
            .unwrap()
            .len(),
        0
    );
    s.assert_healthy();
}

#[test]
fn unknown_ids_and_endpoints_get_404() {
    let dir = TempDir::new("ids");
    let s = Server::start(dir.path(), &[]);
    for path in [
        "/api/runs/nope",
        "/api/runs/1797236445116-eb7eb5",
        "/api/runs/..%2F..%2Fetc",
        "/api/runs/%00",
        "/api/runs/nope/fragments",
        "/api/runs/nope/recording.rrd",
        "/api/runs/nope/stream",
        "/api/nothing",
    ] {
        let r = get(s.addr, path);
        assert_eq!(r.status, 404, "{path}: {}", r.text());
        assert!(r.json()["error"].is_string(), "{path}");
    }
    let r = request(s.addr, "DELETE", "/api/runs/nope", None);
    assert_eq!(r.status, 404);
    let r = request(s.addr, "PUT", "/api/runs", Some(b"{}"));
    assert_eq!(r.status, 405);
    assert!(r.json()["error"].is_string());
    // Fragments of a run that is still running: 409.
    let id = s.submit(&endless_run(3000));
    s.wait_running(&id, Duration::from_secs(60));
    let r = get(s.addr, &format!("/api/runs/{id}/fragments"));
    assert_eq!(r.status, 409, "{}", r.text());
    assert_eq!(r.json()["state"], "running");
    // The stream endpoint without an upgrade, and with a bad fps: 400.
    let r = get(s.addr, &format!("/api/runs/{id}/stream"));
    assert_eq!(r.status, 400, "{}", r.text());
    for q in ["fps=0", "fps=121", "fps=abc", "fps=-1", "fps=1.5"] {
        let r = get(s.addr, &format!("/api/runs/{id}/stream?{q}"));
        assert_eq!(r.status, 400, "{q}: {}", r.text());
        assert_eq!(r.json()["field"], "fps");
    }
    assert!(matches!(
        connect(s.addr, &id, "fps=0"),
        Err(e) if e.contains("400")
    ));
    assert_eq!(
        request(s.addr, "DELETE", &format!("/api/runs/{id}"), None).status,
        200
    );
    s.assert_healthy();
}

#[test]
fn garbage_on_the_wire_and_the_websocket() {
    let dir = TempDir::new("ws");
    let s = Server::start(dir.path(), &[]);
    let id = s.submit(&endless_run(3000));
    s.wait_running(&id, Duration::from_secs(60));

    // Random text messages: an error reply each, the stream goes on; fps changes work.
    let mut ws = connect(s.addr, &id, "fps=20").unwrap();
    for t in [
        "hello",
        "{\"fps\": 0}",
        "{\"fps\": 1000}",
        "{\"fps\": \"x\"}",
        "{\"speed\": 3}",
        "[1,2,3]",
        "\u{1F600}\u{0}",
    ] {
        ws.send(Message::text(t)).unwrap();
    }
    ws.send(Message::text("{\"fps\": 60}")).unwrap();
    let mut errors = 0;
    let mut frames = 0;
    while errors < 7 || frames < 5 {
        match ws.read().unwrap() {
            Message::Text(t) => {
                let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
                if v["type"] == "error" {
                    assert!(v["error"].is_string());
                    errors += 1;
                }
            }
            Message::Binary(b) if b[0] == 2 => frames += 1,
            Message::Close(c) => panic!("closed early: {c:?}"),
            _ => {}
        }
    }
    // A binary message closes the connection with 1003.
    ws.send(Message::binary(vec![1u8, 2, 3, 4])).unwrap();
    let log = follow(ws);
    assert_eq!(log.close_code, Some(1003), "{log:?}");

    // Random bytes instead of WebSocket frames after a valid upgrade.
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    for round in 0..5 {
        let ws = connect(s.addr, &id, "fps=10").unwrap();
        let mut tcp = ws.into_inner();
        let junk: Vec<u8> = (0..(1000 + round * 3000)).map(|_| rnd() as u8).collect();
        let _ = tcp.write_all(&junk);
        tcp.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        // The server drops the connection (reads end) without hanging.
        let mut sink = vec![0u8; 1 << 16];
        let t0 = std::time::Instant::now();
        loop {
            match tcp.read(&mut sink) {
                Ok(0) | Err(_) => break,
                Ok(_) => assert!(t0.elapsed() < Duration::from_secs(10), "not dropped"),
            }
        }
    }
    // Random bytes instead of HTTP, and a half-sent request.
    for n in [1usize, 100, 5000] {
        let mut tcp = std::net::TcpStream::connect(s.addr).unwrap();
        let junk: Vec<u8> = (0..n).map(|_| rnd() as u8).collect();
        let _ = tcp.write_all(&junk);
        let _ = tcp.write_all(b"\r\n\r\n");
        tcp.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        let mut buf = Vec::new();
        let _ = tcp.read_to_end(&mut buf);
    }
    {
        let mut tcp = std::net::TcpStream::connect(s.addr).unwrap();
        let _ = tcp
            .write_all(b"POST /api/runs HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n\r\n{\"no");
        // dropped half way
    }
    // Oversized WebSocket text message: the connection is closed, the server stays up.
    let mut ws = connect(s.addr, &id, "fps=10").unwrap();
    let _ = ws.send(Message::text("x".repeat(200_000)));
    let log = follow(ws);
    assert!(log.end.is_none());

    // Still serving: a fresh run completes and streams cleanly.
    s.assert_healthy();
    assert_eq!(
        request(s.addr, "DELETE", &format!("/api/runs/{id}"), None).status,
        200
    );
    let id2 = s.submit(&small_run(2000, 1.0, 1.0));
    let log = shellfrag_e2e::watch(s.addr, &id2, 30);
    log.assert_clean();
    assert_eq!(log.close_code, Some(1000));
    assert!(log.end.is_some());
    let _ = json!({});
}

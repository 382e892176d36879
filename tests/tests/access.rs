//! Who may use the server: with `--token FILE` every `/api` route, the stream's WebSocket
//! upgrade and the downloads answer 401 without the token or with a wrong one, and work with
//! the right one as a bearer header, as the page's cookie from `POST /api/session`, and (on
//! recording.rrd only, for the Rerun viewer) as `?token=`. CORS headers appear only for the
//! origins of `--allow-origin`.

use shellfrag_e2e::client::{connect_with, follow};
use shellfrag_e2e::http::{request_with, Resp};
use shellfrag_e2e::server::{binary, small_run};
use shellfrag_e2e::{Server, TempDir};
use std::net::SocketAddr;
use std::path::Path;
use std::time::{Duration, Instant};

const TOKEN: &str = "e2e-token-0123456789abcdef";
const BEARER: &str = "Bearer e2e-token-0123456789abcdef";
const WRONG: &str = "Bearer e2e-token-0123456789abcdeX";

/// A server that needs [`TOKEN`] (from a file), with `extra` arguments.
fn guarded(dir: &Path, extra: &[&str]) -> Server {
    let file = dir.join("token");
    std::fs::write(&file, format!("{TOKEN}\n")).unwrap();
    let data = dir.join("data");
    let mut args = vec!["--token", file.to_str().unwrap()];
    args.extend_from_slice(extra);
    Server::start(&data, &args)
}

fn call(
    addr: SocketAddr,
    method: &str,
    path: &str,
    auth: Option<&str>,
    body: Option<&str>,
) -> Resp {
    let headers: Vec<(&str, &str)> = auth.map(|a| ("Authorization", a)).into_iter().collect();
    request_with(addr, method, path, &headers, body.map(str::as_bytes))
}

/// A refusal: 401, the JSON error naming the field `token`, and the bearer challenge.
fn assert_refused(r: &Resp, what: &str) {
    assert_eq!(r.status, 401, "{what}: {}", r.text());
    assert_eq!(r.json()["field"], "token", "{what}");
    assert_eq!(
        r.header("www-authenticate"),
        Some("Bearer realm=\"shellfrag\""),
        "{what}"
    );
}

/// Submits `cfg` with the token and waits until the run is done; its id.
fn finished_run(addr: SocketAddr, cfg: &serde_json::Value) -> String {
    let r = call(
        addr,
        "POST",
        "/api/runs",
        Some(BEARER),
        Some(&cfg.to_string()),
    );
    assert_eq!(r.status, 201, "{}", r.text());
    let id = r.json()["id"].as_str().unwrap().to_string();
    let t0 = Instant::now();
    loop {
        let s = call(addr, "GET", &format!("/api/runs/{id}"), Some(BEARER), None).json();
        if s["state"] == "completed" {
            return id;
        }
        assert!(s["state"] != "failed" && s["state"] != "cancelled", "{s}");
        assert!(t0.elapsed() < Duration::from_secs(60), "not done: {s}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A small run with a recording, finished; its id.
fn recorded_run(addr: SocketAddr) -> String {
    let mut cfg = small_run(600, 2.0, 1.2);
    cfg["record"] = serde_json::json!(true);
    finished_run(addr, &cfg)
}

#[test]
fn every_route_refuses_a_missing_or_wrong_token_and_serves_the_right_one() {
    let dir = TempDir::new("access");
    let s = guarded(dir.path(), &[]);
    let id = recorded_run(s.addr);
    let run = format!("/api/runs/{id}");
    let ok = |p: &str| (format!("{run}{p}"), 200);
    let mut routes: Vec<(String, u16)> = vec![
        ("/api/health".into(), 200),
        ("/api/schema".into(), 200),
        ("/api/runs".into(), 200),
        ("/api/sweeps".into(), 200),
        ("/api/sweeps/1798000000000-abcdef".into(), 404),
        (run.clone(), 200),
        ("/api/".into(), 404),
        ("/api/no-such-route".into(), 404),
    ];
    for p in [
        "/fragments",
        "/fragments.json",
        "/series",
        "/series.csv",
        "/figure3.svg",
        "/recording.rrd",
        "/summary.json",
        "/frames",
        "/frames/0",
    ] {
        routes.push(ok(p));
    }
    for (path, want) in &routes {
        assert_refused(&call(s.addr, "GET", path, None, None), path);
        assert_refused(&call(s.addr, "GET", path, Some(WRONG), None), path);
        let r = call(s.addr, "GET", path, Some(BEARER), None);
        assert_eq!(r.status, *want, "GET {path} with the token: {}", r.text());
    }

    // Writes: nothing happens without the token.
    let body = small_run(600, 1.0, 1.2).to_string();
    for auth in [None, Some(WRONG)] {
        assert_refused(
            &call(s.addr, "POST", "/api/runs", auth, Some(&body)),
            "POST",
        );
        assert_refused(&call(s.addr, "DELETE", &run, auth, None), "DELETE");
        let sweep = r#"{"field": "nodes", "values": [300], "seeds": [1]}"#;
        assert_refused(
            &call(s.addr, "POST", "/api/sweeps", auth, Some(sweep)),
            "POST a sweep",
        );
    }
    let list = call(s.addr, "GET", "/api/runs", Some(BEARER), None).json();
    assert_eq!(list["runs"].as_array().unwrap().len(), 1, "{list}");

    // The stream's upgrade.
    for auth in [None, Some(WRONG)] {
        let headers: Vec<(&str, &str)> = auth.map(|a| ("Authorization", a)).into_iter().collect();
        match connect_with(s.addr, &id, "fps=30", &headers) {
            Err(tungstenite::Error::Http(resp)) => assert_eq!(resp.status(), 401),
            Err(e) => panic!("upgrade without the token: {e}"),
            Ok(_) => panic!("upgrade without the token was accepted"),
        }
    }
    let ws = connect_with(s.addr, &id, "fps=30", &[("Authorization", BEARER)]).unwrap();
    let log = follow(ws);
    log.assert_clean();
    assert!(log.end.is_some() && log.frames > 0, "{:?}", log.end);

    // The page's files are public: the page must load to ask for the token.
    assert_eq!(call(s.addr, "GET", "/", None, None).status, 200);

    let r = call(s.addr, "DELETE", &run, Some(BEARER), None);
    assert_eq!(r.status, 204, "{}", r.text());
}

#[test]
fn the_page_trades_the_token_for_a_cookie_and_the_rerun_viewer_uses_the_query() {
    let dir = TempDir::new("access-cookie");
    let s = guarded(dir.path(), &[]);
    let id = recorded_run(s.addr);

    let session = |body: &str| call(s.addr, "POST", "/api/session", None, Some(body));
    assert_refused(
        &session(r#"{"token": "e2e-token-0123456789abcdeX"}"#),
        "wrong",
    );
    assert_eq!(session(r#"{"tokn": 1}"#).status, 400);
    let r = session(&format!(r#"{{"token": "{TOKEN}"}}"#));
    assert_eq!(r.status, 204, "{}", r.text());
    let cookie = r.header("set-cookie").expect("a cookie").to_string();
    for attr in ["HttpOnly", "SameSite=Strict", "Path=/api"] {
        assert!(cookie.contains(attr), "{cookie}");
    }
    let pair = cookie.split(';').next().unwrap().to_string();
    assert_eq!(pair, format!("shellfrag_token={TOKEN}"));
    let with_cookie =
        |path: &str, c: &str| request_with(s.addr, "GET", path, &[("Cookie", c)], None);
    assert_eq!(with_cookie("/api/runs", &pair).status, 200);
    assert_refused(
        &with_cookie("/api/runs", "shellfrag_token=e2e-token-0123456789abcdeX"),
        "wrong cookie",
    );
    let ws = connect_with(s.addr, &id, "fps=30", &[("Cookie", &pair)]).unwrap();
    let log = follow(ws);
    log.assert_clean();
    assert!(log.end.is_some());
    let out = call(s.addr, "DELETE", "/api/session", None, None);
    assert_eq!(out.status, 204);
    assert!(out.header("set-cookie").unwrap().contains("Max-Age=0"));

    // The Rerun viewer opens a URL: recording.rrd takes ?token=, with Range as before.
    let rrd = format!("/api/runs/{id}/recording.rrd?token={TOKEN}");
    let r = request_with(s.addr, "GET", &rrd, &[("Range", "bytes=0-9")], None);
    assert_eq!(r.status, 206, "{}", r.text());
    assert_eq!(r.body.len(), 10);
    assert_refused(
        &call(
            s.addr,
            "GET",
            &format!("/api/runs/{id}/recording.rrd?token=x{TOKEN}"),
            None,
            None,
        ),
        "wrong query token",
    );
    let csv = format!("/api/runs/{id}/series.csv?token={TOKEN}");
    assert_refused(
        &call(s.addr, "GET", &csv, None, None),
        "query token off recording.rrd",
    );
}

#[test]
fn cors_headers_appear_only_for_an_allowed_origin() {
    let dir = TempDir::new("access-cors");
    let closed = guarded(dir.path(), &[]);
    let from = |s: &Server, origin: &str| {
        let h = [("Origin", origin), ("Authorization", BEARER)];
        request_with(s.addr, "GET", "/api/health", &h, None)
    };
    let r = from(&closed, "https://ok.example");
    assert_eq!(r.status, 200);
    assert_eq!(r.header("access-control-allow-origin"), None);
    drop(closed);

    let dir = TempDir::new("access-cors-open");
    let open = guarded(dir.path(), &["--allow-origin", "https://ok.example"]);
    let r = from(&open, "https://ok.example");
    assert_eq!(
        r.header("access-control-allow-origin"),
        Some("https://ok.example")
    );
    assert_eq!(
        from(&open, "https://evil.example").header("access-control-allow-origin"),
        None
    );
    // The preflight carries no token; it is answered before the token is asked for.
    let pre = [
        ("Origin", "https://ok.example"),
        ("Access-Control-Request-Method", "POST"),
        (
            "Access-Control-Request-Headers",
            "authorization,content-type",
        ),
    ];
    let r = request_with(open.addr, "OPTIONS", "/api/runs", &pre, None);
    assert_eq!(r.status, 200, "{}", r.text());
    let allowed = r.header("access-control-allow-headers").unwrap_or("");
    assert!(allowed.contains("authorization"), "{allowed}");
}

#[test]
fn a_bad_token_setting_is_refused_at_start_naming_its_source() {
    let dir = TempDir::new("access-cli");
    let short = dir.path().join("short");
    std::fs::write(&short, "tooshort\n").unwrap();
    let serve = |args: &[&str], env: Option<&str>| {
        let mut c = std::process::Command::new(binary());
        c.arg("serve")
            .args(["--addr", "127.0.0.1:0", "--no-npm-install"])
            .args(args);
        c.arg("--data-dir").arg(dir.path().join("data"));
        match env {
            Some(v) => c.env("SHELLFRAG_TOKEN", v),
            None => c.env_remove("SHELLFRAG_TOKEN"),
        };
        c.output().unwrap()
    };
    let out = serve(&["--token", short.to_str().unwrap()], None);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--token: the token must be 16 to 4096 characters long"),
        "{err}"
    );
    let out = serve(&[], Some("bad;token;0123456789"));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("SHELLFRAG_TOKEN: the token may hold only"),
        "{err}"
    );
    let out = serve(&["--token", short.to_str().unwrap()], Some(TOKEN));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("not both"), "{err}");
    let out = serve(&["--allow-origin", "https://ok.example/path"], None);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--allow-origin:"), "{err}");
}

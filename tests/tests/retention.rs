//! Removing runs and serving their files: `DELETE` of a finished run removes it and its
//! directory (of an active one it cancels), `--max-data-bytes` removes the runs that finished
//! first and never a running one, and the recording is served with Range and conditional
//! requests (tower-http's ServeFile).

use shellfrag_e2e::http::{get, raw_request, request, Resp};
use shellfrag_e2e::server::{endless_run, small_run};
use shellfrag_e2e::{Server, TempDir};
use std::path::Path;
use std::time::{Duration, Instant};

const T: Duration = Duration::from_secs(60);

/// Ids of GET /api/runs, newest first.
fn listed(s: &Server) -> Vec<String> {
    let r = get(s.addr, "/api/runs");
    assert_eq!(r.status, 200, "{}", r.text());
    r.json()["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["id"].as_str().unwrap().to_string())
        .collect()
}

/// Run directories on disk, sorted (ids sort by creation).
fn on_disk(data: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(data.join("runs"))
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

fn bytes_under(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.metadata().unwrap().len())
        .sum()
}

#[test]
fn delete_cancels_an_active_run_and_removes_a_finished_one_with_its_files() {
    let data = TempDir::new("delete");
    let s = Server::start(data.path(), &[]);
    let done = s.submit(&small_run(500, 1.0, 1.0));
    assert_eq!(s.wait_done(&done, T)["state"], "completed");
    let dir = data.path().join("runs").join(&done);
    assert!(dir.join("summary.json").is_file());

    let d = request(s.addr, "DELETE", &format!("/api/runs/{done}"), None);
    assert_eq!(d.status, 204, "{}", d.text());
    assert!(d.body.is_empty());
    assert!(!dir.exists(), "the run directory is still there");
    assert_eq!(get(s.addr, &format!("/api/runs/{done}")).status, 404);
    assert!(!listed(&s).contains(&done));
    let again = request(s.addr, "DELETE", &format!("/api/runs/{done}"), None);
    assert_eq!(again.status, 404, "{}", again.text());
    assert_eq!(again.json()["field"], "id");

    // A running run: the first DELETE cancels it (its files stay), the second removes it.
    let live = s.submit(&endless_run(2000));
    s.wait_running(&live, T);
    let d = request(s.addr, "DELETE", &format!("/api/runs/{live}"), None);
    assert_eq!(d.status, 200, "{}", d.text());
    assert_eq!(d.json()["state"], "cancelled");
    assert!(data
        .path()
        .join("runs")
        .join(&live)
        .join("summary.json")
        .is_file());
    let d = request(s.addr, "DELETE", &format!("/api/runs/{live}"), None);
    assert_eq!(d.status, 204, "{}", d.text());
    assert!(
        on_disk(data.path()).is_empty(),
        "{:?}",
        on_disk(data.path())
    );
    s.assert_healthy();
}

/// Polls until GET /api/runs lists exactly `want` (newest first) and the data directory holds
/// exactly their directories (the limit is enforced just after a run ends).
fn wait_kept(s: &Server, want: &[&String]) {
    let listed_want: Vec<String> = want.iter().map(|s| s.to_string()).collect();
    let mut disk_want = listed_want.clone();
    disk_want.sort();
    let t0 = Instant::now();
    while listed(s) != listed_want || on_disk(&s.data_dir) != disk_want {
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "listed {:?}, on disk {:?}, want {listed_want:?}; log: {}",
            listed(s),
            on_disk(&s.data_dir),
            s.log()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn max_data_bytes_removes_the_runs_that_finished_first_and_never_a_running_one() {
    let data = TempDir::new("retention");
    // One run's size, measured without a limit; then a limit that holds two such runs.
    let first = {
        let s = Server::start(data.path(), &[]);
        let id = s.submit(&small_run(500, 1.0, 1.0));
        assert_eq!(s.wait_done(&id, T)["state"], "completed");
        id
    };
    let one = bytes_under(&data.path().join("runs").join(&first));
    assert!(one > 1000, "a run of {one} bytes");
    let limit = (one * 5 / 2).to_string();
    let s = Server::start(
        data.path(),
        &["--max-concurrent", "2", "--max-data-bytes", &limit],
    );
    assert_eq!(
        get(s.addr, "/api/health").json()["limits"]["max_data_bytes"],
        one * 5 / 2
    );
    assert_eq!(
        listed(&s),
        vec![first.clone()],
        "one run is under the limit"
    );
    let running = s.submit(&endless_run(2000));
    s.wait_running(&running, T);
    let mut done = vec![first];
    for _ in 0..3 {
        let id = s.submit(&small_run(500, 1.0, 1.0));
        assert_eq!(s.wait_done(&id, T)["state"], "completed");
        done.push(id);
    }
    // Four finished runs of about `one` bytes each under a limit of 2.5: the two that
    // finished first are gone, from the list and from the disk; the running one stays.
    wait_kept(&s, &[&done[3], &done[2], &running]);
    assert_eq!(s.run_status(&running)["state"], "running");
    let log = s.log();
    assert!(
        log.contains("over --max-data-bytes"),
        "the removal is not logged: {log}"
    );
    assert_eq!(
        request(s.addr, "DELETE", &format!("/api/runs/{running}"), None).status,
        200
    );
}

#[test]
fn a_bad_max_data_bytes_names_the_flag() {
    let data = TempDir::new("retention-flag");
    let o = std::process::Command::new(shellfrag_e2e::server::binary())
        .args(["serve", "--max-data-bytes", "0", "--data-dir"])
        .arg(data.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--max-data-bytes: must be at least 1"),
        "{err}"
    );
}

fn get_with(s: &Server, path: &str, header: &str) -> Resp {
    raw_request(
        s.addr,
        format!(
            "GET {path} HTTP/1.1\r\nHost: {}\r\nConnection: close\r\n{header}\r\n\r\n",
            s.addr
        )
        .as_bytes(),
    )
}

#[test]
fn the_recording_is_served_with_ranges_and_conditional_requests() {
    let data = TempDir::new("rrd-range");
    let s = Server::start(data.path(), &[]);
    let mut cfg = small_run(500, 1.0, 1.0);
    cfg["record"] = serde_json::json!(true);
    let id = s.submit(&cfg);
    let st = s.wait_done(&id, T);
    assert_eq!(st["has_recording"], true, "{st}");
    let path = format!("/api/runs/{id}/recording.rrd");
    let file = std::fs::read(data.path().join("runs").join(&id).join("recording.rrd")).unwrap();
    assert!(file.len() > 200);

    let full = get(s.addr, &path);
    assert_eq!(full.status, 200);
    assert_eq!(full.body, file);
    assert_eq!(
        full.header("content-type"),
        Some("application/octet-stream")
    );
    assert_eq!(
        full.header("content-disposition"),
        Some(format!("attachment; filename=\"shellfrag-{id}.rrd\"").as_str())
    );
    assert_eq!(full.header("accept-ranges"), Some("bytes"));
    let modified = full
        .header("last-modified")
        .expect("Last-Modified")
        .to_string();

    let part = get_with(&s, &path, "Range: bytes=100-199");
    assert_eq!(part.status, 206, "{}", part.text());
    assert_eq!(part.body, file[100..200]);
    assert_eq!(
        part.header("content-range"),
        Some(format!("bytes 100-199/{}", file.len()).as_str())
    );
    let tail = get_with(&s, &path, "Range: bytes=-50");
    assert_eq!(tail.status, 206);
    assert_eq!(tail.body, file[file.len() - 50..]);
    let past = get_with(&s, &path, &format!("Range: bytes={}-", file.len() + 10));
    assert_eq!(past.status, 416);

    let same = get_with(&s, &path, &format!("If-Modified-Since: {modified}"));
    assert_eq!(same.status, 304, "{}", same.text());
    assert!(same.body.is_empty());
    let old = "Fri, 09 Aug 1996 14:21:40 GMT";
    assert_eq!(
        get_with(&s, &path, &format!("If-Modified-Since: {old}")).status,
        200
    );
    assert_eq!(
        get_with(&s, &path, &format!("If-Unmodified-Since: {old}")).status,
        412
    );
    // A run without a recording: the API's JSON 404, not ServeFile's empty one.
    let plain = s.submit(&small_run(500, 1.0, 1.0));
    s.wait_done(&plain, T);
    let r = get(s.addr, &format!("/api/runs/{plain}/recording.rrd"));
    assert_eq!(r.status, 404);
    assert!(r.json()["error"].as_str().unwrap().contains("no recording"));
}

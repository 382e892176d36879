//! Sweeps as a resource against the real server: create, progress, the runs as ordinary runs,
//! the analysis, cancel, a kill and a restart that resumes, bad input, and CLI sweep files
//! imported.

use serde_json::{json, Value};
use shellfrag_e2e::client::{compare_with_fragments, watch};
use shellfrag_e2e::http::{get, post_json, request};
use shellfrag_e2e::server::{binary, endless_run, springs};
use shellfrag_e2e::{Server, TempDir};
use std::time::{Duration, Instant};

const T: Duration = Duration::from_secs(120);

/// The paper's springs on `nodes` nodes, stopped after `max_time` R/c (about 0.3 s a run at
/// 400 nodes and 6 R/c).
fn tiny_base(nodes: usize, max_time: f64) -> Value {
    springs(&json!({"nodes": nodes, "max_time": max_time, "quiet_time": max_time}))
}

fn sweep_of(base: Value, values: &[f64], seeds: &[u64]) -> Value {
    json!({"base": base, "field": "loading.energy_ratio", "values": values, "seeds": seeds})
}

fn create(s: &Server, body: &Value) -> String {
    let r = post_json(s.addr, "/api/sweeps", body);
    assert_eq!(r.status, 201, "POST /api/sweeps: {}", r.text());
    let id = r.json()["id"].as_str().unwrap().to_string();
    assert_eq!(
        r.header("location"),
        Some(format!("/api/sweeps/{id}").as_str())
    );
    id
}

fn sweep(s: &Server, id: &str) -> Value {
    let r = get(s.addr, &format!("/api/sweeps/{id}"));
    assert_eq!(r.status, 200, "GET sweep {id}: {}", r.text());
    r.json()
}

/// Polls the sweep until `done` holds of it; returns every state seen.
fn wait_for(s: &Server, id: &str, done: impl Fn(&Value) -> bool) -> Vec<Value> {
    let t0 = Instant::now();
    let mut seen = Vec::new();
    loop {
        let v = sweep(s, id);
        let stop = done(&v);
        seen.push(v);
        if stop {
            return seen;
        }
        assert!(t0.elapsed() < T, "sweep {id}: {}", seen.last().unwrap());
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn count(v: &Value, state: &str) -> u64 {
    v["counts"][state].as_u64().unwrap()
}

#[test]
fn a_load_sweep_runs_its_points_as_runs_and_is_analysed() {
    let dir = TempDir::new("sweep-life");
    let s = Server::start(dir.path(), &["--max-concurrent", "1"]);
    let values = [0.6, 0.9, 1.2, 1.5, 2.0];
    let id = create(&s, &sweep_of(tiny_base(400, 6.0), &values, &[1, 2]));
    let seen = wait_for(&s, &id, |v| v["state"] == "completed");
    // The sweep keeps at most --max-concurrent of its runs queued or running.
    for v in &seen {
        assert!(count(v, "queued") + count(v, "running") <= 1, "{v}");
    }
    // The curve filled in run by run: some state showed part of the values.
    let partial = seen.iter().any(|v| {
        let n = v["curves"].as_array().unwrap().len();
        n > 0 && n < values.len()
    });
    assert!(partial, "no state between none and all values finished");
    let last = seen.last().unwrap();
    assert_eq!(
        (last["progress"].as_f64(), count(last, "completed")),
        (Some(1.0), 10)
    );
    let curves = last["curves"].as_array().unwrap();
    assert_eq!(curves.len(), 5);
    assert_eq!(curves[0]["value"], 0.6);
    assert_eq!(curves[0]["runs"], 2);
    // Below the springs' threshold the shell stays whole, above it it shatters.
    assert_eq!(curves[0]["m_max"][0], 1.0);
    assert!(
        curves[4]["m_max"][0].as_f64().unwrap() < 0.1,
        "{}",
        curves[4]
    );
    // The project's analysis, served once enough values are done.
    let analysis = &last["analysis"];
    assert_eq!(analysis["n_runs"], 10, "{}", last["analysis_note"]);
    let ds = &analysis["datasets"][0];
    assert_eq!(
        (ds["kind"].as_str(), ds["n_nodes"].as_u64()),
        (Some("impact"), Some(400))
    );
    assert!(
        ds["checks"].as_array().is_some_and(|c| !c.is_empty()),
        "{ds}"
    );
    assert_eq!(last["mass_distributions"].as_array().unwrap().len(), 5);
    // Each point's run is an ordinary run, with the point's config, and without replay frames.
    let points = last["points"].as_array().unwrap();
    assert_eq!(points.len(), 10);
    let p = &points[3];
    assert_eq!(
        (p["value"].as_f64(), p["seed"].as_u64()),
        (Some(0.9), Some(2))
    );
    let run = p["run"].as_str().unwrap();
    let r = s.run_status(run);
    assert_eq!(r["state"], "completed");
    assert_eq!(r["config"]["seed"], 2);
    assert_eq!(r["config"]["loading"]["energy_ratio"], 0.9);
    assert_eq!(p["m_max"], r["result"]["m_max_over_m_tot"]);
    assert_eq!(get(s.addr, &format!("/api/runs/{run}/frames")).status, 404);
    // Its stream replays its final state, byte for byte as any run's.
    let log = watch(s.addr, run, 30);
    log.assert_clean();
    assert_eq!(log.end.as_ref().unwrap()["summary"]["config"]["seed"], 2);
    let fragments = get(s.addr, &format!("/api/runs/{run}/fragments")).json();
    compare_with_fragments(&log, &fragments).unwrap();
    assert!(!s
        .data_dir
        .join("runs")
        .join(run)
        .join("frames.bin")
        .exists());
    assert_eq!(
        get(s.addr, "/api/runs").json()["runs"]
            .as_array()
            .unwrap()
            .len(),
        10
    );
    let list = get(s.addr, "/api/sweeps").json();
    assert_eq!(list["sweeps"][0]["id"], id.as_str());
    // A finished sweep is removed by DELETE; its runs stay.
    assert_eq!(
        request(s.addr, "DELETE", &format!("/api/sweeps/{id}"), None).status,
        204
    );
    assert_eq!(get(s.addr, &format!("/api/sweeps/{id}")).status, 404);
    assert!(!s.data_dir.join("sweeps").join(&id).exists());
    assert_eq!(s.run_status(run)["state"], "completed");
}

#[test]
fn a_sweep_over_nodes_gets_curves_only_and_a_cancel_stops_what_has_not_run() {
    let dir = TempDir::new("sweep-cancel");
    let s = Server::start(dir.path(), &["--max-concurrent", "1"]);
    let body =
        json!({"base": tiny_base(300, 4.0), "field": "nodes", "values": [300, 500], "seeds": [1]});
    let id = create(&s, &body);
    let v = wait_for(&s, &id, |v| v["state"] == "completed")
        .pop()
        .unwrap();
    assert!(v["analysis"].is_null());
    assert!(
        v["analysis_note"].as_str().unwrap().contains("curves only"),
        "{v}"
    );
    assert_eq!(v["curves"].as_array().unwrap().len(), 2);
    assert_eq!(v["points"][1]["n_nodes"], 500);

    let endless = endless_run(3000);
    let id = create(&s, &sweep_of(endless, &[0.1, 0.11, 0.12], &[1]));
    let v = wait_for(&s, &id, |v| count(v, "running") == 1)
        .pop()
        .unwrap();
    let running = v["points"][0]["run"].as_str().unwrap().to_string();
    // A running sweep's run streams live as any run does, until the cancel ends it.
    let live = std::thread::spawn({
        let (addr, running) = (s.addr, running.clone());
        move || watch(addr, &running, 30)
    });
    std::thread::sleep(Duration::from_millis(500));
    let r = request(s.addr, "DELETE", &format!("/api/sweeps/{id}"), None);
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json()["state"], "cancelled");
    assert_eq!(s.wait_done(&running, T)["state"], "cancelled");
    let log = live.join().unwrap();
    log.assert_clean();
    assert!(log.frames > 1, "live frames: {}", log.frames);
    assert_eq!(log.end.as_ref().unwrap()["state"], "cancelled");
    std::thread::sleep(Duration::from_millis(300));
    let v = sweep(&s, &id);
    assert_eq!(
        (count(&v, "not_submitted"), count(&v, "cancelled")),
        (2, 1),
        "{v}"
    );
    let health = get(s.addr, "/api/health").json();
    assert_eq!(
        health["queued"], 0,
        "nothing of the cancelled sweep is queued"
    );
    assert_eq!(
        request(s.addr, "DELETE", &format!("/api/sweeps/{id}"), None).status,
        204
    );
}

#[test]
fn a_killed_server_resumes_its_sweep_after_a_restart() {
    resumes_after("KILL", "server stopped");
}

#[test]
fn a_server_stopped_by_sigterm_resumes_its_sweep_after_a_restart() {
    resumes_after("TERM", "server shutting down");
}

/// Stops the server by `signal` while one of a sweep's runs is done and one runs, restarts it:
/// the finished run is kept, the stopped one (ended with `error`) runs again.
fn resumes_after(signal: &str, error: &str) {
    let dir = TempDir::new("sweep-resume");
    let mut s = Server::start(dir.path(), &["--max-concurrent", "1"]);
    let id = create(
        &s,
        &sweep_of(tiny_base(2000, 8.0), &[0.8, 1.2, 1.6], &[1, 2]),
    );
    let before = wait_for(&s, &id, |v| {
        count(v, "completed") >= 1 && count(v, "running") == 1
    })
    .pop()
    .unwrap();
    let kept: Vec<(usize, String)> = points_in(&before, "completed");
    let stopped: Vec<(usize, String)> = points_in(&before, "running");
    s.signal_and_wait(signal, Duration::from_secs(30));
    let s = Server::start(dir.path(), &["--max-concurrent", "1"]);
    let after = wait_for(&s, &id, |v| v["state"] == "completed")
        .pop()
        .unwrap();
    assert_eq!(count(&after, "completed"), 6, "{after}");
    let points = after["points"].as_array().unwrap();
    for (i, run) in &kept {
        assert_eq!(
            points[*i]["run"].as_str(),
            Some(run.as_str()),
            "kept its run"
        );
    }
    for (i, run) in &stopped {
        assert_ne!(points[*i]["run"].as_str(), Some(run.as_str()), "ran again");
        assert_eq!(s.run_status(run)["error"], error);
    }
    assert!(
        s.log().contains("resuming: 1 point(s) to run again"),
        "{}",
        s.log()
    );
}

/// The points (index, run) whose run is in `state`.
fn points_in(v: &Value, state: &str) -> Vec<(usize, String)> {
    v["points"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .filter(|(_, p)| p["state"] == state)
        .map(|(i, p)| (i, p["run"].as_str().unwrap().to_string()))
        .collect()
}

#[test]
fn bad_sweeps_are_refused_before_they_start_naming_the_field() {
    let dir = TempDir::new("sweep-bad");
    let s = Server::start(
        dir.path(),
        &["--max-nodes", "5000", "--max-sweep-runs", "6"],
    );
    let base = tiny_base(400, 6.0);
    let refused = |body: Value, status: u16, field: &str| {
        let r = post_json(s.addr, "/api/sweeps", &body);
        assert_eq!(r.status, status, "{body}: {}", r.text());
        assert_eq!(r.json()["field"], field, "{}", r.text());
        r.json()["error"].as_str().unwrap().to_string()
    };
    let mut unknown = sweep_of(base.clone(), &[1.0], &[1]);
    unknown["colour"] = json!("red");
    refused(unknown, 422, "colour");
    refused(sweep_of(base.clone(), &[], &[1]), 422, "values");
    refused(sweep_of(base.clone(), &[1.0], &[]), 422, "seeds");
    refused(
        json!({"field": "colour", "values": [1], "seeds": [1]}),
        422,
        "field",
    );
    let e = refused(sweep_of(base.clone(), &[1.0, 1.0], &[1]), 422, "values");
    assert!(e.contains("given twice"), "{e}");
    let e = refused(
        sweep_of(base.clone(), &[1.0, 2.0, 3.0, 4.0], &[1, 2]),
        422,
        "values",
    );
    assert!(
        e.contains("8 runs") && e.contains("--max-sweep-runs"),
        "{e}"
    );
    let e = refused(
        json!({"base": base, "field": "nodes", "values": [400, 9000], "seeds": [1]}),
        422,
        "values",
    );
    assert!(
        e.contains("at nodes = 9000") && e.contains("--max-nodes"),
        "{e}"
    );
    let mut long = base.clone();
    long["max_time"] = json!(1e6);
    refused(sweep_of(long, &[1.0], &[1]), 422, "base.max_time");
    refused(sweep_of(base.clone(), &[-1.0], &[1]), 422, "values");
    let r = request(s.addr, "POST", "/api/sweeps", Some(b"{\"field\": "));
    assert_eq!(r.status, 400, "{}", r.text());
    assert_eq!(get(s.addr, "/api/sweeps/1798000000000-abcdef").status, 404);
    // Nothing was started or written.
    assert_eq!(get(s.addr, "/api/sweeps").json()["sweeps"], json!([]));
    assert_eq!(get(s.addr, "/api/runs").json()["runs"], json!([]));
}

#[test]
fn cli_sweep_files_are_imported_with_their_rows() {
    let dir = TempDir::new("sweep-import");
    let files = TempDir::new("sweep-files");
    let config = files.path().join("base.json");
    std::fs::write(&config, tiny_base(300, 4.0).to_string()).unwrap();
    let out = std::process::Command::new(binary())
        .args([
            "sweep",
            "--kind",
            "impact",
            "--loads",
            "0.6,1.5",
            "--realizations",
            "2",
        ])
        .arg("--config")
        .arg(&config)
        .arg("--out")
        .arg(files.path().join("cli.csv"))
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let import = files.path().to_str().unwrap();
    let s = Server::start(dir.path(), &["--import", import]);
    let v = sweep(&s, "import-cli");
    assert_eq!(v["state"], "imported");
    assert_eq!(v["field"], "loading.energy_ratio");
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 4);
    assert!(points[0]["run"].is_null());
    assert_eq!(points[0]["row"]["load"], "0.6");
    assert_eq!(points[0]["row"]["n_nodes"], "300");
    assert_eq!(v["curves"].as_array().unwrap().len(), 2);
}

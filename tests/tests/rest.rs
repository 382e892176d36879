//! The REST life cycle, queueing past K, cancel, restart with persistence.

use serde_json::json;
use shellfrag_e2e::client::{compare_with_fragments, watch};
use shellfrag_e2e::http::{get, post_json, request};
use shellfrag_e2e::server::{endless_run, small_run};
use shellfrag_e2e::{Server, TempDir};
use std::time::{Duration, Instant};

const T: Duration = Duration::from_secs(60);

#[test]
fn rest_life_cycle() {
    let dir = TempDir::new("life");
    let s = Server::start(dir.path(), &[]);
    s.assert_healthy();
    let h = get(s.addr, "/api/health").json();
    assert_eq!(h["limits"]["max_nodes"], 200000);

    // The web page is served at /.
    let page = get(s.addr, "/");
    assert_eq!(page.status, 200);
    assert!(page.text().contains("<title>"));

    let r = post_json(s.addr, "/api/runs", &small_run(2000, 3.0, 1.0));
    assert_eq!(r.status, 201, "{}", r.text());
    let v = r.json();
    let id = v["id"].as_str().unwrap().to_string();
    assert_eq!(
        r.header("location"),
        Some(format!("/api/runs/{id}").as_str())
    );
    assert_eq!(v["links"]["stream"], format!("/api/runs/{id}/stream"));
    assert!(matches!(v["state"].as_str(), Some("queued" | "running")));

    let done = s.wait_done(&id, T);
    assert_eq!(done["state"], "completed", "{done}");
    assert_eq!(done["progress"], 1.0);
    assert!(done["error"].is_null());
    let summary = &done["summary"];
    assert_eq!(summary["n_nodes"], 2000);
    assert_eq!(summary["config"]["nodes"], 2000);
    assert!(summary["steps"].as_u64().unwrap() > 0);
    assert_eq!(done["config"]["max_time"], 3.0);

    let list = get(s.addr, "/api/runs").json();
    let runs = list["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 1);
    assert_eq!(runs[0]["id"], id.as_str());
    assert_eq!(runs[0]["state"], "completed");

    let f = get(s.addr, &format!("/api/runs/{id}/fragments"));
    assert_eq!(f.status, 200);
    let f = f.json();
    let ids = f["fragment_ids"].as_array().unwrap();
    assert_eq!(ids.len(), 2000);
    assert_eq!(
        f["broken_bonds"].as_array().unwrap().len() as u64,
        summary["broken_bonds"].as_u64().unwrap()
    );
    let total: f64 = f["fragments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["mass"].as_f64().unwrap())
        .sum();
    let m_tot = summary["natural_units"]["total_mass"].as_f64().unwrap();
    assert!((total - m_tot).abs() < 1e-6 * m_tot, "{total} vs {m_tot}");

    // Files on disk (state.json is written last, just after the run turned terminal).
    let rd = dir.path().join("runs").join(&id);
    wait_until_completed_on_disk(&rd);
    for name in [
        "config.json",
        "state.json",
        "summary.json",
        "series.csv",
        "fragments.json",
        "events.json",
        "figure3.svg",
    ] {
        assert!(rd.join(name).is_file(), "{name} missing");
    }
    assert!(std::fs::read_to_string(rd.join("series.csv"))
        .unwrap()
        .starts_with("t,kinetic"));

    // The Figure 3 picture: SVG, one Voronoi cell per node, captioned with the summary's
    // crack diagnostics.
    let pic = get(s.addr, &format!("/api/runs/{id}/figure3.svg"));
    assert_eq!(pic.status, 200);
    assert_eq!(pic.header("content-type"), Some("image/svg+xml"));
    let svg = pic.text();
    assert_eq!(svg.matches("<polygon").count(), 2000);
    let broken = summary["cracks"]["broken_fraction"].as_f64().unwrap();
    assert!(
        svg.contains(&format!("broken {broken:.3}")),
        "caption of {broken}"
    );
    assert_eq!(
        std::fs::read_to_string(rd.join("figure3.svg")).unwrap(),
        svg
    );
    assert_eq!(v["links"]["figure3"], format!("/api/runs/{id}/figure3.svg"));

    // No recording was asked for: 404 JSON.
    let rec = get(s.addr, &format!("/api/runs/{id}/recording.rrd"));
    assert_eq!(rec.status, 404);
    assert!(rec.json()["error"].is_string());

    // A stream client joining after the end: hello, topology, one key+final frame, summary.
    let log = watch(s.addr, &id, 30);
    log.assert_clean();
    assert_eq!(log.frames, 1);
    assert!(log.final_frame.as_ref().unwrap().is_key());
    assert_eq!(log.end.as_ref().unwrap()["type"], "summary");
    assert_eq!(log.close_code, Some(1000));
    compare_with_fragments(&log, &f).unwrap();
    s.assert_healthy();
}

#[test]
fn record_true_serves_recording_or_explains() {
    let dir = TempDir::new("rec");
    let s = Server::start(dir.path(), &[]);
    let mut cfg = small_run(2000, 1.0, 1.0);
    cfg["record"] = json!(true);
    let id = s.submit(&cfg);
    let done = s.wait_done(&id, T);
    let rec = get(s.addr, &format!("/api/runs/{id}/recording.rrd"));
    eprintln!(
        "record: true -> {} ({} bytes)",
        done["state"],
        rec.body.len()
    );
    if done["state"] == "completed" {
        assert_eq!(rec.status, 200);
        assert!(!rec.body.is_empty());
        assert_eq!(done["has_recording"], true);
    } else {
        // Built without the recorder: the run fails with the reason, the file is a JSON 404.
        assert_eq!(done["state"], "failed", "{done}");
        assert!(
            done["error"].as_str().unwrap().contains("recording"),
            "{done}"
        );
        assert_eq!(rec.status, 404);
        assert!(rec.json()["error"].is_string());
    }
}

#[test]
fn queueing_past_k_and_cancel_within_100ms() {
    let dir = TempDir::new("queue");
    let s = Server::start(dir.path(), &["--max-concurrent", "1", "--queue-len", "1"]);
    let a = s.submit(&endless_run(3000));
    let b = s.submit(&endless_run(3000));
    // K = 1 running + Q = 1 waiting: the third is refused.
    let c = post_json(s.addr, "/api/runs", &endless_run(3000));
    assert_eq!(c.status, 503, "{}", c.text());
    assert!(c.header("retry-after").is_some());
    assert!(c.json()["error"].as_str().unwrap().contains("queue"));

    s.wait_running(&a, T);
    let sb = s.run_status(&b);
    assert_eq!(sb["state"], "queued");
    assert_eq!(sb["queue_position"], 0);
    assert_eq!(get(s.addr, "/api/health").json()["running"], 1);

    // Cancel the queued one: immediate.
    let d = request(s.addr, "DELETE", &format!("/api/runs/{b}"), None);
    assert_eq!(d.status, 200, "{}", d.text());
    assert_eq!(d.json()["state"], "cancelled");

    // Cancel the running one: effective within 100 ms.
    let p0 = s.run_status(&a)["progress"].as_f64().unwrap();
    let t0 = Instant::now();
    let d = request(s.addr, "DELETE", &format!("/api/runs/{a}"), None);
    let dt = t0.elapsed();
    assert_eq!(d.status, 200, "{}", d.text());
    assert_eq!(d.json()["state"], "cancelled");
    eprintln!("cancel of a running run took {dt:?}");
    assert!(dt < Duration::from_millis(100), "cancel took {dt:?}");
    let sa = s.run_status(&a);
    assert_eq!(sa["state"], "cancelled");
    assert_eq!(sa["summary"]["stop_reason"], "cancelled");
    assert!(sa["summary"]["sim_time_natural"].as_f64().unwrap() < 900.0);
    assert!(sa["progress"].as_f64().unwrap() >= p0);
    // Fragments of a cancelled run are its state at the cancel.
    assert_eq!(get(s.addr, &format!("/api/runs/{a}/fragments")).status, 200);
    // Both slots are free again.
    let e = s.submit(&small_run(2000, 1.0, 1.0));
    assert_eq!(s.wait_done(&e, T)["state"], "completed");
    // A DELETE of the cancelled (finished) run removes it (tests/tests/retention.rs).
    let d = request(s.addr, "DELETE", &format!("/api/runs/{a}"), None);
    assert_eq!(d.status, 204, "{}", d.text());
}

#[test]
fn restart_keeps_runs_and_marks_interrupted_ones() {
    let dir = TempDir::new("restart");
    let (done_id, killed_id, fragments, series) = {
        let mut s = Server::start(dir.path(), &["--max-concurrent", "1"]);
        let done_id = s.submit(&small_run(2000, 2.0, 1.0));
        assert_eq!(s.wait_done(&done_id, T)["state"], "completed");
        let fragments = get(s.addr, &format!("/api/runs/{done_id}/fragments")).json();
        let series = get(s.addr, &format!("/api/runs/{done_id}/series")).json();
        let killed_id = s.submit(&endless_run(3000));
        s.wait_running(&killed_id, T);
        let queued_id = s.submit(&endless_run(3000));
        assert_eq!(s.run_status(&queued_id)["state"], "queued");
        // kill -9: no chance to clean up.
        s.signal_and_wait("KILL", T);
        (done_id, killed_id, fragments, series)
    };
    let s = Server::start(dir.path(), &[]);
    let list = get(s.addr, "/api/runs").json();
    let runs = list["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 3, "{list}");
    for r in runs {
        let st = r["state"].as_str().unwrap();
        assert!(st != "running" && st != "queued", "{r}");
    }
    let d = s.run_status(&done_id);
    assert_eq!(d["state"], "completed");
    assert_eq!(d["summary"]["n_nodes"], 2000);
    let k = s.run_status(&killed_id);
    assert_eq!(k["state"], "failed");
    assert_eq!(k["error"], "server stopped");
    let f2 = get(s.addr, &format!("/api/runs/{done_id}/fragments")).json();
    assert_eq!(f2, fragments);
    // The series of a persisted run is served from its series.csv.
    assert_eq!(
        get(s.addr, &format!("/api/runs/{done_id}/series")).json(),
        series
    );
    assert_eq!(
        get(s.addr, &format!("/api/runs/{killed_id}/series")).status,
        404
    );
    // The stream of a persisted run is replayed from disk.
    let log = watch(s.addr, &done_id, 30);
    log.assert_clean();
    assert_eq!(log.frames, 1);
    assert_eq!(log.end.as_ref().unwrap()["type"], "summary");
    assert_eq!(log.close_code, Some(1000));
    compare_with_fragments(&log, &fragments).unwrap();
    let ks = watch(s.addr, &killed_id, 30);
    assert_eq!(ks.end.as_ref().unwrap()["state"], "failed");
    assert_eq!(ks.close_code, Some(1000));
}

#[test]
fn sigterm_cancels_runs_and_closes_streams() {
    let dir = TempDir::new("term");
    let id;
    {
        let mut s = Server::start(dir.path(), &["--max-concurrent", "1"]);
        id = s.submit(&endless_run(3000));
        let queued = s.submit(&endless_run(3000));
        s.wait_running(&id, T);
        let addr = s.addr;
        let id2 = id.clone();
        let watcher = std::thread::spawn(move || watch(addr, &id2, 20));
        std::thread::sleep(Duration::from_millis(500));
        let st = s.signal_and_wait("TERM", Duration::from_secs(20));
        assert!(st.success(), "exit status {st}: {}", s.log());
        let log = watcher.join().unwrap();
        log.assert_clean();
        assert!(log.final_frame.is_some());
        let end = log.end.as_ref().expect("end message");
        assert_eq!(end["type"], "end");
        assert_eq!(end["state"], "cancelled");
        assert_eq!(log.close_code, Some(1000));
        let q: serde_json::Value = serde_json::from_slice(
            &std::fs::read(dir.path().join("runs").join(&queued).join("state.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(q["state"], "cancelled");
    }
    let s = Server::start(dir.path(), &[]);
    let st = s.run_status(&id);
    assert_eq!(st["state"], "cancelled");
    assert_eq!(st["error"], "server shutting down");
    assert_eq!(st["summary"]["stop_reason"], "cancelled");
}

/// series.csv parsed as the endpoint should serve it (integers for the `integer` columns,
/// null for a non-finite value).
fn csv_rows(text: &str, integer: &[&str]) -> (Vec<String>, Vec<Vec<serde_json::Value>>) {
    let mut lines = text.lines();
    let columns: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .filter(|l| !l.is_empty())
        .map(|l| {
            l.split(',')
                .zip(&columns)
                .map(|(c, name)| match integer.contains(&name.as_str()) {
                    true => json!(c.parse::<u64>().unwrap()),
                    false => {
                        let x: f64 = c.parse().unwrap();
                        if x.is_finite() {
                            json!(x)
                        } else {
                            serde_json::Value::Null
                        }
                    }
                })
                .collect()
        })
        .collect();
    (columns, rows)
}

#[test]
fn series_endpoint_serves_series_csv() {
    let dir = TempDir::new("series");
    let s = Server::start(dir.path(), &["--max-concurrent", "1"]);
    let id = s.submit(&small_run(2000, 3.0, 1.0));
    let done = s.wait_done(&id, T);
    assert_eq!(done["state"], "completed", "{done}");
    assert_eq!(done["links"]["series"], format!("/api/runs/{id}/series"));

    // Served from memory right after the end, from series.csv later: the same answer.
    let early = get(s.addr, &format!("/api/runs/{id}/series"));
    assert_eq!(early.status, 200, "{}", early.text());
    assert!(early
        .header("content-type")
        .unwrap()
        .starts_with("application/json"));
    let rd = dir.path().join("runs").join(&id);
    wait_until_completed_on_disk(&rd);
    let v = get(s.addr, &format!("/api/runs/{id}/series")).json();
    assert_eq!(v, early.json());
    let columns: Vec<&str> = v["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    // t, the simulation's scalars in the order of its table (the same as the stream's scalar
    // table, which lists them by name), residual, step.
    let log = watch(s.addr, &id, 30);
    log.assert_clean();
    let table = &log.topology.as_ref().expect("a topology").scalars;
    let mut want = vec!["t"];
    want.extend(table.iter().map(|s| s.name.as_str()));
    want.extend(["residual", "step"]);
    assert_eq!(columns, want);
    let mut integer: Vec<&str> = table
        .iter()
        .filter(|s| s.integer)
        .map(|s| s.name.as_str())
        .collect();
    integer.push("step");
    assert!(integer.contains(&"broken_bonds") && integer.contains(&"n_fragments"));
    let at = |name: &str| {
        columns
            .iter()
            .position(|c| *c == name)
            .unwrap_or_else(|| panic!("no column {name} in {columns:?}"))
    };
    for name in [
        "kinetic",
        "elastic",
        "work",
        "dissipated",
        "broken_bonds",
        "n_fragments",
        "m_max_over_m_tot",
        "mean_radius",
        "released",
    ] {
        at(name);
    }
    let series_csv = std::fs::read_to_string(rd.join("series.csv")).unwrap();
    let (csv_columns, csv) = csv_rows(&series_csv, &integer);
    assert_eq!(csv_columns, columns);
    let rows = v["rows"].as_array().unwrap();
    assert!(rows.len() > 10, "{} rows", rows.len());
    assert_eq!(rows.len(), csv.len());
    assert_rows_equal_csv(rows, &csv, &columns);
    // Time and step increase; the last row's counts are at most the summary's.
    for w in rows.windows(2) {
        assert!(w[1][0].as_f64().unwrap() > w[0][0].as_f64().unwrap());
        assert!(w[1][at("step")].as_u64().unwrap() > w[0][at("step")].as_u64().unwrap());
    }
    let last = rows.last().unwrap();
    let broken = last[at("broken_bonds")].as_u64().unwrap();
    assert!(broken <= done["summary"]["broken_bonds"].as_u64().unwrap());

    // The list carries each run's config.
    let list = get(s.addr, "/api/runs").json();
    let item = &list["runs"][0];
    assert_eq!(item["id"], id.as_str());
    assert_eq!(item["config"], done["config"]);
    assert_eq!(item["config"]["loading"]["energy_ratio"], 1.0);

    series_of_unfinished_runs(&s);

    // Unknown and malformed ids: 404 JSON naming the id.
    for bad in ["1797236445116-000000", "no%20such"] {
        let r = get(s.addr, &format!("/api/runs/{bad}/series"));
        assert_eq!(r.status, 404, "{bad}: {}", r.text());
        assert_eq!(r.json()["field"], "id", "{bad}");
    }
    // Not a method of the endpoint.
    let r = request(
        s.addr,
        "POST",
        &format!("/api/runs/{id}/series"),
        Some(b"{}"),
    );
    assert_eq!(r.status, 405);
    s.assert_healthy();
}

/// The series endpoint's rows against series.csv's: the same values.
fn assert_rows_equal_csv(
    rows: &[serde_json::Value],
    csv: &[Vec<serde_json::Value>],
    columns: &[&str],
) {
    // Integers exactly; floats to the last bit or two (the client's serde_json, without its
    // `float_roundtrip` feature, may parse a number one ulp off).
    for (k, (r, c)) in rows.iter().zip(csv).enumerate() {
        let r = r.as_array().unwrap();
        assert_eq!(r.len(), c.len(), "row {k}");
        for (j, (x, y)) in r.iter().zip(c).enumerate() {
            if x.is_u64() || y.is_u64() || x.is_null() || y.is_null() {
                assert_eq!(x, y, "row {k}, {}", columns[j]);
            } else {
                let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                assert!(
                    (x - y).abs() <= 4.0 * f64::EPSILON * y.abs(),
                    "row {k}, {}: {x} vs {y}",
                    columns[j]
                );
            }
        }
    }
}

/// The series of runs that have not finished or never ran.
fn series_of_unfinished_runs(s: &Server) {
    // Not finished yet: 409 with the state; cancelled in the queue: no series (404);
    // cancelled while running: the rows up to the cancel.
    let a = s.submit(&endless_run(3000));
    let b = s.submit(&endless_run(3000));
    s.wait_running(&a, T);
    let ra = get(s.addr, &format!("/api/runs/{a}/series"));
    assert_eq!(ra.status, 409, "{}", ra.text());
    assert_eq!(ra.json()["state"], "running");
    assert!(ra.json()["error"].is_string());
    let rb = get(s.addr, &format!("/api/runs/{b}/series"));
    assert_eq!(rb.status, 409, "{}", rb.text());
    assert_eq!(rb.json()["state"], "queued");
    assert_eq!(
        request(s.addr, "DELETE", &format!("/api/runs/{b}"), None).status,
        200
    );
    let rb = get(s.addr, &format!("/api/runs/{b}/series"));
    assert_eq!(rb.status, 404, "{}", rb.text());
    assert!(rb.json()["error"].is_string());
    assert_eq!(
        request(s.addr, "DELETE", &format!("/api/runs/{a}"), None).status,
        200
    );
    let ra = get(s.addr, &format!("/api/runs/{a}/series"));
    assert_eq!(ra.status, 200, "{}", ra.text());
    assert!(!ra.json()["rows"].as_array().unwrap().is_empty());
}

/// Waits (10 s at most) until the run's state.json says completed: it is written last, just
/// after the run turned terminal.
fn wait_until_completed_on_disk(rd: &std::path::Path) {
    let t0 = Instant::now();
    while !std::fs::read_to_string(rd.join("state.json"))
        .unwrap_or_default()
        .contains("\"completed\"")
    {
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "state.json not final"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

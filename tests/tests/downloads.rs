//! The files a finished run offers for download: fragments.json, events.json, summary.json and
//! series.csv over REST are the ones `shellfrag run` writes for the same config and seed, and the series
//! route answers CSV or JSON by the request's `Accept`.

use shellfrag_e2e::http::{get, raw_request, Resp};
use shellfrag_e2e::server::{binary, small_run};
use shellfrag_e2e::{Server, TempDir};
use std::time::Duration;

const T: Duration = Duration::from_secs(60);

fn get_accepting(s: &Server, path: &str, accept: &str) -> Resp {
    let raw = format!(
        "GET {path} HTTP/1.1\r\nHost: {}\r\nAccept: {accept}\r\nConnection: close\r\n\r\n",
        s.addr
    );
    raw_request(s.addr, raw.as_bytes())
}

#[test]
fn rest_files_equal_the_cli_files_and_series_negotiates_csv() {
    let dir = TempDir::new("downloads");
    let s = Server::start(dir.path(), &[]);
    let cfg = small_run(2000, 3.0, 1.2);
    let id = s.submit(&cfg);
    let done = s.wait_done(&id, T);
    assert_eq!(done["state"], "completed", "{done}");
    let links = &done["links"];
    assert_eq!(links["fragments"], format!("/api/runs/{id}/fragments.json"));
    assert_eq!(links["summary"], format!("/api/runs/{id}/summary.json"));
    assert_eq!(links["series_csv"], format!("/api/runs/{id}/series.csv"));

    // The CLI on the same config (its seed included), with one thread.
    let cfg_file = dir.path().join("cfg.json");
    std::fs::write(&cfg_file, cfg.to_string()).unwrap();
    let out = dir.path().join("cli");
    let st = std::process::Command::new(binary())
        .args(["run", "--config", cfg_file.to_str().unwrap(), "-q"])
        .args(["--threads", "1", "--out", out.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(st.success());
    let cli = |name: &str| std::fs::read(out.join(name)).unwrap();
    // The JSON file behind `links[key]`: 200, JSON, the bytes of the CLI's file `name`.
    let json_file = |key: &str, name: &str| {
        let r = get(s.addr, links[key].as_str().unwrap());
        assert_eq!(r.status, 200, "{name}");
        assert_eq!(r.header("content-type"), Some("application/json"));
        assert!(
            r.body == cli(name),
            "{name} over REST differs from the CLI's"
        );
        r
    };

    let fragments = json_file("fragments", "fragments.json");
    let v = fragments.json();
    assert!(v["fragments"].as_array().unwrap().len() > 1);
    assert!(v["fragments"][0]["internal_kinetic"].as_f64().is_some());
    let alias = get(s.addr, &format!("/api/runs/{id}/fragments"));
    assert_eq!(alias.body, fragments.body);

    let summary = get(s.addr, links["summary"].as_str().unwrap());
    assert_eq!(summary.status, 200);
    assert_eq!(summary.json(), done["summary"]);

    // The events: the CLI's file, with the summary's counts, one entry per break and
    // separation, and a length history per crack.
    assert_eq!(links["events"], format!("/api/runs/{id}/events.json"));
    let e = json_file("events", "events.json").json();
    let counts = &done["summary"]["events"];
    assert_eq!(&e["counts"], counts);
    let n = |k: &str| counts[k].as_u64().unwrap();
    let breaks = n("nucleations") + n("growths") + n("mergers");
    assert_eq!(breaks, done["summary"]["broken_bonds"].as_u64().unwrap());
    assert!(breaks > 0, "the run breaks bonds");
    let list = e["events"].as_array().unwrap();
    assert_eq!(list.len() as u64, breaks + n("separations"));
    let cracks = e["cracks"].as_array().unwrap();
    assert_eq!(cracks.len() as u64, n("nucleations"));
    let merged = cracks
        .iter()
        .filter(|c| !c["merged_into"].is_null())
        .count();
    assert_eq!(merged as u64, n("mergers"));

    let csv = get(s.addr, links["series_csv"].as_str().unwrap());
    assert_eq!(csv.status, 200);
    assert_eq!(csv.header("content-type"), Some("text/csv; charset=utf-8"));
    assert!(
        csv.body == cli("series.csv"),
        "series.csv differs from the CLI's"
    );
    let series = format!("/api/runs/{id}/series");
    let negotiated = get_accepting(&s, &series, "text/csv");
    assert_eq!(negotiated.status, 200);
    assert_eq!(negotiated.body, csv.body);
    assert_eq!(negotiated.header("vary"), Some("accept"));
    for accept in [
        "application/json",
        "*/*",
        "text/csv;q=0.5, application/json",
    ] {
        let r = get_accepting(&s, &series, accept);
        assert!(
            r.header("content-type")
                .unwrap()
                .starts_with("application/json"),
            "{accept}"
        );
        assert!(r.json()["rows"].as_array().unwrap().len() > 10);
    }
}

/// The download routes of a run that does not exist: 404 naming the id.
#[test]
fn download_routes_of_an_unknown_run_are_404() {
    let dir = TempDir::new("downloads404");
    let s = Server::start(dir.path(), &[]);
    for route in [
        "fragments.json",
        "events.json",
        "summary.json",
        "series.csv",
    ] {
        let r = get(s.addr, &format!("/api/runs/1797236445116-eb7eb5/{route}"));
        assert_eq!(r.status, 404, "{route}");
        assert_eq!(r.json()["field"], "id", "{route}");
    }
}

//! Files left damaged in a data directory (cut short by a crash or a full disk): at start the
//! server repairs what it can and sets aside what it cannot, one log line each, and never
//! serves a damaged file as a complete one. No root needed: the damage is done by hand to a
//! stopped server's directory.

use shellfrag_e2e::http::get;
use shellfrag_e2e::server::small_run;
use shellfrag_e2e::{Server, TempDir};
use std::path::{Path, PathBuf};
use std::time::Duration;

const T: Duration = Duration::from_secs(60);

/// Cuts `path` to half its length.
fn cut_in_half(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    std::fs::write(path, &bytes[..bytes.len() / 2]).unwrap();
}

#[test]
fn damaged_files_are_repaired_or_set_aside_at_start_one_log_line_each() {
    let data = TempDir::new("damaged");
    let mut s = Server::start(data.path(), &["--max-concurrent", "2"]);
    let ids: Vec<String> = (0..6)
        .map(|k| s.submit(&small_run(500, 1.0, 1.0 + 0.1 * k as f64)))
        .collect();
    for id in &ids {
        assert_eq!(s.wait_done(id, T)["state"], "completed");
    }
    let intact_fragments = get(s.addr, &format!("/api/runs/{}/fragments", ids[5])).body;
    s.signal_and_wait("TERM", Duration::from_secs(30));

    let dir = |id: &str| -> PathBuf { data.path().join("runs").join(id) };
    let [state, frames, partial, config, summary, intact] =
        [0, 1, 2, 3, 4, 5].map(|k| ids[k].as_str());
    cut_in_half(&dir(state).join("state.json"));
    cut_in_half(&dir(frames).join("frames.bin"));
    std::fs::write(
        dir(partial).join("recording.rrd.partial"),
        b"half a recording",
    )
    .unwrap();
    cut_in_half(&dir(config).join("config.json"));
    cut_in_half(&dir(summary).join("summary.json"));

    let s = Server::start(data.path(), &[]);
    let log = s.log();
    let lines = |needle: &str| log.lines().filter(|l| l.contains(needle)).count();

    // A cut state.json: set aside, the run kept as failed, its cause said.
    let st = s.run_status(state);
    assert_eq!(st["state"], "failed", "{st}");
    assert_eq!(
        st["error"], "damaged on disk, set aside at start: state.json",
        "{st}"
    );
    assert!(dir(state).join("state.json.damaged").is_file());
    assert_eq!(lines(&format!("run={state}")), 1, "{log}");

    // Frames cut short: the replay is set aside, the run keeps its results.
    assert_eq!(s.run_status(frames)["state"], "completed");
    assert_eq!(
        get(s.addr, &format!("/api/runs/{frames}/frames")).status,
        404
    );
    assert_eq!(
        get(s.addr, &format!("/api/runs/{frames}/fragments")).status,
        200
    );
    assert!(dir(frames).join("frames.bin.damaged").is_file());
    assert_eq!(lines("frames.json set aside"), 1, "{log}");
    assert_eq!(lines("frames.bin set aside"), 1, "{log}");

    // A recording without its end is removed: no recording, none served.
    let st = s.run_status(partial);
    assert_eq!(st["has_recording"], false);
    assert!(!dir(partial).join("recording.rrd.partial").exists());
    assert_eq!(
        get(s.addr, &format!("/api/runs/{partial}/recording.rrd")).status,
        404
    );
    assert_eq!(
        lines("removed half-written recording.rrd.partial"),
        1,
        "{log}"
    );

    // An unreadable config: the run is moved aside whole and not listed.
    assert_eq!(get(s.addr, &format!("/api/runs/{config}")).status, 404);
    assert!(data
        .path()
        .join("damaged")
        .join(config)
        .join("config.json")
        .is_file());
    assert_eq!(lines(&format!("run={config}")), 1, "{log}");

    // A cut summary: set aside, the run failed, no summary served.
    let st = s.run_status(summary);
    assert_eq!(st["state"], "failed", "{st}");
    assert_eq!(
        get(s.addr, &format!("/api/runs/{summary}/summary.json")).status,
        404
    );
    assert_eq!(lines("summary.json set aside"), 1, "{log}");

    // The undamaged run is as it was, and nothing else was logged about it.
    assert_eq!(s.run_status(intact)["state"], "completed");
    assert_eq!(
        get(s.addr, &format!("/api/runs/{intact}/fragments")).body,
        intact_fragments
    );
    assert_eq!(lines(&format!("run={intact}")), 0, "{log}");
    s.assert_healthy();
}

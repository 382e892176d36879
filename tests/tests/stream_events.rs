//! The stream carries a run's crack events: the summary message of a live client and of one
//! that joins after the run (its files read from disk) has `events`, the run's events.json,
//! whose breaks are the broken bonds the client decoded from the binary frames, in order.

use serde_json::Value;
use shellfrag_e2e::client::{watch, StreamLog};
use shellfrag_e2e::http::get;
use shellfrag_e2e::server::small_run;
use shellfrag_e2e::{Server, TempDir};
use std::time::Duration;

const T: Duration = Duration::from_secs(60);

/// Checks the events of `log`'s summary message against its decoded frames and `file`.
fn check_events(log: &StreamLog, file: &Value, who: &str) {
    log.assert_clean();
    let end = log
        .end
        .as_ref()
        .unwrap_or_else(|| panic!("{who}: no summary"));
    assert_eq!(end["type"], "summary", "{who}");
    let events = &end["events"];
    assert_eq!(events, file, "{who}: the stream's events are events.json");
    assert_eq!(events["counts"], end["summary"]["events"], "{who}");
    let breaks: Vec<u32> = events["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] != "separation")
        .map(|e| e["bond"].as_u64().unwrap() as u32)
        .collect();
    assert!(!breaks.is_empty(), "{who}: the run breaks bonds");
    assert_eq!(
        breaks, log.broken,
        "{who}: one event per decoded broken bond"
    );
}

#[test]
fn the_summary_message_carries_the_events_live_and_from_disk() {
    let dir = TempDir::new("stream-events");
    let (id, file) = {
        let mut s = Server::start(dir.path(), &[]);
        let id = s.submit(&small_run(2000, 3.0, 1.2));
        let live = watch(s.addr, &id, 30);
        let done = s.wait_done(&id, T);
        assert_eq!(done["state"], "completed", "{done}");
        let file = get(s.addr, &format!("/api/runs/{id}/events.json")).json();
        check_events(&live, &file, "live client");
        s.signal_and_wait("TERM", T);
        (id, file)
    };
    // A new server has the finished run from its files on disk only.
    let s = Server::start(dir.path(), &[]);
    let late = watch(s.addr, &id, 30);
    check_events(&late, &file, "client of the run on disk");
}

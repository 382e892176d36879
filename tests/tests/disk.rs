//! A full and a read-only disk under the data directory (a small tmpfs, and a read-only bind
//! mount of a run's directory, mounted by the test; it needs root and says so when it cannot
//! mount): the server reports what is on disk, a
//! failed write fails the run with its reason, and nothing truncated is served.

use serde_json::json;
use shellfrag_e2e::http::{get, request};
use shellfrag_e2e::server::{endless_run, half_written_files};
use shellfrag_e2e::{Server, TempDir};
use std::path::Path;
use std::process::Command;
use std::time::Duration;

/// A tmpfs of `mib` MiB mounted on a fresh directory, unmounted on drop.
struct Tmpfs(TempDir);

impl Tmpfs {
    fn mount(tag: &str, mib: u32) -> Option<Tmpfs> {
        let dir = TempDir::new(tag);
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={mib}m"), "tmpfs"])
            .arg(dir.path())
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            eprintln!("disk tests skipped: cannot mount a tmpfs (they need root)");
            return None;
        }
        Some(Tmpfs(dir))
    }
    fn path(&self) -> &Path {
        self.0.path()
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(self.path()).status();
    }
}

/// `dir` made read-only by a read-only bind mount of it on itself, undone on drop.
struct ReadOnly(std::path::PathBuf);

impl ReadOnly {
    fn make(dir: &Path) -> ReadOnly {
        let run = |args: &[&str]| {
            let st = Command::new("mount").args(args).arg(dir).arg(dir).status();
            assert!(st.is_ok_and(|s| s.success()), "mount {args:?}");
        };
        run(&["--bind"]);
        let guard = ReadOnly(dir.to_path_buf());
        let st = Command::new("mount")
            .args(["-o", "remount,bind,ro"])
            .arg(dir)
            .status();
        assert!(st.is_ok_and(|s| s.success()), "remount read-only");
        guard
    }
}

impl Drop for ReadOnly {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.0).status();
    }
}

#[test]
fn a_recording_cut_by_a_full_disk_is_not_served_and_the_state_says_what_is_on_disk() {
    let Some(disk) = Tmpfs::mount("full", 6) else {
        return;
    };
    let data = disk.path().join("data");
    let mut s = Server::start(&data, &[]);
    // About 40 MB of recording on a 6 MiB disk.
    let id = s.submit_springs(&json!({"nodes": 3000, "max_time": 8, "record": true,
        "record_interval": 0.01, "loading": {"kind": "impact", "energy_ratio": 1.2}}));
    let st = s.wait_done(&id, Duration::from_secs(120));
    assert_eq!(st["has_recording"], false, "{st}");
    let r = get(s.addr, &format!("/api/runs/{id}/recording.rrd"));
    assert_eq!(r.status, 404, "a truncated recording was served");
    match st["state"].as_str() {
        Some("completed") => {}
        Some("failed") => {
            let e = st["error"].as_str().unwrap();
            assert!(e.contains("could not be"), "{e}");
        }
        other => panic!("{other:?}: {st}"),
    }
    let run_dir = data.join("runs").join(&id);
    assert_eq!(half_written_files(&run_dir), Vec::<String>::new());
    s.signal_and_wait("TERM", Duration::from_secs(30));
    let s = Server::start(&data, &[]);
    let again = s.run_status(&id);
    assert_eq!(again["state"], st["state"], "{again}");
    assert_eq!(again["has_recording"], false);
}

#[test]
fn results_that_cannot_be_written_fail_the_run_with_the_reason_and_stay_served() {
    let Some(disk) = Tmpfs::mount("ro", 256) else {
        return;
    };
    let data = disk.path().join("data");
    let mut s = Server::start(&data, &[]);
    let id = s.submit(&endless_run(2000));
    s.wait_running(&id, Duration::from_secs(30));
    let read_only = ReadOnly::make(&data.join("runs").join(&id));
    let r = request(s.addr, "DELETE", &format!("/api/runs/{id}"), None);
    assert!(r.status == 200 || r.status == 202, "{}", r.text());
    let st = s.wait_done(&id, Duration::from_secs(30));
    assert_eq!(st["state"], "failed", "{st}");
    let e = st["error"].as_str().unwrap();
    assert!(e.starts_with("the results could not be saved: "), "{e}");
    assert!(e.contains("Read-only file system"), "{e}");
    // Still in memory: served until the server stops.
    assert_eq!(
        get(s.addr, &format!("/api/runs/{id}/fragments")).status,
        200
    );
    drop(read_only);
    s.signal_and_wait("TERM", Duration::from_secs(30));
    let s = Server::start(&data, &[]);
    let again = s.run_status(&id);
    assert_eq!(again["state"], "failed", "{again}");
    assert_eq!(again["error"], "server stopped", "{again}");
}

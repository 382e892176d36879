//! A full and a read-only disk under the data directory (a small tmpfs, and read-only bind
//! mounts of a run's directory and of all runs, mounted by the test: it needs root, and
//! without it fails saying so, since CI runs as root): the server reports what is on disk, a
//! failed write fails the run with its reason ("disk full"), the runs before it stay as they
//! were, nothing truncated is served, and the server keeps serving.

use serde_json::json;
use shellfrag_e2e::http::{get, request};
use shellfrag_e2e::server::{endless_run, half_written_files, small_run};
use shellfrag_e2e::{Server, TempDir};
use std::path::Path;
use std::process::Command;
use std::time::Duration;

/// A tmpfs of `mib` MiB mounted on a fresh directory, unmounted on drop.
struct Tmpfs(TempDir);

impl Tmpfs {
    fn mount(tag: &str, mib: u32) -> Tmpfs {
        let dir = TempDir::new(tag);
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={mib}m"), "tmpfs"])
            .arg(dir.path())
            .status()
            .is_ok_and(|s| s.success());
        assert!(
            ok,
            "cannot mount a tmpfs: the disk tests need root (`mount -t tmpfs` failed)"
        );
        Tmpfs(dir)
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
    let disk = Tmpfs::mount("full", 6);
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
    let disk = Tmpfs::mount("ro", 256);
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

/// Fills the file system of `dir` up to its last `leave` bytes with the file `dir/filler`.
fn fill(dir: &Path, leave: u64) -> std::path::PathBuf {
    use std::io::Write;
    let path = dir.join("filler");
    let mut f = std::fs::File::create(&path).unwrap();
    let chunk = vec![7u8; 64 * 1024];
    let mut written = 0u64;
    while let Ok(n) = f.write(&chunk) {
        if n == 0 {
            break;
        }
        written += n as u64;
    }
    f.set_len(written.saturating_sub(leave)).unwrap();
    path
}

/// The bytes of a finished run's files, as served.
fn served_files(s: &Server, id: &str) -> Vec<Vec<u8>> {
    ["fragments.json", "series.csv", "summary.json", "frames"]
        .iter()
        .map(|f| {
            let r = get(s.addr, &format!("/api/runs/{id}/{f}"));
            assert_eq!(r.status, 200, "{f}: {}", r.text());
            r.body
        })
        .collect()
}

/// A server on a tmpfs of `mib` MiB with one finished run: the mount, the data directory,
/// the server, the run's id and its files as served.
fn with_a_finished_run(
    tag: &str,
    mib: u32,
) -> (Tmpfs, std::path::PathBuf, Server, String, Vec<Vec<u8>>) {
    let disk = Tmpfs::mount(tag, mib);
    let data = disk.path().join("data");
    let s = Server::start(&data, &[]);
    let id = s.submit(&small_run(600, 2.0, 1.2));
    assert_eq!(
        s.wait_done(&id, Duration::from_secs(60))["state"],
        "completed"
    );
    let files = served_files(&s, &id);
    (disk, data, s, id, files)
}

#[test]
fn a_run_that_fills_the_disk_fails_with_disk_full_and_the_runs_before_it_stay() {
    let (disk, data, s, before, files) = with_a_finished_run("fill", 8);
    // Room for the new run's config and state, not for its results.
    let filler = fill(disk.path(), 24 * 1024);
    let id = s.submit(&small_run(3000, 3.0, 1.2));
    let st = s.wait_done(&id, Duration::from_secs(120));
    assert_eq!(st["state"], "failed", "{st}");
    let e = st["error"].as_str().unwrap();
    assert!(e.starts_with("the results could not be saved: "), "{e}");
    assert!(e.contains("disk full"), "{e}");
    assert_eq!(
        half_written_files(&data.join("runs").join(&id)),
        Vec::<String>::new()
    );
    // Still serving: the run before is as it was, the list and the health answer.
    s.assert_healthy();
    assert_eq!(served_files(&s, &before), files);
    assert_eq!(get(s.addr, "/api/runs").status, 200);
    // Room again: runs complete again.
    std::fs::remove_file(filler).unwrap();
    let after = s.submit(&small_run(600, 1.0, 1.2));
    assert_eq!(
        s.wait_done(&after, Duration::from_secs(60))["state"],
        "completed"
    );
}

#[test]
fn a_read_only_remount_refuses_new_runs_and_keeps_serving_the_old_ones() {
    let (_disk, data, s, before, files) = with_a_finished_run("remount", 64);
    let read_only = ReadOnly::make(&data.join("runs"));
    let r = shellfrag_e2e::http::post_json(s.addr, "/api/runs", &small_run(600, 1.0, 1.2));
    assert_eq!(r.status, 500, "{}", r.text());
    let e = r.json()["error"].as_str().unwrap().to_string();
    assert!(e.contains("Read-only file system"), "{e}");
    s.assert_healthy();
    assert_eq!(served_files(&s, &before), files);
    assert_eq!(
        get(s.addr, "/api/runs").json()["runs"]
            .as_array()
            .unwrap()
            .len(),
        1
    );
    drop(read_only);
    let after = s.submit(&small_run(600, 1.0, 1.2));
    assert_eq!(
        s.wait_done(&after, Duration::from_secs(60))["state"],
        "completed"
    );
}

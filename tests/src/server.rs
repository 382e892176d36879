//! Runs the real server for a test.
//!
//! The binary is `$SHELLFRAG_BIN` if set, else `$CARGO_TARGET_DIR/release/shellfrag`, else
//! `<workspace>/target/release/shellfrag`. Unless `SHELLFRAG_BIN` is set, the harness first runs
//! `cargo build --release -p shellfrag` once per test process so the binary is current.
//! The server listens on 127.0.0.1 port 0 (a free port, read back from its log line
//! "listening on http://ADDR") with a fresh temporary data directory.

use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// A directory removed on drop.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        static N: AtomicU64 = AtomicU64::new(0);
        let p = std::env::temp_dir().join(format!(
            "shellfrag-e2e-{tag}-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("create temp dir");
        TempDir(p)
    }
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The server binary (built once per test process unless `SHELLFRAG_BIN` is set).
///
/// The target directory may be shared with other checkouts of the workspace whose builds
/// replace `release/shellfrag` at any time; `release/shellfrag` is a hard link to
/// `release/deps/shellfrag-<hash>`, and that hash is specific to this checkout. So right after
/// the build the harness finds the deps file with the same inode and runs that one.
pub fn binary() -> PathBuf {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        if let Some(b) = std::env::var_os("SHELLFRAG_BIN") {
            return PathBuf::from(b);
        }
        let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let target = std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| workspace.join("target"));
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let status = Command::new(cargo)
            .args([
                "build",
                "--release",
                "-p",
                "shellfrag",
                "--bin",
                "shellfrag",
            ])
            .current_dir(&workspace)
            .status()
            .expect("run cargo build");
        assert!(
            status.success(),
            "cargo build --release -p shellfrag failed"
        );
        let release = target.join("release");
        let exe = release.join("shellfrag");
        own_artifact(&exe, &release.join("deps")).unwrap_or(exe)
    })
    .clone()
}

#[cfg(unix)]
fn own_artifact(exe: &Path, deps: &Path) -> Option<PathBuf> {
    use std::os::unix::fs::MetadataExt;
    let ino = std::fs::metadata(exe).ok()?.ino();
    std::fs::read_dir(deps)
        .ok()?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            name.starts_with("shellfrag-") && p.extension().is_none()
        })
        .find(|p| {
            std::fs::metadata(p)
                .map(|m| m.ino() == ino)
                .unwrap_or(false)
        })
}

#[cfg(not(unix))]
fn own_artifact(_exe: &Path, _deps: &Path) -> Option<PathBuf> {
    None
}

pub struct Server {
    child: Option<Child>,
    pub addr: SocketAddr,
    pub data_dir: PathBuf,
    pub log: Arc<Mutex<String>>,
    _web: TempDir,
}

impl Server {
    /// Starts `shellfrag serve` with `extra` arguments on a data directory.
    pub fn start(data_dir: &Path, extra: &[&str]) -> Server {
        let web = TempDir::new("web");
        std::fs::write(
            web.path().join("index.html"),
            "<!doctype html><title>t</title>",
        )
        .unwrap();
        let mut child = Command::new(binary())
            .arg("serve")
            .args(["--addr", "127.0.0.1:0"])
            .arg("--data-dir")
            .arg(data_dir)
            .arg("--web-dir")
            .arg(web.path())
            .args(extra)
            .env_remove("SHELLFRAG_TOKEN")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn shellfrag");
        let stderr = child.stderr.take().unwrap();
        let log = Arc::new(Mutex::new(String::new()));
        let (tx, rx) = std::sync::mpsc::channel();
        let log2 = log.clone();
        std::thread::spawn(move || {
            let mut tx = Some(tx);
            for line in BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                if let Some(a) = line.split("listening on http://").nth(1) {
                    if let (Some(t), Ok(addr)) = (tx.take(), a.trim().parse::<SocketAddr>()) {
                        let _ = t.send(addr);
                    }
                }
                let mut l = log2.lock().unwrap();
                l.push_str(&line);
                l.push('\n');
            }
        });
        let addr = match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(a) => a,
            Err(_) => {
                let _ = child.kill();
                panic!("server did not start: {}", log.lock().unwrap());
            }
        };
        Server {
            child: Some(child),
            addr,
            data_dir: data_dir.to_path_buf(),
            log,
            _web: web,
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.as_ref().map(|c| c.id()).unwrap_or(0)
    }

    pub fn log(&self) -> String {
        self.log.lock().unwrap().clone()
    }

    /// VmRSS of the server in KiB.
    pub fn rss_kib(&self) -> u64 {
        let s = std::fs::read_to_string(format!("/proc/{}/status", self.pid())).unwrap_or_default();
        s.lines()
            .find(|l| l.starts_with("VmRSS:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    }

    /// Open file descriptors of the server.
    pub fn fd_count(&self) -> usize {
        std::fs::read_dir(format!("/proc/{}/fd", self.pid()))
            .map(|d| d.count())
            .unwrap_or(0)
    }

    /// Threads of the server.
    pub fn thread_count(&self) -> usize {
        let s = std::fs::read_to_string(format!("/proc/{}/status", self.pid())).unwrap_or_default();
        s.lines()
            .find_map(|l| l.strip_prefix("Threads:"))
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or(0)
    }

    /// Sends a signal (e.g. "TERM", "KILL") and waits for the exit (panics after `timeout`).
    pub fn signal_and_wait(&mut self, sig: &str, timeout: Duration) -> std::process::ExitStatus {
        let pid = self.pid().to_string();
        Command::new("kill")
            .args([&format!("-{sig}"), &pid])
            .status()
            .expect("kill");
        let mut child = self.child.take().expect("running");
        let t0 = Instant::now();
        loop {
            if let Some(st) = child.try_wait().expect("wait") {
                return st;
            }
            if t0.elapsed() > timeout {
                let _ = child.kill();
                panic!("server did not exit within {timeout:?} after SIG{sig}");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// POSTs a run config and returns the new id (asserts 201).
    /// POSTs `cfg` on the paper's springs ([`springs`]); returns the run's id.
    pub fn submit_springs(&self, cfg: &serde_json::Value) -> String {
        self.submit(&springs(cfg))
    }

    pub fn submit(&self, cfg: &serde_json::Value) -> String {
        let r = crate::http::post_json(self.addr, "/api/runs", cfg);
        assert_eq!(r.status, 201, "POST /api/runs: {}", r.text());
        r.json()["id"].as_str().unwrap().to_string()
    }

    pub fn run_status(&self, id: &str) -> serde_json::Value {
        let r = crate::http::get(self.addr, &format!("/api/runs/{id}"));
        assert_eq!(r.status, 200, "GET run {id}: {}", r.text());
        r.json()
    }

    /// Polls until the run is in a terminal state; returns its status.
    pub fn wait_done(&self, id: &str, timeout: Duration) -> serde_json::Value {
        let t0 = Instant::now();
        loop {
            let s = self.run_status(id);
            if matches!(
                s["state"].as_str(),
                Some("completed" | "failed" | "cancelled")
            ) {
                return s;
            }
            assert!(
                t0.elapsed() < timeout,
                "run {id} not done after {timeout:?}: {s}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Polls until the run is running.
    pub fn wait_running(&self, id: &str, timeout: Duration) {
        let t0 = Instant::now();
        loop {
            let s = self.run_status(id);
            if s["state"] == "running" && s["progress"].as_f64().unwrap_or(0.0) > 0.0 {
                return;
            }
            assert!(
                t0.elapsed() < timeout,
                "run {id} not running after {timeout:?}: {s}"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    pub fn assert_healthy(&self) {
        let r = crate::http::get(self.addr, "/api/health");
        assert_eq!(r.status, 200, "health: {}", r.text());
        assert_eq!(r.json()["status"], "ok");
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// configs/springs.json, the paper's original model (central springs, E0/E* = 1.2): the base
/// of the tests that need bonds to break within a few R/c at small N, as the server's default
/// (the crack-forming model of configs/paper-impact.json) does not.
pub fn springs_config_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/springs.json")
}

/// `cfg` with the top-level fields it leaves out taken from configs/springs.json.
pub fn springs(cfg: &serde_json::Value) -> serde_json::Value {
    let text = std::fs::read_to_string(springs_config_path()).expect("read configs/springs.json");
    let mut out: serde_json::Value = serde_json::from_str(&text).expect("springs.json is JSON");
    for (k, v) in cfg.as_object().expect("a config is an object") {
        out[k] = v.clone();
    }
    out
}

/// A small, quick run of the paper's springs: impact loading, N nodes, `max_time` in R/c.
pub fn small_run(nodes: usize, max_time: f64, energy_ratio: f64) -> serde_json::Value {
    springs(&serde_json::json!({
        "nodes": nodes,
        "seed": 7,
        "max_time": max_time,
        "loading": {"kind": "impact", "energy_ratio": energy_ratio},
    }))
}

/// A run of the paper's springs that goes on until cancelled: a load too weak to break bonds
/// (E0 = 0.1 E*), and a quiet window as long as the time limit (900 R/c, about 20 s at
/// N = 3000).
pub fn endless_run(nodes: usize) -> serde_json::Value {
    springs(&serde_json::json!({
        "nodes": nodes,
        "max_time": 900,
        "quiet_time": 900,
        "loading": {"kind": "impact", "energy_ratio": 0.1},
    }))
}

/// Files of a run directory that only an interrupted write leaves: temporary files of atomic
/// writes and unfinished recordings.
pub fn half_written_files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .expect("read the run directory")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.contains(".tmp") || n.ends_with(".partial"))
        .collect()
}

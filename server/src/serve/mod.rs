//! `shellfrag serve`: the REST API, the WebSocket stream and the static viewer page.
//!
//! Layout:
//! - [`state`]: the run registry, the bounded scheduler (K worker threads + a queue), the
//!   simulation threads and persistence under `<data-dir>/runs/<id>/`.
//! - [`api`]: the REST handlers and the JSON error type.
//! - [`live`]: the shared "latest snapshot" a running simulation publishes for stream clients,
//!   and the [`sim_core::Sink`] that publishes it.
//! - [`snapshot`]: one published state and its wire sections, encoded once for all clients.
//! - [`stream`]: the WebSocket sessions (one task per client, its own cursor into the log).
//! - [`protocol`]: the byte layout of docs/protocol.md.
//!
//! Endpoints, status codes, limits and defaults: docs/api.md.

mod api;
mod live;
pub(crate) mod positions;
pub mod protocol;
pub(crate) mod snapshot;
mod state;
mod stream;

use crate::CliError;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Options of `shellfrag serve`.
#[derive(clap::Args, Debug, Default, Clone)]
pub struct ServeArgs {
    /// Address to listen on (port 0 picks a free port; the address is printed).
    #[arg(long)]
    pub addr: Option<SocketAddr>,
    /// Where runs are persisted (default: $XDG_DATA_HOME/shellfrag if XDG_DATA_HOME is set,
    /// else ./data).
    #[arg(long)]
    pub data_dir: Option<PathBuf>,
    /// Simulations running at once (default: the number of cores).
    #[arg(long)]
    pub max_concurrent: Option<usize>,
    /// Runs waiting for a free slot; beyond it POST /api/runs answers 503 (default 64).
    #[arg(long)]
    pub queue_len: Option<usize>,
    /// Largest `nodes` a POSTed config may ask for (default 200000).
    #[arg(long)]
    pub max_nodes: Option<usize>,
    /// Largest `max_time` (in R/c) a POSTed config may ask for (default 1000).
    #[arg(long)]
    pub max_time: Option<f64>,
    /// Largest request body in bytes (default 1048576).
    #[arg(long)]
    pub max_body_bytes: Option<usize>,
    /// Largest number of WebSocket stream clients at once (default 256).
    #[arg(long)]
    pub max_clients: Option<usize>,
    /// Directory of the viewer page (default: the web/ directory of the source tree).
    #[arg(long)]
    pub web_dir: Option<PathBuf>,
    /// Do not run `npm install` in the web directory when node_modules is missing.
    #[arg(long)]
    pub no_npm_install: bool,
}

/// The resolved server settings (every limit with its default applied).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Settings {
    pub addr: SocketAddr,
    pub data_dir: PathBuf,
    pub max_concurrent: usize,
    pub queue_len: usize,
    pub max_nodes: usize,
    pub max_time: f64,
    pub max_body_bytes: usize,
    pub max_clients: usize,
    pub web_dir: PathBuf,
}

pub const DEFAULT_ADDR: &str = "127.0.0.1:3000";
pub const DEFAULT_QUEUE_LEN: usize = 64;
pub const DEFAULT_MAX_NODES: usize = 200_000;
pub const DEFAULT_MAX_TIME: f64 = 1000.0;
pub const DEFAULT_MAX_BODY_BYTES: usize = 1 << 20;
pub const DEFAULT_MAX_CLIENTS: usize = 256;

impl Settings {
    fn from_args(a: &ServeArgs) -> Result<Settings, CliError> {
        let cores = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1);
        let data_dir = match &a.data_dir {
            Some(d) => d.clone(),
            None => match std::env::var_os("XDG_DATA_HOME") {
                Some(x) if !x.is_empty() => PathBuf::from(x).join("shellfrag"),
                _ => PathBuf::from("data"),
            },
        };
        let s = Settings {
            addr: a
                .addr
                .unwrap_or_else(|| DEFAULT_ADDR.parse().expect("valid default address")),
            data_dir,
            max_concurrent: a.max_concurrent.unwrap_or(cores),
            queue_len: a.queue_len.unwrap_or(DEFAULT_QUEUE_LEN),
            max_nodes: a.max_nodes.unwrap_or(DEFAULT_MAX_NODES),
            max_time: a.max_time.unwrap_or(DEFAULT_MAX_TIME),
            max_body_bytes: a.max_body_bytes.unwrap_or(DEFAULT_MAX_BODY_BYTES),
            max_clients: a.max_clients.unwrap_or(DEFAULT_MAX_CLIENTS),
            web_dir: a
                .web_dir
                .clone()
                .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../web")),
        };
        if s.max_concurrent == 0 || s.max_concurrent > 1024 {
            return Err(CliError::bad_input(
                "--max-concurrent: must be in [1, 1024]",
            ));
        }
        if s.queue_len > 1_000_000 {
            return Err(CliError::bad_input("--queue-len: must be in [0, 1000000]"));
        }
        if s.max_nodes < 4 {
            return Err(CliError::bad_input("--max-nodes: must be at least 4"));
        }
        if !(s.max_time.is_finite() && s.max_time > 0.0) {
            return Err(CliError::bad_input("--max-time: must be a positive number"));
        }
        if s.max_body_bytes < 64 {
            return Err(CliError::bad_input("--max-body-bytes: must be at least 64"));
        }
        Ok(s)
    }
}

pub fn main(args: ServeArgs) -> Result<(), CliError> {
    let settings = Settings::from_args(&args)?;
    if args.web_dir.is_none() && !args.no_npm_install {
        npm_install_once(&settings.web_dir);
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| CliError::failure(format!("tokio runtime: {e}")))?;
    rt.block_on(serve(settings))
}

/// Runs `npm install` in `web` once if it has a package.json but no node_modules.
fn npm_install_once(web: &Path) {
    if !web.join("package.json").is_file() || web.join("node_modules").exists() {
        return;
    }
    eprintln!(
        "shellfrag serve: {} has no node_modules: running `npm install` once",
        web.display()
    );
    match std::process::Command::new("npm")
        .arg("install")
        .current_dir(web)
        .status()
    {
        Ok(s) if s.success() => eprintln!("shellfrag serve: npm install done"),
        Ok(s) => eprintln!("shellfrag serve: warning: npm install failed ({s}); continuing"),
        Err(e) => eprintln!(
            "shellfrag serve: warning: could not run npm ({e}); the viewer page may miss its \
             modules; continuing"
        ),
    }
}

async fn serve(settings: Settings) -> Result<(), CliError> {
    let app = state::App::open(settings.clone()).map_err(|e| {
        CliError::failure(format!("--data-dir {}: {e}", settings.data_dir.display()))
    })?;
    let workers = app.start_workers();
    let listener = tokio::net::TcpListener::bind(settings.addr)
        .await
        .map_err(|e| CliError::failure(format!("--addr {}: {e}", settings.addr)))?;
    let local = listener
        .local_addr()
        .map_err(|e| CliError::failure(format!("local address: {e}")))?;
    if !settings.web_dir.is_dir() {
        eprintln!(
            "shellfrag serve: warning: web directory {} does not exist; / will answer 404",
            settings.web_dir.display()
        );
    }
    eprintln!(
        "shellfrag serve: data in {}, {} run(s) at once, queue {}, web page from {}",
        settings.data_dir.display(),
        settings.max_concurrent,
        settings.queue_len,
        settings.web_dir.display()
    );
    eprintln!("shellfrag serve: listening on http://{local}");
    let router = api::router(app.clone());
    let shutdown_app = app.clone();
    let server = axum::serve(listener, router).with_graceful_shutdown(async move {
        wait_for_signal().await;
        eprintln!("shellfrag serve: shutting down: cancelling runs");
        shutdown_app.begin_shutdown();
        // A second signal exits at once.
        tokio::spawn(async {
            wait_for_signal().await;
            eprintln!("shellfrag serve: second signal: exiting now");
            std::process::exit(130);
        });
    });
    if let Err(e) = server.await {
        eprintln!("shellfrag serve: server error: {e}");
    }
    // HTTP connections are done; wait for the simulation threads (they have been cancelled
    // and write their files) and for the WebSocket sessions to send their close frames.
    let app2 = app.clone();
    let joined = tokio::task::spawn_blocking(move || {
        for w in workers {
            let _ = w.join();
        }
        app2.flush_state_files();
    });
    if tokio::time::timeout(Duration::from_secs(20), joined)
        .await
        .is_err()
    {
        eprintln!("shellfrag serve: warning: simulation threads did not stop within 20 s");
    }
    if tokio::time::timeout(Duration::from_secs(5), app.ws_sessions_done())
        .await
        .is_err()
    {
        eprintln!("shellfrag serve: warning: some stream clients did not close within 5 s");
    }
    eprintln!("shellfrag serve: stopped");
    Ok(())
}

async fn wait_for_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
}

/// Locks a mutex, ignoring poisoning (a panicking simulation thread must not take the server
/// down with it; the data behind our locks stays consistent at every await/unlock point).
pub(crate) fn lock<T>(m: &std::sync::Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

//! Serving: the tokio runtime, the listener, and the orderly shutdown (cancel the runs, let
//! the simulation threads write their files, let the stream sessions close).

use crate::api::router;
use crate::connections::{self, ConnectionLimits};
use crate::error::ServeError;
use crate::registry::App;
use crate::settings::Settings;
use crate::worker::start_workers;
use std::path::Path;
use std::time::Duration;

/// How long a shutdown waits for the cancelled simulations to write their files.
const WORKERS_STOP_TIMEOUT: Duration = Duration::from_secs(20);

/// Serves until Ctrl-C or SIGTERM. With `npm_install`, first runs `npm install` in the web
/// directory if it has a package.json but no node_modules.
pub fn run(settings: Settings, npm_install: bool) -> Result<(), ServeError> {
    settings.check()?;
    if npm_install {
        npm_install_once(&settings.web_dir);
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| ServeError::Failure(format!("tokio runtime: {e}")))?;
    let served = rt.block_on(serve(settings));
    // A simulation thread that did not stop in time must not keep the process alive.
    rt.shutdown_timeout(Duration::from_secs(1));
    served
}

/// The dependencies named in `web`'s package.json that its node_modules lacks (all of them
/// when there is no node_modules; none when there is no package.json).
fn missing_web_modules(web: &Path) -> Vec<String> {
    let Ok(text) = std::fs::read_to_string(web.join("package.json")) else {
        return Vec::new();
    };
    let package: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    package["dependencies"]
        .as_object()
        .into_iter()
        .flat_map(|deps| deps.keys())
        .filter(|name| !web.join("node_modules").join(name).is_dir())
        .cloned()
        .collect()
}

/// Runs `npm install` in `web` once if its node_modules lacks a dependency of its package.json
/// (none installed yet, or a module added since, such as the video muxer).
fn npm_install_once(web: &Path) {
    let missing = missing_web_modules(web);
    if missing.is_empty() {
        return;
    }
    tracing::info!(
        "{}/node_modules lacks {}: running `npm install` once",
        web.display(),
        missing.join(", ")
    );
    match std::process::Command::new("npm")
        .arg("install")
        .current_dir(web)
        .status()
    {
        Ok(s) if s.success() => tracing::info!("npm install done"),
        Ok(s) => tracing::warn!("npm install failed ({s}); continuing"),
        Err(e) => tracing::warn!(
            "could not run npm ({e}); the viewer page may miss its \
             modules; continuing"
        ),
    }
}

async fn serve(settings: Settings) -> Result<(), ServeError> {
    let app = App::open(settings.clone()).map_err(|e| {
        ServeError::Failure(format!("--data-dir {}: {e}", settings.data_dir.display()))
    })?;
    crate::retention::enforce_limit(&app);
    for dir in &settings.import {
        let imported = crate::sweep_import::import_dir(dir)
            .map_err(|e| ServeError::Failure(format!("--import {}: {e}", dir.display())))?;
        tracing::info!(
            "--import {}: {} sweep file(s)",
            dir.display(),
            imported.len()
        );
        for sweep in imported {
            app.sweeps.insert(sweep);
        }
    }
    let workers = start_workers(&app);
    crate::sweep_feed::resume(&app);
    // Built before the address is announced: a client that reads it finds the routes ready.
    let router = router(app.clone());
    let listener = tokio::net::TcpListener::bind(settings.addr)
        .await
        .map_err(|e| ServeError::Failure(format!("--addr {}: {e}", settings.addr)))?;
    let local = listener
        .local_addr()
        .map_err(|e| ServeError::Failure(format!("local address: {e}")))?;
    if !settings.web_dir.is_dir() {
        tracing::warn!(
            "web directory {} does not exist; / will answer 404",
            settings.web_dir.display()
        );
    }
    tracing::info!(
        "data in {}, {} run(s) at once, queue {}, web page from {}",
        settings.data_dir.display(),
        settings.max_concurrent,
        settings.queue_len,
        settings.web_dir.display()
    );
    if let Some(w) = exposure_warning(local.ip(), settings.token.is_some()) {
        tracing::warn!("{w}");
    }
    tracing::info!(
        "access: {}; cross-origin pages: {}",
        match settings.token {
            Some(_) => "the token is required on /api",
            None => "open (no --token)",
        },
        match settings.allow_origins.is_empty() {
            true => "none".to_string(),
            false => settings.allow_origins.join(", "),
        }
    );
    tracing::info!("listening on http://{local}");
    let shutdown_app = app.clone();
    let limits = ConnectionLimits {
        max_connections: settings.max_connections,
        header_timeout: Duration::from_secs_f64(settings.header_timeout_s),
    };
    let server = connections::serve(listener, router, limits, async move {
        wait_for_signal().await;
        // A second signal exits at once, whatever the first one is still waiting for.
        tokio::spawn(async {
            wait_for_signal().await;
            tracing::warn!("second signal: exiting now");
            std::process::exit(130);
        });
        tracing::info!("shutting down: cancelling runs");
        shutdown_app.begin_shutdown();
    });
    server.await;
    // HTTP connections are done; wait for the simulation threads (they have been cancelled
    // and write their files) and for the WebSocket sessions to send their close frames.
    let app2 = app.clone();
    let joined = tokio::task::spawn_blocking(move || {
        for w in workers {
            let _ = w.join();
        }
        app2.flush_state_files();
    });
    if tokio::time::timeout(WORKERS_STOP_TIMEOUT, joined)
        .await
        .is_err()
    {
        tracing::warn!(
            "simulation threads did not stop within {} s; exiting without them",
            WORKERS_STOP_TIMEOUT.as_secs()
        );
        app.flush_state_files();
    }
    if tokio::time::timeout(Duration::from_secs(5), app.sessions.all_ended())
        .await
        .is_err()
    {
        tracing::warn!("some stream clients did not close within 5 s");
    }
    tracing::info!("stopped");
    Ok(())
}

/// The warning for a server that anyone on the network may use: bound beyond loopback
/// without a token.
fn exposure_warning(ip: std::net::IpAddr, has_token: bool) -> Option<String> {
    (!ip.is_loopback() && !has_token).then(|| {
        format!(
            "listening on {ip}, beyond loopback, without --token: anyone who can reach this \
             address may start, read and delete runs"
        )
    })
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

#[cfg(test)]
mod tests {
    use super::{exposure_warning, missing_web_modules};

    #[test]
    fn a_web_module_added_to_package_json_is_missing_until_installed() {
        let web = std::env::temp_dir().join(format!("shellfrag-web-{}", std::process::id()));
        std::fs::create_dir_all(web.join("node_modules/three")).unwrap();
        assert!(
            missing_web_modules(&web).is_empty(),
            "no package.json: nothing to install"
        );
        std::fs::write(
            web.join("package.json"),
            r#"{"dependencies": {"three": "^0.170.0", "mediabunny": "^1.66.6"}}"#,
        )
        .unwrap();
        assert_eq!(missing_web_modules(&web), ["mediabunny"]);
        std::fs::create_dir_all(web.join("node_modules/mediabunny")).unwrap();
        assert!(missing_web_modules(&web).is_empty());
        std::fs::remove_dir_all(&web).unwrap();
    }

    #[test]
    fn binding_beyond_loopback_without_a_token_warns() {
        let any: std::net::IpAddr = "0.0.0.0".parse().unwrap();
        let lan: std::net::IpAddr = "192.168.1.5".parse().unwrap();
        let lo: std::net::IpAddr = "127.0.0.1".parse().unwrap();
        let lo6: std::net::IpAddr = "::1".parse().unwrap();
        assert!(exposure_warning(any, false)
            .unwrap()
            .contains("without --token"));
        assert!(exposure_warning(lan, false).is_some());
        assert_eq!(exposure_warning(any, true), None);
        assert_eq!(exposure_warning(lo, false), None);
        assert_eq!(exposure_warning(lo6, false), None);
    }
}

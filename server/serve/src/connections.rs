//! The accept loop: HTTP/1 connections with a header read timeout and a limit on open
//! connections (axum::serve has neither, so half-sent or idle connections stayed open until
//! the file descriptors ran out).
//!
//! The header read timeout starts whenever a connection waits for a request head: it bounds
//! a client that sends its headers slowly and a keep-alive connection left idle alike. A
//! connection over the limit is closed at once. A WebSocket stream leaves the count once
//! upgraded (`--max-clients` bounds those).

use axum::Router;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use std::future::Future;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::net::TcpListener;
use tokio::sync::{watch, Semaphore};

/// How long a shutdown lets open connections finish their requests.
const DRAIN_TIMEOUT: Duration = Duration::from_secs(5);

/// The limits of the accept loop.
#[derive(Clone, Copy, Debug)]
pub struct ConnectionLimits {
    /// Open HTTP connections at most.
    pub max_connections: usize,
    /// Time a client has to send a request's headers, idle keep-alive time included.
    pub header_timeout: Duration,
}

/// Serves `router` on `listener` until `shutdown` resolves, then lets the open connections
/// finish (at most [`DRAIN_TIMEOUT`]).
pub async fn serve(
    listener: TcpListener,
    router: Router,
    limits: ConnectionLimits,
    shutdown: impl Future<Output = ()>,
) {
    let open = Arc::new(Semaphore::new(limits.max_connections));
    let (stop_tx, stop_rx) = watch::channel(false);
    let mut http = hyper::server::conn::http1::Builder::new();
    http.timer(TokioTimer::new())
        .header_read_timeout(limits.header_timeout);
    let mut last_accept_error: Option<Instant> = None;
    tokio::pin!(shutdown);
    loop {
        let accepted = tokio::select! {
            a = listener.accept() => a,
            _ = &mut shutdown => break,
        };
        let stream = match accepted {
            Ok((stream, _)) => stream,
            Err(e) => {
                // Out of file descriptors and the like: wait rather than spin, log once a second.
                if last_accept_error.is_none_or(|t| t.elapsed() > Duration::from_secs(1)) {
                    tracing::error!("accept: {e}");
                    last_accept_error = Some(Instant::now());
                }
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        let Ok(permit) = open.clone().try_acquire_owned() else {
            continue; // over the limit: dropping the stream closes it
        };
        let _ = stream.set_nodelay(true);
        let service = TowerToHyperService::new(router.clone());
        let conn = http
            .serve_connection(TokioIo::new(stream), service)
            .with_upgrades();
        let mut stop = stop_rx.clone();
        tokio::spawn(async move {
            tokio::pin!(conn);
            tokio::select! {
                _ = conn.as_mut() => {}
                _ = stop.changed() => {
                    conn.as_mut().graceful_shutdown();
                    let _ = conn.await;
                }
            }
            drop(permit);
        });
    }
    drop(listener);
    stop_tx.send_replace(true);
    let all = limits.max_connections as u32;
    let drained = tokio::time::timeout(DRAIN_TIMEOUT, open.acquire_many(all)).await;
    if drained.is_err() {
        tracing::warn!("connections still open after {} s", DRAIN_TIMEOUT.as_secs());
    }
}

//! `GET /api/runs/{id}/stream`: one WebSocket session per client (docs/protocol.md).
//!
//! A session is two tasks: a reader (client -> server: fps changes, bad messages, close) and
//! the writer below, which waits for a publication of the run's [`Live`] state and then sends
//! what this client still lacks: the newest snapshot, the bonds since its own cursor and the
//! fragment ids if their version changed. It holds at most one message in flight, so a slow
//! client costs a bounded amount of memory and never holds up the simulation.

use crate::api_error::ApiError;
use crate::live::{next_frame_time, Live};
use crate::registry::App;
use crate::run::{valid_id, Run};
use crate::status::end_message;
use crate::sync::lock;
use axum::extract::ws::{CloseFrame, Message, Utf8Bytes, WebSocket, WebSocketUpgrade};
use axum::extract::{RawQuery, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use futures_util::stream::{SplitSink, SplitStream};
use futures_util::{SinkExt, StreamExt};
use shellfrag_files::config::clip_quoted;
use shellfrag_wire::protocol::{compact_topology, PositionLayout, PROTOCOL_VERSION};
use shellfrag_wire::snapshot::{FrameKey, IdsPart};
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU16, AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::time::Instant;

pub const DEFAULT_FPS: u32 = 30;
pub const MAX_FPS: u32 = 120;
/// A client that takes no data for this long is dropped.
pub const SEND_TIMEOUT: Duration = Duration::from_secs(30);
/// Largest message a client may send.
pub const MAX_CLIENT_MESSAGE: usize = 64 * 1024;
/// On shutdown, how long a session waits for its run's cancelled end before closing.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(3);
/// Replies to bad client messages queued at most (more are dropped).
const MAX_REPLIES: usize = 16;

const CLOSE_UNSUPPORTED: u16 = 1003;
const PEER_GONE: u16 = 1;

/// What a client asked for in the query string.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct StreamOptions {
    fps: u32,
    layout: PositionLayout,
    ids_delta: bool,
    compact_topology: bool,
}

/// A 400 for a bad query parameter; a long value is quoted by its start only.
fn query_error(field: &str, msg: String) -> ApiError {
    ApiError::new(StatusCode::BAD_REQUEST, clip_quoted(&msg)).field(field)
}

/// The value of query parameter `field` = `v` among `choices` (name, value), or a 400 that
/// names them.
fn one_of<T: Copy>(field: &str, v: &str, choices: &[(&str, T)]) -> Result<T, ApiError> {
    if let Some(&(_, value)) = choices.iter().find(|c| c.0 == v) {
        return Ok(value);
    }
    let names: Vec<String> = choices.iter().map(|c| format!("`{}`", c.0)).collect();
    let (last, rest) = names.split_last().expect("choices");
    let allowed = match rest {
        [] => last.clone(),
        _ => format!("{} or {last}", rest.join(", ")),
    };
    Err(query_error(
        field,
        format!("{field} must be {allowed}, got `{v}`"),
    ))
}

/// `fps=N`, `positions=f32|q16|q16changes`, `ids=full|delta`, `topology=full|compact`; other
/// parameters are ignored.
fn parse_query(q: Option<&str>) -> Result<StreamOptions, ApiError> {
    let mut o = StreamOptions {
        fps: DEFAULT_FPS,
        layout: PositionLayout::F32,
        ids_delta: false,
        compact_topology: false,
    };
    for pair in q.unwrap_or("").split('&') {
        let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
        match k {
            "fps" => {
                o.fps = v
                    .parse::<u32>()
                    .ok()
                    .filter(|f| (1..=MAX_FPS).contains(f))
                    .ok_or_else(|| {
                        query_error(
                            "fps",
                            format!("fps must be an integer in 1 ..= {MAX_FPS}, got `{v}`"),
                        )
                    })?
            }
            "positions" => {
                use PositionLayout::*;
                o.layout = one_of(
                    k,
                    v,
                    &[("f32", F32), ("q16", Q16), ("q16changes", Q16Changes)],
                )?
            }
            "ids" => o.ids_delta = one_of(k, v, &[("full", false), ("delta", true)])?,
            "topology" => o.compact_topology = one_of(k, v, &[("full", false), ("compact", true)])?,
            _ => {}
        }
    }
    Ok(o)
}

pub async fn handler(
    State(app): State<Arc<App>>,
    crate::run_id::RunId(id): crate::run_id::RunId,
    RawQuery(query): RawQuery,
    ws: Result<WebSocketUpgrade, axum::extract::ws::rejection::WebSocketUpgradeRejection>,
) -> Response {
    let run = match valid_id(&id).then(|| app.get(&id)).flatten() {
        Some(r) => r,
        None => return ApiError::not_found_run(&id).into_response(),
    };
    let opts = match parse_query(query.as_deref()) {
        Ok(o) => o,
        Err(e) => return e.into_response(),
    };
    let ws = match ws {
        Ok(ws) => ws,
        Err(e) => {
            return ApiError::new(
                StatusCode::BAD_REQUEST,
                format!("this endpoint needs a WebSocket upgrade: {e}"),
            )
            .into_response()
        }
    };
    let Some(open) = app.sessions.enter(app.settings.max_clients) else {
        return ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            format!(
                "too many stream clients (at most {}, --max-clients)",
                app.settings.max_clients
            ),
        )
        .into_response();
    };
    if app.is_shutting_down() {
        return ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "the server is shutting down",
        )
        .into_response();
    }
    ws.max_message_size(MAX_CLIENT_MESSAGE)
        .max_frame_size(MAX_CLIENT_MESSAGE)
        .on_upgrade(move |socket| async move {
            let _open = open;
            session(socket, app, run, opts).await;
        })
}

/// What the reader tells the writer.
#[derive(Default)]
struct Control {
    replies: Mutex<VecDeque<String>>,
    fps: AtomicU32,
    fps_changed: AtomicBool,
    close: AtomicU16,
    notify: tokio::sync::Notify,
}

async fn read_loop(mut rx: SplitStream<WebSocket>, ctl: Arc<Control>) {
    while let Some(msg) = rx.next().await {
        match msg {
            Ok(Message::Text(t)) => {
                match parse_fps_message(t.as_str()) {
                    Ok(f) => {
                        ctl.fps.store(f, Ordering::Release);
                        ctl.fps_changed.store(true, Ordering::Release);
                    }
                    Err(e) => {
                        let mut q = lock(&ctl.replies);
                        if q.len() < MAX_REPLIES {
                            q.push_back(
                                serde_json::json!({"type": "error", "error": e}).to_string(),
                            );
                        }
                    }
                }
                ctl.notify.notify_one();
            }
            Ok(Message::Binary(_)) => {
                ctl.close.store(CLOSE_UNSUPPORTED, Ordering::Release);
                ctl.notify.notify_one();
                return;
            }
            Ok(Message::Close(_)) | Err(_) => break,
            Ok(_) => {}
        }
    }
    ctl.close.store(PEER_GONE, Ordering::Release);
    ctl.notify.notify_one();
}

fn parse_fps_message(text: &str) -> Result<u32, String> {
    let v: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| format!("expected a JSON message like {{\"fps\": 30}}: {e}"))?;
    let obj = v
        .as_object()
        .ok_or("expected a JSON object like {\"fps\": 30}")?;
    if let Some(k) = obj.keys().find(|k| *k != "fps") {
        return Err(format!(
            "unknown field `{k}`; the only message is {{\"fps\": N}}"
        ));
    }
    let fps = obj
        .get("fps")
        .ok_or("expected a JSON object like {\"fps\": 30}")?;
    fps.as_u64()
        .filter(|f| (1..=MAX_FPS as u64).contains(f))
        .map(|f| f as u32)
        .ok_or_else(|| format!("fps must be an integer in 1 ..= {MAX_FPS}, got {fps}"))
}

type Tx = SplitSink<WebSocket, Message>;

/// Sends with a timeout; false if the client is gone or too slow.
async fn send(tx: &mut Tx, msg: Message) -> bool {
    matches!(
        tokio::time::timeout(SEND_TIMEOUT, tx.send(msg)).await,
        Ok(Ok(()))
    )
}

async fn close(tx: &mut Tx, code: u16, reason: &str) {
    let _ = send(
        tx,
        Message::Close(Some(CloseFrame {
            code,
            reason: Utf8Bytes::from(reason),
        })),
    )
    .await;
}

async fn session(socket: WebSocket, app: Arc<App>, run: Arc<Run>, opts: StreamOptions) {
    let (mut tx, rx) = socket.split();
    let ctl = Arc::new(Control::default());
    let reader = tokio::spawn(read_loop(rx, ctl.clone()));
    let closed = write_loop(&mut tx, &app, &run, opts, &ctl).await;
    if closed {
        // Give the client a moment to answer the close frame.
        let wait = async {
            while ctl.close.load(Ordering::Acquire) == 0 {
                ctl.notify.notified().await;
            }
        };
        let _ = tokio::time::timeout(Duration::from_secs(1), wait).await;
    }
    reader.abort();
}

/// What the writer does next.
enum Next {
    Topology(axum::body::Bytes),
    Frame(Frame),
    End(String),
    Wait(Option<Instant>),
}

/// A frame message for this client and what sending it tells about the client.
struct Frame {
    message: axum::body::Bytes,
    seq: u64,
    /// Length of the broken-bond log at the frame's snapshot.
    broken_len: usize,
    ids_version: Option<u64>,
    last: bool,
    /// Taken against the frame this client got before (see [`Sent::was_in_step`]).
    in_step: bool,
}

/// What one client has been sent so far, and when it may get the next frame.
struct Sent {
    topology: bool,
    /// Seq of the last frame.
    seq: u64,
    /// The broken-bond log up to here is with the client.
    cursor: usize,
    /// Version of the fragment ids the client has.
    ids_version: Option<u64>,
    /// No frame yet: the next one is a key frame.
    first: bool,
    final_frame: bool,
    /// Whether the last frame sent was in step (against the one before it): then the client's
    /// last two frames tell how far each code moved, which residuals are taken against.
    was_in_step: bool,
    fps: u32,
    next_allowed: Instant,
}

impl Sent {
    fn new(fps: u32) -> Sent {
        Sent {
            topology: false,
            seq: 0,
            cursor: 0,
            ids_version: None,
            first: true,
            final_frame: false,
            was_in_step: false,
            fps,
            next_allowed: Instant::now(),
        }
    }

    fn frame_sent(&mut self, f: &Frame) {
        self.seq = f.seq;
        self.cursor = f.broken_len;
        self.ids_version = f.ids_version;
        self.first = false;
        self.final_frame = f.last;
        self.was_in_step = f.in_step;
        self.next_allowed = next_frame_time(self.next_allowed, Instant::now(), self.fps);
    }

    /// The fragment ids part a frame of a snapshot with ids `version` carries for this client:
    /// none if it has them, the changes if it has the version before and they were kept
    /// (`has_delta`), else all.
    fn ids_part(
        &self,
        version: Option<u64>,
        last: bool,
        ids_delta: bool,
        has_delta: bool,
    ) -> IdsPart {
        match version {
            None => IdsPart::None,
            Some(_) if self.first || last => IdsPart::Full,
            Some(v) if self.ids_version == Some(v) => IdsPart::None,
            Some(v) if ids_delta && self.ids_version == Some(v - 1) && has_delta => IdsPart::Delta,
            Some(_) => IdsPart::Full,
        }
    }
}

/// What the writer does next for a client with `sent`, from the run's live state.
fn next_message(live: &Live, sent: &Sent, opts: StreamOptions, join_seq: u64) -> Next {
    let g = lock(&live.inner);
    if !sent.topology {
        return match (&g.topology, &g.end) {
            (Some(t), _) => Next::Topology(t.get(opts.compact_topology).clone()),
            (None, Some(e)) => Next::End(e.message.clone()),
            _ => Next::Wait(None),
        };
    }
    let fresh = g
        .snapshot
        .as_ref()
        .filter(|s| s.seq > sent.seq && !sent.final_frame && (s.seq > join_seq || s.last));
    let Some(s) = fresh.filter(|s| s.last || g.end.is_none()) else {
        return match &g.end {
            Some(e) => Next::End(e.message.clone()),
            None => Next::Wait(None),
        };
    };
    if !s.last && Instant::now() < sent.next_allowed {
        return Next::Wait(Some(sent.next_allowed));
    }
    let from = if sent.first {
        0
    } else {
        sent.cursor.min(s.broken_len)
    };
    let version = s.ids.as_ref().map(|i| i.version);
    let has_delta = s.ids.as_ref().is_some_and(|i| i.delta.is_some());
    let ids = sent.ids_part(version, s.last, opts.ids_delta, has_delta);
    let in_step = !sent.first && s.changes_base == Some(sent.seq);
    let layout = s.layout_for(opts.layout, in_step, sent.was_in_step);
    let key = FrameKey {
        seq: s.seq,
        from,
        ids,
        key_frame: sent.first,
        layout,
    };
    let bonds = g.broken[from..s.broken_len].to_vec();
    let s = s.clone();
    drop(g);
    Next::Frame(Frame {
        message: live.frame_message(&s, key, &bonds),
        seq: s.seq,
        broken_len: s.broken_len,
        ids_version: version,
        last: s.last,
        in_step,
    })
}

/// Acts on what the reader saw (a close, replies to bad messages, an fps change): `Some` if the
/// session is over (true if a close frame was sent).
async fn answer_client(
    tx: &mut Tx,
    ctl: &Control,
    live: &Live,
    client: u64,
    sent: &mut Sent,
) -> Option<bool> {
    match ctl.close.load(Ordering::Acquire) {
        CLOSE_UNSUPPORTED => {
            close(tx, CLOSE_UNSUPPORTED, "binary messages are not supported").await;
            return Some(true);
        }
        0 => {}
        _ => return Some(false),
    }
    let replies: Vec<String> = lock(&ctl.replies).drain(..).collect();
    for r in replies {
        if !send(tx, Message::text(r)).await {
            return Some(false);
        }
    }
    if ctl.fps_changed.swap(false, Ordering::AcqRel) {
        sent.fps = ctl.fps.load(Ordering::Acquire);
        live.set_fps(client, sent.fps);
        sent.next_allowed = Instant::now();
    }
    None
}

/// What a waiting writer wakes up for: a publication, the reader, its own frame time, the
/// server's shutdown and the grace after it.
struct Wakeups {
    seq_rx: tokio::sync::watch::Receiver<u64>,
    shutdown: tokio::sync::watch::Receiver<bool>,
    shutdown_deadline: Option<Instant>,
}

impl Wakeups {
    /// Waits until something may have changed; `Some(true)` once the shutdown grace is over
    /// (the close frame sent).
    async fn wait(&mut self, tx: &mut Tx, ctl: &Control, until: Option<Instant>) -> Option<bool> {
        let far = Instant::now() + Duration::from_secs(3600);
        tokio::select! {
            _ = self.seq_rx.changed() => {}
            _ = ctl.notify.notified() => {}
            _ = tokio::time::sleep_until(until.unwrap_or(far)), if until.is_some() => {}
            _ = self.shutdown.changed(), if self.shutdown_deadline.is_none() => {
                self.shutdown_deadline = Some(Instant::now() + SHUTDOWN_GRACE);
            }
            _ = tokio::time::sleep_until(self.shutdown_deadline.unwrap_or(far)), if self.shutdown_deadline.is_some() => {
                close(tx, 1000, "server shutting down").await;
                return Some(true);
            }
        }
        None
    }
}

/// Returns true if it sent a close frame.
async fn write_loop(
    tx: &mut Tx,
    app: &Arc<App>,
    run: &Arc<Run>,
    opts: StreamOptions,
    ctl: &Control,
) -> bool {
    let status = run.snapshot();
    let hello = serde_json::json!({
        "type": "hello",
        "protocol": PROTOCOL_VERSION,
        "run_id": run.id,
        "state": status.state,
    });
    if !send(tx, Message::text(hello.to_string())).await {
        return false;
    }
    let Some(live) = run.live() else {
        return send_from_disk(tx, run, opts.compact_topology).await;
    };
    let client = live.join(opts.fps, opts.layout);
    struct Leave<'a>(&'a Live, u64);
    impl Drop for Leave<'_> {
        fn drop(&mut self) {
            self.0.leave(self.1);
        }
    }
    let _leave = Leave(&live, client);
    let join_seq = live.snapshot_seq();
    let mut wakeups = Wakeups {
        seq_rx: live.subscribe(),
        shutdown: app.shutdown_signal(),
        shutdown_deadline: None,
    };
    let mut sent = Sent::new(opts.fps);
    loop {
        if let Some(closed) = answer_client(tx, ctl, &live, client, &mut sent).await {
            return closed;
        }
        wakeups.seq_rx.borrow_and_update();
        match next_message(&live, &sent, opts, join_seq) {
            Next::Topology(t) => {
                if !send(tx, Message::Binary(t)).await {
                    return false;
                }
                sent.topology = true;
            }
            Next::Frame(mut frame) => {
                if !send(tx, Message::Binary(std::mem::take(&mut frame.message))).await {
                    return false;
                }
                sent.frame_sent(&frame);
            }
            Next::End(text) => {
                if send(tx, Message::text(text)).await {
                    close(tx, 1000, "").await;
                    return true;
                }
                return false;
            }
            Next::Wait(until) => {
                if let Some(closed) = wakeups.wait(tx, ctl, until).await {
                    return closed;
                }
            }
        }
    }
}

/// A finished run whose live state is gone: its files on disk.
async fn send_from_disk(tx: &mut Tx, run: &Arc<Run>, compact: bool) -> bool {
    let status = run.snapshot();
    let dir = run.dir.clone();
    let files = tokio::task::spawn_blocking(move || {
        let topo = std::fs::read(dir.join("topology.bin"))
            .ok()
            .and_then(|t| match compact {
                true => compact_topology(&t),
                false => Some(t),
            });
        let last = std::fs::read(dir.join("final_frame.bin")).ok();
        // Sent as they are, once they are known to be JSON.
        let json = |name: &str| {
            std::fs::read(dir.join(name))
                .ok()
                .filter(|b| serde_json::from_slice::<serde::de::IgnoredAny>(b).is_ok())
        };
        (topo, last, json("summary.json"), json("events.json"))
    })
    .await;
    let (topo, last, summary, events) = files.unwrap_or((None, None, None, None));
    // Files of an older protocol version (written by an older server) are not replayed.
    let current = |m: &Vec<u8>| m.get(1) == Some(&PROTOCOL_VERSION);
    if let (Some(t), Some(l)) = (topo.filter(current), last.filter(current)) {
        if !send(tx, Message::Binary(t.into())).await || !send(tx, Message::Binary(l.into())).await
        {
            return false;
        }
    }
    let text = end_message(
        status.state,
        status.error.as_deref().unwrap_or(""),
        summary.as_deref(),
        events.as_deref(),
    );
    if !send(tx, Message::text(text)).await {
        return false;
    }
    close(tx, 1000, "").await;
    true
}

#[cfg(test)]
#[path = "stream_tests.rs"]
mod tests;

//! The live state a running simulation shares with its stream clients.
//!
//! The simulation thread never waits on a socket: its [`LiveSink`] publishes, at the fastest
//! rate any connected client asked for (and not at all when nobody is connected), one
//! *latest snapshot* (positions as f32, scalars, step/time, fragment ids with their version)
//! and appends to a broken-bond log that is bounded by the bond count. Each client task keeps
//! its own cursor into the log and the fragment version it sent last, and whenever its socket
//! can take a message it encodes the newest snapshot plus the bonds since its cursor. A slow
//! client therefore skips stale positions but never misses a bond or a fragment change.

use super::lock;
use super::protocol::{encode_topology, positions_le, u32s_le, FrameData};
use axum::body::Bytes;
use sim_core::{Frame, FrameNeed, RunSummary, Scalars, Sink, Topology};
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// The newest published state.
pub struct Snapshot {
    /// Publication counter (shared with topology and end events).
    pub seq: u64,
    pub step: u64,
    pub time: f64,
    pub scalars: Scalars,
    /// Positions as f32 LE bytes (12 N).
    pub positions_le: Bytes,
    pub n_nodes: u32,
    /// Length of the broken-bond log at this snapshot.
    pub broken_len: usize,
    /// Fragment ids as u32 LE bytes (4 N).
    pub fragment_ids_le: Option<Bytes>,
    pub fragments_version: u64,
    /// The run's last frame.
    pub last: bool,
}

impl Snapshot {
    pub fn frame_data(&self) -> FrameData<'_> {
        FrameData {
            step: self.step,
            time: self.time,
            scalars: &self.scalars,
            positions_le: &self.positions_le,
            n_nodes: self.n_nodes,
        }
    }
}

/// How the stream of a run ends: the text message sent after the final frame.
#[derive(Clone)]
pub struct End {
    /// The JSON text message (`{"type":"summary",...}` or `{"type":"end",...}`).
    pub message: String,
}

#[derive(Default)]
pub struct LiveInner {
    /// The encoded topology message, once the mesh exists.
    pub topology: Option<Bytes>,
    pub snapshot: Option<Arc<Snapshot>>,
    /// Every bond broken so far, in order (bounded by the bond count).
    pub broken: Vec<u32>,
    pub end: Option<End>,
}

/// Shared between one simulation thread and its stream clients.
pub struct Live {
    pub inner: Mutex<LiveInner>,
    seq: AtomicU64,
    /// Bumped on every publication; clients wait on it.
    notify: watch::Sender<u64>,
    /// Connected clients and the rate each asked for.
    clients: Mutex<Vec<(u64, u32)>>,
    next_client: AtomicU64,
    /// The fastest rate any connected client asked for; 0 = nobody listens.
    max_fps: AtomicU32,
    /// Frames already encoded for the newest snapshot, shared by the clients that are in step
    /// (same snapshot, same cursor, same fragment version): (key, message).
    encoded: Mutex<Vec<(FrameKey, Bytes)>>,
}

/// What makes one client's frame of a snapshot differ from another's.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct FrameKey {
    pub seq: u64,
    pub from: usize,
    pub with_ids: bool,
    pub key: bool,
}

/// Encoded frames kept per snapshot (clients out of step encode their own).
const ENCODED_CACHE: usize = 8;

impl Default for Live {
    fn default() -> Self {
        Live {
            inner: Mutex::new(LiveInner::default()),
            seq: AtomicU64::new(0),
            notify: watch::channel(0).0,
            clients: Mutex::new(Vec::new()),
            next_client: AtomicU64::new(1),
            max_fps: AtomicU32::new(0),
            encoded: Mutex::new(Vec::new()),
        }
    }
}

impl Live {
    pub fn subscribe(&self) -> watch::Receiver<u64> {
        self.notify.subscribe()
    }

    fn bump(&self) -> u64 {
        let s = self.seq.fetch_add(1, Ordering::AcqRel) + 1;
        self.notify.send_replace(s);
        s
    }

    /// Takes the next publication number (call under the `inner` lock, then [`Live::wake`]).
    fn take_seq(&self) -> u64 {
        self.seq.fetch_add(1, Ordering::AcqRel) + 1
    }

    fn wake(&self, seq: u64) {
        self.notify.send_replace(seq);
    }

    /// Registers a client with its frame rate; returns its handle.
    pub fn join(&self, fps: u32) -> u64 {
        let id = self.next_client.fetch_add(1, Ordering::Relaxed);
        let mut c = lock(&self.clients);
        c.push((id, fps));
        self.update_max(&c);
        id
    }

    pub fn set_fps(&self, client: u64, fps: u32) {
        let mut c = lock(&self.clients);
        if let Some(e) = c.iter_mut().find(|e| e.0 == client) {
            e.1 = fps;
        }
        self.update_max(&c);
    }

    pub fn leave(&self, client: u64) {
        let mut c = lock(&self.clients);
        c.retain(|e| e.0 != client);
        self.update_max(&c);
    }

    fn update_max(&self, c: &[(u64, u32)]) {
        let m = c.iter().map(|e| e.1).max().unwrap_or(0);
        self.max_fps.store(m, Ordering::Release);
    }

    pub fn max_fps(&self) -> u32 {
        self.max_fps.load(Ordering::Acquire)
    }

    pub fn set_topology(&self, bytes: Vec<u8>) {
        lock(&self.inner).topology = Some(Bytes::from(bytes));
        self.bump();
    }

    /// Ends the stream with a text message (sent after the final frame).
    pub fn set_end(&self, message: String) {
        {
            let mut g = lock(&self.inner);
            if g.end.is_some() {
                return;
            }
            g.end = Some(End { message });
        }
        self.bump();
    }

    /// A frame of `snap` for a client, from the shared cache or freshly encoded (and cached).
    pub fn frame_message(&self, snap: &Snapshot, k: FrameKey, bonds: &[u32]) -> Bytes {
        {
            let c = lock(&self.encoded);
            if let Some((_, b)) = c.iter().find(|(key, _)| *key == k) {
                return b.clone();
            }
        }
        let ids = if k.with_ids {
            snap.fragment_ids_le.as_deref()
        } else {
            None
        };
        let msg = Bytes::from(super::protocol::encode_frame(
            &snap.frame_data(),
            bonds,
            ids,
            k.key,
            snap.last,
        ));
        let mut c = lock(&self.encoded);
        c.retain(|(key, _)| key.seq == k.seq);
        if c.len() >= ENCODED_CACHE {
            c.remove(0);
        }
        c.push((k, msg.clone()));
        msg
    }

    /// The last published snapshot's seq (0 if none).
    pub fn snapshot_seq(&self) -> u64 {
        lock(&self.inner).snapshot.as_ref().map_or(0, |s| s.seq)
    }
}

/// The sink the simulation thread drives: publishes snapshots into a [`Live`].
pub struct LiveSink {
    live: Arc<Live>,
    next_due: Option<Instant>,
    ids: Option<Bytes>,
    ids_version: u64,
}

impl LiveSink {
    pub fn new(live: Arc<Live>) -> LiveSink {
        LiveSink {
            live,
            next_due: None,
            ids: None,
            ids_version: u64::MAX,
        }
    }

    fn publish(&mut self, f: &Frame, last: bool) {
        let positions = Bytes::from(positions_le(f.positions));
        if let Some(ids) = f.fragment_ids {
            if self.ids.is_none() || self.ids_version != f.fragments_version {
                self.ids = Some(Bytes::from(u32s_le(ids)));
                self.ids_version = f.fragments_version;
            }
        }
        let seq = {
            let mut g = lock(&self.live.inner);
            if g.broken.len() < f.broken.len() {
                let from = g.broken.len();
                g.broken.extend(f.broken[from..].iter().map(|b| b.bond));
            }
            let snap = Snapshot {
                seq: self.live.take_seq(),
                step: f.step,
                time: f.time,
                scalars: f.scalars,
                positions_le: positions,
                n_nodes: f.positions.len() as u32,
                broken_len: f.broken.len(),
                fragment_ids_le: self.ids.clone(),
                fragments_version: self.ids_version,
                last,
            };
            let seq = snap.seq;
            g.snapshot = Some(Arc::new(snap));
            seq
        };
        self.live.wake(seq);
    }
}

impl Sink for LiveSink {
    fn need(&mut self, _step: u64, _time: f64) -> FrameNeed {
        let fps = self.live.max_fps();
        if fps == 0 {
            return FrameNeed::NONE;
        }
        let now = Instant::now();
        if let Some(due) = self.next_due {
            if now < due {
                return FrameNeed::NONE;
            }
        }
        self.next_due = Some(now + Duration::from_secs_f64(1.0 / fps as f64));
        FrameNeed {
            frame: true,
            fragment_ids: true,
        }
    }

    fn start(&mut self, topology: &Topology) {
        self.live.set_topology(encode_topology(topology));
    }

    fn frame(&mut self, frame: &Frame) {
        self.publish(frame, false);
    }

    fn finish(&mut self, last: &Frame, _summary: &RunSummary) {
        self.publish(last, true);
    }
}

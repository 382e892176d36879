//! The live state a running simulation shares with its stream clients.
//!
//! The simulation thread never waits on a socket: its [`LiveSink`] publishes, at the fastest
//! rate any connected client asked for (and not at all when nobody is connected), one
//! *latest snapshot* (positions, scalars, step/time, the newest fragment ids) and appends to a
//! broken-bond log that is bounded by the bond count. Each client task keeps its own cursor
//! into the log and the fragment-id version it sent last, and whenever its socket can take a
//! message it sends the newest snapshot plus the bonds since its cursor, encoded once for all
//! clients in step. A slow client therefore skips stale positions but never misses a bond or
//! a fragment change.

use crate::sync::lock;
use bytes::Bytes;
use shellfrag_wire::positions::Positions;
use shellfrag_wire::protocol::{compact_topology, encode_topology, PositionLayout};
use shellfrag_wire::snapshot::{FrameKey, Ids, Snapshot};
use sim_core::{Frame, FrameNeed, RunSummary, Sink, Topology};
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// How the stream of a run ends: the text message sent after the final frame.
#[derive(Clone)]
pub struct End {
    /// The JSON text message (`{"type":"summary",...}` or `{"type":"end",...}`).
    pub message: String,
}

/// The topology message in both forms (docs/protocol.md).
#[derive(Clone)]
pub struct Topologies {
    pub full: Bytes,
    pub compact: Bytes,
}

impl Topologies {
    pub fn new(full: Vec<u8>) -> Topologies {
        let compact = compact_topology(&full).expect("a full topology");
        Topologies {
            full: Bytes::from(full),
            compact: Bytes::from(compact),
        }
    }

    /// The form a client asked for.
    pub fn get(&self, compact: bool) -> &Bytes {
        if compact {
            &self.compact
        } else {
            &self.full
        }
    }
}

#[derive(Default)]
pub struct LiveInner {
    /// The encoded topology messages, once the mesh exists.
    pub topology: Option<Topologies>,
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
    /// Connected clients: handle, the rate and the position layout each asked for.
    clients: Mutex<Vec<(u64, u32, PositionLayout)>>,
    next_client: AtomicU64,
    /// The fastest rate any connected client asked for; 0 = nobody listens.
    max_fps: AtomicU32,
    /// Frames already encoded for the newest snapshot, shared by the clients that are in step
    /// (same snapshot, cursor, fragment-id version and layout): (key, message).
    encoded: Mutex<Vec<(FrameKey, Bytes)>>,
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

    /// Registers a client with its frame rate and position layout; returns its handle.
    pub fn join(&self, fps: u32, layout: PositionLayout) -> u64 {
        let id = self.next_client.fetch_add(1, Ordering::Relaxed);
        let mut c = lock(&self.clients);
        c.push((id, fps, layout));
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

    fn update_max(&self, c: &[(u64, u32, PositionLayout)]) {
        let m = c.iter().map(|e| e.1).max().unwrap_or(0);
        self.max_fps.store(m, Ordering::Release);
    }

    pub fn max_fps(&self) -> u32 {
        self.max_fps.load(Ordering::Acquire)
    }

    /// The position layouts the connected clients asked for (each once).
    fn layouts(&self) -> Vec<PositionLayout> {
        let mut out: Vec<PositionLayout> = Vec::with_capacity(2);
        for &(_, _, layout) in lock(&self.clients).iter() {
            if !out.contains(&layout) {
                out.push(layout);
            }
        }
        out
    }

    pub fn set_topology(&self, bytes: Vec<u8>) {
        lock(&self.inner).topology = Some(Topologies::new(bytes));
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
        let msg = Bytes::from(snap.encode(k, bonds));
        let mut c = lock(&self.encoded);
        c.retain(|(key, _)| key.seq == k.seq);
        if c.len() >= ENCODED_CACHE {
            c.remove(0);
        }
        c.push((k, msg.clone()));
        msg
    }

    /// What a finished run's stream is replayed from: the full topology and the final frame
    /// as a key frame (every broken bond, all fragment ids, f32 positions); `None` before the
    /// final frame.
    pub fn final_messages(&self) -> Option<(Bytes, Vec<u8>)> {
        let g = lock(&self.inner);
        let last = g.snapshot.as_ref().filter(|s| s.last)?;
        let topology = g.topology.as_ref()?.full.clone();
        let frame = last.encode(FrameKey::complete(last.seq), &g.broken[..last.broken_len]);
        Some((topology, frame))
    }

    /// The last published snapshot's seq (0 if none).
    pub fn snapshot_seq(&self) -> u64 {
        lock(&self.inner).snapshot.as_ref().map_or(0, |s| s.seq)
    }
}

/// The earliest time of the next frame at `fps`, after the frame due at `prev` was taken at
/// `now`: one period after `prev`, a schedule that does not drift (the live sink and each
/// client's session both timed it from `now`, so every late step and every send pushed the
/// later frames back until a client missed a snapshot, some 5 times per run at 30 fps, and then
/// got whole codes instead of residuals), but at least half a period after `now`, so that
/// after a stall there is no burst. (Generic over the instant: the sink runs on the
/// simulation thread with `std`'s, the sessions on tokio's.)
pub fn next_frame_time<T>(prev: T, now: T, fps: u32) -> T
where
    T: Copy + Ord + std::ops::Add<Duration, Output = T>,
{
    let period = Duration::from_secs_f64(1.0 / fps.max(1) as f64);
    (prev + period).max(now + period / 2)
}

/// How often the live sink asks for fragment ids at most: a labelling costs about four time
/// steps at 10^5 nodes (3 ms), so at 30 frames per second it alone slowed the run by a tenth;
/// the page applies new ids every 150 ms, so more often would be labelled for nothing.
const IDS_INTERVAL: Duration = Duration::from_millis(150);

/// Position buffers kept for reuse (published ones return once no client holds them).
const POSITION_BUFFERS: usize = 4;

/// The sink the simulation thread drives: publishes snapshots into a [`Live`]: the positions
/// in a reused buffer with the layouts the clients asked for, the fragment ids when they
/// changed; client tasks put the messages together.
pub struct LiveSink {
    live: Arc<Live>,
    next_due: Option<Instant>,
    next_ids_due: Option<Instant>,
    ids: Option<Arc<Ids>>,
    /// The ids of `ids`, to compare the next labelling with.
    last_ids: Vec<u32>,
    buffers: Vec<Arc<Positions>>,
    /// The seq of the snapshot published last (the base of the next one's q16 changes).
    published: Option<u64>,
}

impl LiveSink {
    pub fn new(live: Arc<Live>) -> LiveSink {
        LiveSink {
            live,
            next_due: None,
            next_ids_due: None,
            ids: None,
            last_ids: Vec::new(),
            buffers: Vec::new(),
            published: None,
        }
    }

    /// `positions` in a buffer no client holds any more (or a new one), with q16 changes
    /// against the buffer published last.
    fn positions(&mut self, positions: &[[f64; 3]]) -> Arc<Positions> {
        // The newest buffer is the last one; it stays (it is the base of the changes).
        let reusable = self.buffers.len().saturating_sub(1);
        let free = self.buffers[..reusable]
            .iter()
            .position(|b| Arc::strong_count(b) == 1);
        let mut buf = free
            .and_then(|k| Arc::try_unwrap(self.buffers.remove(k)).ok())
            .unwrap_or_default();
        buf.fill(
            positions,
            &self.live.layouts(),
            self.buffers.last().map(|b| &**b),
        );
        let buf = Arc::new(buf);
        if self.buffers.len() >= POSITION_BUFFERS {
            self.buffers.remove(0);
        }
        self.buffers.push(buf.clone());
        buf
    }

    fn update_ids(&mut self, ids: &[u32]) {
        let prev = self.ids.as_deref().map(|i| (i, &self.last_ids[..]));
        if let Some(next) = Ids::next(prev, ids) {
            self.ids = Some(Arc::new(next));
            self.last_ids.clear();
            self.last_ids.extend_from_slice(ids);
        }
    }

    fn publish(&mut self, f: &Frame, last: bool) {
        let positions = self.positions(f.positions);
        if let Some(ids) = f.fragment_ids {
            self.update_ids(ids);
        }
        let seq = {
            let mut g = lock(&self.live.inner);
            if g.broken.len() < f.broken.len() {
                let from = g.broken.len();
                g.broken.extend(f.broken[from..].iter().map(|b| b.bond));
            }
            let seq = self.live.take_seq();
            let changes_base = positions.has_deltas().then_some(self.published).flatten();
            self.published = Some(seq);
            let snap = Snapshot {
                seq,
                changes_base,
                step: f.step,
                time: f.time,
                scalars: f.scalars,
                positions,
                n_nodes: f.positions.len() as u32,
                broken_len: f.broken.len(),
                ids: self.ids.clone(),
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
        if self.next_due.is_some_and(|due| now < due) {
            return FrameNeed::NONE;
        }
        self.next_due = Some(next_frame_time(self.next_due.unwrap_or(now), now, fps));
        let ids = self.next_ids_due.is_none_or(|due| now >= due);
        if ids {
            self.next_ids_due = Some(now + IDS_INTERVAL);
        }
        FrameNeed {
            frame: true,
            fragment_ids: ids,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_times_keep_to_the_rate_however_late_the_sends() {
        let t0 = Instant::now();
        let period = Duration::from_secs_f64(1.0 / 30.0);
        // Every send ends 2 ms after its frame was allowed: the schedule stays at k periods.
        let mut allowed = t0;
        for _ in 0..100 {
            allowed = next_frame_time(allowed, allowed + Duration::from_millis(2), 30);
        }
        let drift = allowed - (t0 + 100 * period);
        assert!(drift < Duration::from_micros(10), "{drift:?}");
        // After a stall (a send that took a second) no burst: at least half a period on.
        let late = allowed + Duration::from_secs(1);
        assert_eq!(next_frame_time(allowed, late, 30), late + period / 2);
    }
}

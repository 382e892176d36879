//! Stored frames for the replay of a finished run (docs/api.md: `GET /api/runs/{id}/frames`).
//!
//! The live sink publishes frames only while a client watches, so the page could not replay a
//! run nobody watched. The [`ReplaySink`] takes its own frames at a fixed simulated-time
//! interval, each a self-contained key frame of the stream's wire format (q16 positions, every
//! fragment id, every bond broken so far), so a client can show any one of them without the
//! ones before. Bounded: at most [`MAX_FRAMES`] frames and [`MAX_BYTES`] bytes per run; when
//! either would be exceeded every other frame is dropped and the interval doubled, so a run
//! keeps between half and all of the frames it may have, evenly spread over whatever time it
//! ran (the first interval is fine, so a run that relaxes early is not left with a handful). The frames live in memory while
//! the run runs and are written as `frames.bin` (the messages back to back) and `frames.json`
//! (their index) when it stops.

use serde::Serialize;
use shellfrag_wire::positions::Positions;
use shellfrag_wire::protocol::{encode_frame, u32s_le, FrameData, IdsSection, PositionLayout};
use sim_core::{Frame, FrameNeed, RunSummary, Sink};

/// Most frames a run keeps (even, so that halving keeps the schedule's multiples).
pub const MAX_FRAMES: usize = 128;
/// Most bytes of frames a run keeps (in memory while it runs, on disk after).
pub const MAX_BYTES: usize = 64 << 20;
/// The first interval spreads [`MAX_FRAMES`] over this share of the time limit, so a run that
/// stops early (relaxed) still keeps more than half of them; thinning coarsens it as it runs.
const FIRST_SHARE: f64 = 64.0;
/// A frame larger than this share of [`MAX_BYTES`] is not stored at all: a shell so large
/// would keep too few frames to be worth a replay (about 2.9 million nodes).
const MAX_FRAME_SHARE: usize = 4;

/// One stored frame in the index (`frames.json`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FrameEntry {
    pub step: u64,
    /// Simulated time in R/c.
    pub t: f64,
    /// Offset and length of the message in `frames.bin`.
    pub offset: u64,
    pub bytes: u64,
}

/// The frames of a run, as written to disk.
pub struct ReplayFrames {
    /// `frames.json`: `{"frames": [FrameEntry, ...]}`.
    pub index: Vec<u8>,
    /// `frames.bin`: the frame messages back to back.
    pub data: Vec<u8>,
}

/// Takes the replay frames of one run (see the module doc).
pub struct ReplaySink {
    /// Simulated seconds between frames (doubles when the store is thinned).
    interval: f64,
    next_time: f64,
    transit_time: f64,
    frames: Vec<(u64, f64, Vec<u8>)>,
    bytes: usize,
    positions: Positions,
    /// Nothing is stored (a single frame would be too large).
    off: bool,
}

impl ReplaySink {
    /// A sink for a run of `max_time` (R/c) with transit time `transit_time` (s).
    pub fn new(max_time: f64, transit_time: f64) -> ReplaySink {
        ReplaySink {
            interval: max_time * transit_time / (FIRST_SHARE * MAX_FRAMES as f64),
            next_time: 0.0,
            transit_time,
            frames: Vec::new(),
            bytes: 0,
            positions: Positions::default(),
            off: false,
        }
    }

    /// Drops every other frame (keeping the first) and doubles the interval.
    fn thin(&mut self) {
        let mut k = 0;
        self.frames.retain(|_| {
            k += 1;
            k % 2 == 1
        });
        self.bytes = self.frames.iter().map(|f| f.2.len()).sum();
        self.interval *= 2.0;
    }

    /// The first multiple of the interval after `time` (kept frames sit on multiples of every
    /// interval, so thinning keeps them evenly spaced).
    fn next_after(&self, time: f64) -> f64 {
        let next = ((time / self.interval).floor() + 1.0) * self.interval;
        if next > time {
            next
        } else {
            time.next_up()
        }
    }

    fn store(&mut self, f: &Frame, last: bool) {
        let Some(ids) = f.fragment_ids else { return };
        if self.off {
            return;
        }
        self.positions
            .fill(f.positions, &[PositionLayout::Q16], None);
        let bonds: Vec<u32> = f.broken.iter().map(|b| b.bond).collect();
        let ids = u32s_le(ids);
        let data = FrameData {
            step: f.step,
            time: f.time,
            scalars: &f.scalars,
            n_nodes: f.positions.len() as u32,
            positions: self.positions.section(PositionLayout::Q16),
            layout: PositionLayout::Q16,
        };
        let msg = encode_frame(&data, &bonds, IdsSection::Full(&ids), true, last);
        if msg.len() > MAX_BYTES / MAX_FRAME_SHARE {
            self.off = true;
            self.frames.clear();
            self.bytes = 0;
            return;
        }
        while !self.frames.is_empty()
            && (self.frames.len() >= MAX_FRAMES || self.bytes + msg.len() > MAX_BYTES)
        {
            self.thin();
            self.next_time = self.next_after(f.time);
        }
        self.bytes += msg.len();
        self.frames.push((f.step, f.time / self.transit_time, msg));
    }

    /// The stored frames as the two files; `None` when there are none.
    pub fn files(&self) -> Option<ReplayFrames> {
        if self.frames.is_empty() {
            return None;
        }
        let mut data = Vec::with_capacity(self.bytes);
        let mut entries = Vec::with_capacity(self.frames.len());
        for (step, t, msg) in &self.frames {
            entries.push(FrameEntry {
                step: *step,
                t: *t,
                offset: data.len() as u64,
                bytes: msg.len() as u64,
            });
            data.extend_from_slice(msg);
        }
        let index = serde_json::to_vec(&serde_json::json!({ "frames": entries })).ok()?;
        Some(ReplayFrames { index, data })
    }

    /// Frames stored so far.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }
}

impl Sink for ReplaySink {
    fn need(&mut self, _step: u64, time: f64) -> FrameNeed {
        if self.off || time < self.next_time {
            return FrameNeed::NONE;
        }
        self.next_time = self.next_after(time);
        FrameNeed {
            frame: true,
            fragment_ids: true,
        }
    }

    fn frame(&mut self, frame: &Frame) {
        self.store(frame, false);
    }

    fn finish(&mut self, last: &Frame, _summary: &RunSummary) {
        // The last frame may repeat the step of the frame taken just before it.
        if self.frames.last().is_some_and(|f| f.0 == last.step) {
            let dropped = self.frames.pop().map_or(0, |f| f.2.len());
            self.bytes -= dropped;
        }
        self.store(last, true);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shellfrag_wire::protocol::{FLAG_FINAL, FLAG_KEY, FLAG_Q16, MSG_FRAME};
    use sim_core::{BrokenBond, Scalars};

    /// Drives the sink through `steps` steps of `dt` (s) on a shell of `n` nodes, one bond
    /// breaking per step; returns it.
    fn drive(sink: &mut ReplaySink, n: usize, steps: u64, dt: f64) {
        let positions: Vec<[f64; 3]> = (0..n).map(|i| [i as f64, 0.0, 1.0]).collect();
        let ids = vec![0u32; n];
        let mut broken = Vec::new();
        for step in 0..steps {
            let time = step as f64 * dt;
            broken.push(BrokenBond {
                bond: step as u32,
                step,
                time,
            });
            let need = sink.need(step, time);
            assert!(
                !need.frame || need.fragment_ids,
                "a replay frame carries the ids"
            );
            let frame = Frame {
                step,
                time,
                positions: &positions,
                velocities: &positions,
                broken: &broken,
                fragment_ids: Some(&ids),
                fragments_version: 0,
                scalars: Scalars::default(),
            };
            if need.frame {
                sink.frame(&frame);
            }
            if step + 1 == steps {
                sink.store(&frame, true);
            }
        }
    }

    #[test]
    fn frames_stay_within_the_bound_evenly_spread_and_self_contained() {
        // Time limit 10 (R/c = 2 s): the run stops at a quarter of it, after 20000 steps.
        let mut sink = ReplaySink::new(10.0, 2.0);
        drive(&mut sink, 50, 20_000, 2.5e-4);
        let n = sink.len();
        assert!((MAX_FRAMES / 2..=MAX_FRAMES).contains(&n), "{n} frames");
        let files = sink.files().expect("frames");
        let index: serde_json::Value = serde_json::from_slice(&files.index).unwrap();
        let list = index["frames"].as_array().unwrap();
        assert_eq!(list.len(), n);
        // Evenly spread except the last, final frame: each frame is the first step at or
        // after its time, so the gaps agree to a time step (1.25e-4 R/c here).
        let t: Vec<f64> = list.iter().map(|e| e["t"].as_f64().unwrap()).collect();
        let gap = (t[n - 2] - t[0]) / (n - 2) as f64;
        for w in t[..n - 1].windows(2) {
            assert!(((w[1] - w[0]) - gap).abs() <= 1.3e-4, "{gap} {t:?}");
        }
        assert!(
            t[n - 1] > 2.49,
            "the last frame is the run's end: {}",
            t[n - 1]
        );
        let mut offset = 0;
        for (k, e) in list.iter().enumerate() {
            assert_eq!(e["offset"].as_u64().unwrap(), offset);
            let bytes = e["bytes"].as_u64().unwrap() as usize;
            let msg = &files.data[offset as usize..offset as usize + bytes];
            let flags = u16::from_le_bytes([msg[2], msg[3]]);
            assert_eq!(msg[0], MSG_FRAME);
            assert_eq!(
                flags & (FLAG_KEY | FLAG_Q16),
                FLAG_KEY | FLAG_Q16,
                "frame {k}"
            );
            assert_eq!(flags & FLAG_FINAL != 0, k == n - 1, "frame {k}");
            // Every bond broken up to its step is listed (one per step, from step 0).
            let step = e["step"].as_u64().unwrap() as u32;
            let n_broken = u32::from_le_bytes(msg[24..28].try_into().unwrap());
            assert_eq!(n_broken, step + 1, "frame {k}");
            offset += bytes as u64;
        }
        assert_eq!(offset as usize, files.data.len());
    }

    #[test]
    fn a_byte_budget_thins_large_frames_and_an_oversized_shell_stores_none() {
        // 10^5 nodes: about 1 MB per frame, so the byte budget binds before the count.
        let mut sink = ReplaySink::new(1.0, 1.0);
        drive(&mut sink, 100_000, 400, 1.0 / 400.0);
        let bytes: usize = sink.files().unwrap().data.len();
        assert!(bytes <= MAX_BYTES, "{bytes}");
        assert!(
            sink.len() >= 16 && sink.len() < MAX_FRAMES,
            "{}",
            sink.len()
        );
        let mut huge = ReplaySink::new(1.0, 1.0);
        drive(&mut huge, MAX_BYTES / MAX_FRAME_SHARE / 10 + 1, 3, 0.5);
        assert!(huge.is_empty() && huge.files().is_none());
        assert_eq!(huge.need(3, 2.0), FrameNeed::NONE);
    }
}

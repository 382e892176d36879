//! One published state of a live run, and the wire sections built from it.
//!
//! The simulation thread only copies: positions into a reused f32 buffer, fragment ids (when a
//! labelling changed them) with the nodes that changed. Each wire encoding of the positions is
//! built lazily, once per snapshot, by the first client task that needs it, so the encoding
//! runs off the simulation thread and is shared by every client.

use super::protocol::{
    encode_frame, positions_f32, positions_q16, u32s_le, FrameData, IdsSection, PositionLayout,
};
use axum::body::Bytes;
use sim_core::Scalars;
use std::sync::{Arc, OnceLock};

/// Positions of one frame (x, y, z per node as f32) and their encodings.
#[derive(Default)]
pub struct Positions {
    xyz: Vec<f32>,
    f32_le: OnceLock<Bytes>,
    q16: OnceLock<Bytes>,
}

impl Positions {
    /// Overwrites the buffer with `positions` (reusing its allocation) and forgets the encodings.
    pub fn fill(&mut self, positions: &[[f64; 3]]) {
        self.xyz.resize(3 * positions.len(), 0.0);
        for (o, p) in self.xyz.chunks_exact_mut(3).zip(positions) {
            o[0] = p[0] as f32;
            o[1] = p[1] as f32;
            o[2] = p[2] as f32;
        }
        self.f32_le = OnceLock::new();
        self.q16 = OnceLock::new();
    }

    /// The positions section in `layout`, encoded on first use.
    pub fn section(&self, layout: PositionLayout) -> &Bytes {
        match layout {
            PositionLayout::F32 => self
                .f32_le
                .get_or_init(|| Bytes::from(positions_f32(&self.xyz))),
            PositionLayout::Q16 => self
                .q16
                .get_or_init(|| Bytes::from(positions_q16(&self.xyz))),
        }
    }
}

/// A set of fragment ids that differs from the one before it, and how.
pub struct Ids {
    /// Counts the distinct id sets published in this run (1, 2, ...).
    pub version: u64,
    /// u32 LE per node.
    pub full: Bytes,
    /// (node, id) u32 LE pairs of the nodes whose id differs from version - 1; `None` for
    /// version 1 and when they would not be smaller than `full` (8 bytes per change against 4
    /// per node: when the largest fragment splits, most nodes change id at once).
    pub delta: Option<Bytes>,
}

impl Ids {
    /// The id section for a client that has version - 1: the changes, or the full list where
    /// they would not be smaller.
    pub fn changes_or_full(&self) -> IdsSection<'_> {
        match &self.delta {
            Some(d) => IdsSection::Delta(d),
            None => IdsSection::Full(&self.full),
        }
    }

    /// The ids after `prev`, or `None` if they are the same.
    pub fn next(prev: Option<(&Ids, &[u32])>, ids: &[u32]) -> Option<Ids> {
        let Some((p, old)) = prev else {
            return Some(Ids {
                version: 1,
                full: Bytes::from(u32s_le(ids)),
                delta: None,
            });
        };
        let pairs: Vec<u32> = ids
            .iter()
            .zip(old)
            .enumerate()
            .filter(|(_, (a, b))| a != b)
            .flat_map(|(i, (&a, _))| [i as u32, a])
            .collect();
        (!pairs.is_empty()).then(|| Ids {
            version: p.version + 1,
            full: Bytes::from(u32s_le(ids)),
            delta: (pairs.len() < ids.len()).then(|| Bytes::from(u32s_le(&pairs))),
        })
    }
}

/// What a client gets of the fragment ids of a snapshot.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum IdsPart {
    None,
    Full,
    Delta,
}

/// What makes one client's frame of a snapshot differ from another's.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct FrameKey {
    pub seq: u64,
    /// First broken-bond log index the frame lists.
    pub from: usize,
    pub ids: IdsPart,
    pub key: bool,
    pub layout: PositionLayout,
}

/// The newest published state.
pub struct Snapshot {
    /// Publication counter (shared with topology and end events).
    pub seq: u64,
    pub step: u64,
    pub time: f64,
    pub scalars: Scalars,
    pub positions: Arc<Positions>,
    pub n_nodes: u32,
    /// Length of the broken-bond log at this snapshot.
    pub broken_len: usize,
    /// The newest fragment ids (not necessarily of this step: they are labelled less often).
    pub ids: Option<Arc<Ids>>,
    /// The run's last frame.
    pub last: bool,
}

impl Snapshot {
    /// The frame message of this snapshot for `k`, listing `bonds` (the log from `k.from`).
    pub fn encode(&self, k: FrameKey, bonds: &[u32]) -> Vec<u8> {
        let ids = match (&self.ids, k.ids) {
            (Some(i), IdsPart::Full) => IdsSection::Full(&i.full),
            (Some(i), IdsPart::Delta) => i.changes_or_full(),
            _ => IdsSection::None,
        };
        let data = FrameData {
            step: self.step,
            time: self.time,
            scalars: &self.scalars,
            n_nodes: self.n_nodes,
            positions: self.positions.section(k.layout),
            layout: k.layout,
        };
        encode_frame(&data, bonds, ids, k.key, self.last)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_change_only_with_their_content_and_list_what_changed() {
        let zeros = [0u32; 6];
        let a = Ids::next(None, &zeros).unwrap();
        assert_eq!((a.version, a.full.len(), a.delta.is_none()), (1, 24, true));
        assert!(Ids::next(Some((&a, &zeros)), &zeros).is_none());
        let b = Ids::next(Some((&a, &zeros)), &[0, 0, 0, 0, 4, 4]).unwrap();
        assert_eq!(b.version, 2);
        assert_eq!(&b.delta.unwrap()[..], &u32s_le(&[4, 4, 5, 4])[..]);
        // Three of six nodes changing: the pairs (24 bytes) would not be smaller than the list.
        let c = Ids::next(Some((&a, &zeros)), &[0, 0, 0, 3, 3, 3]).unwrap();
        assert!(c.delta.is_none());
    }
}

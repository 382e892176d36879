//! One published state of a live run, and the wire sections built from it.
//!
//! The simulation thread copies the positions into a reused buffer with the encodings its
//! clients asked for ([`Positions`]), and the fragment ids (when a labelling changed them) with
//! the nodes that changed. Client tasks put the frame messages together, once for all clients
//! in step.

use crate::positions::Positions;
use crate::protocol::{encode_frame, u32s_le, FrameData, IdsSection, PositionLayout};
use bytes::Bytes;
use sim_core::Scalars;
use std::sync::Arc;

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
    /// A key frame: the broken list complete (`from` is 0), not a delta.
    pub key_frame: bool,
    pub layout: PositionLayout,
}

impl FrameKey {
    /// The frame that needs nothing before it: every broken bond, all fragment ids, f32
    /// positions (a key frame of snapshot `seq`).
    pub fn complete(seq: u64) -> FrameKey {
        FrameKey {
            seq,
            from: 0,
            ids: IdsPart::Full,
            key_frame: true,
            layout: PositionLayout::F32,
        }
    }
}

/// The newest published state.
pub struct Snapshot {
    /// Publication counter (shared with topology and end events).
    pub seq: u64,
    /// The snapshot whose q16 codes the q16 changes of this one are against (the one published
    /// before, on the same grid), if they were taken.
    pub changes_base: Option<u64>,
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
    /// The positions section a client that asked for `wanted` gets of this snapshot: q16
    /// changes only against the frame it got last (`in_step`: that frame is `changes_base`),
    /// residuals only if that frame was in step too (so the client's last two frames are the
    /// ones the residuals' changes are taken from), each where it was built.
    pub fn layout_for(
        &self,
        wanted: PositionLayout,
        in_step: bool,
        was_in_step: bool,
    ) -> PositionLayout {
        match wanted {
            PositionLayout::Q16Changes | PositionLayout::Q16Residuals if in_step => {
                self.positions.available(match was_in_step {
                    true => PositionLayout::Q16Residuals,
                    false => PositionLayout::Q16Changes,
                })
            }
            PositionLayout::Q16Changes | PositionLayout::Q16Residuals => PositionLayout::Q16,
            l => l,
        }
    }

    /// The frame message of this snapshot for `k`, listing `bonds` (the log from `k.from`).
    pub fn encode(&self, k: FrameKey, bonds: &[u32]) -> Vec<u8> {
        let ids = match (&self.ids, k.ids) {
            (Some(i), IdsPart::Full) => IdsSection::Full(&i.full),
            (Some(i), IdsPart::Delta) => i.changes_or_full(),
            _ => IdsSection::None,
        };
        // Changes or residuals only where they were built.
        let layout = self.positions.available(k.layout);
        let data = FrameData {
            step: self.step,
            time: self.time,
            scalars: &self.scalars,
            n_nodes: self.n_nodes,
            positions: self.positions.section(layout),
            layout,
        };
        encode_frame(&data, bonds, ids, k.key_frame, self.last)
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

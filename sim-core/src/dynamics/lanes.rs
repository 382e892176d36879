//! The intact bonds again, laid out for four nodes at a time ("lanes"), so that the force loop
//! can evaluate the k-th bond of four neighbouring nodes with one vector instruction each.
//!
//! Group g holds nodes 4g .. 4g+3; its slot s holds the s-th intact bond of each of the four
//! nodes at index `start[g] + 4 s + lane`. A node with fewer bonds than the group's widest is
//! padded with "empty" slots (zero stiffness, the node itself as partner) that add exactly zero.
//! Slots follow the node's entries in [`BondTable`] and removals permute both alike, so a node's
//! forces are summed in the same order, with the same operations, as the scalar loop: the
//! results are bit-identical whichever path runs.

use super::bonds::BondTable;

/// Nodes per group (one AVX2 register of f64).
pub const LANES: usize = 4;

/// Slot-major bond data of the full groups of four nodes.
#[derive(Clone, Debug)]
pub struct LaneTable {
    /// Nodes covered: the full groups, `4 * (N / 4)`; the rest use the scalar loop.
    pub full_nodes: usize,
    /// First slot index of each group.
    pub start: Vec<u32>,
    /// Slots in use by the group's widest node.
    pub slots: Vec<u32>,
    /// Intact bonds of each node.
    pub live: Vec<u32>,
    pub other: Vec<u32>,
    pub k: Vec<f64>,
    pub k_l0: Vec<f64>,
    pub break_len2: Vec<f64>,
    pub bond: Vec<u32>,
}

impl LaneTable {
    pub fn new(b: &BondTable) -> LaneTable {
        let n = b.live.len();
        let groups = n / LANES;
        let mut start = Vec::with_capacity(groups + 1);
        let mut slots = Vec::with_capacity(groups);
        let mut total = 0u32;
        for g in 0..groups {
            start.push(total);
            let widest = (0..LANES).map(|l| b.live[g * LANES + l]).max().unwrap_or(0);
            slots.push(widest);
            total += widest * LANES as u32;
        }
        start.push(total);
        let m = total as usize;
        let mut t = LaneTable {
            full_nodes: groups * LANES,
            start,
            slots,
            live: b.live[..groups * LANES].to_vec(),
            other: vec![0; m],
            k: vec![0.0; m],
            k_l0: vec![0.0; m],
            break_len2: vec![f64::INFINITY; m],
            bond: vec![u32::MAX; m],
        };
        for g in 0..groups {
            for l in 0..LANES {
                let i = g * LANES + l;
                let s0 = b.start[i] as usize;
                for s in 0..t.slots[g] as usize {
                    let idx = t.start[g] as usize + LANES * s + l;
                    if s < b.live[i] as usize {
                        let en = &b.entries[s0 + s];
                        t.other[idx] = en.other;
                        t.k[idx] = en.k;
                        t.k_l0[idx] = en.k_l0;
                        t.break_len2[idx] = en.break_len2;
                        t.bond[idx] = en.bond;
                    } else {
                        t.other[idx] = i as u32;
                    }
                }
            }
        }
        t
    }

    /// Removes bond `bond` of node `node` the way [`BondTable::remove`] does: the last live slot
    /// takes its place and becomes empty.
    /// As [`super::BondTable::neutralize`]: the slot stays, with no force (bench only).
    pub fn neutralize(&mut self, node: u32, bond: u32) {
        let i = node as usize;
        if i >= self.full_nodes {
            return;
        }
        let base = self.start[i / LANES] as usize + i % LANES;
        if let Some(s) = (0..self.live[i] as usize).find(|&s| self.bond[base + LANES * s] == bond) {
            let a = base + LANES * s;
            self.k[a] = super::bonds::NEUTRAL_STIFFNESS;
            self.k_l0[a] = 0.0;
            self.break_len2[a] = f64::INFINITY;
        }
    }

    pub fn remove(&mut self, node: u32, bond: u32) {
        let i = node as usize;
        if i >= self.full_nodes {
            return;
        }
        let (g, l) = (i / LANES, i % LANES);
        let base = self.start[g] as usize + l;
        let live = self.live[i] as usize;
        let Some(s) = (0..live).find(|&s| self.bond[base + LANES * s] == bond) else {
            return;
        };
        let (a, z) = (base + LANES * s, base + LANES * (live - 1));
        self.other.swap(a, z);
        self.k.swap(a, z);
        self.k_l0.swap(a, z);
        self.break_len2.swap(a, z);
        self.bond.swap(a, z);
        self.other[z] = node;
        self.k[z] = 0.0;
        self.k_l0[z] = 0.0;
        self.break_len2[z] = f64::INFINITY;
        self.bond[z] = u32::MAX;
        self.live[i] -= 1;
        self.slots[g] = (0..LANES)
            .map(|l| self.live[g * LANES + l])
            .max()
            .unwrap_or(0);
    }
}

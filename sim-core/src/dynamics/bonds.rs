//! The intact bonds of each node, as a compressed row table whose live entries come first.
//!
//! A broken bond is swapped behind the live entries of both its nodes, so the force loop only
//! ever visits intact bonds and never tests a "broken" flag.

/// What the force loop reads of one bond end, packed in 32 bytes so that one load stream
/// (and one bounds check) serves the whole inner loop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct Entry {
    /// Squared breaking length (l0 (1 + eps_c))^2.
    pub break_len2: f64,
    /// Stiffness k = E S / l0 (N/m).
    pub k: f64,
    /// k * l0 (N); the force factor is k - k l0 / r.
    pub k_l0: f64,
    /// The other node of the bond.
    pub other: u32,
    /// Bond index.
    pub bond: u32,
}

/// Stiffness of a broken bond left in the loop by `neutralize` (bench only), see there.
pub const NEUTRAL_STIFFNESS: f64 = 1e-200;

/// Per-node table of incident bonds (each bond appears at both ends).
#[derive(Clone, Debug)]
pub struct BondTable {
    /// Start of node i's entries; node i owns `start[i] .. start[i + 1]`.
    pub start: Vec<u32>,
    /// Number of live (intact) entries of node i, stored first in its range.
    pub live: Vec<u32>,
    /// The entries: other node, bond, stiffness, breaking length.
    pub entries: Vec<Entry>,
    /// Dashpot coefficient c = zeta * 2 sqrt(k m_red) (kg/s) of each entry (read with damping only).
    pub damp: Vec<f64>,
}

/// Per-bond material data used to build the table.
pub struct BondData<'a> {
    pub bonds: &'a [[u32; 2]],
    pub stiffness: &'a [f64],
    pub rest_length: &'a [f64],
    pub breaking_strain: &'a [f64],
    pub damping: &'a [f64],
}

impl BondTable {
    pub fn new(n_nodes: usize, d: &BondData) -> BondTable {
        let mut start = vec![0u32; n_nodes + 1];
        for b in d.bonds {
            start[b[0] as usize + 1] += 1;
            start[b[1] as usize + 1] += 1;
        }
        for i in 0..n_nodes {
            start[i + 1] += start[i];
        }
        let m = start[n_nodes] as usize;
        let mut t = BondTable {
            live: (0..n_nodes).map(|i| start[i + 1] - start[i]).collect(),
            start,
            entries: vec![Entry::default(); m],
            damp: vec![0.0; m],
        };
        let mut fill: Vec<u32> = t.start[..n_nodes].to_vec();
        // Bonds are sorted by (low, high), so each node's entries end up sorted by neighbour.
        for (bi, b) in d.bonds.iter().enumerate() {
            for (me, other) in [(b[0], b[1]), (b[1], b[0])] {
                let e = fill[me as usize] as usize;
                fill[me as usize] += 1;
                let l0 = d.rest_length[bi];
                let lb = l0 * (1.0 + d.breaking_strain[bi]);
                t.entries[e] = Entry {
                    break_len2: lb * lb,
                    k: d.stiffness[bi],
                    k_l0: d.stiffness[bi] * l0,
                    other,
                    bond: bi as u32,
                };
                t.damp[e] = d.damping[bi];
            }
        }
        // Entries of each node sorted by neighbour index: the inner loop walks memory forward.
        t
    }

    /// Moves bond `bond` of node `node` behind the node's live entries.
    pub fn remove(&mut self, node: u32, bond: u32) {
        let n = node as usize;
        let s = self.start[n] as usize;
        let live = self.live[n] as usize;
        if let Some(pos) = (s..s + live).find(|&e| self.entries[e].bond == bond) {
            let last = s + live - 1;
            self.entries.swap(pos, last);
            self.damp.swap(pos, last);
            self.live[n] -= 1;
        }
    }

    /// Leaves a broken bond in the loop as a force-free entry instead of removing it: only for
    /// `shellfrag bench skips`, to measure what removing it is worth. (A stiffness of 1e-200
    /// rather than 0 keeps the elastic-energy term k dl^2 / k finite; its force, ~1e-201 N, is
    /// far below the round-off of any real force.)
    pub fn neutralize(&mut self, node: u32, bond: u32) {
        let n = node as usize;
        let s = self.start[n] as usize;
        let live = self.live[n] as usize;
        if let Some(e) = self.entries[s..s + live]
            .iter_mut()
            .find(|e| e.bond == bond)
        {
            *e = Entry {
                break_len2: f64::INFINITY,
                k: NEUTRAL_STIFFNESS,
                k_l0: 0.0,
                ..*e
            };
        }
    }

    /// Number of live entries / 2 = number of intact bonds.
    pub fn intact_bonds(&self) -> usize {
        self.live.iter().map(|&l| l as usize).sum::<usize>() / 2
    }
}

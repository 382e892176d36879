//! The intact bonds, as one flat list per chunk of nodes whose live entries come first.
//!
//! Nodes are split into fixed chunks (the kernel's work units). A bond inside a chunk has one
//! entry: the kernel evaluates it once and updates both nodes through the chunk's force
//! accumulator, half the work of evaluating it from each end. A bond between two chunks has an
//! entry in each, and each chunk keeps only its own node's share, so chunks never write to each
//! other and run in parallel with results that do not depend on the thread count. Both sides
//! compute the same length bit for bit, so they always agree on whether a bond is broken.
//!
//! One flat loop over a chunk's entries, rather than a loop per node over its few bonds, keeps
//! the branch predictor out of the way (a per-node loop of 3-6 bonds mispredicts its exit at
//! every node). A broken bond is swapped behind the live entries, so the loop only ever visits
//! intact bonds and never tests a "broken" flag.

use super::row::Row;

/// What the force loop reads of one entry, packed in 32 bytes so that one load stream serves
/// the whole loop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct Entry {
    /// Squared breaking length (l0 (1 + eps_c))^2.
    pub break_len2: f64,
    /// Stiffness k = E S / l0 (N/m).
    pub k: f64,
    /// k * l0 (N); the force factor is k - k l0 / r.
    pub k_l0: f64,
    /// The node of this chunk (for a bond inside the chunk: its lower node).
    pub me: u32,
    /// The other node.
    pub other: u32,
}

/// What the cold path of a bond past its threshold reads: the softening law's inputs and state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Limit {
    pub rest_length: f64,
    /// 1 / eps_th.
    pub inv_strain_threshold: f64,
    /// Damage D (0: intact); see [`BondTable::set_damage`].
    pub damage: f64,
}

/// Stiffness of a broken bond left in the loop by `neutralize` (bench only), see there.
pub const NEUTRAL_STIFFNESS: f64 = 1e-200;

/// Not in a chunk's list (`BondTable::slot`).
const NONE: u32 = u32::MAX;

/// The bonds of every chunk, see the module doc. `R` is the bond model's own row of constants
/// and state per entry (none for springs: `()`), kept in step with the entries.
#[derive(Clone, Debug)]
pub struct BondTable<R: Row = ()> {
    /// Nodes per chunk: the table is only valid for a kernel with the same chunking.
    pub chunk: usize,
    /// Number of nodes; every node index in the table is below it.
    pub n_nodes: usize,
    /// Start of chunk c's entries; chunk c owns `start[c] .. start[c + 1]`.
    pub start: Vec<u32>,
    /// Number of live (intact) entries of chunk c, stored first in its range.
    pub live: Vec<u32>,
    pub entries: Vec<Entry>,
    /// Bond index of each entry (read when a bond breaks).
    pub bond: Vec<u32>,
    /// Dashpot coefficient c = zeta * 2 sqrt(k m_red) (kg/s) of each entry (read with damping only).
    pub damp: Vec<f64>,
    /// The bond model's row of each entry.
    pub rows: Vec<R>,
    /// The softening law's data of each entry.
    pub limit: Vec<Limit>,
    /// Softening width s: past its threshold a bond's damage grows as (g - 1) / s with the
    /// breaking criterion's value g, and it breaks at D = 1; 0 = brittle (it breaks at g = 1).
    pub softening: f64,
    /// Where each bond's entries are: in the chunk of its lower node, in that of its higher node
    /// (`NONE` for a bond inside one chunk).
    slot: Vec<[u32; 2]>,
}

/// Per-bond material data used to build the table.
pub struct BondData<'a> {
    pub bonds: &'a [[u32; 2]],
    pub stiffness: &'a [f64],
    pub rest_length: &'a [f64],
    pub breaking_strain: &'a [f64],
    pub damping: &'a [f64],
    /// Softening width (see [`BondTable::softening`]).
    pub softening: f64,
}

impl<R: Row> BondTable<R> {
    /// The table of `d`'s bonds for chunks of `chunk` nodes; `row(bond)` makes the bond
    /// model's row of each of a bond's entries.
    pub fn new(
        n_nodes: usize,
        chunk: usize,
        d: &BondData,
        row: impl Fn(usize) -> R,
    ) -> BondTable<R> {
        let chunks = n_nodes.div_ceil(chunk);
        // (me, other, side) of each entry of a bond: the lower node's, and for a bond between
        // chunks the higher node's too.
        let ends = |b: &[u32; 2]| {
            let (lo, hi) = (b[0].min(b[1]), b[0].max(b[1]));
            let cross = lo as usize / chunk != hi as usize / chunk;
            [Some((lo, hi, 0)), cross.then_some((hi, lo, 1))]
        };
        // Entries of a chunk sorted by (me, other): the loop walks the positions forward.
        let mut list: Vec<(u32, u32, usize, usize)> = Vec::with_capacity(d.bonds.len() * 21 / 20);
        for (bi, b) in d.bonds.iter().enumerate() {
            assert!(
                b[0].max(b[1]) < n_nodes as u32,
                "bond {bi} names a node beyond {n_nodes}"
            );
            for (me, other, side) in ends(b).into_iter().flatten() {
                list.push((me, other, bi, side));
            }
        }
        list.sort_unstable_by_key(|&(me, other, _, _)| (me, other));
        let mut start = vec![0u32; chunks + 1];
        for &(me, ..) in &list {
            start[me as usize / chunk + 1] += 1;
        }
        for c in 0..chunks {
            start[c + 1] += start[c];
        }
        let mut t = BondTable {
            chunk,
            n_nodes,
            live: (0..chunks).map(|c| start[c + 1] - start[c]).collect(),
            start,
            entries: Vec::with_capacity(list.len()),
            bond: Vec::with_capacity(list.len()),
            damp: Vec::with_capacity(list.len()),
            rows: Vec::with_capacity(list.len()),
            limit: Vec::with_capacity(list.len()),
            softening: d.softening,
            slot: vec![[NONE; 2]; d.bonds.len()],
        };
        for (e, &(me, other, bi, side)) in list.iter().enumerate() {
            let l0 = d.rest_length[bi];
            let lb = l0 * (1.0 + d.breaking_strain[bi]);
            t.entries.push(Entry {
                break_len2: lb * lb,
                k: d.stiffness[bi],
                k_l0: d.stiffness[bi] * l0,
                me,
                other,
            });
            t.bond.push(bi as u32);
            t.damp.push(d.damping[bi]);
            t.limit.push(Limit {
                rest_length: l0,
                inv_strain_threshold: 1.0 / d.breaking_strain[bi],
                damage: 0.0,
            });
            t.rows.push(row(bi));
            t.slot[bi][side] = e as u32;
        }
        t
    }

    /// The live entries of chunk c.
    pub fn chunk_entries(&self, c: usize) -> std::ops::Range<usize> {
        let s = self.start[c] as usize;
        s..s + self.live[c] as usize
    }

    /// One live entry per intact bond, its lower node's (entry indices, chunk by chunk).
    pub fn bond_entries(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.live.len())
            .flat_map(move |c| self.chunk_entries(c))
            .filter(move |&k| self.entries[k].me < self.entries[k].other)
    }

    /// Takes bond `bond` out of the loop: each of its entries is swapped with the last live one
    /// of its chunk, which then ends the live range.
    pub fn remove(&mut self, bond: u32) {
        for side in 0..2 {
            let e = self.slot[bond as usize][side];
            if e == NONE {
                continue;
            }
            let c = self.entries[e as usize].me as usize / self.chunk;
            let last = self.start[c] + self.live[c] - 1;
            let moved = self.bond[last as usize] as usize;
            let moved_side = self.side_of(last as usize);
            self.entries.swap(e as usize, last as usize);
            self.bond.swap(e as usize, last as usize);
            self.damp.swap(e as usize, last as usize);
            self.limit.swap(e as usize, last as usize);
            self.rows.swap(e as usize, last as usize);
            self.slot[moved][moved_side] = e;
            self.slot[bond as usize][side] = NONE;
            self.live[c] -= 1;
        }
    }

    /// Which of its bond's entries entry e is (0: the lower node's).
    fn side_of(&self, e: usize) -> usize {
        let en = &self.entries[e];
        usize::from(en.me > en.other)
    }

    /// Sets the damage of bond `bond` (both of its entries): from now on its loads are (1 - D)
    /// times the elastic ones, and every force path treats it as past its threshold (the
    /// spring entry's breaking length is -1, so the vector path hands it to the scalar one).
    pub fn set_damage(&mut self, bond: u32, damage: f64) {
        for e in self.slot[bond as usize] {
            if e != NONE {
                let e = e as usize;
                self.limit[e].damage = damage;
                self.entries[e].break_len2 = -1.0;
                self.rows[e].set_damage(damage);
            }
        }
    }

    /// Leaves a broken bond in the loop as a force-free entry instead of removing it: only for
    /// `shellfrag bench skips`, to measure what removing it is worth. (A stiffness of 1e-200
    /// rather than 0 keeps the elastic-energy term k dl^2 / k finite; its force, ~1e-201 N, is
    /// far below the round-off of any real force.)
    pub fn neutralize(&mut self, bond: u32) {
        for e in self.slot[bond as usize] {
            if e != NONE {
                let en = &mut self.entries[e as usize];
                *en = Entry {
                    break_len2: f64::INFINITY,
                    k: NEUTRAL_STIFFNESS,
                    k_l0: 0.0,
                    ..*en
                };
                let row = &mut self.rows[e as usize];
                *row = row.neutralized();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Removing bonds in any order keeps every chunk's live range exactly the intact bonds, each
    /// once per chunk it touches.
    #[test]
    fn removal_keeps_the_live_ranges_exact() {
        // A ring of 10 nodes in chunks of 4, plus chords.
        let mut bonds: Vec<[u32; 2]> = (0..10).map(|i| [i, (i + 1) % 10]).collect();
        bonds.extend([[0, 5], [1, 3], [2, 9], [4, 7], [6, 8]]);
        for b in &mut bonds {
            b.sort();
        }
        bonds.sort();
        let m = bonds.len();
        let ones = vec![1.0; m];
        let mut t: BondTable = BondTable::new(
            10,
            4,
            &BondData {
                bonds: &bonds,
                stiffness: &ones,
                rest_length: &ones,
                breaking_strain: &ones,
                damping: &ones,
                softening: 0.0,
            },
            |_| (),
        );
        let mut intact = vec![true; m];
        for (step, &b) in [3usize, 0, 14, 7, 1, 12, 5, 9].iter().enumerate() {
            t.remove(b as u32);
            intact[b] = false;
            let mut seen: Vec<(usize, u32)> = Vec::new();
            for c in 0..t.live.len() {
                for e in t.chunk_entries(c) {
                    let en = t.entries[e];
                    assert_eq!(en.me as usize / 4, c, "step {step}");
                    assert_eq!(
                        bonds[t.bond[e] as usize],
                        [en.me.min(en.other), en.me.max(en.other)]
                    );
                    seen.push((c, t.bond[e]));
                }
            }
            let mut want: Vec<(usize, u32)> = Vec::new();
            for (bi, &[lo, hi]) in bonds.iter().enumerate() {
                if intact[bi] {
                    want.push((lo as usize / 4, bi as u32));
                    if lo / 4 != hi / 4 {
                        want.push((hi as usize / 4, bi as u32));
                    }
                }
            }
            seen.sort();
            want.sort();
            assert_eq!(seen, want, "step {step}");
        }
    }
}

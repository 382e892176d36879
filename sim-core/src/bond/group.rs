//! Groups of four entries for the four-lane paths: a chunk's entries checked once per step, so
//! that the lanes' reads of node records and writes to accumulator slots need no bounds check
//! each (about 20 checks per bond, a fifth of the beam loop's instructions), and the unchecked
//! reads ([`records`], [`lanes4`]) those paths and the four-node pass use.

use super::accumulate::{slots, Slot};
use super::simd::F4;
use super::table::Entry;

/// The entries of one chunk's range, checked: every entry's own node is in the chunk and its
/// other node is below the node count.
#[derive(Clone, Copy)]
pub(crate) struct CheckedEntries<'a> {
    entries: &'a [Entry],
    first: usize,
    spare: usize,
}

impl<'a> CheckedEntries<'a> {
    /// Checks `entries[range]` for a chunk whose nodes start at `first` with `spare` slots
    /// (its node count; the spare slot's index), the network having `n_nodes` nodes. The
    /// table guarantees both when built; this keeps the unchecked accesses sound whatever
    /// else touched the table. A failure is a broken table, not bad input: it panics.
    #[inline(always)]
    pub(crate) fn new(
        entries: &'a [Entry],
        range: std::ops::Range<usize>,
        first: usize,
        spare: usize,
        n_nodes: usize,
    ) -> CheckedEntries<'a> {
        let entries = &entries[range];
        let fine = entries.iter().fold(true, |ok, e| {
            ok & ((e.me as usize).wrapping_sub(first) < spare) & ((e.other as usize) < n_nodes)
        });
        assert!(fine, "bond table entry outside its chunk or the network");
        CheckedEntries {
            entries,
            first,
            spare,
        }
    }

    /// Number of entries.
    #[inline(always)]
    pub(crate) fn len(&self) -> usize {
        self.entries.len()
    }

    /// The group of entries j .. j + 4 (relative to the range's start; j + 4 <= len).
    #[inline(always)]
    pub(crate) fn group(&self, j: usize) -> Group<'a> {
        let en: &'a [Entry; 4] = self.entries[j..j + 4].try_into().expect("four entries");
        let me = en.map(|e| e.me as usize);
        let other = en.map(|e| e.other as usize);
        let mut s_me = [0; 4];
        let mut s_other = [0; 4];
        let mut inside = [false; 4];
        for l in 0..4 {
            (s_me[l], s_other[l], inside[l]) = slots(me[l], other[l], self.first, self.spare);
        }
        Group {
            entries: en,
            me,
            other,
            lo: [0, 1, 2, 3].map(|l| me[l].min(other[l])),
            hi: [0, 1, 2, 3].map(|l| me[l].max(other[l])),
            s_me,
            s_other,
            inside,
        }
    }
}

/// Four checked entries: their nodes, lower and higher nodes, and accumulator slots (the
/// spare one for a node of another chunk).
#[derive(Clone, Copy)]
pub(crate) struct Group<'a> {
    pub(crate) entries: &'a [Entry; 4],
    pub(crate) me: [usize; 4],
    pub(crate) other: [usize; 4],
    pub(crate) lo: [usize; 4],
    pub(crate) hi: [usize; 4],
    pub(crate) s_me: [usize; 4],
    pub(crate) s_other: [usize; 4],
    pub(crate) inside: [bool; 4],
}

impl Group<'_> {
    /// Whether lane l's own node is the bond's lower one (whose point of view loads take).
    #[inline(always)]
    pub(crate) fn lower(&self, l: usize) -> bool {
        self.me[l] < self.other[l]
    }
}

/// Slot `s` of a chunk's accumulators, unchecked.
///
/// # Safety
/// `s` must be a slot of a [`Group`] checked for a chunk whose accumulators `acc` are (its
/// node count plus the spare slot).
#[inline(always)]
pub(crate) unsafe fn slot(acc: &mut [Slot], s: usize) -> &mut Slot {
    debug_assert!(s < acc.len());
    // SAFETY: the caller's contract.
    unsafe { acc.get_unchecked_mut(s) }
}

/// Pointers to the records `s[n[l]]` of four nodes, read as f64s (unchecked: the gathers'
/// callers check their indices once, not per read).
///
/// # Safety
/// Every `n[l]` must be an index of `s`, and `T` must be made of f64s.
#[inline(always)]
pub unsafe fn records<T>(s: &[T], n: [usize; 4]) -> [*const f64; 4] {
    // SAFETY: the caller's contract.
    n.map(|i| unsafe { s.as_ptr().add(i) } as *const f64)
}

/// `s[i .. i + 4]` as lanes (unchecked).
///
/// # Safety
/// i + 4 <= s.len().
#[inline(always)]
pub unsafe fn lanes4(s: &[f64], i: usize) -> F4 {
    // SAFETY: the caller's contract.
    F4::new(unsafe { *(s.as_ptr().add(i) as *const [f64; 4]) })
}

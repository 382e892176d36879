//! How a chunk's bond loop accumulates: the slot of each of an entry's nodes in the chunk's
//! accumulators, the adds, and the share of a bond's energy each evaluation books. The same for
//! every bond model, so the chunk scheme of [`crate::bond`] is written once.
//!
//! A slot is a 3-vector padded to four f64s, so that the four-lane paths add a bond's vector to
//! it with one load, one add and one store instead of three scalar read-modify-writes (the
//! scatter was as costly as the beam formulas). Each slot still receives the same values in the
//! same order as on the one-at-a-time path, so the sums are bit-identical; the fourth value is
//! never read.

use super::simd::F4;
use crate::geometry::voronoi::V3;

/// One node's accumulator: x, y, z and an unused fourth value, aligned to its 32 bytes (a
/// slot across two cache lines makes every vector add to it split in two).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
pub(crate) struct Slot(pub(crate) [f64; 4]);

/// Accumulator slots of an entry's two nodes i (in the chunk starting at `first`) and j (the
/// spare slot if j is in another chunk), and whether j is in the chunk.
#[inline(always)]
pub(crate) fn slots(i: usize, j: usize, first: usize, spare: usize) -> (usize, usize, bool) {
    let inside = j.wrapping_sub(first) < spare;
    (i - first, if inside { j - first } else { spare }, inside)
}

/// The fraction of dl^2 / k booked for one evaluation of a bond (see the spring kernel's `energy_share`).
#[inline(always)]
pub(crate) fn energy_fraction(inside: bool) -> f64 {
    if inside {
        0.5
    } else {
        0.25
    }
}

/// `buf` ready for a step's sums of `n` nodes and the spare slot. Unless `clean`, zeroed
/// whole (its allocation reused); when `clean`, the last step's node pass has zeroed every
/// node's slot as it read it ([`take`]), while its sums were still in cache (a buffer that
/// step did not use, such as the dashpots' of an undamped one, is as the last pass that used
/// it left it: zero), and only the spare slot, which no node pass reads, is cleared: a separate pass over the accumulators cost a
/// few percent of a step, as it ran through memory the cache no longer held.
pub(crate) fn ready(buf: &mut Vec<Slot>, n: usize, clean: bool) {
    if clean && buf.len() == n + 1 {
        buf[n] = Slot::default();
    } else {
        buf.clear();
        buf.resize(n + 1, Slot::default());
    }
}

/// The 3-vector held in a slot, leaving the slot zero for the next step (see [`ready`]).
#[inline(always)]
pub(crate) fn take(a: &mut Slot) -> V3 {
    let v = [a.0[0], a.0[1], a.0[2]];
    *a = Slot::default();
    v
}

#[inline(always)]
pub(crate) fn add(a: &mut Slot, g: V3) {
    a.0[0] += g[0];
    a.0[1] += g[1];
    a.0[2] += g[2];
}

#[inline(always)]
pub(crate) fn sub(a: &mut Slot, g: V3) {
    a.0[0] -= g[0];
    a.0[1] -= g[1];
    a.0[2] -= g[2];
}

/// [`add`] of a row (x, y, z, 0) of [`crate::bond::simd::V::rows`], in one vector add.
#[inline(always)]
pub(crate) fn add_row(a: &mut Slot, r: F4) {
    (F4::new(a.0) + r).store(&mut a.0);
}

/// [`sub`] of a row, in one vector subtraction.
#[inline(always)]
pub(crate) fn sub_row(a: &mut Slot, r: F4) {
    (F4::new(a.0) - r).store(&mut a.0);
}

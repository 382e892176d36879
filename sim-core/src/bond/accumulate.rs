//! How a chunk's bond loop accumulates: the slot of each of an entry's nodes in the chunk's
//! accumulators, the adds, and the share of a bond's energy each evaluation books. The same for
//! every bond model, so the chunk scheme of [`crate::bond`] is written once.

use crate::geometry::voronoi::V3;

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

#[inline(always)]
pub(crate) fn add(a: &mut V3, g: V3) {
    a[0] += g[0];
    a[1] += g[1];
    a[2] += g[2];
}

#[inline(always)]
pub(crate) fn sub(a: &mut V3, g: V3) {
    a[0] -= g[0];
    a[1] -= g[1];
    a[2] -= g[2];
}

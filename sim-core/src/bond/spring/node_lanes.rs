//! The spring kernel's node pass four nodes at a time with AVX2: the shared translation of
//! [`crate::bond::node_lanes`] (bit-identical to the one-at-a-time pass), its sums booked node
//! by node in node order.
#![cfg(target_arch = "x86_64")]

use crate::bond::accumulate::Slot;
use crate::bond::node_lanes::{
    all_finite, book_translation, store_translation, translate_four, translation_terms, zero_slots,
    Kick,
};
use crate::bond::node_pass::{NodeView, Sums};
use crate::dynamics::Evaluation;
use crate::geometry::voronoi::V3;
use crate::load::traits::Load;

/// The chunk's new positions and velocities, one per node.
pub(super) struct Moved<'a> {
    pub(super) x: &'a mut [V3],
    pub(super) v: &'a mut [V3],
}

/// Nodes 0 .. of the chunk starting at node `first`, four at a time, until fewer than four
/// are left; returns the first node not done (the caller moves the rest one at a time).
///
/// # Safety
/// AVX2 and FMA must be available; `spring` (and, with `DAMP`, `damp`) must have a slot per
/// node of the chunk, whose node count is the length of both output arrays; the node arrays
/// of `nv` must hold the chunk's nodes.
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn four_nodes<L: Load, const DAMP: bool, const DIAG: bool>(
    nv: &NodeView<L>,
    first: usize,
    spring: &mut [Slot],
    damp: &mut [Slot],
    o: Moved,
    sums: &mut Sums,
    e: Evaluation,
    k: Kick,
) -> usize {
    let n = o.x.len();
    assert!(o.v.len() == n && spring.len() >= n && (!DAMP || damp.len() >= n));
    let end = first + n;
    assert!(nv.x.len() >= end && nv.v.len() >= end && nv.inv_mass.len() >= end);
    assert!(!DIAG || nv.mass.len() >= end);
    let mut local = 0;
    while local + 4 <= n {
        let i = first + local;
        // SAFETY: nodes local .. local + 4 of the chunk, inside every array (asserted above).
        unsafe {
            let t = translate_four::<L, DAMP>(nv, i, spring, damp, local, k);
            let terms = translation_terms::<L, DAMP, DIAG>(nv, i, &t, e);
            if DIAG {
                sums.finite &= all_finite(&[t.xn, t.vn]);
            }
            for tt in &terms {
                book_translation::<L, DAMP, DIAG>(sums, tt);
            }
            zero_slots(spring, local);
            if DAMP {
                zero_slots(damp, local);
            }
            store_translation(o.x, o.v, local, &t);
        }
        local += 4;
    }
    local
}

//! The passes over the nodes of a frame in blocks: in parallel on the calling thread's rayon
//! pool (the simulation's, between two steps) or in order on this thread (a client task).

use rayon::prelude::*;

/// Nodes per block of the parallel passes (a multiple of 4: the q16 encoder takes four nodes at
/// a time).
pub(super) const BLOCK: usize = 4096;

/// `f` on each block of BLOCK nodes: `out` has `out_per_node` items per node, `input`
/// `in_per_node`; in parallel on the calling thread's rayon pool, or in order on this thread.
pub(super) fn by_blocks<A: Send, B: Sync>(
    parallel: bool,
    out: &mut [A],
    out_per_node: usize,
    input: &[B],
    in_per_node: usize,
    f: impl Fn((&mut [A], &[B])) + Send + Sync,
) {
    let (o, i) = (out_per_node * BLOCK, in_per_node * BLOCK);
    if parallel {
        out.par_chunks_mut(o).zip(input.par_chunks(i)).for_each(f);
    } else {
        out.chunks_mut(o).zip(input.chunks(i)).for_each(f);
    }
}

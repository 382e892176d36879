//! The unit of parallel work: fixed chunks of consecutive nodes. Every parallel loop (the
//! force kernels, the integrators' node passes) splits the nodes this way and adds the chunks'
//! partial sums in chunk order, so results never depend on the thread count.

/// Nodes per work chunk. Fixed, so partial sums never depend on the thread count.
pub const CHUNK: usize = 2048;

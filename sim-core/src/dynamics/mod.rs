//! Dynamics: the node state and the force kernel of the bond network.
//!
//! The hot loop runs over fixed chunks of nodes in parallel. Within a chunk it goes node by
//! node: a bond inside the chunk is evaluated once, at its lower node, which hands the opposite
//! force to its partner through a chunk-local accumulator; a bond between chunks is evaluated by
//! both of its nodes. No chunk writes to another, there are no atomics and every sum has a fixed
//! order: results are bit-identical for any thread count.

mod beam_bond;
pub mod beam_math;
pub mod beams;
mod beams_avx;
pub mod bonds;
pub mod fragment_damping;
pub mod kernel;
pub mod lanes;
pub mod node;
pub mod springs;
pub mod state;

pub use beams::BeamForces;
pub use bonds::BondTable;
pub use kernel::{ChunkOutput, CHUNK};
pub use springs::SpringForces;
pub use state::State;

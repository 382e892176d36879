//! Dynamics: the bond network, the loading forces and the time integrator.
//!
//! The hot loop runs over fixed chunks of nodes in parallel. Within a chunk it goes node by
//! node: a bond inside the chunk is evaluated once, at its lower node, which hands the opposite
//! force to its partner through a chunk-local accumulator; a bond between chunks is evaluated by
//! both of its nodes. No chunk writes to another, there are no atomics and every sum has a fixed
//! order: results are bit-identical for any thread count.

pub mod bonds;
pub mod gear;
pub mod kernel;
pub mod pressure;
pub mod stability;

pub use bonds::BondTable;
pub use gear::GearState;
pub use kernel::{ChunkOutput, KernelParams, CHUNK};
pub use pressure::TriangleTable;

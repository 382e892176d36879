//! Dynamics: the bond network, the loading forces and the time integrator.
//!
//! The hot loop is node-centric: every node gathers the forces of its intact bonds and of its
//! triangles from the *previous* positions and writes only its own new position and velocity.
//! Each bond is therefore evaluated twice (once from each end), but there is no scatter, no
//! atomics and no order-dependent reduction: results are bit-identical for any thread count.

pub mod bonds;
pub mod gear;
pub mod kernel;
pub mod lanes;
pub mod pressure;
pub mod stability;

pub use bonds::BondTable;
pub use gear::GearState;
pub use kernel::{ChunkOutput, KernelParams, CHUNK};
pub use pressure::TriangleTable;

//! Dynamics: the node state and the contract between the force fields (the bond models of
//! [`crate::bond`]) and the time integrators ([`crate::integrator`]). Both sides import this
//! folder and neither imports the other.
//!
//! - [`state`]: positions, velocities and the nodes' orientations.
//! - [`force_field`]: the [`ForceField`] trait, what one force evaluation is asked to do.
//! - [`chunks`]: the fixed chunks of nodes that every parallel loop works on.
//! - [`fragment_damping`]: the drag on each node's motion relative to its fragment.

pub mod chunks;
pub mod force_field;
pub mod fragment_damping;
pub mod state;

pub use chunks::CHUNK;
pub use force_field::{Evaluation, ForceField, NodeUpdate};
pub use state::State;

//! Geometry: points on the sphere, their Delaunay triangulation and its Voronoi dual.
//!
//! Everything here is computed once per run from (N, seed, placement, radius); the dynamics
//! never changes it.

pub mod mesh;
pub mod placement;
pub mod sfc;
pub mod triangulation;
pub mod voronoi;

pub use mesh::{Mesh, MeshError};
pub use placement::Placement;

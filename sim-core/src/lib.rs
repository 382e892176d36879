//! sim-core: a discrete element model of closed brittle shells (Wittel, Kun, Herrmann and
//! Kröplin, "Fragmentation of shells", PRL 93, 035504, 2004).
//!
//! Pipeline: [`geometry`] (points, Delaunay triangulation, Voronoi dual) -> [`model`] (masses,
//! springs, thresholds) -> [`bond`] (the bond models' force kernels), [`load`] (impact,
//! pressure, plate) and [`integrator`] (velocity Verlet, Gear), which meet in [`dynamics`]
//! (the node state and the force-field contract) -> fracture and [`fragments`] -> [`observables`].
//! [`simulation::Simulation`] drives it as named stages and feeds [`events::Sink`]s.
//! No I/O here beyond what callers hand in.

pub mod bond;
pub mod config;
pub mod crack_events;
pub mod crack_speeds;
pub mod cracks;
pub mod dynamics;
pub mod events;
pub mod fragments;
pub mod geometry;
pub mod integrator;
pub mod load;
pub mod model;
pub mod motion;
pub mod observables;
pub mod simulation;
pub mod sleep;
pub mod speed_stats;
pub mod summary;
pub mod wave_measure;
pub mod wave_speeds;

pub use config::{
    BondModel, CrossSection, Integrator, Loading, PressureSplit, RunConfig, ThresholdDistribution,
};
pub use cracks::BrokenBond;
pub use events::{
    schedule_after, Frame, FrameNeed, ScalarField, ScalarGroup, Scalars, Sink, Topology,
    PLATE_DRAWN_HALF_WIDTH,
};
pub use geometry::{Mesh, Placement};
pub use simulation::{RunControl, SeriesRow, Simulation, Skips};
pub use summary::{RunSummary, StopReason, MODEL_VERSION};

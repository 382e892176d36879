//! Rerun recordings (.rrd) of a run: the same content as the live stream.
//!
//! [`recorder_sink`] returns a [`Sink`] that writes a `.rrd` file while the simulation runs.
//! Layout of a recording (documented for users in docs/recordings.md):
//!
//! - timelines `step` (sequence: the step number) and `sim_time` (duration, simulated seconds);
//! - `shell`: the nodes as `Points3D` (positions per recorded frame, radii static, class ids when
//!   the fragments change) and the surface as `Mesh3D` (triangle indices static, vertex colours
//!   when the fragments change); the exact fragment ids as `fragment_id` (u32 per node, when they
//!   change); a static `AnnotationContext` with the class colours. The mesh has no vertex
//!   positions of its own: the blueprint maps `Mesh3D:vertex_positions` to `Points3D:positions`
//!   (a visualizer component mapping), so the positions, by far the largest part of a recording,
//!   are stored once. Without that blueprint the viewer shows the points only.
//! - `cracks/f000123`: `LineStrips3D`, the dual Voronoi edges (on the reference sphere) of the
//!   bonds that broke since the previous recorded frame, logged once at the frame they appear,
//!   under a new entity, so scrubbing the timeline shows the cracks nucleate, grow and merge;
//! - `plots/{group}/{name}` for every scalar of [`sim_core::Scalars::FIELDS`] (for example
//!   `plots/energy/kinetic`, `plots/fragments/n_fragments`, `plots/shape/mean_radius`):
//!   `Scalars`, at the simulation's series sampling times (where it computes energies anyway)
//!   and at every recorded frame;
//! - the crack events, logged when the run ends ([`story`]): nucleations and mergers as points
//!   under `events/`, an event log (`events/log`), the crack count and total length as plots
//!   (`plots/cracks/count`, `plots/cracks/length`);
//! - energies in E* for a dimensionless run (R = E = rho = 1, where `sim_time` is also in R/c),
//!   else in J;
//! - a blueprint: the shell (its surface; the nodes' points are in the recording but not drawn)
//!   and the crack network with the events in 3D side by side with the plots (one per group,
//!   the fragment counts apart from the fragment shares, the cracks) and the event log.
//!
//! Fragments are coloured by class ids derived from their fragment ids ([`palette`]); the
//! annotation context never changes, only the per-node class ids are re-logged when the labels
//! change.

use sim_core::{RunConfig, Sink};
use std::path::Path;

#[cfg(feature = "rerun")]
mod blueprint;
pub mod palette;
#[cfg(feature = "rerun")]
mod recorder;
#[cfg(feature = "rerun")]
mod story;
#[cfg(feature = "rerun")]
mod viewer_layout;

#[cfg(feature = "rerun")]
pub use recorder::FINAL_STATE_ENV;

/// The Rerun recorder sink writing to `path`, with the frame interval of `cfg`.
#[cfg(feature = "rerun")]
pub fn recorder_sink(path: &Path, cfg: &RunConfig) -> Result<Box<dyn Sink>, String> {
    recorder::Recorder::create(path, cfg).map(|r| Box::new(r) as Box<dyn Sink>)
}

/// The Rerun recorder sink (not available: built without the `rerun` feature).
#[cfg(not(feature = "rerun"))]
pub fn recorder_sink(_path: &Path, _cfg: &RunConfig) -> Result<Box<dyn Sink>, String> {
    Err("built without the rerun feature".into())
}

#[cfg(all(test, not(feature = "rerun")))]
mod tests {
    use super::*;

    #[test]
    fn without_the_feature_the_recorder_says_so() {
        let e = recorder_sink(Path::new("x.rrd"), &RunConfig::default()).err();
        assert_eq!(e.as_deref(), Some("built without the rerun feature"));
    }
}

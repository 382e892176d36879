//! The event stream a simulation produces, and the interface of the sinks that consume it.
//!
//! A sink says before every step whether it wants a frame of that step and with which fields;
//! the simulation computes only what some sink asked for (energies need a diagnostic kernel
//! pass, fragment ids a labelling). With no sink, no frame is built at all.

use crate::geometry::Mesh;
use crate::summary::RunSummary;
use serde::{Deserialize, Serialize};

/// A bond that broke, in the order of breaking.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BrokenBond {
    pub bond: u32,
    pub step: u64,
    pub time: f64,
}

/// Scalars at a frame's time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Scalars {
    pub kinetic: f64,
    pub elastic: f64,
    /// Work done by the pressure so far.
    pub work: f64,
    /// Energy taken out by dashpots so far.
    pub dissipated: f64,
    /// Elastic energy of the bonds that broke so far.
    pub released: f64,
    pub broken_bonds: u64,
    pub n_fragments: u64,
    pub m_max_over_m_tot: f64,
    pub mean_radius: f64,
}

/// What a sink wants of the coming step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameNeed {
    pub frame: bool,
    /// Fragment ids (forces a relabelling if bonds broke).
    pub fragment_ids: bool,
}

impl FrameNeed {
    pub const NONE: FrameNeed = FrameNeed {
        frame: false,
        fragment_ids: false,
    };
    pub fn merge(self, o: FrameNeed) -> FrameNeed {
        FrameNeed {
            frame: self.frame || o.frame,
            fragment_ids: self.fragment_ids || o.fragment_ids,
        }
    }
}

/// The static part of a run, sent once.
pub struct Topology<'a> {
    pub mesh: &'a Mesh,
    pub mass: &'a [f64],
    pub dt: f64,
    /// Time limit of the run (s).
    pub max_time: f64,
    /// Elastic transit time R/c (s).
    pub transit_time: f64,
}

/// One frame: borrowed views of the simulation state at t_n; a sink copies what it keeps.
pub struct Frame<'a> {
    pub step: u64,
    pub time: f64,
    /// Positions x_n.
    pub positions: &'a [[f64; 3]],
    /// Every bond broken since the start, in order; a sink keeps its own cursor into it.
    pub broken: &'a [BrokenBond],
    /// Fragment id of every node, when some sink asked for them.
    pub fragment_ids: Option<&'a [u32]>,
    /// Increments whenever the fragment labels change.
    pub fragments_version: u64,
    /// `n_fragments` and `m_max_over_m_tot` are those of the last labelling: current when
    /// some sink asked for fragment ids of this frame or a series row was due, else older.
    pub scalars: Scalars,
}

/// A consumer of the event stream (live broadcaster, recorder, CLI writer, test probe).
pub trait Sink: Send {
    /// Called before step `step` (time `time`): does the sink want a frame of it?
    fn need(&mut self, step: u64, time: f64) -> FrameNeed;
    fn start(&mut self, _topology: &Topology) {}
    fn frame(&mut self, frame: &Frame);
    /// The last frame (always with fragment ids) and the summary.
    fn finish(&mut self, last: &Frame, summary: &RunSummary);
}

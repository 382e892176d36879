//! The event stream a simulation produces, and the interface of the sinks that consume it.
//!
//! A sink says before every step whether it wants a frame of that step and with which fields;
//! the simulation computes only what some sink asked for (energies need a diagnostic kernel
//! pass, fragment ids a labelling). With no sink, no frame is built at all.

use crate::cracks::BrokenBond;
use crate::geometry::Mesh;
use crate::summary::RunSummary;
use serde::{Deserialize, Serialize};

/// Scalars at a frame's time: the one list that the time series (series.csv), the live
/// stream, the recording and the summary carry. [`Scalars::FIELDS`] names them in the order of
/// [`Scalars::values`]; consumers iterate over that table instead of spelling the fields out.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Scalars {
    pub kinetic: f64,
    pub elastic: f64,
    /// Work done by the pressure so far.
    pub work: f64,
    /// Energy taken out by dashpots so far.
    pub dissipated: f64,
    pub broken_bonds: u64,
    pub n_fragments: u64,
    pub m_max_over_m_tot: f64,
    pub mean_radius: f64,
    /// Elastic energy of the bonds that broke so far.
    pub released: f64,
    /// Kinetic energy of the nodes' rotation (beams; 0 for springs).
    pub rotational: f64,
    /// Share of the broken bonds that lie between two fragments (of the last labelling).
    pub boundary_fraction: f64,
    /// Number of crack clusters: broken bonds joined through shared triangles (of the last
    /// labelling).
    pub crack_clusters: u64,
}

/// What a scalar measures, for grouping (plots, tables).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ScalarGroup {
    /// An energy (J).
    Energy,
    /// A count or share of broken bonds or fragments.
    Fragments,
    /// A length (m).
    Shape,
}

/// One entry of [`Scalars::FIELDS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct ScalarField {
    /// The field's name (the series.csv column, the JSON key).
    pub name: &'static str,
    /// A short human label (plot legends).
    pub label: &'static str,
    pub group: ScalarGroup,
    /// Whether the value is a whole number (written without exponent).
    pub integer: bool,
}

const fn field(name: &'static str, label: &'static str, group: ScalarGroup) -> ScalarField {
    ScalarField {
        name,
        label,
        group,
        integer: false,
    }
}

const fn count(name: &'static str, label: &'static str) -> ScalarField {
    ScalarField {
        name,
        label,
        group: ScalarGroup::Fragments,
        integer: true,
    }
}

/// Number of scalars.
pub const N_SCALARS: usize = 12;

impl Scalars {
    /// The scalars in the order of [`Scalars::values`].
    pub const FIELDS: [ScalarField; N_SCALARS] = [
        field("kinetic", "kinetic", ScalarGroup::Energy),
        field("elastic", "elastic", ScalarGroup::Energy),
        field("work", "load work", ScalarGroup::Energy),
        field("dissipated", "dissipated", ScalarGroup::Energy),
        count("broken_bonds", "broken bonds"),
        count("n_fragments", "fragments"),
        field("m_max_over_m_tot", "M_max / M_tot", ScalarGroup::Fragments),
        field("mean_radius", "mean radius", ScalarGroup::Shape),
        field("released", "released (broken bonds)", ScalarGroup::Energy),
        field("rotational", "rotational kinetic", ScalarGroup::Energy),
        field(
            "boundary_fraction",
            "broken bonds on fragment boundaries",
            ScalarGroup::Fragments,
        ),
        count("crack_clusters", "crack clusters"),
    ];

    /// The values in the order of [`Scalars::FIELDS`] (counts as f64).
    pub fn values(&self) -> [f64; N_SCALARS] {
        [
            self.kinetic,
            self.elastic,
            self.work,
            self.dissipated,
            self.broken_bonds as f64,
            self.n_fragments as f64,
            self.m_max_over_m_tot,
            self.mean_radius,
            self.released,
            self.rotational,
            self.boundary_fraction,
            self.crack_clusters as f64,
        ]
    }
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

/// Half the side of the square of the plate that viewers draw (the plane itself is unbounded),
/// in units of R: the recorder and the page show the same 4 R x 4 R square, centred under the
/// shell's start centre, wide enough for the shell and the fragments sliding off near it.
pub const PLATE_DRAWN_HALF_WIDTH: f64 = 2.0;

/// The static part of a run, sent once.
pub struct Topology<'a> {
    pub mesh: &'a Mesh,
    pub mass: &'a [f64],
    pub dt: f64,
    /// Time limit of the run (s).
    pub max_time: f64,
    /// Elastic transit time R/c (s).
    pub transit_time: f64,
    /// Height z_p of the plate (the plane z = z_p, normal +z) of a plate throw (m).
    pub plate_height: Option<f64>,
}

/// One frame: borrowed views of the simulation state at t_n; a sink copies what it keeps.
pub struct Frame<'a> {
    pub step: u64,
    pub time: f64,
    /// Positions x_n.
    pub positions: &'a [[f64; 3]],
    /// The velocities the next step reads, as [`crate::Simulation::node_motion`] has them
    /// (velocity Verlet: v_{n+1/2}, half a step after the positions).
    pub velocities: &'a [[f64; 3]],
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

/// The first time of a schedule `next, next + interval, ...` that lies after `t`, summed as
/// the sinks always did (so the times stay the same to the bit). Where `interval` is below
/// the float spacing at `next` the sum stalls; the schedule then jumps just past `t`, so the
/// loop ends for any interval, zero included.
pub fn schedule_after(mut next: f64, interval: f64, t: f64) -> f64 {
    while next <= t {
        let after = next + interval;
        next = if after > next { after } else { t.next_up() };
    }
    next
}

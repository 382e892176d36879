//! The simulation pipeline: setup, the time step as named stages, stop rules, sinks and the
//! summary.
//!
//! - [`setup`]: mesh, model, load, integrator and the start state from a configuration.
//! - [`step`]: one time step, `advance`, as a list of stages: integrate (forces and motion),
//!   fracture (remove the bonds that broke), account (energies, scalars, the series row).
//! - [`run`]: the loop that drives the steps, feeds the sinks and decides when to stop.
//! - [`ledger`]: the running energy sums.
//!
//! Each stage's wall time is counted in [`StageCounters`].

mod ledger;
mod run;
mod setup;
mod step;

use crate::config::{NaturalUnits, RunConfig};
use crate::cracks::BrokenBond;
use crate::cracks::{boundary_fraction, ClusterScratch};
use crate::dynamics::fragment_damping::FragmentDamping;
use crate::dynamics::{BondTable, ChunkOutput, State};
use crate::events::Scalars;
use crate::fragments::{fragment_masses, fragment_stats, label_fragments_into};
use crate::geometry::voronoi::V3;
use crate::geometry::{Mesh, MeshError};
use crate::integrator::Integrator;
use crate::load::AnyLoad;
use crate::model::Model;
use crate::observables::FragmentStats;
use crate::summary::StageCounters;
use ledger::Ledger;
use serde::{Deserialize, Serialize};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

/// One row of the time series (series.csv): the scalars at t_n, the energy residual and the
/// step. Serialised flat (t, the scalars, residual, step), the order of series.csv's columns.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeriesRow {
    pub t: f64,
    #[serde(flatten)]
    pub scalars: Scalars,
    pub residual: f64,
    pub step: u64,
}

/// Why a simulation could not be set up.
#[derive(Debug, Clone)]
pub enum SetupError {
    Config(crate::config::ConfigError),
    Mesh(MeshError),
}

impl std::fmt::Display for SetupError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SetupError::Config(e) => e.fmt(f),
            SetupError::Mesh(e) => e.fmt(f),
        }
    }
}
impl std::error::Error for SetupError {}

/// How a caller stops a running [`Simulation::run`]: set `cancel` from any thread and the run
/// ends after the current step with [`crate::StopReason::Cancelled`].
#[derive(Clone, Default)]
pub struct RunControl {
    pub cancel: Arc<AtomicBool>,
}

/// Work the pipeline skips when a scene does not need it, all on by default. Switching one off
/// only costs time (results stay correct); `shellfrag bench skips` measures what each is worth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Skips {
    /// Broken bonds leave the force loop (off: they stay as force-free entries), so a node
    /// with no intact bond left does no bond work at all (it moves ballistically).
    pub drop_broken_bonds: bool,
    /// Fragments are relabelled only when bonds broke since the last labelling (off: at every
    /// diagnostic step and frame).
    pub relabel_only_after_breaks: bool,
    /// Stop once every bond is broken or none broke for `quiet_time` (off: run to `max_time`).
    pub early_stop: bool,
}

impl Default for Skips {
    fn default() -> Self {
        Skips {
            drop_broken_bonds: true,
            relabel_only_after_breaks: true,
            early_stop: true,
        }
    }
}

/// The fragment labels and their statistics, relabelled only when bonds broke.
struct Fragments {
    labels: Vec<u32>,
    /// Reused buffers: the next labelling, the fragment masses by root for the statistics.
    label_scratch: Vec<u32>,
    mass_scratch: Vec<f64>,
    /// Bonds broke since the last labelling.
    dirty: bool,
    /// Counts changes of the labels (a broken bond need not split anything): sinks re-send
    /// the ids only when it moves.
    version: u64,
    stats: FragmentStats,
    /// Crack scalars of the last labelling, and the cluster labelling's buffers.
    boundary_fraction: f64,
    crack_clusters: u64,
    cluster_scratch: ClusterScratch,
}

impl Fragments {
    /// The fragment and crack scalars of the last labelling into `s`.
    fn copy_scalars(&self, s: &mut Scalars) {
        s.n_fragments = self.stats.n_fragments as u64;
        s.m_max_over_m_tot = self.stats.m_max_over_m_tot;
        s.boundary_fraction = self.boundary_fraction;
        s.crack_clusters = self.crack_clusters;
    }
}

/// The bonds' fracture state.
struct Damage {
    intact: Vec<bool>,
    intact_count: usize,
    log: Vec<BrokenBond>,
    /// Reused buffer of the bonds broken in one step.
    scratch: Vec<(u32, f64)>,
    last_break_time: f64,
}

/// A running shell simulation.
pub struct Simulation {
    pub cfg: RunConfig,
    /// Natural units of `cfg`, computed once.
    units: NaturalUnits,
    pub model: Model,
    bonds: BondTable,
    load: AnyLoad,
    integrator: Box<dyn Integrator>,
    /// Whether the kernel may use its AVX2 path (results are the same either way).
    vector_path: bool,
    skips: Skips,
    state: State,
    outs: Vec<ChunkOutput>,
    pub dt: f64,
    step: u64,
    started: bool,
    damage: Damage,
    fragments: Fragments,
    ledger: Ledger,
    last: Scalars,
    non_finite: bool,
    series: Vec<SeriesRow>,
    sample_interval: f64,
    next_sample: f64,
    /// The last check of the fragments' internal motion for the relaxed stop: (time, J).
    relax_check: Option<(f64, f64)>,
    /// With `fragment_damping` > 0: the drag, and the fragment labels it last used with the
    /// number of broken bonds they were made for (usize::MAX: not labelled yet).
    fragment_damping: Option<(FragmentDamping, Vec<u32>, usize)>,
    pub counters: StageCounters,
    warnings: Vec<String>,
}

impl Simulation {
    pub fn mesh(&self) -> &Mesh {
        &self.model.mesh
    }
    pub fn step_index(&self) -> u64 {
        self.step
    }
    /// Time t_n of the next step to run.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }
    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Positions x_n of the next step to run (the current state).
    pub fn positions(&self) -> &[V3] {
        &self.state.x
    }
    pub fn broken_log(&self) -> &[BrokenBond] {
        &self.damage.log
    }
    pub fn intact(&self) -> &[bool] {
        &self.damage.intact
    }
    pub fn intact_bonds(&self) -> usize {
        self.damage.intact_count
    }
    pub fn series(&self) -> &[SeriesRow] {
        &self.series
    }
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
    /// Scalars of the last diagnostic step.
    pub fn last_scalars(&self) -> Scalars {
        self.last
    }

    /// Switches the vectorised (AVX2) force path on or off; a test hook, since both paths
    /// give bit-identical results.
    pub fn set_vector_path(&mut self, on: bool) {
        self.vector_path = on;
    }

    /// Sets the whole shell turning rigidly at angular velocity `omega` (rad/s) about the
    /// origin: v_i = omega x x_i and, for beams, every node spinning with omega. Only before
    /// the first step (a test and demonstration hook: a rigid motion must strain nothing).
    pub fn set_rigid_motion(&mut self, omega: glam::DVec3) {
        assert!(!self.started, "set_rigid_motion before the first step");
        for (v, x) in self.state.v.iter_mut().zip(&self.state.x) {
            *v = omega.cross(glam::DVec3::from_array(*x)).to_array();
        }
        if let Some(r) = &mut self.state.rot {
            r.w.fill(omega);
        }
    }

    /// Switches skipped work back on, to measure what skipping it is worth (bench hook).
    pub fn set_skips(&mut self, skips: Skips) {
        self.skips = skips;
    }

    /// The internal pressure now (Pa), for a pressure loading: P0, or less once a leaking gas
    /// has found torn triangles.
    pub fn pressure(&self) -> Option<f64> {
        self.load.pressure()
    }

    /// Energy-ledger residual at the last diagnostic step (J).
    pub fn residual(&self) -> f64 {
        self.ledger.residual
    }

    /// Energy put in up to the last diagnostic step: initial energy plus the load's work (J).
    pub fn imparted_energy(&self) -> f64 {
        self.ledger.imparted(self.last.work)
    }

    /// Fragment id of every node, relabelling first if bonds broke since the last labelling.
    pub fn fragment_ids(&mut self) -> &[u32] {
        self.relabel_if_needed();
        &self.fragments.labels
    }

    /// Fragment (id, mass) pairs, largest first.
    pub fn fragments(&mut self) -> Vec<(u32, f64)> {
        self.relabel_if_needed();
        fragment_masses(&self.fragments.labels, &self.model.mass)
    }

    /// The velocities the next step reads: v_{n-1/2} for velocity Verlet (synchronised
    /// velocities of the current positions would need the next force), the predicted v_n for
    /// Gear.
    pub fn half_step_velocities(&self) -> &[V3] {
        &self.state.v
    }

    fn relabel_if_needed(&mut self) {
        let f = &mut self.fragments;
        let needed = f.dirty || !self.skips.relabel_only_after_breaks;
        if !needed && f.version > 0 {
            return;
        }
        let t0 = Instant::now();
        let n = self.model.mesh.n_nodes();
        label_fragments_into(
            &mut f.label_scratch,
            n,
            &self.model.mesh.bonds,
            &self.damage.intact,
        );
        if f.version == 0 || f.label_scratch != f.labels {
            std::mem::swap(&mut f.labels, &mut f.label_scratch);
            f.stats = fragment_stats(&f.labels, &self.model.mass, &mut f.mass_scratch);
            f.version += 1;
        }
        let mesh = &self.model.mesh;
        f.boundary_fraction = boundary_fraction(mesh, &self.damage.log, &f.labels);
        f.crack_clusters = f.cluster_scratch.count(mesh, &self.damage.log) as u64;
        f.dirty = false;
        self.counters.labellings += 1;
        self.counters.labelling_s += t0.elapsed().as_secs_f64();
    }

    /// The fragments' internal kinetic energy now (J): kinetic energy beyond each fragment's
    /// rigid motion (see [`crate::motion`]), from x_n and the velocities the next step reads.
    pub fn internal_kinetic_energy(&mut self) -> f64 {
        self.relabel_if_needed();
        crate::motion::internal_kinetic_energy(&self.fragments.labels, &self.node_motion())
    }

    /// The nodes' state as the fragment motion analysis reads it: x_n (the positions of the
    /// last frame), the velocities the next step reads (velocity Verlet: v_{n+1/2}; Gear: the
    /// predicted v_{n+1}), the masses and, for beams, the spins and their inertia. With
    /// [`Simulation::fragment_ids`] it is what [`crate::motion::fragment_motion`] takes.
    pub fn node_motion(&self) -> crate::motion::NodeMotion<'_> {
        let spin = self.state.rot.as_ref().zip(self.model.beams.as_ref());
        crate::motion::NodeMotion {
            x: &self.state.x_at_forces,
            v: &self.state.v,
            mass: &self.model.mass,
            spin: spin.map(|(r, b)| (&r.w[..], &b.inertia[..])),
        }
    }

    /// Relabels if bonds broke and puts the fragment statistics into the last scalars, so a
    /// frame with fragment ids (and the final frame) carries their counts.
    fn refresh_fragment_scalars(&mut self) {
        self.relabel_if_needed();
        self.fragments.copy_scalars(&mut self.last);
    }
}

//! The [`Simulation`] type: what a running shell holds (model, bond network, load, integrator,
//! state, damage, fragments, ledger) and what callers may read of it. Its stages live in
//! [`super::setup`], [`super::step`] and [`super::run`].

use super::damping_start::DampingStart;
use super::ledger::Ledger;
use super::options::Skips;
use super::series::SeriesRow;
use crate::bond::{ChunkOutput, Network};
use crate::config::{NaturalUnits, RunConfig};
use crate::crack_events::{crack_events, CrackEvent};
use crate::cracks::BrokenBond;
use crate::cracks::{boundary_fraction, ClusterScratch};
use crate::dynamics::fragment_damping::FragmentDamping;
use crate::dynamics::State;
use crate::events::Scalars;
use crate::fragments::{fragment_masses, fragment_stats, label_fragments_into};
use crate::geometry::voronoi::V3;
use crate::geometry::Mesh;
use crate::integrator::Integrator;
use crate::load::AnyLoad;
use crate::model::Model;
use crate::observables::FragmentStats;
use crate::sleep::budget::{fragment_budgets, BondView, FragmentBudget};
use crate::summary::StageCounters;
use std::time::Instant;

/// The fragment labels and their statistics, relabelled only when bonds broke.
pub(super) struct Fragments {
    pub(super) labels: Vec<u32>,
    /// Reused buffers: the next labelling, the fragment masses by root for the statistics.
    pub(super) label_scratch: Vec<u32>,
    pub(super) mass_scratch: Vec<f64>,
    /// Bonds broke since the last labelling.
    pub(super) dirty: bool,
    /// Counts changes of the labels (a broken bond need not split anything): sinks re-send
    /// the ids only when it moves.
    pub(super) version: u64,
    pub(super) stats: FragmentStats,
    /// Crack scalars of the last labelling, and the cluster labelling's buffers.
    pub(super) boundary_fraction: f64,
    pub(super) crack_clusters: u64,
    pub(super) cluster_scratch: ClusterScratch,
}

impl Fragments {
    /// The fragment and crack scalars of the last labelling into `s`.
    pub(super) fn copy_scalars(&self, s: &mut Scalars) {
        s.n_fragments = self.stats.n_fragments as u64;
        s.m_max_over_m_tot = self.stats.m_max_over_m_tot;
        s.boundary_fraction = self.boundary_fraction;
        s.crack_clusters = self.crack_clusters;
    }
}

/// The bonds' fracture state.
pub(super) struct Damage {
    pub(super) intact: Vec<bool>,
    pub(super) intact_count: usize,
    pub(super) log: Vec<BrokenBond>,
    /// Reused buffer of the bonds broken in one step.
    pub(super) scratch: Vec<(u32, f64)>,
    pub(super) last_break_time: f64,
}

/// A running shell simulation.
pub struct Simulation {
    pub cfg: RunConfig,
    /// Natural units of `cfg`, computed once.
    pub(super) units: NaturalUnits,
    pub model: Model,
    pub(super) bonds: Network,
    pub(super) load: AnyLoad,
    pub(super) integrator: Box<dyn Integrator>,
    /// Whether the kernel may use its AVX2 path (results are the same either way).
    pub(super) vector_path: bool,
    pub(super) skips: Skips,
    pub(super) state: State,
    pub(super) outs: Vec<ChunkOutput>,
    pub dt: f64,
    pub(super) step: u64,
    pub(super) started: bool,
    pub(super) damage: Damage,
    pub(super) fragments: Fragments,
    pub(super) ledger: Ledger,
    pub(super) last: Scalars,
    pub(super) non_finite: bool,
    pub(super) series: Vec<SeriesRow>,
    pub(super) sample_interval: f64,
    pub(super) next_sample: f64,
    /// The last check of the fragments' internal motion for the relaxed stop: (time, J).
    pub(super) relax_check: Option<(f64, f64)>,
    /// When an escaping gas left the shell (s), if it has.
    pub(super) escape_time: Option<f64>,
    /// With `fragment_damping` > 0: the drag, and the fragment labels it last used with the
    /// number of broken bonds they were made for (usize::MAX: not labelled yet).
    pub(super) fragment_damping: Option<(FragmentDamping, Vec<u32>, usize)>,
    /// When that drag starts.
    pub(super) damping_start: DampingStart,
    pub counters: StageCounters,
    pub(super) warnings: Vec<String>,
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
    /// When the fragment drag started (s), if it has.
    pub fn fragment_damping_started(&self) -> Option<f64> {
        self.damping_start.started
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

    /// Sets every node's start velocity to `v(x_i)` of its rest position, spins at zero: a hook
    /// for measuring the network's waves ([`crate::wave_measure`]). Only before the
    /// first step.
    pub fn set_velocities(&mut self, v: impl Fn(V3) -> V3) {
        assert!(!self.started, "set_velocities before the first step");
        for (vi, x) in self.state.v.iter_mut().zip(&self.state.x) {
            *vi = v(*x);
        }
        if let Some(r) = &mut self.state.rot {
            r.w.fill(glam::DVec3::ZERO);
        }
    }

    /// Breaks `bonds` before the first step, a notch cut into the shell at rest (no energy
    /// released): they enter the log at step 0, time 0, in the order given. Only before the
    /// first step; bonds out of range are ignored.
    pub fn cut(&mut self, bonds: &[u32]) {
        assert!(!self.started, "cut before the first step");
        let n = self.damage.intact.len();
        for &b in bonds.iter().filter(|&&b| (b as usize) < n) {
            self.break_bond(b, 0.0);
        }
        self.fragments.dirty = true;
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

    pub(super) fn relabel_if_needed(&mut self) {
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

    /// The crack events of the breaks so far: nucleations, growths, mergers and separations
    /// (see [`crate::crack_events`]).
    pub fn crack_events(&self) -> Vec<CrackEvent> {
        crack_events(&self.model.mesh, &self.model.mass, &self.damage.log)
    }

    /// Every fragment's energy budget against the least energy that could break one of its
    /// bonds (see [`crate::sleep`]), at x_n, the next step's velocities and the nodes' current
    /// orientations.
    pub fn fragment_budgets(&mut self) -> Vec<FragmentBudget> {
        self.relabel_if_needed();
        let rot = self.state.rot.as_ref().map(|r| &r.m[..]);
        let elastic = self.bonds.elastic_energies(&self.state.x, rot);
        let breaking = self.bonds.breaking_energies();
        let view = BondView {
            ends: &self.model.mesh.bonds,
            rest_length: &self.model.rest_length,
            breaking_strain: &self.model.breaking_strain,
            elastic: &elastic,
            breaking: &breaking,
        };
        let spin = self.state.rot.as_ref().zip(self.model.beams.as_ref());
        let nodes = crate::motion::NodeMotion {
            x: &self.state.x,
            v: &self.state.v,
            mass: &self.model.mass,
            spin: spin.map(|(r, b)| (&r.w[..], &b.inertia[..])),
        };
        fragment_budgets(&self.fragments.labels, &nodes, &view)
    }

    /// Relabels if bonds broke and puts the fragment statistics into the last scalars, so a
    /// frame with fragment ids (and the final frame) carries their counts.
    pub(super) fn refresh_fragment_scalars(&mut self) {
        self.relabel_if_needed();
        self.fragments.copy_scalars(&mut self.last);
    }
}

//! The simulation pipeline: setup, the time loop, stop rules, sinks and the summary.
//!
//! One step = kernel (forces + velocity Verlet) -> breaking (remove broken bonds from the force
//! loop, book their energy) -> optional diagnostics and labelling -> sinks. Each stage's wall time
//! is counted in [`StageCounters`].

use crate::config::{Integrator, Loading, NaturalUnits, PressureSplit, RunConfig};
use crate::dynamics::bonds::{BondData, BondTable};
use crate::dynamics::gear::GearState;
use crate::dynamics::kernel::{self, ChunkOutput, KernelInputs, KernelParams, CHUNK};
use crate::dynamics::pressure::TriangleTable;
use crate::events::{BrokenBond, Frame, FrameNeed, Scalars, Sink, Topology};
use crate::fragments::{fragment_masses, fragment_stats, label_fragments_into};
use crate::geometry::voronoi::V3;
use crate::geometry::{Mesh, MeshError};
use crate::model::Model;
use crate::observables::FragmentStats;
use crate::summary::{AppliedLoad, EnergyLedger, RunSummary, StageCounters, StopReason};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// One row of the time series (series.csv).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeriesRow {
    pub step: u64,
    pub t: f64,
    pub kinetic: f64,
    pub elastic: f64,
    pub work: f64,
    pub dissipated: f64,
    pub released: f64,
    pub residual: f64,
    pub broken_bonds: u64,
    pub n_fragments: u64,
    pub m_max_over_m_tot: f64,
    pub mean_radius: f64,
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

/// Cancellation and progress reporting for [`Simulation::run`].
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

/// A running shell simulation.
pub struct Simulation {
    pub cfg: RunConfig,
    /// Natural units of `cfg`, computed once.
    units: NaturalUnits,
    pub model: Model,
    bonds: BondTable,
    /// Whether the kernel may use its AVX2 path (results are the same either way).
    vector_path: bool,
    skips: Skips,
    triangles: TriangleTable,
    x: Vec<V3>,
    v: Vec<V3>,
    x_prev: Vec<V3>,
    v_prev: Vec<V3>,
    outs: Vec<ChunkOutput>,
    /// The higher derivatives of Gear's predictor-corrector (None: velocity Verlet).
    gear: Option<GearState>,
    pub dt: f64,
    pressure: f64,
    vent: bool,
    step: u64,
    primed: bool,
    intact: Vec<bool>,
    intact_count: usize,
    broken_log: Vec<BrokenBond>,
    /// Reused buffer of the bonds broken in one step.
    broken_scratch: Vec<(u32, f64)>,
    labels: Vec<u32>,
    /// Reused buffers: the next labelling, the fragment masses by root for the statistics.
    label_scratch: Vec<u32>,
    mass_scratch: Vec<f64>,
    labels_dirty: bool,
    fragments_version: u64,
    stats: FragmentStats,
    work_acc: f64,
    dissipated_acc: f64,
    released: f64,
    first_work: f64,
    first_dissipated: f64,
    initial_energy: f64,
    last_break_time: f64,
    last: Scalars,
    last_residual: f64,
    non_finite: bool,
    series: Vec<SeriesRow>,
    sample_interval: f64,
    next_sample: f64,
    pub counters: StageCounters,
    warnings: Vec<String>,
}

impl Simulation {
    /// Builds mesh and model from a validated configuration.
    pub fn new(cfg: &RunConfig) -> Result<Simulation, SetupError> {
        cfg.validate().map_err(SetupError::Config)?;
        let t0 = Instant::now();
        let mesh = Mesh::generate(
            cfg.nodes,
            cfg.radius,
            cfg.placement,
            cfg.min_separation,
            cfg.seed,
        )
        .map_err(SetupError::Mesh)?;
        let mut sim = Simulation::with_mesh(Arc::new(mesh), cfg)?;
        sim.counters.setup_s = t0.elapsed().as_secs_f64();
        Ok(sim)
    }

    /// Builds the model on a given mesh (its positions are the stress-free state).
    pub fn with_mesh(mesh: Arc<Mesh>, cfg: &RunConfig) -> Result<Simulation, SetupError> {
        cfg.validate().map_err(SetupError::Config)?;
        let model = Model::new(mesh.clone(), cfg);
        let n = mesh.n_nodes();
        let units = cfg.natural_units();
        let bonds = BondTable::new(
            n,
            CHUNK,
            &BondData {
                bonds: &mesh.bonds,
                stiffness: &model.stiffness,
                rest_length: &model.rest_length,
                breaking_strain: &model.breaking_strain,
                damping: &model.damping,
            },
        );
        let (pressure, split, vent) = match cfg.loading {
            Loading::Pressure {
                pressure_split,
                vent,
                ..
            } => (cfg.pressure(), pressure_split, vent),
            Loading::Impact { .. } => (0.0, PressureSplit::Voronoi, false),
        };
        let triangles = TriangleTable::new(&mesh, split, &model.breaking_strain);
        let v0 = cfg.impact_velocity();
        let x = mesh.positions.clone();
        let mut v: Vec<V3> = x
            .iter()
            .map(|p| {
                let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                [v0 * p[0] / r, v0 * p[1] / r, v0 * p[2] / r]
            })
            .collect();
        // The discrete sum of m_i v0 x_i/|x_i| is not exactly zero: remove the centre-of-mass
        // velocity (a relative correction of order 1e-5) so that the momentum is zero.
        let total_mass = model.total_mass();
        let mut p = [0.0f64; 3];
        for (vi, m) in v.iter().zip(&model.mass) {
            for k in 0..3 {
                p[k] += m * vi[k];
            }
        }
        for vi in v.iter_mut() {
            for k in 0..3 {
                vi[k] -= p[k] / total_mass;
            }
        }
        let dt = cfg.dt_fraction * model.dt_stable;
        let breathing = units.breathing_period;
        let sample_interval = cfg
            .sample_interval
            .map(|s| s * units.transit_time)
            .unwrap_or(breathing / 50.0)
            .max(dt);
        let mut warnings = Vec::new();
        let l = &model.rest_length;
        let mean_l = l.iter().sum::<f64>() / l.len() as f64;
        let min_l = l.iter().cloned().fold(f64::INFINITY, f64::min);
        if min_l < 0.1 * mean_l {
            warnings.push(format!(
                "shortest bond is {:.2e} of the mean bond length: the stable time step is reduced to {:.3e} s ({:.2e} R/c); placement \"poisson_disk\" avoids this",
                min_l / mean_l,
                model.dt_stable,
                model.dt_stable / units.transit_time
            ));
        }
        if cfg.dt_fraction > 1.0 {
            warnings.push(format!(
                "dt_fraction {} exceeds the stability bound 1: the integration may diverge",
                cfg.dt_fraction
            ));
        }
        let n_bonds = mesh.bonds.len();
        Ok(Simulation {
            cfg: cfg.clone(),
            units: units.clone(),
            skips: Skips::default(),
            bonds,
            vector_path: true,
            triangles,
            x_prev: x.clone(),
            v_prev: v.clone(),
            x,
            v,
            outs: vec![ChunkOutput::default(); n.div_ceil(CHUNK)],
            gear: None,
            dt,
            pressure,
            vent,
            step: 0,
            primed: false,
            intact: vec![true; n_bonds],
            intact_count: n_bonds,
            broken_log: Vec::new(),
            broken_scratch: Vec::new(),
            labels: vec![0; n],
            label_scratch: Vec::new(),
            mass_scratch: Vec::new(),
            labels_dirty: false,
            fragments_version: 0,
            stats: FragmentStats {
                n_fragments: 1,
                m_max_over_m_tot: 1.0,
                mbar: 0.0,
            },
            work_acc: 0.0,
            dissipated_acc: 0.0,
            released: 0.0,
            first_work: 0.0,
            first_dissipated: 0.0,
            initial_energy: 0.0,
            last_break_time: 0.0,
            last: Scalars::default(),
            last_residual: 0.0,
            non_finite: false,
            series: Vec::new(),
            sample_interval,
            next_sample: 0.0,
            counters: StageCounters::default(),
            warnings,
            model,
        })
    }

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
    /// Positions x_n of the next step to run (the current state).
    pub fn positions(&self) -> &[V3] {
        &self.x
    }
    pub fn broken_log(&self) -> &[BrokenBond] {
        &self.broken_log
    }
    pub fn intact(&self) -> &[bool] {
        &self.intact
    }
    pub fn intact_bonds(&self) -> usize {
        self.intact_count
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

    /// Switches skipped work back on, to measure what skipping it is worth (bench hook).
    pub fn set_skips(&mut self, skips: Skips) {
        self.skips = skips;
    }

    /// Energy-ledger residual at the last diagnostic step (J).
    pub fn residual(&self) -> f64 {
        self.last_residual
    }

    /// Energy put in up to the last diagnostic step: initial energy plus pressure work (J).
    pub fn imparted_energy(&self) -> f64 {
        self.imparted()
    }

    /// Fragment id of every node, relabelling first if bonds broke since the last labelling.
    pub fn fragment_ids(&mut self) -> &[u32] {
        self.relabel_if_needed();
        &self.labels
    }

    /// Fragment (id, mass) pairs, largest first.
    pub fn fragments(&mut self) -> Vec<(u32, f64)> {
        self.relabel_if_needed();
        fragment_masses(&self.labels, &self.model.mass)
    }

    /// Synchronised velocities v_n of the current positions would need the next force; this
    /// returns the stored half-step velocities v_{n-1/2}.
    pub fn half_step_velocities(&self) -> &[V3] {
        &self.v
    }

    fn relabel_if_needed(&mut self) {
        let needed = self.labels_dirty || !self.skips.relabel_only_after_breaks;
        if !needed && self.fragments_version > 0 {
            return;
        }
        let t0 = Instant::now();
        let n = self.model.mesh.n_nodes();
        label_fragments_into(
            &mut self.label_scratch,
            n,
            &self.model.mesh.bonds,
            &self.intact,
        );
        // The version counts changes of the labels (a broken bond need not split anything):
        // sinks re-send the ids only when it moves.
        if self.fragments_version == 0 || self.label_scratch != self.labels {
            std::mem::swap(&mut self.labels, &mut self.label_scratch);
            self.stats = fragment_stats(&self.labels, &self.model.mass, &mut self.mass_scratch);
            self.fragments_version += 1;
        }
        self.labels_dirty = false;
        self.counters.labellings += 1;
        self.counters.labelling_s += t0.elapsed().as_secs_f64();
    }

    /// Relabels if bonds broke and puts the fragment statistics into the last scalars, so a
    /// frame with fragment ids (and the final frame) carries their counts.
    fn refresh_fragment_scalars(&mut self) {
        self.relabel_if_needed();
        self.last.n_fragments = self.stats.n_fragments as u64;
        self.last.m_max_over_m_tot = self.stats.m_max_over_m_tot;
    }

    /// One kernel call: reads (x, v), writes (x_prev, v_prev).
    fn run_kernel(&mut self, p: KernelParams) {
        let inp = KernelInputs {
            bonds: &self.bonds,
            vector: self.vector_path,
            triangles: &self.triangles,
            mass: &self.model.mass,
            inv_mass: &self.model.inv_mass,
            x: &self.x,
            v: &self.v,
        };
        kernel::run(&inp, &mut self.x_prev, &mut self.v_prev, &mut self.outs, p);
    }

    /// Starts the integrator. Velocity Verlet: v_{-1/2} = v_0 - F_0 dt / (2m). Gear: the
    /// acceleration a_0 = F_0 / m is the second derivative, the higher ones start at zero.
    fn prime(&mut self) {
        let gear = self.cfg.integrator == Integrator::Gear;
        let damping = self.cfg.damping > 0.0;
        let p = KernelParams {
            kick: -0.5 * self.dt,
            drift: 0.0,
            dt: 0.0,
            half: 0.0,
            accel_out: gear,
            pressure: self.pressure,
            damping,
            diagnostics: false,
        };
        self.run_kernel(p);
        if gear {
            self.gear = Some(self.gear_start(p));
        } else {
            std::mem::swap(&mut self.v, &mut self.v_prev);
        }
        self.x_prev.copy_from_slice(&self.x);
        self.primed = true;
    }

    /// Gear's derivatives at t_0, so that the first steps carry no start-up error (zero higher
    /// derivatives would leave an energy offset of order dt^2). With a_0 in `v_prev`, the jerk
    /// and snap are central differences of the acceleration at t_0 +- dt along the Taylor
    /// trajectory (x_0 + s v_0 + s^2/2 a_0 + s^3/6 j, v_0 + s a_0 + s^2/2 j), evaluated twice:
    /// the second pass includes the jerk of the first. Errors: O(dt^2) in the jerk and snap,
    /// so O(dt^5) in the scaled values the predictor uses.
    fn gear_start(&mut self, p: KernelParams) -> GearState {
        let (x0, v0, a0) = (self.x.clone(), self.v.clone(), self.v_prev.clone());
        let n = x0.len();
        let h = self.dt;
        let mut jerk = vec![[0.0; 3]; n];
        let mut snap = vec![[0.0; 3]; n];
        let mut a_at = [vec![[0.0; 3]; n], vec![[0.0; 3]; n]];
        for _pass in 0..2 {
            for (k, s) in [h, -h].into_iter().enumerate() {
                for i in 0..n {
                    for d in 0..3 {
                        self.x[i][d] = x0[i][d]
                            + s * v0[i][d]
                            + s * s / 2.0 * a0[i][d]
                            + s * s * s / 6.0 * jerk[i][d];
                        self.v[i][d] = v0[i][d] + s * a0[i][d] + s * s / 2.0 * jerk[i][d];
                    }
                }
                self.run_kernel(p);
                a_at[k].copy_from_slice(&self.v_prev);
            }
            for i in 0..n {
                for d in 0..3 {
                    let (ap, am) = (a_at[0][i][d], a_at[1][i][d]);
                    jerk[i][d] = (ap - am) / (2.0 * h);
                    snap[i][d] = (ap - 2.0 * a0[i][d] + am) / (h * h);
                }
            }
        }
        self.x.copy_from_slice(&x0);
        self.v.copy_from_slice(&v0);
        GearState::new(&a0, &jerk, &snap, h, p.damping)
    }

    /// Advances one step. With `diagnostics`, energies at t_n are computed and a series row is
    /// due if the sample time has come. Returns the number of bonds broken in this step.
    pub fn advance(&mut self, diagnostics: bool) -> usize {
        if !self.primed {
            self.prime();
        }
        let t_n = self.time();
        let sample_due = t_n >= self.next_sample;
        let diag = diagnostics || sample_due || self.step == 0;
        let t0 = Instant::now();
        let p = KernelParams {
            kick: self.dt,
            drift: self.dt,
            dt: self.dt,
            half: if self.gear.is_some() {
                0.0
            } else {
                0.5 * self.dt
            },
            accel_out: self.gear.is_some(),
            pressure: self.pressure,
            damping: self.cfg.damping > 0.0,
            diagnostics: diag,
        };
        self.run_kernel(p);
        if let Some(gear) = &mut self.gear {
            // v_prev holds a_n. Nodes of bonds that broke now restart with the force jump.
            for out in &self.outs {
                for &(bond, _) in &out.broken {
                    let b = bond as usize;
                    let [i, j] = self.model.mesh.bonds[b].map(|k| k as usize);
                    let f = bond_force(&self.model, b, self.x[i], self.x[j], self.v[i], self.v[j]);
                    let im = &self.model.inv_mass;
                    gear.add_jump(i, self.v_prev[i], f.map(|c| c * im[i]));
                    gear.add_jump(j, self.v_prev[j], f.map(|c| -c * im[j]));
                }
            }
            // Correct x_n into x_prev, predict t_{n+1} into x and v.
            gear.correct_predict(&mut self.x, &mut self.v, &self.v_prev, &mut self.x_prev);
        } else {
            // Now x_prev holds x_{n+1}; swap so that x = x_{n+1} and x_prev = x_n.
            std::mem::swap(&mut self.x, &mut self.x_prev);
            std::mem::swap(&mut self.v, &mut self.v_prev);
        }
        let t1 = Instant::now();
        self.counters.kernel_s += (t1 - t0).as_secs_f64();

        let mut work = 0.0;
        let mut dissipated = 0.0;
        let mut kinetic = 0.0;
        let mut elastic = 0.0;
        let mut radius_sum = 0.0;
        let mut n_broken = 0;
        for out in &self.outs {
            work += out.work;
            dissipated += out.dissipated;
            kinetic += out.kinetic;
            elastic += out.elastic;
            radius_sum += out.radius_sum;
            self.non_finite |= out.non_finite;
            n_broken += out.broken.len();
        }
        if n_broken > 0 {
            // Bonds that broke in the same step are applied in bond order: a canonical order,
            // whichever path or chunk reported them (it fixes the order of the survivors in
            // every node's list, and so the order in which later forces are summed).
            let mut broken = std::mem::take(&mut self.broken_scratch);
            broken.clear();
            for out in &self.outs {
                broken.extend_from_slice(&out.broken);
            }
            broken.sort_unstable_by_key(|b| b.0);
            for &(bond, energy) in &broken {
                self.break_bond(bond, t_n);
                self.released += energy;
            }
            self.broken_scratch = broken;
            self.labels_dirty = true;
            self.last_break_time = t_n;
            self.counters.breaking_s += t1.elapsed().as_secs_f64();
        }
        if self.step == 0 {
            self.first_work = work;
            self.first_dissipated = dissipated;
        }
        if diag {
            self.counters.diagnostic_steps += 1;
            // The series rows carry fragment statistics; a frame relabels only if a sink asked
            // for fragment ids (a union-find over every bond costs more than a time step).
            if sample_due || self.step == 0 {
                self.relabel_if_needed();
            }
            // Trapezoid rule: W(t_n) = sum_{k<n} w_k + w_n / 2 - w_0 / 2.
            let w = self.work_acc + 0.5 * (work - self.first_work);
            let d = self.dissipated_acc + 0.5 * (dissipated - self.first_dissipated);
            if self.step == 0 {
                self.initial_energy = kinetic + elastic;
            }
            self.last = Scalars {
                kinetic,
                elastic,
                work: w,
                dissipated: d,
                released: self.released,
                broken_bonds: self.broken_log.len() as u64,
                n_fragments: self.stats.n_fragments as u64,
                m_max_over_m_tot: self.stats.m_max_over_m_tot,
                mean_radius: radius_sum / self.x.len() as f64,
            };
            self.last_residual = kinetic + elastic + d + self.released - w - self.initial_energy;
            if sample_due {
                self.series.push(SeriesRow {
                    step: self.step,
                    t: t_n,
                    kinetic,
                    elastic,
                    work: w,
                    dissipated: d,
                    released: self.released,
                    residual: self.last_residual,
                    broken_bonds: self.broken_log.len() as u64,
                    n_fragments: self.stats.n_fragments as u64,
                    m_max_over_m_tot: self.stats.m_max_over_m_tot,
                    mean_radius: radius_sum / self.x.len() as f64,
                });
                while self.next_sample <= t_n {
                    self.next_sample += self.sample_interval;
                }
            }
        }
        self.work_acc += work;
        self.dissipated_acc += dissipated;
        self.step += 1;
        n_broken
    }

    fn break_bond(&mut self, bond: u32, t_n: f64) {
        let b = bond as usize;
        if !self.intact[b] {
            return;
        }
        self.intact[b] = false;
        self.intact_count -= 1;
        if self.skips.drop_broken_bonds {
            self.bonds.remove(bond);
        } else {
            self.bonds.neutralize(bond);
        }
        if self.pressure != 0.0 {
            for &t in &self.model.mesh.bond_triangles[b] {
                for &c in &self.model.mesh.triangles[t as usize] {
                    if self.vent {
                        self.triangles.remove(c, t);
                    } else {
                        self.triangles.tear(c, t);
                    }
                }
            }
        }
        self.broken_log.push(BrokenBond {
            bond,
            step: self.step,
            time: t_n,
        });
    }

    /// The energy put in so far: initial kinetic + elastic energy plus the pressure work.
    fn imparted(&self) -> f64 {
        self.initial_energy + self.last.work.max(0.0)
    }

    /// Why the run should stop now, if it should (checked after a step).
    fn stop_reason(&self, control: &RunControl) -> Option<StopReason> {
        let units = &self.units;
        let t = self.time();
        if control.cancel.load(Ordering::Relaxed) {
            return Some(StopReason::Cancelled);
        }
        if self.non_finite || !self.last_residual.is_finite() {
            return Some(StopReason::Diverged);
        }
        // Relative to the energy put in, with a floor of 1e-9 E* so that round-off of a run
        // with (almost) nothing imparted is not taken for a blow-up.
        let scale = self.imparted().max(1e-9 * units.e_star);
        if self.step > 1 && self.last_residual.abs() > 0.05 * scale {
            return Some(StopReason::Diverged);
        }
        if self.intact_count == 0 && self.skips.early_stop {
            return Some(StopReason::AllBondsBroken);
        }
        let quiet = t - self.last_break_time >= self.cfg.quiet_time * units.transit_time;
        if quiet && self.skips.early_stop {
            return Some(StopReason::Relaxed);
        }
        if t >= self.cfg.max_time * units.transit_time {
            return Some(StopReason::TimeLimit);
        }
        None
    }

    /// Runs to a stop with the given sinks; returns the summary.
    pub fn run(&mut self, sinks: &mut [&mut dyn Sink], control: &RunControl) -> RunSummary {
        self.run_with_progress(sinks, control, &mut |_| {})
    }

    /// As [`Simulation::run`], calling `progress` with the fraction of `max_time` done now and then.
    pub fn run_with_progress(
        &mut self,
        sinks: &mut [&mut dyn Sink],
        control: &RunControl,
        progress: &mut dyn FnMut(f64),
    ) -> RunSummary {
        let wall = Instant::now();
        {
            let topo = Topology {
                mesh: &self.model.mesh,
                mass: &self.model.mass,
                dt: self.dt,
                max_time: self.cfg.max_time * self.units.transit_time,
                transit_time: self.units.transit_time,
            };
            for s in sinks.iter_mut() {
                s.start(&topo);
            }
        }
        let t_max = self.cfg.max_time * self.units.transit_time;
        let mut needs: Vec<FrameNeed> = vec![FrameNeed::NONE; sinks.len()];
        let reason = loop {
            let t_n = self.time();
            let mut need = FrameNeed::NONE;
            for (k, s) in sinks.iter_mut().enumerate() {
                needs[k] = s.need(self.step, t_n);
                need = need.merge(needs[k]);
            }
            self.advance(need.frame);
            if need.frame {
                let ts = Instant::now();
                if need.fragment_ids {
                    self.refresh_fragment_scalars();
                }
                let frame = Frame {
                    step: self.step - 1,
                    time: t_n,
                    positions: &self.x_prev,
                    broken: &self.broken_log,
                    fragment_ids: if need.fragment_ids {
                        Some(&self.labels)
                    } else {
                        None
                    },
                    fragments_version: self.fragments_version,
                    scalars: self.last,
                };
                for (k, s) in sinks.iter_mut().enumerate() {
                    if needs[k].frame {
                        s.frame(&frame);
                    }
                }
                self.counters.sinks_s += ts.elapsed().as_secs_f64();
            }
            if self.step.is_multiple_of(64) {
                progress((t_n / t_max).min(1.0));
            }
            if let Some(r) = self.stop_reason(control) {
                break r;
            }
        };
        // A final diagnostic step, so the last frame, the ledger and the labels agree.
        let t_n = self.time();
        if reason != StopReason::Diverged {
            self.advance(true);
        }
        self.refresh_fragment_scalars();
        let summary = self.summary(reason, wall.elapsed().as_secs_f64());
        let frame = Frame {
            step: self.step.saturating_sub(1),
            time: t_n,
            positions: &self.x_prev,
            broken: &self.broken_log,
            fragment_ids: Some(&self.labels),
            fragments_version: self.fragments_version,
            scalars: self.last,
        };
        for s in sinks.iter_mut() {
            s.finish(&frame, &summary);
        }
        progress(1.0);
        summary
    }

    /// The summary of the run so far.
    pub fn summary(&mut self, reason: StopReason, wall_s: f64) -> RunSummary {
        self.relabel_if_needed();
        let units = self.units.clone();
        let masses: Vec<f64> = fragment_masses(&self.labels, &self.model.mass)
            .iter()
            .map(|f| f.1)
            .collect();
        let stats = FragmentStats::from_masses(&masses);
        let imparted = self.imparted();
        let s = self.last;
        let failure = (reason == StopReason::Diverged).then(|| {
            format!(
                "diverged at step {} (t = {:.4e} s): {}; the time step dt = {:.3e} s is too large, try dt_fraction <= {:.3}",
                self.step,
                self.time(),
                if self.non_finite { "a position or velocity became non-finite" } else { "the energy residual exceeded 5 % of the imparted energy" },
                self.dt,
                (self.cfg.dt_fraction * 0.5).min(0.5)
            )
        });
        let v0 = self.cfg.impact_velocity();
        let p0 = self.cfg.pressure();
        RunSummary {
            config: self.cfg.clone(),
            n_nodes: self.model.mesh.n_nodes(),
            n_bonds: self.model.mesh.bonds.len(),
            n_triangles: self.model.mesh.triangles.len(),
            steps: self.step,
            sim_time: self.time(),
            sim_time_natural: self.time() / units.transit_time,
            dt: self.dt,
            dt_stable: self.model.dt_stable,
            wall_s,
            threads: rayon::current_num_threads(),
            stop_reason: reason,
            failure,
            broken_bonds: self.broken_log.len() as u64,
            n_fragments: stats.n_fragments,
            m_max_over_m_tot: stats.m_max_over_m_tot,
            mbar: stats.mbar,
            fragment_masses: masses,
            energy: EnergyLedger {
                kinetic: s.kinetic,
                elastic: s.elastic,
                work: s.work,
                dissipated: s.dissipated,
                released: s.released,
                initial: self.initial_energy,
                imparted,
                residual: self.last_residual,
                relative_residual: self.last_residual.abs() / imparted.max(1e-300),
            },
            load: AppliedLoad {
                velocity: v0,
                energy_ratio: (v0 / units.v_star).powi(2),
                pressure: p0,
                pressure_ratio: p0 / units.p_star,
            },
            natural_units: units,
            counters: self.counters,
            warnings: self.warnings.clone(),
        }
    }
}

/// Force of bond `b` (spring and dashpot) on its first node at the given states, with the
/// kernel's formulas.
fn bond_force(model: &Model, b: usize, xi: V3, xj: V3, vi: V3, vj: V3) -> V3 {
    let d = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let k = model.stiffness[b];
    let (f, inv_r) = kernel::spring_force(k, k * model.rest_length[b], d, r2);
    let fd = kernel::dashpot_force(model.damping[b], d, vi, vj, inv_r);
    [f[0] + fd[0], f[1] + fd[1], f[2] + fd[2]]
}

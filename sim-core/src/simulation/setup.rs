//! Setup: mesh, model, bond table, load, integrator and the start state of a run.

use super::damping_start::DampingStart;
use super::engine::{Damage, Fragments, Simulation};
use super::ledger::Ledger;
use super::options::Skips;
use crate::bond::{ChunkOutput, Network};
use crate::config::{ConfigError, RunConfig};
use crate::dynamics::fragment_damping::FragmentDamping;
use crate::dynamics::{State, CHUNK};
use crate::events::Scalars;
use crate::geometry::{Mesh, MeshError};
use crate::integrator;
use crate::load::AnyLoad;
use crate::model::Model;
use crate::observables::FragmentStats;
use crate::summary::StageCounters;
use std::sync::Arc;
use std::time::Instant;

/// Why a simulation could not be set up.
#[derive(Debug, Clone)]
pub enum SetupError {
    Config(ConfigError),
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

impl Simulation {
    /// Builds mesh and model from a validated configuration.
    pub fn new(cfg: &RunConfig) -> Result<Simulation, SetupError> {
        cfg.validate().map_err(SetupError::Config)?;
        let t0 = Instant::now();
        let mut sim = Simulation::with_mesh(Arc::new(Simulation::mesh_of(cfg)?), cfg)?;
        sim.counters.setup_s = t0.elapsed().as_secs_f64();
        Ok(sim)
    }

    /// The mesh of a configuration: its nodes, radius, placement and seed.
    pub fn mesh_of(cfg: &RunConfig) -> Result<Mesh, SetupError> {
        Mesh::generate(
            cfg.nodes,
            cfg.radius,
            cfg.placement,
            cfg.min_separation,
            cfg.seed,
        )
        .map_err(SetupError::Mesh)
    }

    /// Builds the model on a given mesh (its positions are the stress-free state).
    pub fn with_mesh(mesh: Arc<Mesh>, cfg: &RunConfig) -> Result<Simulation, SetupError> {
        cfg.validate().map_err(SetupError::Config)?;
        let model = Model::new(mesh.clone(), cfg);
        let n = mesh.n_nodes();
        let units = cfg.natural_units();
        let bonds = Network::new(
            n,
            CHUNK,
            &model.bond_data(cfg.softening),
            model
                .beams
                .as_ref()
                .map(|b| (b, &model.bending_threshold[..])),
        );
        let load = AnyLoad::new(cfg, &mesh, &model.breaking_strain);
        let x = mesh.positions.clone();
        let v = load.initial_velocities(&x, &model.mass);
        let dt = cfg.dt_fraction * model.dt_stable;
        if !dt.is_normal() {
            // A zero or subnormal step never reaches max_time, and the schedules stall.
            return Err(SetupError::Config(crate::config::err(
                "dt_fraction",
                format!(
                    "the time step dt_fraction * dt_stable = {} s is too small to advance time",
                    crate::config::format_number(dt)
                ),
            )));
        }
        let sample_interval = cfg
            .sample_interval
            .map(|s| s * units.transit_time)
            .unwrap_or(units.breathing_period / 50.0)
            .max(dt);
        let warnings = setup_warnings(cfg, &model);
        let n_bonds = mesh.bonds.len();
        let velocity_dependent = cfg.damping > 0.0 || load.velocity_dependent();
        let fragment_damping = (cfg.fragment_damping > 0.0).then(|| {
            let rate = cfg.fragment_damping / units.transit_time;
            (FragmentDamping::new(rate), vec![0; n], usize::MAX)
        });
        let wait = cfg
            .fragment_damping_after_contact
            .map(|w| w * units.transit_time);
        let damping_start = DampingStart::new(
            cfg.fragment_damping_start * units.transit_time,
            load.plate().copied().zip(wait),
        );
        Ok(Simulation {
            cfg: cfg.clone(),
            units,
            skips: Skips::default(),
            bonds,
            load,
            integrator: integrator::integrator(cfg.integrator, dt, velocity_dependent),
            vector_path: true,
            state: State::new(x, v, model.beams.is_some()),
            outs: vec![ChunkOutput::default(); n.div_ceil(CHUNK)],
            dt,
            step: 0,
            started: false,
            damage: Damage {
                intact: vec![true; n_bonds],
                intact_count: n_bonds,
                log: Vec::new(),
                scratch: Vec::new(),
                last_break_time: 0.0,
            },
            fragments: Fragments {
                labels: vec![0; n],
                label_scratch: Vec::new(),
                mass_scratch: Vec::new(),
                dirty: false,
                version: 0,
                stats: FragmentStats {
                    n_fragments: 1,
                    m_max_over_m_tot: 1.0,
                    mbar: 0.0,
                },
                boundary_fraction: 0.0,
                crack_clusters: 0,
                cluster_scratch: Default::default(),
            },
            ledger: Ledger::default(),
            last: Scalars::default(),
            non_finite: false,
            series: Vec::new(),
            sample_interval,
            next_sample: 0.0,
            relax_check: None,
            escape_time: None,
            fragment_damping,
            damping_start,
            counters: StageCounters::default(),
            warnings,
            model,
        })
    }
}

/// Warnings about a setup that runs but may disappoint: a tiny stable step, a step above it.
fn setup_warnings(cfg: &RunConfig, model: &Model) -> Vec<String> {
    let mut warnings = Vec::new();
    let l = &model.rest_length;
    let mean_l = l.iter().sum::<f64>() / l.len() as f64;
    let min_l = l.iter().cloned().fold(f64::INFINITY, f64::min);
    if min_l < 0.1 * mean_l {
        warnings.push(format!(
            "shortest bond is {:.2e} of the mean bond length: the stable time step is reduced to {:.3e} s ({:.2e} R/c); placement \"poisson_disk\" avoids this",
            min_l / mean_l,
            model.dt_stable,
            model.dt_stable / cfg.natural_units().transit_time
        ));
    }
    if cfg.dt_fraction > 1.0 {
        warnings.push(format!(
            "dt_fraction {} exceeds the stability bound 1: the integration may diverge",
            cfg.dt_fraction
        ));
    }
    warnings
}

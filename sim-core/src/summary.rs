//! The result of a run, as written to summary.json and served by the API.

use crate::config::{NaturalUnits, RunConfig};
use crate::crack_events::EventCounts;
use crate::cracks::CrackStats;
use serde::{Deserialize, Serialize};

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// No bond broke for `quiet_time`.
    Relaxed,
    /// `max_time` reached.
    TimeLimit,
    /// Every bond is broken: all fragments are single nodes.
    AllBondsBroken,
    /// Cancelled by the caller.
    Cancelled,
    /// A non-finite value or an energy blow-up: the time step is too large.
    Diverged,
}

/// Energy ledger at the end of the run (J). Balance: kinetic + rotational + elastic +
/// dissipated + released - work - initial = residual (the integration error).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger {
    pub kinetic: f64,
    /// Kinetic energy of the nodes' rotation (beams).
    pub rotational: f64,
    pub elastic: f64,
    pub work: f64,
    pub dissipated: f64,
    pub released: f64,
    /// Kinetic + elastic energy at t = 0.
    pub initial: f64,
    /// The energy put in: initial + work.
    pub imparted: f64,
    pub residual: f64,
    /// |residual| / imparted.
    pub relative_residual: f64,
}

/// Wall time spent per stage (s), rapier style.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageCounters {
    pub setup_s: f64,
    pub kernel_s: f64,
    pub breaking_s: f64,
    pub labelling_s: f64,
    pub sinks_s: f64,
    /// The fragment damping's drag (and the labelling it needs).
    #[serde(default)]
    pub fragment_damping_s: f64,
    pub labellings: u64,
    pub diagnostic_steps: u64,
}

/// The applied load, raw and in natural units.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AppliedLoad {
    pub velocity: f64,
    pub energy_ratio: f64,
    pub pressure: f64,
    pub pressure_ratio: f64,
    /// The pressure at the end of the run in units of P*: `pressure_ratio` for a sealed gas,
    /// less once a leaking one found torn triangles (0 for impact and plate).
    #[serde(default)]
    pub final_pressure_ratio: f64,
    /// When the gas escaped (R/c), with `escape_fraction`: the pressure is zero from then on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub escape_time: Option<f64>,
}

/// The version of the model's numbers: raised by every build that changes what a run gives
/// for the same config and seed (a new time step rule, a new bond formula, a new stop rule),
/// so that summaries and sweeps say which numbers they hold and no analysis pools two
/// versions. 1: the numbers of the crack-forming model as first released (commit fde228c).
/// 2: the bond formulas with fused multiply-adds (the same formulas, rounded once where they
/// were rounded twice).
pub const MODEL_VERSION: u32 = 2;

/// Everything summary.json holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// [`MODEL_VERSION`] of the build that made the run (0: a summary from before versions).
    #[serde(default)]
    pub model_version: u32,
    pub config: RunConfig,
    pub n_nodes: usize,
    pub n_bonds: usize,
    pub n_triangles: usize,
    pub steps: u64,
    /// Simulated time (s).
    pub sim_time: f64,
    /// Simulated time in units of R/c.
    pub sim_time_natural: f64,
    pub dt: f64,
    pub dt_stable: f64,
    pub wall_s: f64,
    pub threads: usize,
    pub stop_reason: StopReason,
    /// Why the run diverged, with a suggested dt_fraction.
    pub failure: Option<String>,
    pub broken_bonds: u64,
    pub n_fragments: usize,
    pub m_max_over_m_tot: f64,
    pub mbar: f64,
    /// Fragment masses (kg), largest first.
    pub fragment_masses: Vec<f64>,
    /// The fragments' internal kinetic energy at the end: beyond each one's rigid motion (J).
    pub internal_kinetic: f64,
    /// With `fragment_damping_after_contact`: when the fragment drag started (R/c; absent
    /// if it never did).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fragment_damping_started: Option<f64>,
    /// Crack diagnostics of the final state.
    pub cracks: CrackStats,
    /// How many breaks nucleated, grew and merged cracks, and how many cut a piece off (the
    /// events themselves: [`crate::Simulation::crack_events`]).
    #[serde(default)]
    pub events: EventCounts,
    pub energy: EnergyLedger,
    pub natural_units: NaturalUnits,
    pub load: AppliedLoad,
    pub counters: StageCounters,
    /// Warnings about the setup (for example a tiny stable time step).
    pub warnings: Vec<String>,
}

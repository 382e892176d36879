//! The declaration of a run's fields: each field once, with its meaning (the doc comment), its
//! name and type (serde), its library default ([`Default`]), its range and unit (schemars).

use super::loading::Loading;
use super::material::{BendingRule, BondModel, CrossSection, ThresholdDistribution};
use crate::geometry::Placement;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The time integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Velocity Verlet (kick-drift): second order, symplectic, one force evaluation per step.
    #[default]
    VelocityVerlet,
    /// Gear's fifth-order predictor-corrector (six values per node, one force evaluation per
    /// step), the scheme the model's authors used: more accurate per step for smooth motion,
    /// not symplectic, and a smaller stable step (see the README's accuracy table).
    Gear,
}

/// Largest node count accepted at all (memory is checked separately).
pub const MAX_NODES: usize = 4_000_000;

/// One simulation run: the declaration of every field. Each field's doc comment is its
/// meaning, its serde attributes its name and type, [`Default`] its library default, and its
/// `schemars` attributes its range (`minimum` / `exclusiveMinimum` / `maximum`), its unit
/// (`x-unit`) and whether the page shows it outside the Advanced section (`x-basic`). The
/// validation ([`RunConfig::validate`]), `--set` ([`super::overrides::apply_override`]), the JSON Schema
/// ([`super::schema::schema`]) and docs/config.md ([`super::doc::config_doc`]) are all read from it.
///
/// All lengths in m, times in s unless the unit says otherwise; the times given in R/c are in
/// units of the elastic transit time with c = sqrt(E/rho).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
#[schemars(
    title = "RunConfig",
    description = "One shellfrag run. Lengths in m and times in s unless a field's unit says otherwise; times in R/c are in units of the elastic transit time, c = sqrt(E / rho)."
)]
pub struct RunConfig {
    /// Number of nodes N (and what fits in free memory).
    #[schemars(extend("minimum" = 4, "maximum" = MAX_NODES, "x-basic" = true))]
    pub nodes: usize,
    /// Realization: the tessellation and the threshold draws.
    #[schemars(extend("x-basic" = true))]
    pub seed: u64,
    /// Point placement: random sequential adsorption with a minimum distance, or a pure
    /// Poisson process.
    pub placement: Placement,
    /// Minimum chord distance of "poisson_disk" points.
    #[schemars(extend("minimum" = 0, "maximum" = 0.8, "x-unit" = "sqrt(4 pi R^2 / N)"))]
    pub min_separation: f64,
    /// Sphere radius R.
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1e9, "x-unit" = "m"))]
    pub radius: f64,
    /// Shell thickness h.
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1e9, "x-unit" = "m"))]
    pub thickness: f64,
    /// Young's modulus E.
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1e15, "x-unit" = "Pa"))]
    pub young: f64,
    /// Density rho (young / density within [1e-100, 1e100]: the wave speed and the time step
    /// follow from it).
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1e9, "x-unit" = "kg/m^3"))]
    pub density: f64,
    /// Tensile breaking strain eps_c.
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1, "x-basic" = true))]
    pub breaking_strain: f64,
    /// Relative spread s of the breaking thresholds (extension): eps_c of each bond is drawn
    /// uniformly from eps_c [1 - s, 1 + s]; 0: equal thresholds (the paper).
    #[schemars(extend("minimum" = 0, "maximum" = 0.99))]
    pub breaking_strain_spread: f64,
    /// What a bond is: a central spring (the paper) or a Timoshenko beam between nodes that
    /// also rotate.
    pub bond_model: BondModel,
    /// Poisson ratio nu of the material (beams: shear modulus E / (2 (1 + nu))).
    #[schemars(extend("minimum" = 0, "maximum" = 0.49))]
    pub poisson_ratio: f64,
    /// How a bond's width w comes from the tessellation.
    pub cross_section: CrossSection,
    /// Beams: bending threshold theta_th of the breaking rule (eps / eps_th)^2 +
    /// max(|theta_i|, |theta_j|) / theta_th >= 1; null: 2 eps_c.
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1, "x-unit" = "rad"))]
    pub bending_threshold: Option<f64>,
    /// Beams: where theta_th comes from: `bending_threshold` for every bond, or each bond's
    /// eps_th l / h (then `bending_threshold` must be null).
    pub bending_threshold_rule: BendingRule,
    /// How the bonds' thresholds scatter: uniformly by `breaking_strain_spread`, or Weibull
    /// with `weibull_shape`.
    pub threshold_distribution: ThresholdDistribution,
    /// Weibull modulus m of the thresholds: P(eps_th < e) = 1 - exp(-(e / eps_c)^m).
    #[schemars(extend("minimum" = 1, "maximum" = 100))]
    pub weibull_shape: f64,
    /// Softening: past its threshold a bond's force falls to zero while the breaking
    /// criterion grows by this much more, instead of at once; 0: brittle.
    #[schemars(extend("minimum" = 0, "maximum" = 1, "x-unit" = "of the threshold"))]
    pub softening: f64,
    /// Bond-axis dashpot damping ratio zeta.
    #[schemars(extend("minimum" = 0, "maximum" = 1, "x-unit" = "of critical", "x-basic" = true))]
    pub damping: f64,
    /// Beams: dashpot on the nodes' relative angular velocity, as a fraction of critical
    /// damping of the bond's bending.
    #[schemars(extend("minimum" = 0, "maximum" = 1, "x-unit" = "of critical"))]
    pub rotational_damping: f64,
    /// Drag on each node's motion relative to its fragment's rigid motion (it decays as
    /// exp(-rate t)); damps the slow ringing of large fragments that bond dashpots leave
    /// alone; 0: off. Velocity Verlet only.
    #[schemars(extend("minimum" = 0, "maximum" = 10, "x-unit" = "c/R"))]
    pub fragment_damping: f64,
    /// When the fragment damping starts: after the break-up it only removes the ringing left
    /// and leaves the break-up exactly as without it.
    #[schemars(extend("minimum" = 0, "maximum" = 1e5, "x-unit" = "R/c"))]
    pub fragment_damping_start: f64,
    /// Plate throws: the fragment damping also waits until no node has touched the plate for
    /// this long after a contact, so that it cannot shape the crush (it stays on after);
    /// null: `fragment_damping_start` alone.
    #[schemars(extend("minimum" = 0, "maximum" = 1e5, "x-unit" = "R/c"))]
    pub fragment_damping_after_contact: Option<f64>,
    /// Time step; above 1 warns (may diverge).
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 2, "x-unit" = "of the stable step 2 / omega_max"))]
    pub dt_fraction: f64,
    /// Time integrator (Gear: fifth-order predictor-corrector, springs only).
    pub integrator: Integrator,
    /// Time limit.
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1e5, "x-unit" = "R/c"))]
    pub max_time: f64,
    /// Stop when no bond broke for this long.
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1e5, "x-unit" = "R/c"))]
    pub quiet_time: f64,
    /// With a value f: the quiet stop also waits until the fragments' internal kinetic energy
    /// (relative to each fragment's rigid motion) is below f times the energy put in; null:
    /// the quiet time alone.
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1, "x-unit" = "of the energy put in"))]
    pub relax_fraction: Option<f64>,
    /// Time-series sampling interval; null: 1/50 of the breathing period.
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1e5, "x-unit" = "R/c"))]
    pub sample_interval: Option<f64>,
    /// The load.
    #[schemars(extend("x-basic" = true))]
    pub loading: Loading,
    /// Make a Rerun recording of the run (server runs; the CLI uses --rrd).
    #[schemars(extend("x-basic" = true))]
    pub record: bool,
    /// Recording frame interval; null: 1/10 of the breathing period.
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1e5, "x-unit" = "R/c"))]
    pub record_interval: Option<f64>,
}

/// The library's default: the paper's original model (central springs, h = 0.01 R, E0/E* =
/// 1.2), configs/springs.json. The physics tests and the studies build on it with
/// `..RunConfig::default()`; a run of the product starts from [`RunConfig::product_default`].
impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            nodes: 10_000,
            seed: 1,
            placement: Placement::PoissonDisk,
            min_separation: 0.5,
            radius: 1.0,
            thickness: 0.01,
            young: 1.0,
            density: 1.0,
            breaking_strain: 0.02,
            breaking_strain_spread: 0.0,
            bond_model: BondModel::Spring,
            poisson_ratio: 0.3,
            cross_section: CrossSection::DualEdge,
            bending_threshold: None,
            bending_threshold_rule: BendingRule::Angle,
            threshold_distribution: ThresholdDistribution::Uniform,
            weibull_shape: 6.0,
            softening: 0.0,
            damping: 0.0,
            rotational_damping: 0.0,
            fragment_damping: 0.0,
            fragment_damping_start: 0.0,
            fragment_damping_after_contact: None,
            dt_fraction: 0.1,
            integrator: Integrator::VelocityVerlet,
            max_time: 40.0,
            quiet_time: 6.0,
            relax_fraction: None,
            sample_interval: None,
            loading: Loading::default(),
            record: false,
            record_interval: None,
        }
    }
}

/// Bytes per node and fixed bytes of the memory estimate.
const MEMORY_PER_NODE: u64 = 1600;
const MEMORY_BASE: u64 = 64 * 1024 * 1024;

impl RunConfig {
    /// Rough memory need of a run in bytes (mesh, model and state), checked before allocating.
    /// Measured: a 10^6-node run peaks at 1.12 GB, so this has about 50 % headroom.
    pub fn estimated_memory_bytes(&self) -> u64 {
        MEMORY_PER_NODE * self.nodes as u64 + MEMORY_BASE
    }

    /// The largest node count whose estimate fits in `bytes`.
    pub fn max_nodes_for_memory(bytes: u64) -> u64 {
        bytes.saturating_sub(MEMORY_BASE) / MEMORY_PER_NODE
    }
}

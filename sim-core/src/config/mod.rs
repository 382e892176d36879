//! The run configuration: every field, its default and its allowed range.
//!
//! Parsing is `serde` with `deny_unknown_fields`; [`RunConfig::validate`] then checks ranges and
//! returns an error that names the field and the allowed range.

mod loading;
mod material;
mod overrides;
mod units;

pub use loading::{Loading, PressureSplit};
pub use material::{BondModel, CrossSection, ThresholdDistribution};
pub use overrides::apply_override;
pub use units::NaturalUnits;

use crate::geometry::Placement;
use serde::{Deserialize, Serialize};

/// The time integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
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

/// Bytes per node and fixed bytes of the memory estimate.
const MEMORY_PER_NODE: u64 = 1600;
const MEMORY_BASE: u64 = 64 * 1024 * 1024;

/// Largest node count accepted at all (memory is checked separately).
pub const MAX_NODES: usize = 4_000_000;

/// One simulation run. All lengths in m, times in s unless the name says otherwise; `max_time`,
/// `quiet_time`, `sample_interval` and `record_interval` are in units of the elastic transit
/// time R/c with c = sqrt(E/rho).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// Number of nodes N, 4 ..= 4,000,000.
    pub nodes: usize,
    /// Seed of the tessellation (realization).
    pub seed: u64,
    /// Point placement: "poisson_disk" (default) or "uniform".
    pub placement: Placement,
    /// Minimum separation of "poisson_disk" points, in units of sqrt(4 pi R^2 / N), 0 ..= 0.8.
    pub min_separation: f64,
    /// Sphere radius R (m), > 0.
    pub radius: f64,
    /// Shell thickness h (m), > 0.
    pub thickness: f64,
    /// Young's modulus E (Pa), > 0.
    pub young: f64,
    /// Density rho (kg/m^3), > 0.
    pub density: f64,
    /// Tensile breaking strain eps_c, (0, 1].
    pub breaking_strain: f64,
    /// Relative spread of breaking thresholds (extension): eps_c of each bond is drawn uniformly
    /// from eps_c * [1 - s, 1 + s]; 0 = equal thresholds (the paper). 0 ..= 0.99.
    pub breaking_strain_spread: f64,
    /// What a bond is: "spring" (default, the paper) or "beam".
    pub bond_model: BondModel,
    /// Poisson ratio nu of the material (beams: shear modulus E / (2 (1 + nu))), 0 ..= 0.49.
    pub poisson_ratio: f64,
    /// How cross-sections come from the tessellation: "dual_edge" (default), "equal",
    /// "triangles".
    pub cross_section: CrossSection,
    /// Bending threshold theta_th of the beams' breaking rule (rad); default (null):
    /// 2 eps_c. (0, 1].
    pub bending_threshold: Option<f64>,
    /// How thresholds scatter: "uniform" (default, with `breaking_strain_spread`) or
    /// "weibull" (with `weibull_shape`).
    pub threshold_distribution: ThresholdDistribution,
    /// Weibull shape m of the thresholds, 1 ..= 100.
    pub weibull_shape: f64,
    /// Softening: past its threshold a bond's force falls to zero as the breaking criterion
    /// grows by this much more (relative), instead of at once; 0 = brittle. 0 ..= 1.
    pub softening: f64,
    /// Bond-axis dashpot damping as a fraction zeta of critical damping per bond, 0 ..= 1.
    pub damping: f64,
    /// Beams: dashpot on the nodes' relative angular velocity, as a fraction of critical
    /// damping of the bond's bending, 0 ..= 1.
    pub rotational_damping: f64,
    /// Drag on each node's motion relative to its fragment's rigid motion, as a rate in units
    /// of c/R (the motion relative to the fragment decays as exp(-rate t)), 0 ..= 10; 0 = off.
    /// Damps the slow ringing of large fragments that bond dashpots leave alone. Velocity
    /// Verlet only.
    pub fragment_damping: f64,
    /// When the fragment damping starts, in R/c, 0 ..= 100000: with a start after the
    /// break-up it only removes the ringing left afterwards and leaves the break-up itself
    /// exactly as without it.
    pub fragment_damping_start: f64,
    /// Time step as a fraction of the stable step 2 / omega_max, (0, 2].
    pub dt_fraction: f64,
    /// Time integrator: "velocity_verlet" (default) or "gear".
    pub integrator: Integrator,
    /// Time limit, in R/c, (0, 100000].
    pub max_time: f64,
    /// Stop when no bond broke for this long, in R/c, (0, 100000].
    pub quiet_time: f64,
    /// With a value f: the quiet stop also waits until the fragments' internal kinetic energy
    /// (relative to each fragment's rigid motion) is below f times the energy put in; default
    /// (null): the quiet time alone. (0, 1].
    pub relax_fraction: Option<f64>,
    /// Time-series sampling interval in R/c; default (null): 1/50 of the breathing period.
    pub sample_interval: Option<f64>,
    /// The load.
    pub loading: Loading,
    /// Record a Rerun recording of the run (server runs; the CLI uses --rrd).
    pub record: bool,
    /// Recording frame interval in R/c; default (null): 1/10 of the breathing period.
    pub record_interval: Option<f64>,
}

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
            threshold_distribution: ThresholdDistribution::Uniform,
            weibull_shape: 6.0,
            softening: 0.0,
            damping: 0.0,
            rotational_damping: 0.0,
            fragment_damping: 0.0,
            fragment_damping_start: 0.0,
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

/// A configuration error: the field (dotted path) and what is allowed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConfigError {
    pub field: String,
    pub message: String,
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}
impl std::error::Error for ConfigError {}

pub(crate) fn err(field: &str, message: String) -> ConfigError {
    ConfigError {
        field: field.to_string(),
        message,
    }
}

/// A number for a message: plain for moderate magnitudes, in exponent form otherwise, so that
/// 1e300 or 1e-320 never print as hundreds of digits.
pub fn format_number(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Checks lo < x <= hi (open below) or lo <= x <= hi (closed), and that x is finite.
pub(crate) fn check(
    field: &str,
    x: f64,
    lo: f64,
    hi: f64,
    open_low: bool,
) -> Result<(), ConfigError> {
    let ok = x.is_finite() && x <= hi && if open_low { x > lo } else { x >= lo };
    if ok {
        Ok(())
    } else {
        let lb = if open_low { "(" } else { "[" };
        let (lo, hi, x) = (format_number(lo), format_number(hi), format_number(x));
        Err(err(field, format!("must be in {lb}{lo}, {hi}], got {x}")))
    }
}

/// Bounds of young / density: beyond them the wave speed, the natural time unit R/c and the
/// time step overflow or underflow (a zero step would never reach `max_time`).
const MIN_STIFFNESS_RATIO: f64 = 1e-100;
const MAX_STIFFNESS_RATIO: f64 = 1e100;

/// A serde error with the path of the field it happened at ("config" for the top level).
fn path_error(e: serde_path_to_error::Error<serde_json::Error>) -> ConfigError {
    let path = e.path().to_string();
    let field = if path == "." {
        "config".to_string()
    } else {
        path
    };
    err(&field, e.inner().to_string())
}

impl RunConfig {
    /// Parses JSON text, naming the offending field on failure.
    pub fn from_json(text: &str) -> Result<RunConfig, ConfigError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let cfg: RunConfig = serde_path_to_error::deserialize(de).map_err(path_error)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Parses a JSON value (for example after `--set` overrides), naming the field on failure.
    pub fn from_value(value: serde_json::Value) -> Result<RunConfig, ConfigError> {
        let cfg: RunConfig = serde_path_to_error::deserialize(value).map_err(path_error)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Range checks of every field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.nodes < 4 || self.nodes > MAX_NODES {
            return Err(err(
                "nodes",
                format!("must be in [4, {MAX_NODES}], got {}", self.nodes),
            ));
        }
        check("min_separation", self.min_separation, 0.0, 0.8, false)?;
        check("radius", self.radius, 0.0, 1e9, true)?;
        check("thickness", self.thickness, 0.0, 1e9, true)?;
        check("young", self.young, 0.0, 1e15, true)?;
        check("density", self.density, 0.0, 1e9, true)?;
        let ratio = self.young / self.density;
        if !(MIN_STIFFNESS_RATIO..=MAX_STIFFNESS_RATIO).contains(&ratio) {
            return Err(err(
                "density",
                format!(
                    "young / density must be in [{}, {}] (the wave speed and the time step follow from it), got {}",
                    format_number(MIN_STIFFNESS_RATIO),
                    format_number(MAX_STIFFNESS_RATIO),
                    format_number(ratio)
                ),
            ));
        }
        check("breaking_strain", self.breaking_strain, 0.0, 1.0, true)?;
        check(
            "breaking_strain_spread",
            self.breaking_strain_spread,
            0.0,
            0.99,
            false,
        )?;
        check("damping", self.damping, 0.0, 1.0, false)?;
        check("poisson_ratio", self.poisson_ratio, 0.0, 0.49, false)?;
        if let Some(t) = self.bending_threshold {
            check("bending_threshold", t, 0.0, 1.0, true)?;
        }
        check("weibull_shape", self.weibull_shape, 1.0, 100.0, false)?;
        check("softening", self.softening, 0.0, 1.0, false)?;
        check(
            "rotational_damping",
            self.rotational_damping,
            0.0,
            1.0,
            false,
        )?;
        check("fragment_damping", self.fragment_damping, 0.0, 10.0, false)?;
        check(
            "fragment_damping_start",
            self.fragment_damping_start,
            0.0,
            1e5,
            false,
        )?;
        if self.fragment_damping > 0.0 && self.integrator == Integrator::Gear {
            return Err(err(
                "fragment_damping",
                "needs integrator \"velocity_verlet\" (it acts between kick-drift steps)".into(),
            ));
        }
        if let Some(f) = self.relax_fraction {
            check("relax_fraction", f, 0.0, 1.0, true)?;
        }
        if self.bond_model == BondModel::Beam && self.integrator == Integrator::Gear {
            return Err(err(
                "integrator",
                "\"gear\" integrates bond_model \"spring\" only; beams use \"velocity_verlet\""
                    .into(),
            ));
        }
        check("dt_fraction", self.dt_fraction, 0.0, 2.0, true)?;
        check("max_time", self.max_time, 0.0, 1e5, true)?;
        check("quiet_time", self.quiet_time, 0.0, 1e5, true)?;
        if let Some(s) = self.sample_interval {
            check("sample_interval", s, 0.0, 1e5, true)?;
        }
        if let Some(s) = self.record_interval {
            check("record_interval", s, 0.0, 1e5, true)?;
        }
        self.loading.validate()?;
        Ok(())
    }

    /// c, R/c, P*, v*, E* and the breathing period of this configuration.
    pub fn natural_units(&self) -> NaturalUnits {
        let c = (self.young / self.density).sqrt();
        let r = self.radius;
        let total_mass = self.density * self.thickness * 4.0 * std::f64::consts::PI * r * r;
        let v_star = self.breaking_strain * (2.0 * self.young / self.density).sqrt();
        NaturalUnits {
            wave_speed: c,
            transit_time: r / c,
            p_star: 2.0 * self.young * self.thickness * self.breaking_strain / r,
            v_star,
            e_star: 0.5 * total_mass * v_star * v_star,
            total_mass,
            breathing_period: 2.0
                * std::f64::consts::PI
                * r
                * (self.density / (2.0 * self.young)).sqrt(),
        }
    }

    /// The start speed v0 in m/s: radial for impact, toward the plate for a plate throw (0 for
    /// pressure loading).
    pub fn impact_velocity(&self) -> f64 {
        let u = self.natural_units();
        match self.loading {
            Loading::Impact {
                velocity: Some(v), ..
            }
            | Loading::Plate {
                velocity: Some(v), ..
            } => v,
            Loading::Impact {
                energy_ratio: Some(e),
                ..
            }
            | Loading::Plate {
                energy_ratio: Some(e),
                ..
            } => u.v_star * e.sqrt(),
            _ => 0.0,
        }
    }

    /// The internal pressure P0 in Pa (0 for impact loading).
    pub fn pressure(&self) -> f64 {
        let u = self.natural_units();
        match self.loading {
            Loading::Pressure {
                pressure: Some(p), ..
            } => p,
            Loading::Pressure {
                pressure_ratio: Some(r),
                ..
            } => u.p_star * r,
            _ => 0.0,
        }
    }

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

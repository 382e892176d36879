//! The run configuration: every field, its default and its allowed range.
//!
//! Parsing is `serde` with `deny_unknown_fields`; [`RunConfig::validate`] then checks ranges and
//! returns an error that names the field and the allowed range.

use crate::geometry::Placement;
use serde::{Deserialize, Serialize};

/// Bytes per node and fixed bytes of the memory estimate.
const MEMORY_PER_NODE: u64 = 1600;
const MEMORY_BASE: u64 = 64 * 1024 * 1024;

/// Largest node count accepted at all (memory is checked separately).
pub const MAX_NODES: usize = 4_000_000;

/// How the load is given and applied.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Loading {
    /// Every node starts with the same outward radial velocity.
    Impact {
        /// Radial velocity v0 (m/s). Exactly one of `velocity`, `energy_ratio`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        velocity: Option<f64>,
        /// Imparted energy in units of E* = M v*^2 / 2.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        energy_ratio: Option<f64>,
    },
    /// A fixed internal pressure on the current surface.
    Pressure {
        /// Pressure P0 (Pa). Exactly one of `pressure`, `pressure_ratio`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pressure: Option<f64>,
        /// Pressure in units of the ideal burst pressure P* = 2 E h eps_c / R.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pressure_ratio: Option<f64>,
        /// How a triangle's area vector is split among its corners.
        #[serde(default)]
        pressure_split: PressureSplit,
        /// Triangles with a broken edge stop carrying pressure (extension).
        #[serde(default)]
        vent: bool,
    },
}

impl Loading {
    /// Impact with the energy E0 = `energy_ratio` E*.
    pub fn impact(energy_ratio: f64) -> Loading {
        Loading::Impact {
            velocity: None,
            energy_ratio: Some(energy_ratio),
        }
    }

    /// Internal pressure P0 = `ratio` P*, with the default split and no venting.
    pub fn pressure(ratio: f64) -> Loading {
        Loading::Pressure {
            pressure: None,
            pressure_ratio: Some(ratio),
            pressure_split: PressureSplit::default(),
            vent: false,
        }
    }
}

impl Default for Loading {
    fn default() -> Self {
        Loading::impact(1.2)
    }
}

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

/// Split of each triangle's pressure force among its three nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PressureSplit {
    /// By the signed circumcentric fractions of the initial triangle (matches the Voronoi masses).
    #[default]
    Voronoi,
    /// One third per node (the exact gradient of the enclosed volume).
    Barycentric,
}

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
    /// Bond-axis dashpot damping as a fraction zeta of critical damping per bond, 0 ..= 1.
    pub damping: f64,
    /// Time step as a fraction of the stable step 2 / omega_max, (0, 2].
    pub dt_fraction: f64,
    /// Time integrator: "velocity_verlet" (default) or "gear".
    pub integrator: Integrator,
    /// Time limit, in R/c, (0, 100000].
    pub max_time: f64,
    /// Stop when no bond broke for this long, in R/c, (0, 100000].
    pub quiet_time: f64,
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
            damping: 0.0,
            dt_fraction: 0.1,
            integrator: Integrator::VelocityVerlet,
            max_time: 40.0,
            quiet_time: 6.0,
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

fn err(field: &str, message: String) -> ConfigError {
    ConfigError {
        field: field.to_string(),
        message,
    }
}

/// Checks lo < x <= hi (open below) or lo <= x <= hi (closed), and that x is finite.
fn check(field: &str, x: f64, lo: f64, hi: f64, open_low: bool) -> Result<(), ConfigError> {
    let ok = x.is_finite() && x <= hi && if open_low { x > lo } else { x >= lo };
    if ok {
        Ok(())
    } else {
        let lb = if open_low { "(" } else { "[" };
        Err(err(field, format!("must be in {lb}{lo}, {hi}], got {x}")))
    }
}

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

/// Natural units of a configuration (DESIGN section 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NaturalUnits {
    /// Bar wave speed c = sqrt(E/rho) (m/s).
    pub wave_speed: f64,
    /// Elastic transit time R/c (s).
    pub transit_time: f64,
    /// Ideal burst pressure P* = 2 E h eps_c / R (Pa).
    pub p_star: f64,
    /// Critical impact velocity v* = eps_c sqrt(2 E / rho) (m/s).
    pub v_star: f64,
    /// E* = M v*^2 / 2 with M = rho h 4 pi R^2 (J).
    pub e_star: f64,
    /// Total mass M (kg).
    pub total_mass: f64,
    /// Breathing period 2 pi R sqrt(rho / (2E)) (s).
    pub breathing_period: f64,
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
        check("breaking_strain", self.breaking_strain, 0.0, 1.0, true)?;
        check(
            "breaking_strain_spread",
            self.breaking_strain_spread,
            0.0,
            0.99,
            false,
        )?;
        check("damping", self.damping, 0.0, 1.0, false)?;
        check("dt_fraction", self.dt_fraction, 0.0, 2.0, true)?;
        check("max_time", self.max_time, 0.0, 1e5, true)?;
        check("quiet_time", self.quiet_time, 0.0, 1e5, true)?;
        if let Some(s) = self.sample_interval {
            check("sample_interval", s, 0.0, 1e5, true)?;
        }
        if let Some(s) = self.record_interval {
            check("record_interval", s, 0.0, 1e5, true)?;
        }
        match &self.loading {
            Loading::Impact { velocity, energy_ratio } => match (velocity, energy_ratio) {
                (Some(v), None) => check("loading.velocity", *v, 0.0, 1e12, false)?,
                (None, Some(e)) => check("loading.energy_ratio", *e, 0.0, 1e8, false)?,
                _ => {
                    return Err(err(
                        "loading",
                        "impact needs exactly one of `velocity` (m/s, >= 0) or `energy_ratio` (E0/E*, 0 ..= 1e8)".into(),
                    ))
                }
            },
            Loading::Pressure {
                pressure, pressure_ratio, ..
            } => match (pressure, pressure_ratio) {
                (Some(p), None) => check("loading.pressure", *p, 0.0, 1e15, false)?,
                (None, Some(r)) => check("loading.pressure_ratio", *r, 0.0, 1e5, false)?,
                _ => {
                    return Err(err(
                        "loading",
                        "pressure needs exactly one of `pressure` (Pa, >= 0) or `pressure_ratio` (P0/P*, 0 ..= 1e5)".into(),
                    ))
                }
            },
        }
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

    /// The impact velocity v0 in m/s (0 for pressure loading).
    pub fn impact_velocity(&self) -> f64 {
        let u = self.natural_units();
        match self.loading {
            Loading::Impact {
                velocity: Some(v), ..
            } => v,
            Loading::Impact {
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

/// Applies a `key=value` override (dotted key, JSON value or a bare string) to a JSON config.
pub fn apply_override(config: &mut serde_json::Value, assignment: &str) -> Result<(), ConfigError> {
    let (key, raw) = assignment
        .split_once('=')
        .ok_or_else(|| err("--set", format!("expected key=value, got `{assignment}`")))?;
    let value: serde_json::Value =
        serde_json::from_str(raw).unwrap_or_else(|_| serde_json::Value::String(raw.to_string()));
    let mut node = config;
    let parts: Vec<&str> = key.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        if !node.is_object() {
            return Err(err(key, "cannot set a field inside a non-object".into()));
        }
        let obj = node.as_object_mut().expect("checked to be an object");
        if i + 1 == parts.len() {
            obj.insert(part.to_string(), value);
            return Ok(());
        }
        let leaf = parts[parts.len() - 1];
        node = obj.entry(part.to_string()).or_insert_with(|| {
            // A missing `loading` object gets the kind its field implies.
            let mut m = serde_json::Map::new();
            if *part == "loading" {
                let kind = match leaf {
                    "velocity" | "energy_ratio" => Some("impact"),
                    "pressure" | "pressure_ratio" | "pressure_split" | "vent" => Some("pressure"),
                    _ => None,
                };
                if let Some(k) = kind {
                    m.insert("kind".into(), serde_json::Value::String(k.into()));
                }
            }
            serde_json::Value::Object(m)
        });
    }
    Ok(())
}

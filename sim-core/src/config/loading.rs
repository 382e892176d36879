//! The load a run applies: impact, internal pressure or a throw at a rigid plate, given raw or
//! in natural units.

use super::errors::{err, ConfigError};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// How the load is given and applied. Each variant's fields are the fields of its kind: their
/// ranges and units are declared here as the run config's are (see [`super::run::RunConfig`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Loading {
    /// Every node starts with the same outward radial velocity.
    Impact {
        /// Radial velocity v0. Exactly one of `velocity`, `energy_ratio`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schemars(extend("minimum" = 0, "maximum" = 1e12, "x-unit" = "m/s"))]
        velocity: Option<f64>,
        /// Imparted energy E0. Exactly one of `velocity`, `energy_ratio`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schemars(extend("minimum" = 0, "maximum" = 1e8, "x-unit" = "E* = M v*^2 / 2"))]
        energy_ratio: Option<f64>,
    },
    /// A sudden internal pressure on the current surface.
    Pressure {
        /// Pressure P0. Exactly one of `pressure`, `pressure_ratio`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schemars(extend("minimum" = 0, "maximum" = 1e15, "x-unit" = "Pa"))]
        pressure: Option<f64>,
        /// Pressure P0 in units of the ideal burst pressure. Exactly one of `pressure`,
        /// `pressure_ratio`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schemars(extend("minimum" = 0, "maximum" = 1e5, "x-unit" = "P* = 2 E h eps_c / R"))]
        pressure_ratio: Option<f64>,
        /// How a triangle's force is split among its corners.
        #[serde(default)]
        pressure_split: PressureSplit,
        /// Whether torn triangles (a broken edge) stop carrying pressure (extension).
        #[serde(default)]
        vent: bool,
        /// Speed u of the gas leaking through the torn triangles (extension):
        /// dP/dt = -u c A_open P / V0; 0 (left out when written): a sealed gas, P0 for the
        /// whole run.
        #[serde(default, skip_serializing_if = "is_zero")]
        #[schemars(extend("default" = 0.0, "minimum" = 0, "maximum" = MAX_LEAK_SPEED, "x-unit" = "c"))]
        leak_speed: f64,
        /// Fraction f of the shell's area (extension): once the torn triangles' rest area
        /// exceeds f times the whole area, the gas has escaped and the pressure drops to zero
        /// for the rest of the run; left out: the gas acts for the whole run.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1, "x-unit" = "1"))]
        escape_fraction: Option<f64>,
    },
    /// The whole shell moves at v0 toward a rigid plane below it (the eggs' experiment).
    Plate {
        /// Speed v0 toward the plate. Exactly one of `velocity`, `energy_ratio`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schemars(extend("minimum" = 0, "maximum" = 1e12, "x-unit" = "m/s"))]
        velocity: Option<f64>,
        /// Kinetic energy E0 = M v0^2 / 2 (as impact's). Exactly one of `velocity`,
        /// `energy_ratio`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schemars(extend("minimum" = 0, "maximum" = 1e8, "x-unit" = "E* = M v*^2 / 2"))]
        energy_ratio: Option<f64>,
        /// Gap between the lowest node and the plate at t = 0.
        #[serde(default = "default_plate_gap")]
        #[schemars(extend("minimum" = 0, "maximum" = 10, "x-unit" = "R"))]
        gap: f64,
        /// Penalty stiffness k of the node contact force k delta^(3/2).
        #[serde(default = "default_contact_stiffness")]
        #[schemars(extend(
            "exclusiveMinimum" = 0,
            "maximum" = MAX_CONTACT_STIFFNESS,
            "x-unit" = "E h / sqrt(mean bond length)"
        ))]
        contact_stiffness: f64,
        /// Coulomb friction coefficient mu of the plate (0: frictionless), regularised below
        /// 1 % of max(v0, v*).
        #[serde(default)]
        #[schemars(extend("minimum" = 0, "maximum" = 1))]
        friction: f64,
    },
}

/// The plate starts 1 % of R below the lowest node: contact begins after 0.01 R / v0.
pub const DEFAULT_PLATE_GAP: f64 = 0.01;

fn default_plate_gap() -> f64 {
    DEFAULT_PLATE_GAP
}

fn default_contact_stiffness() -> f64 {
    1.0
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// Largest leak speed: at u = 1000 the gas is gone within a few steps of the first tear.
pub const MAX_LEAK_SPEED: f64 = 1000.0;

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
            leak_speed: 0.0,
            escape_fraction: None,
        }
    }

    /// A throw at the plate with E0 = `energy_ratio` E*, the default gap and stiffness, no
    /// friction.
    pub fn plate(energy_ratio: f64) -> Loading {
        Loading::Plate {
            velocity: None,
            energy_ratio: Some(energy_ratio),
            gap: DEFAULT_PLATE_GAP,
            contact_stiffness: default_contact_stiffness(),
            friction: 0.0,
        }
    }
}

impl Default for Loading {
    fn default() -> Self {
        Loading::impact(1.2)
    }
}

/// Split of each triangle's pressure force among its three nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PressureSplit {
    /// By the signed circumcentric fractions of the initial triangle (matches the Voronoi masses).
    #[default]
    Voronoi,
    /// One third per node (the exact gradient of the enclosed volume).
    Barycentric,
}

/// Largest contact stiffness factor: beyond it the contact, not the bonds, sets the stable step.
const MAX_CONTACT_STIFFNESS: f64 = 100.0;

impl Loading {
    /// The rule the ranges cannot say: exactly one way of giving the load's strength (the
    /// ranges themselves are the declaration's, checked with the others).
    pub(super) fn validate(&self) -> Result<(), ConfigError> {
        match self {
            Loading::Impact {
                velocity,
                energy_ratio,
            } => speed_or_energy("impact", "radial velocity", *velocity, *energy_ratio),
            Loading::Pressure {
                pressure,
                pressure_ratio,
                ..
            } => match (pressure, pressure_ratio) {
                (Some(_), None) | (None, Some(_)) => Ok(()),
                _ => Err(err(
                    "loading",
                    "pressure needs exactly one of `pressure` (Pa, >= 0) or `pressure_ratio` (P0/P*, 0 ..= 1e5)".into(),
                )),
            },
            Loading::Plate {
                velocity,
                energy_ratio,
                ..
            } => speed_or_energy("plate", "speed toward the plate", *velocity, *energy_ratio),
        }
    }
}

/// Exactly one of a start speed (m/s) and an energy ratio E0/E*.
fn speed_or_energy(
    kind: &str,
    speed: &str,
    velocity: Option<f64>,
    energy_ratio: Option<f64>,
) -> Result<(), ConfigError> {
    match (velocity, energy_ratio) {
        (Some(_), None) | (None, Some(_)) => Ok(()),
        _ => Err(err(
            "loading",
            format!("{kind} needs exactly one of `velocity` ({speed}, m/s, 0 ..= 1e12) or `energy_ratio` (E0/E*, 0 ..= 1e8)"),
        )),
    }
}

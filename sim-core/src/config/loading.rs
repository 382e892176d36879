//! The load a run applies: impact, internal pressure or a throw at a rigid plate, given raw or
//! in natural units.

use super::{check, err, ConfigError};
use serde::{Deserialize, Serialize};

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
        /// Speed u of the gas leaking through the torn triangles, in units of the wave speed c
        /// (extension): dP/dt = -u c A_open P / V0. 0 (the default, left out when written):
        /// a sealed gas, P0 for the whole run.
        #[serde(default, skip_serializing_if = "is_zero")]
        leak_speed: f64,
    },
    /// The whole shell moves at v0 toward a rigid plane below it (the eggs' experiment).
    Plate {
        /// Speed v0 toward the plate (m/s). Exactly one of `velocity`, `energy_ratio`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        velocity: Option<f64>,
        /// Kinetic energy M v0^2 / 2 in units of E* = M v*^2 / 2 (as impact's).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        energy_ratio: Option<f64>,
        /// Gap between the lowest node and the plate at t = 0, in units of R.
        #[serde(default = "default_plate_gap")]
        gap: f64,
        /// Penalty stiffness k of F = k delta^(3/2), in units of E h / sqrt(mean bond length).
        #[serde(default = "default_contact_stiffness")]
        contact_stiffness: f64,
        /// Coulomb friction coefficient mu of the plate, 0 ..= 1 (0: frictionless).
        #[serde(default)]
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
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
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
    /// Range checks of the load's fields, naming the field (`loading.X`) and the allowed range.
    pub(super) fn validate(&self) -> Result<(), ConfigError> {
        match self {
            Loading::Impact {
                velocity,
                energy_ratio,
            } => speed_or_energy("impact", "radial velocity", *velocity, *energy_ratio),
            Loading::Pressure {
                pressure,
                pressure_ratio,
                leak_speed,
                ..
            } => {
                check(
                    "loading.leak_speed",
                    *leak_speed,
                    0.0,
                    MAX_LEAK_SPEED,
                    false,
                )?;
                match (pressure, pressure_ratio) {
                    (Some(p), None) => check("loading.pressure", *p, 0.0, 1e15, false),
                    (None, Some(r)) => check("loading.pressure_ratio", *r, 0.0, 1e5, false),
                    _ => Err(err(
                        "loading",
                        "pressure needs exactly one of `pressure` (Pa, >= 0) or `pressure_ratio` (P0/P*, 0 ..= 1e5)".into(),
                    )),
                }
            }
            Loading::Plate {
                velocity,
                energy_ratio,
                gap,
                contact_stiffness,
                friction,
            } => {
                speed_or_energy("plate", "speed toward the plate", *velocity, *energy_ratio)?;
                check("loading.gap", *gap, 0.0, 10.0, false)?;
                check(
                    "loading.contact_stiffness",
                    *contact_stiffness,
                    0.0,
                    MAX_CONTACT_STIFFNESS,
                    true,
                )?;
                check("loading.friction", *friction, 0.0, 1.0, false)
            }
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
        (Some(v), None) => check("loading.velocity", v, 0.0, 1e12, false),
        (None, Some(e)) => check("loading.energy_ratio", e, 0.0, 1e8, false),
        _ => Err(err(
            "loading",
            format!("{kind} needs exactly one of `velocity` ({speed}, m/s, 0 ..= 1e12) or `energy_ratio` (E0/E*, 0 ..= 1e8)"),
        )),
    }
}

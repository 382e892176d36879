//! The load a run applies: impact or internal pressure, given raw or in natural units.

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

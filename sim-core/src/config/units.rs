//! Natural units of a configuration: wave speed, transit time, ideal burst pressure, critical
//! impact velocity and energy, breathing period.

use serde::{Deserialize, Serialize};

/// Natural units of a configuration (see docs/model.md, "Units").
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

//! Natural units of a configuration: wave speed, transit time, ideal burst pressure, critical
//! impact velocity and energy, breathing period.

use super::loading::Loading;
use super::run::RunConfig;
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

impl RunConfig {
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
}

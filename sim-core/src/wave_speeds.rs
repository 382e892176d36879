//! The elastic wave speeds of the bond network itself, the yardstick of crack speeds: a
//! network's in-plane stiffness is not that of E and nu in the continuum formulas (its Poisson
//! ratio follows from the lattice and the bond model), so crack speeds are compared with the
//! speeds of the membrane the network is. All speeds are in units of c = sqrt(E / rho).
//!
//! The membrane's 2D Lamé constants lambda, mu (per unit area, over E h) give the in-plane
//! longitudinal and shear speeds c_L = sqrt((lambda + 2 mu) / (rho h)), c_S = sqrt(mu / (rho h))
//! and the speed of the Rayleigh wave along a free edge (a crack's faces), the root of the
//! plane-stress Rayleigh equation for c_S / c_L. [`crate::wave_measure`] measures c_L and c_S
//! by the time of flight of pulses on the sphere; [`measured`] holds the numbers of the models
//! measured so (docs/model.md, "Wave speeds").

use crate::config::{BondModel, CrossSection, RunConfig};
use crate::geometry::Placement;
use serde::{Deserialize, Serialize};

/// A membrane's wave speeds (units of c) and its Poisson ratio.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WaveSpeeds {
    /// In-plane longitudinal (P) wave, c_L / c.
    pub longitudinal: f64,
    /// In-plane shear (S) wave, c_S / c.
    pub shear: f64,
    /// Rayleigh wave along a free edge, c_R / c.
    pub rayleigh: f64,
    /// The membrane's Poisson ratio lambda / (lambda + 2 mu).
    pub poisson_ratio: f64,
}

impl WaveSpeeds {
    /// The speeds of a membrane with 2D Lamé constants `lambda`, `mu` in units of E h (areal
    /// density rho h); `None` unless it is stable (mu > 0, lambda + mu > 0).
    pub fn from_lame(lambda: f64, mu: f64) -> Option<WaveSpeeds> {
        let stable = mu > 0.0 && lambda + mu > 0.0 && lambda.is_finite() && mu.is_finite();
        if !stable {
            return None;
        }
        let longitudinal = (lambda + 2.0 * mu).sqrt();
        let shear = mu.sqrt();
        Some(WaveSpeeds {
            longitudinal,
            shear,
            rayleigh: shear * rayleigh_ratio(shear / longitudinal),
            poisson_ratio: lambda / (lambda + 2.0 * mu),
        })
    }
}

/// c_R / c_S for the ratio k = c_S / c_L (0 < k < 1): the root xi in (0, 1) of
/// (2 - xi^2)^2 = 4 sqrt(1 - xi^2) sqrt(1 - k^2 xi^2), by bisection (the difference of the two
/// sides is negative below the root, 1 at xi = 1).
pub fn rayleigh_ratio(k: f64) -> f64 {
    let f = |x: f64| {
        let x2 = x * x;
        (2.0 - x2).powi(2) - 4.0 * (1.0 - x2).sqrt() * (1.0 - k * k * x2).sqrt()
    };
    let (mut lo, mut hi) = (1e-6, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// A measured network: what fixes its in-plane stiffness, and its Lamé constants over E h.
struct Entry {
    bond_model: BondModel,
    cross_section: CrossSection,
    /// Beams only: the poisson_ratio of the beams' shear modulus.
    beam_poisson: Option<f64>,
    lambda: f64,
    mu: f64,
}

/// Measured with `cargo run --release -p sim-core --example wave_speeds`, N = 10^4, seed 1,
/// Poisson-disk points at min_separation 0.5 (docs/model.md, "Wave speeds"): lambda = c_L^2 -
/// 2 c_S^2 and mu = c_S^2 of the pulses, in E h.
const MEASURED: [Entry; 2] = [
    // configs/paper-impact.json
    Entry {
        bond_model: BondModel::Beam,
        cross_section: CrossSection::Triangles,
        beam_poisson: Some(0.3),
        lambda: 0.2040,
        mu: 0.2444,
    },
    // the spring model's defaults (configs/springs.json)
    Entry {
        bond_model: BondModel::Spring,
        cross_section: CrossSection::DualEdge,
        beam_poisson: None,
        lambda: 0.3808,
        mu: 0.1310,
    },
];

/// The measured wave speeds of `cfg`'s network, if a network with its in-plane stiffness was
/// measured (its bond model, cross-section, the beams' poisson_ratio and the point placement;
/// thickness, size and thresholds do not enter the membrane's speeds in units of c).
pub fn measured(cfg: &RunConfig) -> Option<WaveSpeeds> {
    let placed = cfg.placement == Placement::PoissonDisk && cfg.min_separation == 0.5;
    let e = MEASURED.iter().find(|e| {
        e.bond_model == cfg.bond_model
            && e.cross_section == cfg.cross_section
            && e.beam_poisson.is_none_or(|nu| nu == cfg.poisson_ratio)
    })?;
    if !placed {
        return None;
    }
    WaveSpeeds::from_lame(e.lambda, e.mu)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// lambda = mu (the triangular spring lattice, nu = 1/3): c_L = sqrt(3) c_S, and the
    /// Rayleigh root is the classical 0.9194 c_S; an incompressible-like membrane tends to
    /// 0.9553 c_S, and an unstable one has no speeds.
    #[test]
    fn the_rayleigh_speed_of_known_membranes() {
        let w = WaveSpeeds::from_lame(0.25, 0.25).unwrap();
        assert!((w.longitudinal - 0.75f64.sqrt()).abs() < 1e-12);
        assert!((w.shear - 0.5).abs() < 1e-12);
        assert!((w.poisson_ratio - 1.0 / 3.0).abs() < 1e-12);
        assert!((w.rayleigh / w.shear - 0.919402).abs() < 1e-5, "{w:?}");
        assert!((rayleigh_ratio(1e-4) - 0.955313).abs() < 1e-5);
        assert!(WaveSpeeds::from_lame(0.1, 0.0).is_none());
        assert!(WaveSpeeds::from_lame(-0.3, 0.2).is_none());
        assert!(WaveSpeeds::from_lame(f64::NAN, 0.2).is_none());
    }

    #[test]
    fn only_measured_networks_have_speeds() {
        let mut cfg = RunConfig {
            bond_model: BondModel::Beam,
            cross_section: CrossSection::Triangles,
            poisson_ratio: 0.3,
            ..RunConfig::default()
        };
        assert!(measured(&cfg).is_some());
        cfg.poisson_ratio = 0.2;
        assert!(measured(&cfg).is_none());
        cfg.bond_model = BondModel::Spring;
        cfg.cross_section = CrossSection::DualEdge;
        assert!(measured(&cfg).is_some(), "springs have no beam shear");
        cfg.placement = Placement::Uniform;
        assert!(measured(&cfg).is_none());
    }
}

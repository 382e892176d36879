//! The material model on a mesh: node masses, bond cross-sections and stiffness, thresholds,
//! dashpots, the beams' section properties and the stable time step.
//!
//! - [`cross_section`]: the bond widths w from the tessellation (one rule per
//!   [`CrossSection`](crate::config::CrossSection)).
//! - [`thresholds`]: each bond's strength factor (uniform spread or Weibull).
//! - the beams' bending and torsion coefficients, reference frames and node inertia live with
//!   the beam model, in [`crate::bond::beam::sections`].

pub mod cross_section;
pub mod stability;
pub mod thresholds;

pub use crate::bond::beam::sections::BeamSections;
use crate::bond::table::BondData;
use crate::config::{BondModel, RunConfig};
use crate::geometry::Mesh;
use stability::{omega_max_bound, omega_max_bound_beams};
use std::sync::Arc;

/// Static per-node and per-bond data of a shell.
#[derive(Clone, Debug)]
pub struct Model {
    pub mesh: Arc<Mesh>,
    /// m_i = rho h A_i (kg), A_i the Voronoi cell area.
    pub mass: Vec<f64>,
    pub inv_mass: Vec<f64>,
    /// Rest length l_ij (m).
    pub rest_length: Vec<f64>,
    /// Cross-section width w_ij (m); the area is h w_ij.
    pub width: Vec<f64>,
    /// Axial stiffness k_ij = E h w_ij / l_ij (N/m).
    pub stiffness: Vec<f64>,
    /// Tensile breaking strain eps_th of each bond.
    pub breaking_strain: Vec<f64>,
    /// Bending threshold theta_th of each bond (rad; beams).
    pub bending_threshold: Vec<f64>,
    /// Dashpot coefficient c_ij = zeta 2 sqrt(k_ij m_i m_j / (m_i + m_j)) (kg/s).
    pub damping: Vec<f64>,
    /// The beams' section properties and node inertia (bond_model "beam" only).
    pub beams: Option<BeamSections>,
    /// Upper bound of the largest angular frequency (rad/s).
    pub omega_max: f64,
    /// Stable time step 2 / omega_max, reduced by sqrt(1 + zeta^2) - zeta with damping (s).
    pub dt_stable: f64,
}

impl Model {
    pub fn new(mesh: Arc<Mesh>, cfg: &RunConfig) -> Model {
        let mass: Vec<f64> = mesh
            .cell_areas
            .iter()
            .map(|a| cfg.density * cfg.thickness * a)
            .collect();
        let inv_mass = mass.iter().map(|m| 1.0 / m).collect();
        let rest_length = mesh.rest_lengths();
        let width = cross_section::widths(&mesh, &rest_length, cfg.cross_section);
        let stiffness: Vec<f64> = rest_length
            .iter()
            .zip(&width)
            .map(|(l, w)| cfg.young * cfg.thickness * w / l)
            .collect();
        let strength = thresholds::strength_factors(cfg, mesh.bonds.len());
        let breaking_strain: Vec<f64> = strength.iter().map(|s| cfg.breaking_strain * s).collect();
        let bending_threshold =
            thresholds::bending_thresholds(cfg, &strength, &breaking_strain, &rest_length);
        let damping = mesh
            .bonds
            .iter()
            .zip(&stiffness)
            .map(|(&[i, j], &k)| {
                let (mi, mj) = (mass[i as usize], mass[j as usize]);
                cfg.damping * 2.0 * (k * mi * mj / (mi + mj)).sqrt()
            })
            .collect();
        let beams = (cfg.bond_model == BondModel::Beam)
            .then(|| BeamSections::new(&mesh, cfg, &mass, &rest_length, &width));
        let omega_max = match &beams {
            None => omega_max_bound(&mesh.positions, &mass, &mesh.bonds, &stiffness),
            Some(b) => omega_max_bound_beams(&mesh.bonds, &mass, &stiffness, &rest_length, b),
        };
        let zeta = cfg.damping.max(cfg.rotational_damping);
        let dt_stable = 2.0 / omega_max * ((1.0 + zeta * zeta).sqrt() - zeta);
        Model {
            mesh,
            mass,
            inv_mass,
            rest_length,
            width,
            stiffness,
            breaking_strain,
            bending_threshold,
            damping,
            beams,
            omega_max,
            dt_stable,
        }
    }

    /// The per-bond data a bond table is built from, with softening width `softening`.
    pub fn bond_data(&self, softening: f64) -> BondData<'_> {
        BondData {
            bonds: &self.mesh.bonds,
            stiffness: &self.stiffness,
            rest_length: &self.rest_length,
            breaking_strain: &self.breaking_strain,
            damping: &self.damping,
            softening,
        }
    }

    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }
}

//! The material model on a mesh: node masses, bond stiffness, thresholds, dashpots, stable dt.

use crate::config::RunConfig;
use crate::dynamics::stability::omega_max_bound;
use crate::geometry::Mesh;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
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
    /// k_ij = E h w_ij / l_ij (N/m), w_ij the dual Voronoi edge length.
    pub stiffness: Vec<f64>,
    /// Breaking strain of each bond.
    pub breaking_strain: Vec<f64>,
    /// Dashpot coefficient c_ij = zeta 2 sqrt(k_ij m_i m_j / (m_i + m_j)) (kg/s).
    pub damping: Vec<f64>,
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
        let stiffness: Vec<f64> = rest_length
            .iter()
            .zip(&mesh.dual_lengths)
            .map(|(l, w)| cfg.young * cfg.thickness * w / l)
            .collect();
        let breaking_strain = if cfg.breaking_strain_spread > 0.0 {
            // A separate stream, so the thresholds do not disturb the placement of the points.
            let mut rng = Pcg64::seed_from_u64(cfg.seed ^ 0x7468_7265_7368_6f6c);
            let s = cfg.breaking_strain_spread;
            (0..mesh.bonds.len())
                .map(|_| cfg.breaking_strain * (1.0 + s * rng.random_range(-1.0..=1.0)))
                .collect()
        } else {
            vec![cfg.breaking_strain; mesh.bonds.len()]
        };
        let damping = mesh
            .bonds
            .iter()
            .zip(&stiffness)
            .map(|(&[i, j], &k)| {
                let (mi, mj) = (mass[i as usize], mass[j as usize]);
                cfg.damping * 2.0 * (k * mi * mj / (mi + mj)).sqrt()
            })
            .collect();
        let omega_max = omega_max_bound(&mesh.positions, &mass, &mesh.bonds, &stiffness);
        let zeta = cfg.damping;
        let dt_stable = 2.0 / omega_max * ((1.0 + zeta * zeta).sqrt() - zeta);
        Model {
            mesh,
            mass,
            inv_mass,
            rest_length,
            stiffness,
            breaking_strain,
            damping,
            omega_max,
            dt_stable,
        }
    }

    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }
}

//! `shellfrag mesh`: export a tessellation (positions, triangles, bonds, masses, dual edges).

use crate::error::CliError;
use serde::Serialize;
use shellfrag_files::output::write_atomic;
use sim_core::geometry::{Mesh, Placement};
use std::path::PathBuf;

/// Options of `shellfrag mesh`.
#[derive(clap::Args, Debug)]
pub struct MeshArgs {
    /// Number of nodes, 4 ..= 4,000,000.
    #[arg(long, default_value_t = 10_000)]
    pub nodes: usize,
    /// Seed of the point placement.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Point placement: poisson-disk or uniform.
    #[arg(long, value_enum, default_value_t = PlacementArg::PoissonDisk)]
    pub placement: PlacementArg,
    /// Minimum separation (poisson-disk), in units of sqrt(4 pi R^2 / N).
    #[arg(long, default_value_t = 0.5)]
    pub min_separation: f64,
    /// Sphere radius (m).
    #[arg(long, default_value_t = 1.0)]
    pub radius: f64,
    /// Areal density rho h (kg/m^2) used for the node masses.
    #[arg(long, default_value_t = 0.01)]
    pub areal_density: f64,
    /// Output JSON file.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum PlacementArg {
    PoissonDisk,
    Uniform,
}

/// The JSON layout of a mesh file (documented in docs/cli.md).
#[derive(Serialize)]
struct MeshFile<'a> {
    nodes: usize,
    seed: u64,
    radius: f64,
    positions: &'a [[f64; 3]],
    triangles: &'a [[u32; 3]],
    bonds: &'a [[u32; 2]],
    masses: Vec<f64>,
    cell_areas: &'a [f64],
    rest_lengths: Vec<f64>,
    dual_lengths: &'a [f64],
    bond_triangles: &'a [[u32; 2]],
    circumcentres: &'a [[f64; 3]],
}

pub fn main(a: MeshArgs) -> Result<(), CliError> {
    if a.nodes < 4 || a.nodes > sim_core::config::MAX_NODES {
        return Err(CliError::bad_input(format!(
            "--nodes: must be in [4, {}], got {}",
            sim_core::config::MAX_NODES,
            a.nodes
        )));
    }
    if !(a.radius.is_finite() && a.radius > 0.0) {
        return Err(CliError::bad_input(format!(
            "--radius: must be > 0, got {}",
            a.radius
        )));
    }
    if !(a.min_separation.is_finite() && (0.0..=0.8).contains(&a.min_separation)) {
        return Err(CliError::bad_input(format!(
            "--min-separation: must be in [0, 0.8], got {}",
            a.min_separation
        )));
    }
    if !(a.areal_density.is_finite() && a.areal_density > 0.0) {
        return Err(CliError::bad_input(format!(
            "--areal-density: must be > 0, got {}",
            a.areal_density
        )));
    }
    let placement = match a.placement {
        PlacementArg::PoissonDisk => Placement::PoissonDisk,
        PlacementArg::Uniform => Placement::Uniform,
    };
    let mesh = Mesh::generate(a.nodes, a.radius, placement, a.min_separation, a.seed)
        .map_err(|e| CliError::bad_input(e.to_string()))?;
    let file = MeshFile {
        nodes: mesh.n_nodes(),
        seed: a.seed,
        radius: a.radius,
        positions: &mesh.positions,
        triangles: &mesh.triangles,
        bonds: &mesh.bonds,
        masses: mesh
            .cell_areas
            .iter()
            .map(|x| x * a.areal_density)
            .collect(),
        cell_areas: &mesh.cell_areas,
        rest_lengths: mesh.rest_lengths(),
        dual_lengths: &mesh.dual_lengths,
        bond_triangles: &mesh.bond_triangles,
        circumcentres: &mesh.circumcentres,
    };
    let json = serde_json::to_vec(&file).map_err(|e| CliError::failure(e.to_string()))?;
    write_atomic(&a.out, &json)
        .map_err(|e| CliError::failure(format!("--out {}: {e}", a.out.display())))
}

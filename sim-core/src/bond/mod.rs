//! The bond network: the table of intact bonds and one folder per bond model, each a
//! [`ForceField`](crate::dynamics::ForceField) with its formulas, its scalar and its vector path
//! (as a LAMMPS bond style is one self-contained unit).
//!
//! - [`table`]: the intact bonds in chunks of nodes, the layout every kernel walks; a bond
//!   model keeps its own constants per entry in a [`row::Row`];
//! - [`spring`]: central springs with dashpots (the paper's model);
//! - [`beam`]: Timoshenko beams between nodes that turn (the crack-forming model);
//! - shared by both: [`simd`] (one lane type for one bond or four), [`accumulate`] (the chunk's
//!   force slots), [`group`] (a chunk's entries checked once, in groups of four for the vector
//!   paths), [`dashpot`], [`node_pass`] (load, update and diagnostics of each node;
//!   [`node_lanes`] four nodes at a time) and [`output`] (what a chunk hands back).
//!
//! No chunk writes to another, there are no atomics and every sum has a fixed order: results
//! are bit-identical for any thread count.

pub mod accumulate;
pub mod beam;
pub mod dashpot;
pub(crate) mod group;
pub(crate) mod node_lanes;
pub mod node_pass;
pub mod output;
pub mod row;
pub mod simd;
pub mod spring;
pub mod table;

pub use beam::{BeamEntry, BeamForces, BeamSections};
pub use output::ChunkOutput;
pub use spring::SpringForces;
pub use table::{BondData, BondTable};

use crate::geometry::voronoi::V3;
use glam::DMat3;

/// The bond table of a run, typed by its bond model.
#[derive(Clone, Debug)]
pub enum Network {
    Springs(BondTable),
    Beams(BondTable<BeamEntry>),
}

impl Network {
    /// The table of `d`'s bonds for chunks of `chunk` nodes: beams where `beams` gives their
    /// sections and bending thresholds, springs otherwise.
    pub fn new(
        n_nodes: usize,
        chunk: usize,
        d: &BondData,
        beams: Option<(&BeamSections, &[f64])>,
    ) -> Network {
        match beams {
            None => Network::Springs(BondTable::new(n_nodes, chunk, d, |_| ())),
            Some((sections, theta_th)) => Network::Beams(BondTable::new(n_nodes, chunk, d, |b| {
                BeamEntry::new(
                    sections,
                    b,
                    d.rest_length[b],
                    d.breaking_strain[b],
                    theta_th[b],
                )
            })),
        }
    }

    /// The elastic energy of every intact bond at positions `x` (and, for beams, the nodes'
    /// rotation matrices `rot`), as (bond, energy).
    pub fn elastic_energies(&self, x: &[V3], rot: Option<&[DMat3]>) -> Vec<(u32, f64)> {
        match self {
            Network::Springs(t) => spring::energy::elastic_energies(t, x),
            Network::Beams(t) => {
                beam::energy::elastic_energies(t, x, rot.expect("beams need node rotations"))
            }
        }
    }

    /// The least elastic energy each intact bond holds anywhere on its breaking surface, as
    /// (bond, energy).
    pub fn breaking_energies(&self) -> Vec<(u32, f64)> {
        match self {
            Network::Springs(t) => spring::energy::breaking_energies(t),
            Network::Beams(t) => beam::energy::breaking_energies(t),
        }
    }

    /// Takes bond `bond` out of the force loop (see [`BondTable::remove`]).
    pub fn remove(&mut self, bond: u32) {
        match self {
            Network::Springs(t) => t.remove(bond),
            Network::Beams(t) => t.remove(bond),
        }
    }

    /// Sets the damage of bond `bond` (see [`BondTable::set_damage`]).
    pub fn set_damage(&mut self, bond: u32, damage: f64) {
        match self {
            Network::Springs(t) => t.set_damage(bond, damage),
            Network::Beams(t) => t.set_damage(bond, damage),
        }
    }

    /// Leaves bond `bond` in the loop as a force-free entry (see [`BondTable::neutralize`]).
    pub fn neutralize(&mut self, bond: u32) {
        match self {
            Network::Springs(t) => t.neutralize(bond),
            Network::Beams(t) => t.neutralize(bond),
        }
    }
}

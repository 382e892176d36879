//! Loads: how energy enters the shell. Each load is one file behind the [`Load`] trait, as a
//! LAMMPS fix is: its start velocities, the force it puts on a node during the run (the kernel
//! calls it once per node and step, and books its work), and what it does when a bond breaks.
//!
//! - [`impact::Impact`]: every node starts with the same outward radial velocity, no force after.
//! - [`pressure::Pressure`]: a fixed internal pressure on the current surface.
//!
//! [`AnyLoad`] is the one place that lists them: the kernel is compiled once per load, so the
//! per-node call inlines (a load that acts on no node costs nothing).

pub mod impact;
pub mod pressure;

use crate::config::{Loading, RunConfig};
use crate::geometry::voronoi::V3;
use crate::geometry::Mesh;

pub use impact::Impact;
pub use pressure::{Pressure, TriangleTable};

/// A load on the shell.
pub trait Load: Send + Sync {
    /// Whether [`Load::force`] can be non-zero; a load that only sets start velocities says
    /// false and the kernel skips it (and its work sum) at compile time.
    const ACTS: bool;

    /// Velocity of node `i` (at `x_i`) at t = 0.
    fn initial_velocity(&self, _x_i: V3) -> V3 {
        [0.0; 3]
    }

    /// Force on node `i` at positions `x`.
    fn force(&self, i: usize, x: &[V3]) -> V3;

    /// Bond `bond` just broke.
    fn bond_broken(&mut self, _bond: usize, _mesh: &Mesh) {}
}

/// The loads a run can have (the configuration's `loading`).
#[derive(Clone, Debug)]
pub enum AnyLoad {
    Impact(Impact),
    Pressure(Pressure),
}

impl AnyLoad {
    /// The load a configuration asks for; `breaking_strain` is per bond.
    pub fn new(cfg: &RunConfig, mesh: &Mesh, breaking_strain: &[f64]) -> AnyLoad {
        match cfg.loading {
            Loading::Impact { .. } => AnyLoad::Impact(Impact::new(cfg.impact_velocity())),
            Loading::Pressure {
                pressure_split,
                vent,
                ..
            } => AnyLoad::Pressure(Pressure::new(
                cfg.pressure(),
                TriangleTable::new(mesh, pressure_split, breaking_strain),
                vent,
            )),
        }
    }

    /// Start velocities of every node, with the centre-of-mass velocity removed (the discrete
    /// sum of m_i v_i need not vanish: for impact it is a relative 1e-5, left over from the
    /// mesh), so that the momentum is zero.
    pub fn initial_velocities(&self, x: &[V3], mass: &[f64]) -> Vec<V3> {
        let mut v: Vec<V3> = match self {
            AnyLoad::Impact(l) => x.iter().map(|&p| l.initial_velocity(p)).collect(),
            AnyLoad::Pressure(l) => x.iter().map(|&p| l.initial_velocity(p)).collect(),
        };
        let total_mass: f64 = mass.iter().sum();
        let mut p = [0.0f64; 3];
        for (vi, m) in v.iter().zip(mass) {
            for k in 0..3 {
                p[k] += m * vi[k];
            }
        }
        for vi in v.iter_mut() {
            for k in 0..3 {
                vi[k] -= p[k] / total_mass;
            }
        }
        v
    }

    /// Bond `bond` just broke.
    pub fn bond_broken(&mut self, bond: usize, mesh: &Mesh) {
        match self {
            AnyLoad::Impact(l) => l.bond_broken(bond, mesh),
            AnyLoad::Pressure(l) => l.bond_broken(bond, mesh),
        }
    }
}

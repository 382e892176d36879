//! The [`Load`] trait: what a load does to the shell (start velocities, a force on each node
//! during the run, what happens when a bond breaks, its own state over time).

use crate::geometry::voronoi::V3;
use crate::geometry::Mesh;

/// A load on the shell.
pub trait Load: Send + Sync {
    /// Whether [`Load::force`] can be non-zero; a load that only sets start velocities says
    /// false and the kernel skips it (and its work sum) at compile time.
    const ACTS: bool;

    /// Velocity of node `i` (at `x_i`) at t = 0.
    fn initial_velocity(&self, _x_i: V3) -> V3 {
        [0.0; 3]
    }

    /// Velocity of the centre of mass at t = 0 (zero unless the load throws the whole shell).
    fn centre_of_mass_velocity(&self) -> V3 {
        [0.0; 3]
    }

    /// Force on node `i` at positions `x` and velocities `v` (the integrator's velocities at
    /// the force evaluation, as the dashpots see them).
    fn force(&self, i: usize, x: &[V3], v: &[V3]) -> V3;

    /// Bond `bond` just broke.
    fn bond_broken(&mut self, _bond: usize, _mesh: &Mesh) {}

    /// Time `dt` has passed (after the step's breaks): a load with a state of its own advances
    /// it (the pressure of a leaking gas falls).
    fn elapse(&mut self, _dt: f64) {}
}

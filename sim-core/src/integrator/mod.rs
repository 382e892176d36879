//! Time integrators: how a step turns forces into motion. Each integrator is one file behind
//! the [`Integrator`] trait; all of them evaluate the forces once per step through a
//! [`ForceField`], which applies the integrator's [`NodeUpdate`] to each node as soon as the
//! node's force is known (one pass over the nodes, not two).
//!
//! - [`verlet::VelocityVerlet`]: kick-drift velocity Verlet, second order, symplectic.
//! - [`gear::Gear`]: Gear's fifth-order predictor-corrector, the scheme of the model's authors.

pub mod gear;
pub mod verlet;

use crate::config::Integrator as IntegratorKind;
use crate::dynamics::State;
use crate::geometry::voronoi::V3;

pub use gear::Gear;
pub use verlet::VelocityVerlet;

/// What the kernel does with a node's total force F once it has it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NodeUpdate {
    /// v_out = v + F/m kick, x_out = x + v_out drift (velocity Verlet's kick-drift; a half
    /// kick with no drift starts it).
    KickDrift { kick: f64, drift: f64 },
    /// v_out = F/m; x_out is left alone (Gear's corrector does the rest).
    Acceleration,
}

/// One force evaluation as an integrator asks for it.
#[derive(Clone, Copy, Debug)]
pub struct Evaluation {
    pub update: NodeUpdate,
    /// Time from the velocities read to the positions read: the synchronised velocity is
    /// v + F/m `half` (velocity Verlet: dt/2, v_{n-1/2} against x_n; Gear: 0).
    pub half: f64,
    /// The time step, for the work and dissipation of this step (0 when nothing is booked).
    pub dt: f64,
    /// Compute the energies and the mean radius at the evaluated state.
    pub diagnostics: bool,
}

/// The forces of the shell (its bonds and its load), as an integrator sees them.
pub trait ForceField {
    /// Evaluates the forces at `state.x`, `state.v` and applies `e.update` to every node:
    /// new positions go to `state.x_at_forces`, new velocities (or accelerations) to
    /// `state.v_work`.
    fn evaluate(&mut self, state: &mut State, e: Evaluation);

    /// Calls `lost(node, a)` for both nodes of every bond that broke in the last evaluation,
    /// `a` the acceleration that bond gave the node at `state.x`, `state.v`.
    fn broken_bond_accelerations(&self, state: &State, lost: &mut dyn FnMut(usize, V3));
}

/// A time integrator.
pub trait Integrator: Send {
    /// Brings the state at t_0 into the form [`Integrator::step`] reads.
    fn start(&mut self, state: &mut State, forces: &mut dyn ForceField);

    /// Advances from t_n to t_{n+1} with one force evaluation. Afterwards `state.x` and
    /// `state.v` are what the next step reads and `state.x_at_forces` holds the positions at
    /// which this step's forces acted (x_n).
    fn step(&mut self, state: &mut State, forces: &mut dyn ForceField, diagnostics: bool);
}

/// The integrator a configuration names, for time step `dt`.
pub fn integrator(kind: IntegratorKind, dt: f64, velocity_dependent: bool) -> Box<dyn Integrator> {
    match kind {
        IntegratorKind::VelocityVerlet => Box::new(VelocityVerlet::new(dt)),
        IntegratorKind::Gear => Box::new(Gear::new(dt, velocity_dependent)),
    }
}

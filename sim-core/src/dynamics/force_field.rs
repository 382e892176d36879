//! One force evaluation, as an integrator asks for it and a force field (a bond model with its
//! load) carries it out: the [`ForceField`] trait, the [`Evaluation`] it is handed and the
//! [`NodeUpdate`] it applies to each node as soon as the node's force is known (one pass over
//! the nodes, not two).

use super::state::State;
use crate::geometry::voronoi::V3;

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

impl Evaluation {
    /// A unit kick with no drift and no time booked: at zero velocities the new velocities
    /// are the accelerations F/m (and tau/I), which is how tests and probes read the forces.
    pub fn unit_kick() -> Evaluation {
        Evaluation {
            update: NodeUpdate::KickDrift {
                kick: 1.0,
                drift: 0.0,
            },
            half: 0.0,
            dt: 0.0,
            diagnostics: false,
        }
    }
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

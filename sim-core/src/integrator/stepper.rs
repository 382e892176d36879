//! The [`Integrator`] trait: how a time-stepping scheme advances the state with one force
//! evaluation per step.

use crate::dynamics::{ForceField, State};

/// A time integrator.
pub trait Integrator: Send {
    /// Brings the state at t_0 into the form [`Integrator::step`] reads.
    fn start(&mut self, state: &mut State, forces: &mut dyn ForceField);

    /// Advances from t_n to t_{n+1} with one force evaluation. Afterwards `state.x` and
    /// `state.v` are what the next step reads and `state.x_at_forces` holds the positions at
    /// which this step's forces acted (x_n).
    fn step(&mut self, state: &mut State, forces: &mut dyn ForceField, diagnostics: bool);
}

//! Time integrators: how a step turns forces into motion. Each integrator is one file behind
//! the [`Integrator`] trait ([`stepper`]); all of them evaluate the forces once per step
//! through a [`ForceField`](crate::dynamics::ForceField), which applies the integrator's
//! [`NodeUpdate`](crate::dynamics::NodeUpdate) to each node as soon as the node's force is
//! known (one pass over the nodes, not two).
//!
//! - [`verlet::VelocityVerlet`]: kick-drift velocity Verlet, second order, symplectic.
//! - [`gear::Gear`]: Gear's fifth-order predictor-corrector, the scheme of the model's authors.
//!
//! [`integrator`] is the factory: the one place that maps a configuration's choice to a scheme.

pub mod gear;
pub mod stepper;
pub mod verlet;

use crate::config::Integrator as IntegratorKind;

pub use gear::Gear;
pub use stepper::Integrator;
pub use verlet::VelocityVerlet;

/// The integrator a configuration names, for time step `dt`.
pub fn integrator(kind: IntegratorKind, dt: f64, velocity_dependent: bool) -> Box<dyn Integrator> {
    match kind {
        IntegratorKind::VelocityVerlet => Box::new(VelocityVerlet::new(dt)),
        IntegratorKind::Gear => Box::new(Gear::new(dt, velocity_dependent)),
    }
}

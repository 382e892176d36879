//! Velocity Verlet in kick-drift form: the state between steps is (x_n, v_{n-1/2}); a step
//! computes F_n = F(x_n, v_{n-1/2}), v_{n+1/2} = v_{n-1/2} + F_n dt / m and
//! x_{n+1} = x_n + v_{n+1/2} dt. The synchronised v_n = v_{n-1/2} + F_n dt / (2m) is what the
//! diagnostics use, so the energies belong to t_n. Second order, symplectic, one force
//! evaluation per step.
//!
//! Beams' nodes also rotate: the same kick-drift for the angular velocity (omega_{n+1/2} =
//! omega_{n-1/2} + tau_n dt / I, exact for an isotropic inertia, which has no gyroscopic term)
//! and the orientation turned by the exact rotation of omega_{n+1/2} dt,
//! q_{n+1} = exp(omega_{n+1/2} dt / 2) q_n (see [`crate::bond::beam`]).

use super::stepper::Integrator;
use crate::dynamics::{Evaluation, ForceField, NodeUpdate, State};

pub struct VelocityVerlet {
    dt: f64,
}

impl VelocityVerlet {
    pub fn new(dt: f64) -> VelocityVerlet {
        VelocityVerlet { dt }
    }
}

impl Integrator for VelocityVerlet {
    /// v_{-1/2} = v_0 - F_0 dt / (2m).
    fn start(&mut self, state: &mut State, forces: &mut dyn ForceField) {
        let half_kick = Evaluation {
            update: NodeUpdate::KickDrift {
                kick: -0.5 * self.dt,
                drift: 0.0,
            },
            half: 0.0,
            dt: 0.0,
            diagnostics: false,
        };
        forces.evaluate(state, half_kick);
        state.take_new_velocities();
        state.positions_are_at_forces();
    }

    fn step(&mut self, state: &mut State, forces: &mut dyn ForceField, diagnostics: bool) {
        let dt = self.dt;
        forces.evaluate(
            state,
            Evaluation {
                update: NodeUpdate::KickDrift {
                    kick: dt,
                    drift: dt,
                },
                half: 0.5 * dt,
                dt,
                diagnostics,
            },
        );
        // The kernel wrote x_{n+1}, v_{n+1/2}: make them the state, keep x_n for the frames.
        state.take_new_positions();
        state.take_new_velocities();
    }
}

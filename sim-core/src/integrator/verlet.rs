//! Velocity Verlet in kick-drift form: the state between steps is (x_n, v_{n-1/2}); a step
//! computes F_n = F(x_n, v_{n-1/2}), v_{n+1/2} = v_{n-1/2} + F_n dt / m and
//! x_{n+1} = x_n + v_{n+1/2} dt. The synchronised v_n = v_{n-1/2} + F_n dt / (2m) is what the
//! diagnostics use, so the energies belong to t_n. Second order, symplectic, one force
//! evaluation per step.

use super::{Evaluation, ForceField, Integrator, NodeUpdate};
use crate::dynamics::State;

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
        std::mem::swap(&mut state.v, &mut state.v_work);
        state.x_at_forces.copy_from_slice(&state.x);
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
        std::mem::swap(&mut state.x, &mut state.x_at_forces);
        std::mem::swap(&mut state.v, &mut state.v_work);
    }
}

//! The dynamic state of the nodes, with the buffers the force kernel writes into.

use crate::geometry::voronoi::V3;
use glam::{DMat3, DQuat, DVec3};

/// Positions and velocities of every node (and, for beams, orientations and angular
/// velocities). Between steps, `x` and `v` are what the next force evaluation reads (velocity
/// Verlet: x_n and v_{n-1/2}; Gear: the values predicted for t_n) and `x_at_forces` holds the
/// positions at which the last step's forces acted (x_{n-1}, what a frame of that step shows).
/// During a step the kernel writes its output into `x_at_forces` and `v_work`, which the
/// integrator then swaps in or reads.
#[derive(Clone, Debug)]
pub struct State {
    pub x: Vec<V3>,
    pub v: Vec<V3>,
    pub x_at_forces: Vec<V3>,
    /// The kernel's velocity output (velocity Verlet) or acceleration output (Gear); no
    /// meaning between steps.
    pub v_work: Vec<V3>,
    /// Orientations and angular velocities (beams only).
    pub rot: Option<Rotations>,
}

/// The nodes' orientations (rotations from the rest state, in the world frame) and angular
/// velocities, with the same double buffering as the positions.
#[derive(Clone, Debug)]
pub struct Rotations {
    pub q: Vec<DQuat>,
    /// The rotation matrix of each `q` (the bond loop reads matrices, computed once per node).
    pub m: Vec<DMat3>,
    /// Angular velocity (velocity Verlet: omega_{n-1/2}), rad/s.
    pub w: Vec<DVec3>,
    pub q_at_forces: Vec<DQuat>,
    pub m_at_forces: Vec<DMat3>,
    pub w_work: Vec<DVec3>,
}

impl Rotations {
    /// `n` nodes at rest orientation, not spinning.
    pub fn at_rest(n: usize) -> Rotations {
        Rotations {
            q: vec![DQuat::IDENTITY; n],
            m: vec![DMat3::IDENTITY; n],
            w: vec![DVec3::ZERO; n],
            q_at_forces: vec![DQuat::IDENTITY; n],
            m_at_forces: vec![DMat3::IDENTITY; n],
            w_work: vec![DVec3::ZERO; n],
        }
    }
}

impl State {
    /// Positions `x` with start velocities `v`; `rotating`: the nodes carry orientations.
    pub fn new(x: Vec<V3>, v: Vec<V3>, rotating: bool) -> State {
        let n = x.len();
        State {
            x_at_forces: x.clone(),
            v_work: v.clone(),
            x,
            v,
            rot: rotating.then(|| Rotations::at_rest(n)),
        }
    }

    /// Takes the kernel's new velocities (and angular velocities) as the state.
    pub fn take_new_velocities(&mut self) {
        std::mem::swap(&mut self.v, &mut self.v_work);
        if let Some(r) = &mut self.rot {
            std::mem::swap(&mut r.w, &mut r.w_work);
        }
    }

    /// Takes the kernel's new positions (and orientations) as the state; the ones the forces
    /// acted at move to `x_at_forces`.
    pub fn take_new_positions(&mut self) {
        std::mem::swap(&mut self.x, &mut self.x_at_forces);
        if let Some(r) = &mut self.rot {
            std::mem::swap(&mut r.q, &mut r.q_at_forces);
            std::mem::swap(&mut r.m, &mut r.m_at_forces);
        }
    }

    /// Copies the positions (and orientations) read into `x_at_forces` (the start, before any
    /// step moved the nodes).
    pub fn positions_are_at_forces(&mut self) {
        self.x_at_forces.copy_from_slice(&self.x);
        if let Some(r) = &mut self.rot {
            r.q_at_forces.copy_from_slice(&r.q);
            r.m_at_forces.copy_from_slice(&r.m);
        }
    }
}

//! The dynamic state of the nodes, with the buffers the force kernel writes into.

use crate::geometry::voronoi::V3;

/// Positions and velocities of every node. Between steps, `x` and `v` are what the next force
/// evaluation reads (velocity Verlet: x_n and v_{n-1/2}; Gear: the values predicted for t_n)
/// and `x_at_forces` holds the positions at which the last step's forces acted (x_{n-1}, what
/// a frame of that step shows). During a step the kernel writes its output into
/// `x_at_forces` and `v_work`, which the integrator then swaps in or reads.
#[derive(Clone, Debug)]
pub struct State {
    pub x: Vec<V3>,
    pub v: Vec<V3>,
    pub x_at_forces: Vec<V3>,
    /// The kernel's velocity output (velocity Verlet) or acceleration output (Gear); no
    /// meaning between steps.
    pub v_work: Vec<V3>,
}

impl State {
    /// Positions `x` with start velocities `v`.
    pub fn new(x: Vec<V3>, v: Vec<V3>) -> State {
        State {
            x_at_forces: x.clone(),
            v_work: v.clone(),
            x,
            v,
        }
    }
}

//! The beam network: each bond an elastic Timoshenko beam between two nodes that carry an
//! orientation (coefficients in [`sections`]), as a [`ForceField`].
//!
//! Co-rotational form. For a bond from node a (the lower index) to node b, with the current
//! chord e = (x_b - x_a) / L and each node's rotation R, the bond's rest direction e0 and rest
//! normal n0 turn with the nodes into t = R e0 and n = R n0. The ends' bending rotations against
//! the chord are phi = e x t (|phi| = the sine of the bending angle), the twist is
//! psi = (n_a x n_b) . e. In the frame n^ (the mean of n_a and n_b, perpendicular to e) and
//! b^ = e x n^, the energy is
//!   U = k (L - l0)^2 / 2 + sum over a in {n^, b^} of (c1 phi_a,a^2 + 2 c2 phi_a,a phi_b,a +
//!       c1 phi_b,a^2) / 2 + G J / l0 psi^2 / 2,
//! and the forces and torques are its exact derivatives with the frame held fixed (its own
//! turning enters at second order in the bending angles): torque on a node
//! tau = -sum_a M_a (t x (a x e)) - T (...), force from the bending
//! F_b = -F_a = -(I - e e^T) dU/de / L with dU/de = sum_a M_a (t x a) + T (n_a x n_b). For small
//! angles this is the Timoshenko beam's stiffness matrix (tested against beam theory).
//!
//! Breaking: (eps / eps_th)^2 + max(|phi_a|, |phi_b|) / theta_th >= 1 with eps = L / l0 - 1
//! counted in tension only. The bond's energy at x_{n-1/2} (orientations turned back by half a
//! step) is booked as released.
//!
//! The chunk scheme is the table's (see [`super::table`]): a bond inside a chunk is
//! evaluated once, a bond between chunks by both, each in the lower -> higher frame, so both
//! compute the same numbers bit for bit.

pub mod energy;
mod entry;
pub mod formulas;
mod kernel;
mod node_lanes;
pub mod row;
pub mod sections;
#[cfg(target_arch = "x86_64")]
mod vector;

use super::node_pass::NodeView;
use super::output::ChunkOutput;
use super::table::BondTable;
use crate::dynamics::state::Rotations;
use crate::dynamics::{Evaluation, ForceField, State};
use crate::geometry::voronoi::V3;
use crate::load::traits::Load;
use crate::load::{AnyLoad, Impact};
use entry::Inputs;
use entry::Outputs;
use kernel::dispatch;
pub use row::BeamEntry;
pub use sections::BeamSections;

/// The forces of a beam network under a load, for one step.
pub struct BeamForces<'a> {
    pub bonds: &'a BondTable<BeamEntry>,
    pub load: &'a AnyLoad,
    /// Node masses and their inverses (kg, 1/kg).
    pub mass: &'a [f64],
    pub inv_mass: &'a [f64],
    /// The beams' section properties (the node inertia is read here).
    pub sections: &'a BeamSections,
    pub outs: &'a mut [ChunkOutput],
    /// Whether any dashpot (axial or rotational) acts.
    pub damping: bool,
    /// Whether the kernel may use its AVX2 path.
    pub vector: bool,
}

impl BeamForces<'_> {
    fn run<L: Load>(&mut self, load: &L, st: &mut State, e: Evaluation) {
        let sections = self.sections;
        let rot = st.rot.as_mut().expect("beams need node orientations");
        let Rotations {
            q,
            m,
            w,
            q_at_forces,
            m_at_forces,
            w_work,
        } = rot;
        let inp = Inputs {
            bonds: self.bonds,
            vector: self.vector,
            nodes: NodeView {
                load,
                mass: self.mass,
                inv_mass: self.inv_mass,
                x: &st.x,
                v: &st.v,
            },
            inv_inertia: &sections.inv_inertia,
            inertia: &sections.inertia,
            m,
            q,
            w,
        };
        let out = Outputs {
            x: &mut st.x_at_forces,
            v: &mut st.v_work,
            q: q_at_forces,
            m: m_at_forces,
            w: w_work,
        };
        match (self.damping, e.diagnostics) {
            (false, false) => dispatch::<L, false, false>(&inp, out, self.outs, e),
            (false, true) => dispatch::<L, false, true>(&inp, out, self.outs, e),
            (true, false) => dispatch::<L, true, false>(&inp, out, self.outs, e),
            (true, true) => dispatch::<L, true, true>(&inp, out, self.outs, e),
        }
    }
}

impl ForceField for BeamForces<'_> {
    fn evaluate(&mut self, st: &mut State, e: Evaluation) {
        match self.load {
            AnyLoad::Pressure(p) if p.pressure != 0.0 => self.run(p, st, e),
            AnyLoad::Plate(p) => self.run(p, st, e),
            _ => self.run(&Impact::new(0.0), st, e),
        }
    }

    /// Beams are integrated by velocity Verlet only, which needs no force jumps.
    fn broken_bond_accelerations(&self, _st: &State, _lost: &mut dyn FnMut(usize, V3)) {}
}

//! The spring network as a [`ForceField`]: the bond table, the load and the kernel's chunk
//! outputs, borrowed for one step from the simulation.

use super::bonds::BondTable;
use super::kernel::{self, ChunkOutput, KernelInputs};
use super::State;
use crate::geometry::voronoi::V3;
use crate::integrator::{Evaluation, ForceField};
use crate::load::{AnyLoad, Impact, Load};
use crate::model::Model;

/// The forces of a spring network under a load, for one step.
pub struct SpringForces<'a> {
    pub bonds: &'a BondTable,
    pub load: &'a AnyLoad,
    pub model: &'a Model,
    pub outs: &'a mut [ChunkOutput],
    /// Whether the kernel may use its AVX2 path.
    pub vector: bool,
    /// Whether the dashpots act.
    pub damping: bool,
}

impl SpringForces<'_> {
    fn run<L: Load>(&mut self, load: &L, st: &mut State, e: Evaluation) {
        let inp = KernelInputs {
            bonds: self.bonds,
            vector: self.vector,
            damping: self.damping,
            load,
            mass: &self.model.mass,
            inv_mass: &self.model.inv_mass,
            x: &st.x,
            v: &st.v,
        };
        kernel::run(&inp, &mut st.x_at_forces, &mut st.v_work, self.outs, e);
    }
}

impl ForceField for SpringForces<'_> {
    fn evaluate(&mut self, st: &mut State, e: Evaluation) {
        match self.load {
            AnyLoad::Pressure(p) if p.pressure != 0.0 => self.run(p, st, e),
            AnyLoad::Plate(p) => self.run(p, st, e),
            // A load that applies no force: the kernel without a load term.
            _ => self.run(&Impact::new(0.0), st, e),
        }
    }

    fn broken_bond_accelerations(&self, st: &State, lost: &mut dyn FnMut(usize, V3)) {
        let m = self.model;
        for out in self.outs.iter() {
            for &(bond, _) in &out.broken {
                let b = bond as usize;
                let [i, j] = m.mesh.bonds[b].map(|k| k as usize);
                let f = bond_force(m, b, st.x[i], st.x[j], st.v[i], st.v[j]);
                let im = &m.inv_mass;
                lost(i, f.map(|c| c * im[i]));
                lost(j, f.map(|c| -c * im[j]));
            }
        }
    }
}

/// Force of bond `b` (spring and dashpot) on its first node at the given states, with the
/// kernel's formulas.
fn bond_force(model: &Model, b: usize, xi: V3, xj: V3, vi: V3, vj: V3) -> V3 {
    let d = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let k = model.stiffness[b];
    let (f, inv_r) = kernel::spring_force(k, k * model.rest_length[b], d, r2);
    let fd = kernel::dashpot_force(model.damping[b], d, vi, vj, inv_r);
    [f[0] + fd[0], f[1] + fd[1], f[2] + fd[2]]
}

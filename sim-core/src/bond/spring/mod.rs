//! The spring network (the paper's model): each bond a central spring with a dashpot, broken
//! when its strain passes its threshold, as a [`ForceField`].
//!
//! - [`formulas`]: the spring's force, stretch and energy, written once over
//!   [`Real`](crate::bond::simd::Real) for one bond or four;
//! - `entry`: one table entry at a time, and the softening law's cold path;
//! - [`kernel`]: the loop over the chunks (bonds, then nodes);
//! - [`energy`]: a spring's energy now and the least it holds where it breaks;
//! - `vector`: four entries at a time with AVX2, bit-identical to one at a time.

pub mod energy;
mod entry;
pub mod formulas;
pub mod kernel;
mod node_lanes;
#[cfg(test)]
mod tests;
#[cfg(target_arch = "x86_64")]
mod vector;

use super::dashpot::dashpot_force;
use super::output::ChunkOutput;
use super::simd::V;
use super::table::{BondData, BondTable};
use crate::dynamics::{Evaluation, ForceField, State};
use crate::geometry::voronoi::V3;
use crate::load::traits::Load;
use crate::load::{AnyLoad, Impact};
pub use entry::KernelInputs;

/// The forces of a spring network under a load, for one step.
pub struct SpringForces<'a> {
    pub bonds: &'a BondTable,
    /// The per-bond data the table was built from (read when a bond breaks).
    pub data: &'a BondData<'a>,
    pub load: &'a AnyLoad,
    /// Node masses and their inverses (kg, 1/kg).
    pub mass: &'a [f64],
    pub inv_mass: &'a [f64],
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
            mass: self.mass,
            inv_mass: self.inv_mass,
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
        for out in self.outs.iter() {
            for &(bond, _) in &out.broken {
                let b = bond as usize;
                let [i, j] = self.data.bonds[b].map(|k| k as usize);
                let f = bond_force(self.data, b, st.x[i], st.x[j], st.v[i], st.v[j]);
                let im = self.inv_mass;
                lost(i, f.map(|c| c * im[i]));
                lost(j, f.map(|c| -c * im[j]));
            }
        }
    }
}

/// Force of bond `b` (spring and dashpot) on its first node at the given states, with the
/// kernel's formulas.
fn bond_force(d: &BondData, b: usize, xi: V3, xj: V3, vi: V3, vj: V3) -> V3 {
    let dx = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
    let r2 = V::from_array(dx).length_squared();
    let k = d.stiffness[b];
    let (f, inv_r) = entry::scalar_spring_force(k, k * d.rest_length[b], dx, r2);
    let fd = dashpot_force(d.damping[b], dx, vi, vj, inv_r);
    [f[0] + fd[0], f[1] + fd[1], f[2] + fd[2]]
}

//! What one chunk's force evaluation hands back: the bonds it found broken or softened, its
//! energy sums, and the scratch accumulators the kernels reuse from step to step.

use super::accumulate::Slot;

/// Results of one chunk of nodes; reused from step to step, so the kernel does not allocate.
#[derive(Clone, Debug, Default)]
pub struct ChunkOutput {
    /// Bonds broken in this step, reported by their lower node: (bond, released energy).
    pub broken: Vec<(u32, f64)>,
    /// Bonds whose damage grew in this step (softening law), reported by their lower node:
    /// (bond, new damage, energy released by the growth).
    pub softened: Vec<(u32, f64, f64)>,
    /// Work of the load in this step, sum F_load . v_n dt.
    pub work: f64,
    /// Energy taken out by the dashpots in this step.
    pub dissipated: f64,
    /// Kinetic energy of the translation at t_n (diagnostic steps only).
    pub kinetic: f64,
    /// Kinetic energy of the nodes' rotation at t_n (beams, diagnostic steps only).
    pub rotational: f64,
    /// Elastic energy at x_n (diagnostic steps only).
    pub elastic: f64,
    /// Sum of |x_i| at x_n (diagnostic steps only).
    pub radius_sum: f64,
    /// Whether any coordinate or velocity came out non-finite.
    pub non_finite: bool,
    /// Spring and dashpot forces from lower nodes of the chunk, one slot per node plus one
    /// that takes the shares of nodes in other chunks (scratch).
    pub(crate) spring_acc: Vec<Slot>,
    pub(crate) damp_acc: Vec<Slot>,
    /// Torques and dashpot torques of the beams, the same way (scratch).
    pub(crate) torque_acc: Vec<Slot>,
    pub(crate) torque_damp_acc: Vec<Slot>,
    /// Whether the last node pass zeroed every node's slot as it read it (see
    /// [`ready`](super::accumulate::ready)).
    pub(crate) slots_clean: bool,
}

impl ChunkOutput {
    pub(crate) fn reset(&mut self) {
        self.broken.clear();
        self.softened.clear();
        self.work = 0.0;
        self.dissipated = 0.0;
        self.kinetic = 0.0;
        self.rotational = 0.0;
        self.elastic = 0.0;
        self.radius_sum = 0.0;
        self.non_finite = false;
    }
}

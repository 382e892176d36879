//! The spring network's force kernel: one call per force evaluation, in parallel over fixed
//! chunks. It reads positions and velocities, computes every node's force (springs, dashpots,
//! the load) and applies the integrator's [`NodeUpdate`] to the node right away, writing into
//! the other buffers (see [`crate::integrator`]). Energies are those of the positions read and
//! of the synchronised velocity v + F/m `half`.
//!
//! A bond whose length exceeds its breaking length at x_n is broken at t_n: it exerts no force in
//! this step (both of its nodes see the same length bit for bit, so they agree) and its elastic
//! energy at x_n is booked as released.
//!
//! Each chunk takes two passes: one over its bond entries (see [`BondTable`](crate::bond::table::BondTable): a bond inside the
//! chunk is evaluated once and its force added to both nodes' slots of a chunk-local
//! accumulator), then one over its nodes (pressure, update, diagnostics). Both in a fixed order.
//! Where the CPU has AVX2, bond entries (with their dashpots) are evaluated four per
//! instruction, with the operations and order of the scalar loop (bit-identical results).

use super::entry::{bond_entry, BondSums, KernelInputs};
#[cfg(target_arch = "x86_64")]
use super::node_lanes::Moved;
use crate::bond::accumulate::{ready, take};
#[cfg(target_arch = "x86_64")]
use crate::bond::node_lanes::Kick;
use crate::bond::node_pass::{translate, NodeView, Sums};
use crate::bond::output::ChunkOutput;
#[cfg(target_arch = "x86_64")]
use crate::dynamics::NodeUpdate;
use crate::dynamics::{Evaluation, CHUNK};
use crate::geometry::voronoi::V3;
use crate::load::traits::Load;
use rayon::prelude::*;

/// One evaluation over all nodes, in parallel over fixed chunks. `outs` must have one entry per
/// chunk.
pub fn run<L: Load>(
    inp: &KernelInputs<L>,
    x_out: &mut [V3],
    v_out: &mut [V3],
    outs: &mut [ChunkOutput],
    e: Evaluation,
) {
    match (inp.damping, e.diagnostics) {
        (false, false) => dispatch::<L, false, false>(inp, x_out, v_out, outs, e),
        (false, true) => dispatch::<L, false, true>(inp, x_out, v_out, outs, e),
        (true, false) => dispatch::<L, true, false>(inp, x_out, v_out, outs, e),
        (true, true) => dispatch::<L, true, true>(inp, x_out, v_out, outs, e),
    }
}

fn dispatch<L: Load, const DAMP: bool, const DIAG: bool>(
    inp: &KernelInputs<L>,
    x_out: &mut [V3],
    v_out: &mut [V3],
    outs: &mut [ChunkOutput],
    e: Evaluation,
) {
    assert_eq!(
        inp.bonds.chunk, CHUNK,
        "bond table built for another chunking"
    );
    x_out
        .par_chunks_mut(CHUNK)
        .zip(v_out.par_chunks_mut(CHUNK))
        .zip(outs.par_iter_mut())
        .enumerate()
        .for_each(|(c, ((xo, vo), out))| {
            out.reset();
            chunk::<L, DAMP, DIAG>(inp, c, xo, vo, out, e);
        });
}

#[inline(always)]
fn chunk<L: Load, const DAMP: bool, const DIAG: bool>(
    inp: &KernelInputs<L>,
    c: usize,
    xo: &mut [V3],
    vo: &mut [V3],
    out: &mut ChunkOutput,
    e: Evaluation,
) {
    let mut sums = Sums::default();
    let nodes = NodeView {
        load: inp.load,
        mass: inp.mass,
        inv_mass: inp.inv_mass,
        x: inp.x,
        v: inp.v,
    };
    let n = xo.len();
    let first = c * CHUNK;
    let mut spring_acc = std::mem::take(&mut out.spring_acc);
    let mut damp_acc = std::mem::take(&mut out.damp_acc);
    // An undamped step leaves the dashpot slots as the last damped one left them: zero.
    let clean = std::mem::replace(&mut out.slots_clean, false);
    ready(&mut spring_acc, n, clean);
    if DAMP {
        ready(&mut damp_acc, n, clean);
    }
    let mut acc = BondSums {
        first,
        spring: &mut spring_acc,
        damp: &mut damp_acc,
        elastic: 0.0,
        broken: &mut out.broken,
        softened: &mut out.softened,
    };
    chunk_bonds::<L, DAMP, DIAG>(inp, c, &mut acc, e.half);
    sums.elastic = acc.elastic;
    let mut start = 0;
    #[cfg(target_arch = "x86_64")]
    if let (true, NodeUpdate::KickDrift { kick, drift }) =
        (inp.vector && crate::bond::simd::lanes_available(), e.update)
    {
        let moved = Moved {
            x: &mut *xo,
            v: &mut *vo,
        };
        // SAFETY: AVX2 and FMA were detected; the slots are the chunk's (n + 1 each, the
        // dashpots' with DAMP), the outputs its nodes' and the inputs the network's.
        start = unsafe {
            super::node_lanes::four_nodes::<L, DAMP, DIAG>(
                &nodes,
                first,
                &mut spring_acc,
                &mut damp_acc,
                moved,
                &mut sums,
                e,
                Kick { kick, drift },
            )
        };
    }
    for local in start..n {
        let fd = if DAMP {
            take(&mut damp_acc[local])
        } else {
            [0.0; 3]
        };
        translate::<L, DAMP, DIAG>(
            &nodes,
            first + local,
            take(&mut spring_acc[local]),
            fd,
            &mut xo[local],
            &mut vo[local],
            &mut sums,
            e,
        );
    }
    out.spring_acc = spring_acc;
    out.damp_acc = damp_acc;
    out.slots_clean = true;
    out.work = sums.work;
    out.dissipated = sums.dissipated;
    out.kinetic = sums.kinetic;
    out.elastic = sums.elastic;
    out.radius_sum = sums.radius_sum;
    out.non_finite = !sums.finite;
}

/// Spring (and dashpot) forces of the intact bonds of chunk c, into `acc`.
#[inline(always)]
fn chunk_bonds<L, const DAMP: bool, const DIAG: bool>(
    inp: &KernelInputs<L>,
    c: usize,
    acc: &mut BondSums,
    half: f64,
) {
    let range = inp.bonds.chunk_entries(c);
    let mut e = range.start;
    #[cfg(target_arch = "x86_64")]
    if inp.vector && crate::bond::simd::lanes_available() {
        // SAFETY: AVX2 and FMA were detected.
        e = unsafe {
            super::vector::four_at_a_time::<L, DAMP, DIAG>(inp, range.clone(), acc, half)
        };
    }
    for e in e..range.end {
        bond_entry::<L, DAMP, DIAG>(inp, e, acc, half);
    }
}

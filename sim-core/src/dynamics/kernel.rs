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
//! Each chunk takes two passes: one over its bond entries (see [`BondTable`]: a bond inside the
//! chunk is evaluated once and its force added to both nodes' slots of a chunk-local
//! accumulator), then one over its nodes (pressure, update, diagnostics). Both in a fixed order.
//! Where the CPU has AVX2, undamped bond entries are evaluated four per instruction, with the
//! operations and order of the scalar loop (bit-identical results).

use super::bonds::{BondTable, Entry};
use super::node::{translate, NodeView, Sums};
use crate::geometry::voronoi::V3;
use crate::integrator::Evaluation;
use crate::load::Load;
use rayon::prelude::*;

/// Nodes per work chunk. Fixed, so partial sums never depend on the thread count.
pub const CHUNK: usize = 2048;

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
    pub(super) spring_acc: Vec<V3>,
    pub(super) damp_acc: Vec<V3>,
    /// Torques and dashpot torques of the beams, the same way (scratch).
    pub(super) torque_acc: Vec<V3>,
    pub(super) torque_damp_acc: Vec<V3>,
}

impl ChunkOutput {
    pub(super) fn reset(&mut self) {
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

/// Read-only inputs of the kernel.
pub struct KernelInputs<'a, L> {
    pub bonds: &'a BondTable,
    /// Whether the AVX2 path may run (where the CPU has it); results are the same either way.
    pub vector: bool,
    /// Whether the dashpots act.
    pub damping: bool,
    pub load: &'a L,
    pub mass: &'a [f64],
    pub inv_mass: &'a [f64],
    pub x: &'a [V3],
    pub v: &'a [V3],
}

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
    spring_acc.clear();
    spring_acc.resize(n + 1, [0.0; 3]);
    if DAMP {
        damp_acc.clear();
        damp_acc.resize(n + 1, [0.0; 3]);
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
    for local in 0..n {
        let fd = if DAMP { damp_acc[local] } else { [0.0; 3] };
        translate::<L, DAMP, DIAG>(
            &nodes,
            first + local,
            spring_acc[local],
            fd,
            &mut xo[local],
            &mut vo[local],
            &mut sums,
            e,
        );
    }
    out.spring_acc = spring_acc;
    out.damp_acc = damp_acc;
    out.work = sums.work;
    out.dissipated = sums.dissipated;
    out.kinetic = sums.kinetic;
    out.elastic = sums.elastic;
    out.radius_sum = sums.radius_sum;
    out.non_finite = !sums.finite;
}

/// What the bond loop of the chunk whose first node is `first` writes: the spring and dashpot
/// force accumulators (slot `i - first` for a node i of the chunk, the spare last slot for the
/// share of a node in another chunk, whose own chunk evaluates the bond for it), the elastic
/// energy and the bonds found broken (with their energy).
struct BondSums<'a> {
    first: usize,
    spring: &'a mut [V3],
    damp: &'a mut [V3],
    elastic: f64,
    broken: &'a mut Vec<(u32, f64)>,
    softened: &'a mut Vec<(u32, f64, f64)>,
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
    if !DAMP && inp.vector && std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 was detected.
        e = unsafe { four_at_a_time::<L, DIAG>(inp, range.clone(), acc, half) };
    }
    for e in e..range.end {
        bond_entry::<L, DAMP, DIAG>(inp, e, acc, half);
    }
}

/// Entry e of the bond table: its force into the accumulators, its energy, or its breaking.
/// `half`: see [`Evaluation::half`] (where a breaking bond's energy is booked).
#[inline(always)]
fn bond_entry<L, const DAMP: bool, const DIAG: bool>(
    inp: &KernelInputs<L>,
    e: usize,
    acc: &mut BondSums,
    half: f64,
) {
    let b = inp.bonds;
    let (x, v) = (inp.x, inp.v);
    let first = acc.first;
    let spare = acc.spring.len() - 1;
    let en = &b.entries[e];
    let (i, j) = (en.me as usize, en.other as usize);
    let (xi, xj) = (x[i], x[j]);
    let d = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if r2 > en.break_len2 {
        if b.softening > 0.0 {
            softening::<L, DAMP, DIAG>(inp, e, d, r2, acc, half);
        } else if i < j {
            // Reported once: by the lower node's chunk.
            report_broken(b.bond[e], en, d, v[i], v[j], half, acc.broken);
        }
        return;
    }
    let (si, sj, inside) = slots(i, j, first, spare);
    let (g, inv_r) = spring_force(en.k, en.k_l0, d, r2);
    add(&mut acc.spring[si], g);
    sub(&mut acc.spring[sj], g);
    if DAMP {
        let gd = dashpot_force(b.damp[e], d, v[i], v[j], inv_r);
        add(&mut acc.damp[si], gd);
        sub(&mut acc.damp[sj], gd);
    }
    if DIAG {
        let dl = en.k * r2 * inv_r - en.k_l0;
        acc.elastic += energy_share(inside, dl, en.k);
    }
}

/// Entry e past its threshold, or damaged, under the softening law: the damage grows to
/// D = (g - 1) / s with g = eps / eps_th (it never heals), the forces are (1 - D) times the
/// elastic ones, and the bond breaks at D = 1. The growth releases (D_new - D_old) U, a break
/// the remaining (1 - D_old) U, both with U at x_{n-1/2} (where the work sums stand).
#[cold]
#[inline(never)]
fn softening<L, const DAMP: bool, const DIAG: bool>(
    inp: &KernelInputs<L>,
    e: usize,
    d: V3,
    r2: f64,
    acc: &mut BondSums,
    half: f64,
) {
    let b = inp.bonds;
    let (en, lim) = (&b.entries[e], &b.limit[e]);
    let (i, j) = (en.me as usize, en.other as usize);
    let (vi, vj) = (inp.v[i], inp.v[j]);
    let g = (r2.sqrt() / lim.rest_length - 1.0).max(0.0) * lim.inv_strain_threshold;
    let damage = lim.damage.max(((g - 1.0) / b.softening).min(1.0));
    if damage >= 1.0 {
        if i < j {
            let before = acc.broken.len();
            report_broken(b.bond[e], en, d, vi, vj, half, acc.broken);
            acc.broken[before].1 *= 1.0 - lim.damage;
        }
        return;
    }
    let keep = 1.0 - damage;
    let spare = acc.spring.len() - 1;
    let (si, sj, inside) = slots(i, j, acc.first, spare);
    let (f, inv_r) = spring_force(en.k, en.k_l0, d, r2);
    let f = f.map(|c| c * keep);
    add(&mut acc.spring[si], f);
    sub(&mut acc.spring[sj], f);
    if DAMP {
        let fd = dashpot_force(b.damp[e], d, vi, vj, inv_r).map(|c| c * keep);
        add(&mut acc.damp[si], fd);
        sub(&mut acc.damp[sj], fd);
    }
    let dl = en.k * r2 * inv_r - en.k_l0;
    if DIAG {
        acc.elastic += keep * energy_share(inside, dl, en.k);
    }
    if damage > lim.damage && i < j {
        // Its energy at x_{n-1/2}, as for a break (where the work sums stand).
        let before = acc.broken.len();
        report_broken(b.bond[e], en, d, vi, vj, half, acc.broken);
        let (_, u) = acc.broken.pop().expect("just reported");
        debug_assert_eq!(acc.broken.len(), before);
        acc.softened
            .push((b.bond[e], damage, (damage - lim.damage) * u));
    }
}

/// Accumulator slots of an entry's two nodes i (in the chunk starting at `first`) and j (the
/// spare slot if j is in another chunk), and whether j is in the chunk.
#[inline(always)]
pub(super) fn slots(i: usize, j: usize, first: usize, spare: usize) -> (usize, usize, bool) {
    let inside = j.wrapping_sub(first) < spare;
    (i - first, if inside { j - first } else { spare }, inside)
}

/// Spring force on the node at the start of `d` = x_j - x_i (r2 = |d|^2), and 1 / |d|. The one
/// formula of the scalar paths (the AVX2 path does the same operations lane by lane).
#[inline(always)]
pub fn spring_force(k: f64, k_l0: f64, d: V3, r2: f64) -> (V3, f64) {
    let inv_r = 1.0 / r2.sqrt();
    let fs = k - k_l0 * inv_r;
    ([fs * d[0], fs * d[1], fs * d[2]], inv_r)
}

/// Dashpot force (coefficient c) on node i of a bond along `d` = x_j - x_i.
#[inline(always)]
pub fn dashpot_force(c: f64, d: V3, vi: V3, vj: V3, inv_r: f64) -> V3 {
    let dv = [vj[0] - vi[0], vj[1] - vi[1], vj[2] - vi[2]];
    let s = c * (dv[0] * d[0] + dv[1] * d[1] + dv[2] * d[2]) * inv_r * inv_r;
    [s * d[0], s * d[1], s * d[2]]
}

/// Elastic energy booked for one evaluation of a bond: all of it for a bond inside a chunk,
/// half of it for a bond between chunks (evaluated twice).
#[inline(always)]
fn energy_share(inside: bool, dl: f64, k: f64) -> f64 {
    energy_fraction(inside) * dl * dl / k
}

/// The fraction of dl^2 / k booked for one evaluation of a bond (see [`energy_share`]).
#[inline(always)]
pub(super) fn energy_fraction(inside: bool) -> f64 {
    if inside {
        0.5
    } else {
        0.25
    }
}

/// The spring entries of `range` four at a time with AVX2 (no dashpots): the same operations
/// in the same order as [`bond_entry`], lane by lane, so the results are bit-identical; a group
/// with a breaking bond goes to [`bond_entry`] whole. Returns where the scalar loop takes over.
///
/// # Safety
/// AVX2 must be available.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn four_at_a_time<L, const DIAG: bool>(
    inp: &KernelInputs<L>,
    range: std::ops::Range<usize>,
    acc: &mut BondSums,
    half: f64,
) -> usize {
    use std::arch::x86_64::*;
    let b = inp.bonds;
    let first = acc.first;
    let spare = acc.spring.len() - 1;
    let x = inp.x;
    assert!(x.len() == b.n_nodes && range.end <= b.entries.len());
    let xp = x.as_ptr() as *const f64;
    // x, y, z of a node and not the next one's x (so the last node is never read past).
    let xyz = _mm256_set_epi64x(0, -1, -1, -1);
    // Four nodes' positions as x, y, z vectors.
    let gather = |n: [usize; 4]| {
        // SAFETY: the table's node indices are below n_nodes = x.len() (checked when built).
        let q = n.map(|i| unsafe { _mm256_maskload_pd(xp.add(3 * i), xyz) });
        let lo01 = _mm256_unpacklo_pd(q[0], q[1]); // x0 x1 z0 z1
        let hi01 = _mm256_unpackhi_pd(q[0], q[1]); // y0 y1 -  -
        let lo23 = _mm256_unpacklo_pd(q[2], q[3]);
        let hi23 = _mm256_unpackhi_pd(q[2], q[3]);
        [
            _mm256_permute2f128_pd::<0x20>(lo01, lo23),
            _mm256_permute2f128_pd::<0x20>(hi01, hi23),
            _mm256_permute2f128_pd::<0x31>(lo01, lo23),
        ]
    };
    let one = _mm256_set1_pd(1.0);
    // Elastic energy per lane (one chain of adds per lane instead of one for all entries, and
    // one vector division per group: a diagnostic step cost 1.39 steps with a scalar chain),
    // summed in lane order at the end.
    let mut energy = _mm256_setzero_pd();
    let mut e = range.start;
    while e + 4 <= range.end {
        let en = &b.entries[e..e + 4];
        let me = [0, 1, 2, 3].map(|l| en[l].me as usize);
        let other = [0, 1, 2, 3].map(|l| en[l].other as usize);
        let (xi, xj) = (gather(me), gather(other));
        let d = [0, 1, 2].map(|k| _mm256_sub_pd(xj[k], xi[k]));
        let r2 = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(d[0], d[0]), _mm256_mul_pd(d[1], d[1])),
            _mm256_mul_pd(d[2], d[2]),
        );
        let lane = |f: fn(&Entry) -> f64| _mm256_set_pd(f(&en[3]), f(&en[2]), f(&en[1]), f(&en[0]));
        let break_len2 = lane(|en| en.break_len2);
        if _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(r2, break_len2)) != 0 {
            for e in e..e + 4 {
                bond_entry::<L, false, DIAG>(inp, e, acc, half);
            }
            e += 4;
            continue;
        }
        let (k, k_l0) = (lane(|en| en.k), lane(|en| en.k_l0));
        let inv_r = _mm256_div_pd(one, _mm256_sqrt_pd(r2));
        let fs = _mm256_sub_pd(k, _mm256_mul_pd(k_l0, inv_r));
        let mut g = [[0.0f64; 4]; 3];
        for (k, gk) in g.iter_mut().enumerate() {
            _mm256_storeu_pd(gk.as_mut_ptr(), _mm256_mul_pd(fs, d[k]));
        }
        let mut dl = [0.0f64; 4];
        if DIAG {
            let v = _mm256_sub_pd(_mm256_mul_pd(_mm256_mul_pd(k, r2), inv_r), k_l0);
            _mm256_storeu_pd(dl.as_mut_ptr(), v);
        }
        let mut share = [0.0f64; 4];
        for l in 0..4 {
            let (si, sj, inside) = slots(me[l], other[l], first, spare);
            let gl = [g[0][l], g[1][l], g[2][l]];
            add(&mut acc.spring[si], gl);
            sub(&mut acc.spring[sj], gl);
            share[l] = energy_fraction(inside);
        }
        if DIAG {
            // energy_share lane by lane: share * dl * dl / k.
            let dl = _mm256_loadu_pd(dl.as_ptr());
            let share = _mm256_loadu_pd(share.as_ptr());
            let e4 = _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(share, dl), dl), k);
            energy = _mm256_add_pd(energy, e4);
        }
        e += 4;
    }
    if DIAG {
        let mut lanes = [0.0f64; 4];
        _mm256_storeu_pd(lanes.as_mut_ptr(), energy);
        acc.elastic += ((lanes[0] + lanes[1]) + lanes[2]) + lanes[3];
    }
    e
}

#[inline(always)]
pub(super) fn add(a: &mut V3, g: V3) {
    a[0] += g[0];
    a[1] += g[1];
    a[2] += g[2];
}

#[inline(always)]
pub(super) fn sub(a: &mut V3, g: V3) {
    a[0] -= g[0];
    a[1] -= g[1];
    a[2] -= g[2];
}

/// Books a bond that broke at x_n with its energy at x_n - v h (velocity Verlet, h = dt / 2:
/// x_{n-1/2}, up to where its centred work sum has accounted for the force; Gear: h = 0).
#[cold]
#[inline(never)]
fn report_broken(
    bond: u32,
    en: &Entry,
    d: V3,
    vi: V3,
    vj: V3,
    h: f64,
    broken: &mut Vec<(u32, f64)>,
) {
    let dm = [0, 1, 2].map(|c| d[c] - (vj[c] - vi[c]) * h);
    let r = (dm[0] * dm[0] + dm[1] * dm[1] + dm[2] * dm[2]).sqrt();
    let dl = en.k * r - en.k_l0;
    broken.push((bond, 0.5 * dl * dl / en.k));
}

#[cfg(test)]
#[path = "kernel_tests.rs"]
mod tests;

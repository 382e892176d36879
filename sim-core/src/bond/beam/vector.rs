//! The beam kernel's AVX2 path: four bonds at a time on the formulas of [`super::formulas`],
//! with the same operations in the same order as the one-at-a-time path of [`super::entry`]
//! (so bit-identical results).
#![cfg(target_arch = "x86_64")]

use super::entry::{beam_entry, lo_hi, Acc, Inputs};
use super::formulas::{axial_energy2, breaks, geometry, loads, rule_parts, Geometry, Params};
use super::row::BeamEntry;
use crate::bond::accumulate::{add_row, energy_fraction, slots, sub_row, Slot};
use crate::bond::dashpot::dashpot;
use crate::bond::simd::{pointers3, F4, M, V};
use crate::bond::table::Entry;
use glam::{DMat3, DVec3};

// The AVX2 path loads these records as rows of f64s.
const _: () = assert!(std::mem::size_of::<Entry>() == 32);
const _: () = assert!(std::mem::size_of::<BeamEntry>() == 128);
const _: () = assert!(std::mem::size_of::<DMat3>() == 72);

/// The entries of `range` four at a time with AVX2: the formulas of [`super::formulas`] on four lanes
/// (the same operations in the same order as one at a time, so bit-identical results); a group
/// with a damaged or breaking bond goes to [`beam_entry`] whole, and so do the last entries
/// that fill no group. Returns the end of the range.
///
/// # Safety
/// AVX2 and FMA must be available.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn four_at_a_time<L, const DAMP: bool, const DIAG: bool>(
    inp: &Inputs<L>,
    range: std::ops::Range<usize>,
    acc: &mut Acc,
    half: f64,
) -> usize {
    let b = inp.bonds;
    let (x, m) = (inp.nodes.x, inp.m);
    assert!(range.end <= b.entries.len() && range.end <= b.rows.len());
    assert!(b.n_nodes == x.len() && x.len() == m.len());
    let mut k = range.start;
    // No closures in here: they would not be compiled for AVX2, nor inlined.
    while k + 4 <= range.end {
        let (en, bm) = (&b.entries[k..k + 4], &b.rows[k..k + 4]);
        let ends = [lo_hi(&en[0]), lo_hi(&en[1]), lo_hi(&en[2]), lo_hi(&en[3])];
        let (lo, hi) = (
            [ends[0].0, ends[1].0, ends[2].0, ends[3].0],
            [ends[0].1, ends[1].1, ends[2].1, ends[3].1],
        );
        // SAFETY: AVX2 is available (this function's contract); k + 4 <= range.end, inside
        // both tables (asserted above).
        let (g, p) = unsafe { load_four(inp, k, lo, hi) };
        let (strain2, bend2) = rule_parts(&g, &p);
        let (strain2, bend2) = (strain2.lanes(), bend2.lanes());
        let lane_special = |l: usize| {
            bm[l].damage > 0.0 || breaks(strain2[l], bend2[l], bm[l].inv_bending_threshold)
        };
        let special = lane_special(0) || lane_special(1) || lane_special(2) || lane_special(3);
        if special {
            for k in k..k + 4 {
                beam_entry::<L, DAMP, DIAG>(inp, k, acc, half);
            }
            k += 4;
            continue;
        }
        let l4 = loads(&g, &p);
        let axial2 = axial_energy2(&g, &p).lanes();
        let energy = l4.energy.lanes();
        let (force, ta, tb) = (l4.force_a.rows(), l4.torque_a.rows(), l4.torque_b.rows());
        for l in 0..4 {
            let (s_me, s_other, inside, lower) = entry_slots(&b.entries[k + l], acc);
            let (force, ta, tb) = (force[l], ta[l], tb[l]);
            let (t_me, t_other) = if lower { (ta, tb) } else { (tb, ta) };
            add_pair(acc.force, s_me, s_other, force, lower);
            add_row(&mut acc.torque[s_me], t_me);
            add_row(&mut acc.torque[s_other], t_other);
            if DIAG {
                let share = energy_fraction(inside);
                acc.elastic += share * axial2[l] + 2.0 * share * energy[l];
            }
        }
        // The dashpots of intact bonds (keep = 1), on four lanes like the loads.
        if DAMP {
            // SAFETY: AVX2 is available (this function's contract); lo and hi are node
            // indices below n_nodes (checked when the table was built).
            let (fd, td) = unsafe { dashpots_four(inp, k, lo, hi, &g) };
            let (fd, td) = (fd.rows(), td.rows());
            for l in 0..4 {
                let (s_me, s_other, _, lower) = entry_slots(&b.entries[k + l], acc);
                add_pair(acc.damp, s_me, s_other, fd[l], lower);
                add_pair(acc.torque_damp, s_me, s_other, td[l], lower);
            }
        }
        k += 4;
    }
    // The last few entries here too, so that their fused multiply-adds run in hardware.
    for k in k..range.end {
        beam_entry::<L, DAMP, DIAG>(inp, k, acc, half);
    }
    range.end
}

/// The geometry and parameters of the four bonds at entries k .. k + 4, loaded and gathered
/// into lanes (always inlined into its AVX2 caller, so compiled for AVX2 and its lanes kept in
/// registers: as a function of its own it returned some 1.2 kB of lanes through memory).
///
/// # Safety
/// AVX2 must be available; k + 4 must not exceed the entry and beam tables' lengths.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn load_four<L>(
    inp: &Inputs<L>,
    k: usize,
    lo: [usize; 4],
    hi: [usize; 4],
) -> (Geometry<F4>, Params<F4>) {
    use crate::bond::simd::avx::{gather3, quad};
    let b = inp.bonds;
    let (x, m) = (inp.nodes.x, inp.m);
    let (en, bm) = (&b.entries[k..k + 4], &b.rows[k..k + 4]);
    let rows = [&en[0], &en[1], &en[2], &en[3]].map(|e| e as *const Entry as *const f64);
    let beam_rows = [&bm[0], &bm[1], &bm[2], &bm[3]].map(|e| e as *const BeamEntry as *const f64);
    let x_lo = pointers3(x, lo);
    let x_hi = pointers3(x, hi);
    let m_lo =
        [&m[lo[0]], &m[lo[1]], &m[lo[2]], &m[lo[3]]].map(|r| r as *const DMat3 as *const f64);
    let m_hi =
        [&m[hi[0]], &m[hi[1]], &m[hi[2]], &m[hi[3]]].map(|r| r as *const DMat3 as *const f64);
    // SAFETY: AVX2 is available (this function's contract); an Entry is 4 and a BeamEntry
    // 16 f64s, repr(C) (checked at compile time above), so the loads stay inside them; the
    // node indices are below n_nodes (checked when the table was built); a DMat3 is 9 f64s
    // and each column read is 3 of them.
    let (g, p) = unsafe {
        let [_, k4, k_l0, _] = quad(&rows, 0);
        let [a0, a1, a2, a3] = [
            quad(&beam_rows, 0),
            quad(&beam_rows, 1),
            quad(&beam_rows, 2),
            quad(&beam_rows, 3),
        ];
        let p = Params {
            axis: V::new(a0[0], a0[1], a0[2]),
            normal: V::new(a0[3], a1[0], a1[1]),
            cn1: a1[2],
            cn2: a1[3],
            ct1: a2[0],
            ct2: a2[1],
            torsion: a2[2],
            k: k4,
            k_l0,
            rest_length: a2[3],
            inv_strain_threshold: a3[0],
            inv_bending_threshold: a3[1],
        };
        let col =
            |r: &[*const f64; 4], c: usize| [r[0].add(c), r[1].add(c), r[2].add(c), r[3].add(c)];
        let ra = M {
            cols: [
                gather3(&m_lo),
                gather3(&col(&m_lo, 3)),
                gather3(&col(&m_lo, 6)),
            ],
        };
        let rb = M {
            cols: [
                gather3(&m_hi),
                gather3(&col(&m_hi, 3)),
                gather3(&col(&m_hi, 6)),
            ],
        };
        (geometry(&p, gather3(&x_lo), gather3(&x_hi), &ra, &rb), p)
    };
    (g, p)
}

/// The axial dashpot force and the rotational dashpot torque on the lower node of the four
/// intact bonds at entries k .. k + 4, with [`scatter`](super::entry::scatter)'s operations
/// (keep = 1) on four lanes.
///
/// # Safety
/// AVX2 must be available; k + 4 must not exceed the tables' lengths and `lo`, `hi` must be
/// node indices below n_nodes.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn dashpots_four<L>(
    inp: &Inputs<L>,
    k: usize,
    lo: [usize; 4],
    hi: [usize; 4],
    g: &Geometry<F4>,
) -> (V<F4>, V<F4>) {
    use crate::bond::simd::avx::gather3;
    let b = inp.bonds;
    let (v, w) = (inp.nodes.v, inp.w);
    assert!(v.len() == b.n_nodes && w.len() == b.n_nodes);
    let c = F4::new([b.damp[k], b.damp[k + 1], b.damp[k + 2], b.damp[k + 3]]);
    let r = &b.rows[k..k + 4];
    let rd = F4::new([
        r[0].rotational_damping,
        r[1].rotational_damping,
        r[2].rotational_damping,
        r[3].rotational_damping,
    ]);
    let (v_lo, v_hi) = (pointers3(v, lo), pointers3(v, hi));
    let (w_lo, w_hi) = (
        [&w[lo[0]], &w[lo[1]], &w[lo[2]], &w[lo[3]]].map(|s| s as *const DVec3 as *const f64),
        [&w[hi[0]], &w[hi[1]], &w[hi[2]], &w[hi[3]]].map(|s| s as *const DVec3 as *const f64),
    );
    // SAFETY: AVX2 is available (this function's contract); every pointer is a node's three
    // f64s (a DVec3 is three f64s, checked at compile time below).
    let (v_lo, v_hi, w_lo, w_hi) = unsafe {
        (
            gather3(&v_lo),
            gather3(&v_hi),
            gather3(&w_lo),
            gather3(&w_hi),
        )
    };
    let fd = dashpot(c, g.d, v_lo, v_hi, g.inv_len);
    let td = (w_hi - w_lo).scale(rd);
    (fd, td)
}

const _: () = assert!(std::mem::size_of::<DVec3>() == 24);

/// The accumulator slots of an entry's own node and of the other one, whether the other is in
/// the chunk, and whether the entry's own node is the bond's lower one (whose point of view the
/// loads take).
#[inline(always)]
fn entry_slots(en: &Entry, acc: &Acc) -> (usize, usize, bool, bool) {
    let (me, other) = (en.me as usize, en.other as usize);
    let (s_me, s_other, inside) = slots(me, other, acc.first, acc.force.len() - 1);
    (s_me, s_other, inside, me < other)
}

/// A bond's vector `r` on its lower node and -r on its higher one, as the one-at-a-time
/// path adds them (x - r is x + (-r) exactly, so either order of signs is bit-identical).
#[inline(always)]
fn add_pair(acc: &mut [Slot], s_me: usize, s_other: usize, r: F4, lower: bool) {
    if lower {
        add_row(&mut acc[s_me], r);
        sub_row(&mut acc[s_other], r);
    } else {
        sub_row(&mut acc[s_me], r);
        add_row(&mut acc[s_other], r);
    }
}

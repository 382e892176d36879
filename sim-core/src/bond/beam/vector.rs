//! The beam kernel's AVX2 path: four bonds at a time on the formulas of [`super::formulas`],
//! with the same operations in the same order as the one-at-a-time path of [`super::entry`]
//! (so bit-identical results).
#![cfg(target_arch = "x86_64")]

use super::entry::{beam_entry, Acc, Inputs};
use super::formulas::{axial_energy2, geometry, loads, rule_parts, Geometry, Params};
use super::row::BeamEntry;
use crate::bond::accumulate::{add_row, energy_fraction, sub_row, Slot};
use crate::bond::dashpot::dashpot;
use crate::bond::group::{lanes4, records, slot, CheckedEntries, Group};
use crate::bond::simd::{Real, F4, M, V};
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
    let n = b.n_nodes;
    assert!(range.end <= b.entries.len() && range.end <= b.rows.len());
    assert!(inp.nodes.x.len() == n && inp.m.len() == n);
    assert!(inp.nodes.v.len() == n && inp.w.len() == n);
    assert!(!DAMP || b.damp.len() == b.entries.len());
    let spare = acc.force.len() - 1;
    assert!(acc.damp.len() == spare + 1 && acc.torque.len() == spare + 1);
    assert!(acc.torque_damp.len() == spare + 1);
    let checked = CheckedEntries::new(&b.entries, range.clone(), acc.first, spare, n);
    let mut j = 0;
    // No closures in here: they would not be compiled for AVX2, nor inlined.
    while j + 4 <= checked.len() {
        let k = range.start + j;
        let grp = checked.group(j);
        // SAFETY: AVX2 is available (this function's contract); k + 4 <= range.end, inside
        // both tables (asserted above); the group's nodes are checked below n_nodes, the
        // length of every node array (asserted above).
        let (g, p, limits) = unsafe { load_four(inp, k, &grp) };
        let (strain2, bend2) = rule_parts(&g, &p);
        if any_special(strain2, bend2, &p, limits) {
            for k in k..k + 4 {
                beam_entry::<L, DAMP, DIAG>(inp, k, acc, half);
            }
            j += 4;
            continue;
        }
        let l4 = loads(&g, &p);
        let (force, ta, tb) = (l4.force_a.rows(), l4.torque_a.rows(), l4.torque_b.rows());
        for l in 0..4 {
            let (s_me, s_other) = (grp.s_me[l], grp.s_other[l]);
            let (t_me, t_other) = if grp.lower(l) {
                (ta[l], tb[l])
            } else {
                (tb[l], ta[l])
            };
            // SAFETY: the group's slots, checked for this chunk's accumulators (asserted
            // above to have spare + 1 slots each).
            unsafe {
                add_pair(acc.force, s_me, s_other, force[l], grp.lower(l));
                add_row(slot(acc.torque, s_me), t_me);
                add_row(slot(acc.torque, s_other), t_other);
            }
        }
        if DIAG {
            let axial2 = axial_energy2(&g, &p).lanes();
            let energy = l4.energy.lanes();
            for l in 0..4 {
                let share = energy_fraction(grp.inside[l]);
                acc.elastic += share * axial2[l] + 2.0 * share * energy[l];
            }
        }
        // The dashpots of intact bonds (keep = 1), on four lanes like the loads.
        if DAMP {
            // SAFETY: AVX2 is available (this function's contract); the group's nodes are
            // checked below n_nodes = v.len() = w.len(), and k + 4 <= damp.len().
            let (fd, td) = unsafe { dashpots_four(inp, k, &grp, limits, &g) };
            let (fd, td) = (fd.rows(), td.rows());
            for l in 0..4 {
                let (s_me, s_other, lower) = (grp.s_me[l], grp.s_other[l], grp.lower(l));
                // SAFETY: as for the loads above.
                unsafe {
                    add_pair(acc.damp, s_me, s_other, fd[l], lower);
                    add_pair(acc.torque_damp, s_me, s_other, td[l], lower);
                }
            }
        }
        j += 4;
    }
    // The last few entries here too, so that their fused multiply-adds run in hardware.
    for k in range.start + j..range.end {
        beam_entry::<L, DAMP, DIAG>(inp, k, acc, half);
    }
    range.end
}

/// What four beam entries' rows hold beyond [`Params`]: the rotational dashpot and the
/// damage, lane by lane.
#[derive(Clone, Copy)]
struct Limits {
    rotational_damping: F4,
    damage: F4,
}

/// Whether a lane is damaged or breaks: [`breaks`](super::formulas::breaks)'s comparisons on
/// four lanes (the same operations, so the same decisions, NaN included: an ordered
/// comparison with NaN is false on both paths).
#[inline(always)]
fn any_special(strain2: F4, bend2: F4, p: &Params<F4>, l: Limits) -> bool {
    let room = F4::splat(1.0) - strain2;
    let inv = p.inv_bending_threshold;
    l.damage.any_greater(F4::splat(0.0))
        || F4::splat(0.0).any_greater_or_equal(room)
        || (bend2 * inv * inv).any_greater_or_equal(room * room)
}

/// The geometry and parameters of the four bonds at entries k .. k + 4 (the group `grp`),
/// loaded and gathered into lanes, with their [`Limits`] (always inlined into its AVX2 caller,
/// so compiled for AVX2 and its lanes kept in registers: as a function of its own it returned
/// some 1.2 kB of lanes through memory).
///
/// # Safety
/// AVX2 must be available; k + 4 must not exceed the entry and beam tables' lengths, and the
/// group's nodes must be below the length of the position and rotation arrays.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn load_four<L>(
    inp: &Inputs<L>,
    k: usize,
    grp: &Group,
) -> (Geometry<F4>, Params<F4>, Limits) {
    use crate::bond::simd::avx::{gather3, quad};
    let b = inp.bonds;
    let (x, m) = (inp.nodes.x, inp.m);
    let rows = grp
        .entries
        .each_ref()
        .map(|e| e as *const Entry as *const f64);
    // SAFETY: k + 4 <= rows.len() (the contract); the group's nodes are below the arrays'
    // lengths (the contract).
    let (beam_rows, x_lo, x_hi, m_lo, m_hi) = unsafe {
        let bm = b.rows.as_ptr().add(k);
        (
            [0, 1, 2, 3].map(|l| bm.add(l) as *const f64),
            records(x, grp.lo),
            records(x, grp.hi),
            records(m, grp.lo),
            records(m, grp.hi),
        )
    };
    // SAFETY: AVX2 is available (this function's contract); an Entry is 4 and a BeamEntry
    // 16 f64s, repr(C) (checked at compile time above), so the loads stay inside them; a
    // position is 3 f64s, a DMat3 9 and each column read is 3 of them.
    unsafe {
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
        let limits = Limits {
            rotational_damping: a3[2],
            damage: a3[3],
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
        (
            geometry(&p, gather3(&x_lo), gather3(&x_hi), &ra, &rb),
            p,
            limits,
        )
    }
}

/// The axial dashpot force and the rotational dashpot torque on the lower node of the four
/// intact bonds at entries k .. k + 4 (the group `grp`), with
/// [`scatter`](super::entry::scatter)'s operations (keep = 1) on four lanes.
///
/// # Safety
/// AVX2 must be available; k + 4 must not exceed the dashpot table's length and the group's
/// nodes must be below the velocity and spin arrays' lengths.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn dashpots_four<L>(
    inp: &Inputs<L>,
    k: usize,
    grp: &Group,
    limits: Limits,
    g: &Geometry<F4>,
) -> (V<F4>, V<F4>) {
    use crate::bond::simd::avx::gather3;
    let (v, w) = (inp.nodes.v, inp.w);
    // SAFETY: AVX2 is available and the indices are in bounds (this function's contract);
    // a velocity and a DVec3 spin are three f64s each (checked at compile time below).
    let (c, v_lo, v_hi, w_lo, w_hi) = unsafe {
        (
            lanes4(&inp.bonds.damp, k),
            gather3(&records(v, grp.lo)),
            gather3(&records(v, grp.hi)),
            gather3(&records(w, grp.lo)),
            gather3(&records(w, grp.hi)),
        )
    };
    let fd = dashpot(c, g.d, v_lo, v_hi, g.inv_len);
    let td = (w_hi - w_lo).scale(limits.rotational_damping);
    (fd, td)
}

const _: () = assert!(std::mem::size_of::<DVec3>() == 24);

/// A bond's vector `r` on its lower node and -r on its higher one, as the one-at-a-time
/// path adds them (x - r is x + (-r) exactly, so either order of signs is bit-identical).
///
/// # Safety
/// `s_me` and `s_other` must be slots of `acc` (see [`slot`]).
#[inline(always)]
unsafe fn add_pair(acc: &mut [Slot], s_me: usize, s_other: usize, r: F4, lower: bool) {
    // SAFETY: the caller's contract.
    unsafe {
        if lower {
            add_row(slot(acc, s_me), r);
            sub_row(slot(acc, s_other), r);
        } else {
            sub_row(slot(acc, s_me), r);
            add_row(slot(acc, s_other), r);
        }
    }
}

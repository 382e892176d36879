//! The spring kernel's AVX2 path: four entries at a time on the formulas of
//! [`super::formulas`], with the same operations in the same order as the one-at-a-time path
//! of [`super::entry`] (so bit-identical results).
#![cfg(target_arch = "x86_64")]

use super::entry::{bond_entry, BondSums, KernelInputs};
use super::formulas::{energy_share, scaled_stretch, spring_force};
use crate::bond::accumulate::{add_row, energy_fraction, slots, sub_row};
use crate::bond::dashpot::dashpot;
use crate::bond::simd::avx::{gather3, quad};
use crate::bond::simd::{pointers3, Real, F4};
use crate::bond::table::Entry;

// The entries are loaded as rows of four f64s: break_len2, k, k_l0 and the two node indices.
const _: () = assert!(std::mem::size_of::<Entry>() == 32);

/// The spring entries of `range` four at a time with AVX2, with their dashpots when `DAMP`:
/// the formulas of [`super::formulas`] and [`crate::bond::dashpot`] on four lanes, so the
/// results are bit-identical to [`bond_entry`]'s; a group with a breaking bond goes to
/// [`bond_entry`] whole, and so do the last entries that fill no group. Returns the end of
/// the range.
///
/// # Safety
/// AVX2 and FMA must be available.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn four_at_a_time<L, const DAMP: bool, const DIAG: bool>(
    inp: &KernelInputs<L>,
    range: std::ops::Range<usize>,
    acc: &mut BondSums,
    half: f64,
) -> usize {
    let b = inp.bonds;
    let first = acc.first;
    let spare = acc.spring.len() - 1;
    let (x, v) = (inp.x, inp.v);
    assert!(x.len() == b.n_nodes && v.len() == b.n_nodes && range.end <= b.entries.len());
    // Elastic energy per lane (one chain of adds per lane instead of one for all entries, and
    // one vector division per group: a diagnostic step cost 1.39 steps with a scalar chain),
    // summed in lane order at the end.
    let mut energy = F4::splat(0.0);
    let mut e = range.start;
    // No closures in here: they would not be compiled for AVX2, nor inlined.
    while e + 4 <= range.end {
        let en = &b.entries[e..e + 4];
        let me = [
            en[0].me as usize,
            en[1].me as usize,
            en[2].me as usize,
            en[3].me as usize,
        ];
        let other = [
            en[0].other as usize,
            en[1].other as usize,
            en[2].other as usize,
            en[3].other as usize,
        ];
        let rows = [&en[0], &en[1], &en[2], &en[3]].map(|r| r as *const Entry as *const f64);
        let x_me = pointers3(x, me);
        let x_other = pointers3(x, other);
        // SAFETY: AVX2 is available (this function's contract); an Entry is 4 f64s, repr(C)
        // (checked at compile time above), and the table's node indices are below
        // n_nodes = x.len() (checked when the table was built), each position 3 f64s.
        let ([break_len2, k, k_l0, _], xi, xj) =
            unsafe { (quad(&rows, 0), gather3(&x_me), gather3(&x_other)) };
        let d = xj - xi;
        let r2 = d.length_squared();
        if r2.any_greater(break_len2) {
            for e in e..e + 4 {
                bond_entry::<L, DAMP, DIAG>(inp, e, acc, half);
            }
            e += 4;
            continue;
        }
        let (g, inv_r) = spring_force(k, k_l0, d, r2);
        // Each lane's vector as a row the slots add in one vector instruction (see
        // crate::bond::accumulate).
        let g = g.rows();
        let mut gd = [F4::splat(0.0); 4];
        if DAMP {
            let c = F4::new([b.damp[e], b.damp[e + 1], b.damp[e + 2], b.damp[e + 3]]);
            let v_me = pointers3(v, me);
            let v_other = pointers3(v, other);
            // SAFETY: AVX2 is available; the node indices are below n_nodes = v.len().
            let (vi, vj) = unsafe { (gather3(&v_me), gather3(&v_other)) };
            gd = dashpot(c, d, vi, vj, inv_r).rows();
        }
        let mut share = [0.0f64; 4];
        for l in 0..4 {
            let (si, sj, inside) = slots(me[l], other[l], first, spare);
            add_row(&mut acc.spring[si], g[l]);
            sub_row(&mut acc.spring[sj], g[l]);
            if DAMP {
                add_row(&mut acc.damp[si], gd[l]);
                sub_row(&mut acc.damp[sj], gd[l]);
            }
            share[l] = energy_fraction(inside);
        }
        if DIAG {
            let dl = scaled_stretch(k, k_l0, r2, inv_r);
            let booked = energy_share(F4::new(share), dl, k);
            if DAMP {
                // Entry by entry into the chunk's sum, as the one-at-a-time loop adds them:
                // damped runs book the same energies as before they had this path.
                let lanes = booked.lanes();
                for value in lanes {
                    acc.elastic += value;
                }
            } else {
                energy = energy + booked;
            }
        }
        e += 4;
    }
    if DIAG {
        let lanes = energy.lanes();
        acc.elastic += ((lanes[0] + lanes[1]) + lanes[2]) + lanes[3];
    }
    // The last few entries here too, so that their fused multiply-adds run in hardware.
    for e in e..range.end {
        bond_entry::<L, DAMP, DIAG>(inp, e, acc, half);
    }
    range.end
}

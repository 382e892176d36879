//! The spring kernel's AVX2 path: four entries at a time on the formulas of
//! [`super::formulas`], with the same operations in the same order as the one-at-a-time path
//! of [`super::entry`] (so bit-identical results).
#![cfg(target_arch = "x86_64")]

use super::entry::{bond_entry, BondSums, KernelInputs};
use super::formulas::{energy_share, scaled_stretch, spring_force};
use crate::bond::accumulate::{add_row, energy_fraction, sub_row};
use crate::bond::dashpot::dashpot;
use crate::bond::group::{lanes4, records, slot, CheckedEntries};
use crate::bond::simd::avx::{gather3, quad};
use crate::bond::simd::{Real, F4};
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
    let spare = acc.spring.len() - 1;
    let (x, v) = (inp.x, inp.v);
    assert!(x.len() == b.n_nodes && v.len() == b.n_nodes && range.end <= b.entries.len());
    assert!(!DAMP || (acc.damp.len() == spare + 1 && b.damp.len() == b.entries.len()));
    let checked = CheckedEntries::new(&b.entries, range.clone(), acc.first, spare, b.n_nodes);
    // Elastic energy per lane (one chain of adds per lane instead of one for all entries, and
    // one vector division per group: a diagnostic step cost 1.39 steps with a scalar chain),
    // summed in lane order at the end.
    let mut energy = F4::splat(0.0);
    let mut j = 0;
    // No closures in here: they would not be compiled for AVX2, nor inlined.
    while j + 4 <= checked.len() {
        let e = range.start + j;
        let grp = checked.group(j);
        let rows = grp
            .entries
            .each_ref()
            .map(|r| r as *const Entry as *const f64);
        // SAFETY: AVX2 is available (this function's contract); an Entry is 4 f64s, repr(C)
        // (checked at compile time above), and the group's nodes are checked below
        // n_nodes = x.len(), each position 3 f64s.
        let ([break_len2, k, k_l0, _], xi, xj) = unsafe {
            (
                quad(&rows, 0),
                gather3(&records(x, grp.me)),
                gather3(&records(x, grp.other)),
            )
        };
        let d = xj - xi;
        let r2 = d.length_squared();
        if r2.any_greater(break_len2) {
            for e in e..e + 4 {
                bond_entry::<L, DAMP, DIAG>(inp, e, acc, half);
            }
            j += 4;
            continue;
        }
        let (g, inv_r) = spring_force(k, k_l0, d, r2);
        // Each lane's vector as a row the slots add in one vector instruction (see
        // crate::bond::accumulate).
        let g = g.rows();
        let mut gd = [F4::splat(0.0); 4];
        if DAMP {
            // SAFETY: AVX2 is available; e + 4 <= damp.len() and the group's nodes are below
            // n_nodes = v.len() (asserted above).
            let (c, vi, vj) = unsafe {
                (
                    lanes4(&b.damp, e),
                    gather3(&records(v, grp.me)),
                    gather3(&records(v, grp.other)),
                )
            };
            gd = dashpot(c, d, vi, vj, inv_r).rows();
        }
        for l in 0..4 {
            let (si, sj) = (grp.s_me[l], grp.s_other[l]);
            // SAFETY: the group's slots, checked for this chunk's accumulators (asserted above
            // to have spare + 1 slots each).
            unsafe {
                add_row(slot(acc.spring, si), g[l]);
                sub_row(slot(acc.spring, sj), g[l]);
                if DAMP {
                    add_row(slot(acc.damp, si), gd[l]);
                    sub_row(slot(acc.damp, sj), gd[l]);
                }
            }
        }
        if DIAG {
            let share = grp.inside.map(energy_fraction);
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
        j += 4;
    }
    if DIAG {
        let lanes = energy.lanes();
        acc.elastic += ((lanes[0] + lanes[1]) + lanes[2]) + lanes[3];
    }
    // The last few entries here too, so that their fused multiply-adds run in hardware.
    for e in range.start + j..range.end {
        bond_entry::<L, DAMP, DIAG>(inp, e, acc, half);
    }
    range.end
}

//! One spring entry at a time: what the kernel reads and accumulates, each entry's force,
//! energy or breaking, and the softening law's cold path. [`super::kernel`] runs it over the
//! chunks, [`super::vector`] four entries at a time.

use super::formulas::{energy_share, scaled_stretch, spring_force};
use crate::bond::accumulate::{add, energy_fraction, slots, sub, Slot};
use crate::bond::dashpot::dashpot_force;
use crate::bond::simd::V;
use crate::bond::table::{BondTable, Entry};
use crate::geometry::voronoi::V3;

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

/// What the bond loop of the chunk whose first node is `first` writes: the spring and dashpot
/// force accumulators (slot `i - first` for a node i of the chunk, the spare last slot for the
/// share of a node in another chunk, whose own chunk evaluates the bond for it), the elastic
/// energy and the bonds found broken (with their energy).
pub(super) struct BondSums<'a> {
    pub(super) first: usize,
    pub(super) spring: &'a mut [Slot],
    pub(super) damp: &'a mut [Slot],
    pub(super) elastic: f64,
    pub(super) broken: &'a mut Vec<(u32, f64)>,
    pub(super) softened: &'a mut Vec<(u32, f64, f64)>,
}

/// Entry e of the bond table: its force into the accumulators, its energy, or its breaking.
/// `half`: see [`Evaluation::half`] (where a breaking bond's energy is booked).
#[inline(always)]
pub(super) fn bond_entry<L, const DAMP: bool, const DIAG: bool>(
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
    // As the four-lane path computes it (fused multiply-adds).
    let r2 = V::from_array(d).length_squared();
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
    let (g, inv_r) = scalar_spring_force(en.k, en.k_l0, d, r2);
    add(&mut acc.spring[si], g);
    sub(&mut acc.spring[sj], g);
    if DAMP {
        let gd = dashpot_force(b.damp[e], d, v[i], v[j], inv_r);
        add(&mut acc.damp[si], gd);
        sub(&mut acc.damp[sj], gd);
    }
    if DIAG {
        let dl = scaled_stretch(en.k, en.k_l0, r2, inv_r);
        acc.elastic += energy_share(energy_fraction(inside), dl, en.k);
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
    let (f, inv_r) = scalar_spring_force(en.k, en.k_l0, d, r2);
    let f = f.map(|c| c * keep);
    add(&mut acc.spring[si], f);
    sub(&mut acc.spring[sj], f);
    if DAMP {
        let fd = dashpot_force(b.damp[e], d, vi, vj, inv_r).map(|c| c * keep);
        add(&mut acc.damp[si], fd);
        sub(&mut acc.damp[sj], fd);
    }
    let dl = scaled_stretch(en.k, en.k_l0, r2, inv_r);
    if DIAG {
        acc.elastic += keep * energy_share(energy_fraction(inside), dl, en.k);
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

/// [`spring_force`] on one bond, in the kernel's array form.
#[inline(always)]
pub fn scalar_spring_force(k: f64, k_l0: f64, d: V3, r2: f64) -> (V3, f64) {
    let (g, inv_r) = spring_force(k, k_l0, V::from_array(d), r2);
    (g.to_array(), inv_r)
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

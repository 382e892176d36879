//! One bond of the beam kernel at a time: what the kernel reads and accumulates, and each
//! entry's forces, torques, breaking and energy (the formulas of [`super::formulas`] on one
//! lane). [`super::kernel`] runs it over the chunks, [`super::vector`] four bonds at a time.

use super::formulas::{
    axial_energy2, breaks, criterion, geometry, loads, rule_parts, Geometry, Loads, Params,
};
use super::row::BeamEntry;
use crate::bond::accumulate::{add, energy_fraction, slots, sub, Slot};
use crate::bond::dashpot::dashpot_force;
use crate::bond::node_pass::NodeView;
use crate::bond::simd::{M, V};
use crate::bond::table::{BondTable, Entry};
use crate::geometry::voronoi::V3;
use glam::{DMat3, DQuat, DVec3};

/// What the beam kernel reads.
pub(super) struct Inputs<'a, L> {
    pub(super) bonds: &'a BondTable<BeamEntry>,
    /// Whether the AVX2 path may run (results are the same either way).
    pub(super) vector: bool,
    pub(super) nodes: NodeView<'a, L>,
    pub(super) inv_inertia: &'a [f64],
    pub(super) inertia: &'a [f64],
    pub(super) m: &'a [DMat3],
    pub(super) q: &'a [DQuat],
    pub(super) w: &'a [DVec3],
}

/// The kernel's output buffers: a chunk's nodes' new positions, velocities, orientations,
/// rotation matrices and spins.
pub(super) struct Outputs<'a> {
    pub(super) x: &'a mut [V3],
    pub(super) v: &'a mut [V3],
    pub(super) q: &'a mut [DQuat],
    pub(super) m: &'a mut [DMat3],
    pub(super) w: &'a mut [DVec3],
}

/// A chunk's four accumulators as its node pass reads them, one slot per node (and the
/// spare one).
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
pub(super) struct NodeSlots<'a> {
    pub(super) force: &'a mut [Slot],
    pub(super) damp: &'a mut [Slot],
    pub(super) torque: &'a mut [Slot],
    pub(super) torque_damp: &'a mut [Slot],
}

/// The accumulators of a chunk's bond loop (see the spring kernel's `BondSums`).
pub(super) struct Acc<'a> {
    pub(super) first: usize,
    pub(super) force: &'a mut [Slot],
    pub(super) damp: &'a mut [Slot],
    pub(super) torque: &'a mut [Slot],
    pub(super) torque_damp: &'a mut [Slot],
    pub(super) elastic: f64,
    pub(super) broken: &'a mut Vec<(u32, f64)>,
    pub(super) softened: &'a mut Vec<(u32, f64, f64)>,
}

/// The entry's constants and its two nodes' positions and rotations, in its lower -> higher
/// frame.
#[inline(always)]
pub(super) fn scalar_geometry<L>(inp: &Inputs<L>, k: usize) -> (Params<f64>, Geometry<f64>) {
    let b = inp.bonds;
    let (en, bm) = (&b.entries[k], &b.rows[k]);
    let (lo, hi) = lo_hi(en);
    let p = Params::of(en, bm);
    let (x, m) = (inp.nodes.x, inp.m);
    let g = geometry(
        &p,
        V::from_array(x[lo]),
        V::from_array(x[hi]),
        &M::from_cols_array(&m[lo].to_cols_array()),
        &M::from_cols_array(&m[hi].to_cols_array()),
    );
    (p, g)
}

#[inline(always)]
pub(super) fn lo_hi(en: &Entry) -> (usize, usize) {
    let (me, other) = (en.me as usize, en.other as usize);
    (me.min(other), me.max(other))
}

/// Entry k of the table, one at a time: its forces and torques into the accumulators, its
/// energy, its damage growth or its breaking.
#[inline(always)]
pub(super) fn beam_entry<L, const DAMP: bool, const DIAG: bool>(
    inp: &Inputs<L>,
    k: usize,
    acc: &mut Acc,
    half: f64,
) {
    let b = inp.bonds;
    let (en, bm) = (&b.entries[k], &b.rows[k]);
    let (lo, _) = lo_hi(en);
    let (p, g) = scalar_geometry(inp, k);
    let mut keep = 1.0 - bm.damage;
    let (strain2, bend2) = rule_parts(&g, &p);
    if breaks(strain2, bend2, bm.inv_bending_threshold) {
        let damage = if b.softening > 0.0 {
            let c = criterion(strain2, bend2, bm.inv_bending_threshold);
            bm.damage.max(((c - 1.0) / b.softening).min(1.0))
        } else {
            1.0
        };
        let first = en.me as usize == lo;
        if damage >= 1.0 {
            // Reported once: by the lower node's chunk.
            if first {
                let energy = energy_half_step_back(inp, k, half);
                acc.broken.push((b.bond[k], (1.0 - bm.damage) * energy));
            }
            return;
        }
        if damage > bm.damage && first {
            let u = energy_half_step_back(inp, k, half);
            acc.softened
                .push((b.bond[k], damage, (damage - bm.damage) * u));
        }
        keep = 1.0 - damage;
    }
    let mut l = loads(&g, &p);
    if keep < 1.0 {
        l.scale(keep);
    }
    let energy = [axial_energy2(&g, &p), l.energy];
    scatter::<L, DAMP, DIAG>(inp, k, &l, g.d.to_array(), g.inv_len, keep, energy, acc);
}

/// Adds one entry's loads (`l`, from its lower node's point of view), its dashpots and its
/// energy share to the accumulators: the same operations whichever path computed `l`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn scatter<L, const DAMP: bool, const DIAG: bool>(
    inp: &Inputs<L>,
    k: usize,
    l: &Loads<f64>,
    d: [f64; 3],
    inv_len: f64,
    keep: f64,
    energy: [f64; 2],
    acc: &mut Acc,
) {
    scatter_loads::<DIAG, L>(inp, k, l, keep, energy, acc);
    if DAMP {
        let b = inp.bonds;
        let (lo, hi) = lo_hi(&b.entries[k]);
        let v = inp.nodes.v;
        let fd = dashpot_force(keep * b.damp[k], d, v[lo], v[hi], inv_len);
        let td = keep * b.rows[k].rotational_damping * (inp.w[hi] - inp.w[lo]);
        scatter_dashpots(inp, k, fd, td, acc);
    }
}

/// The elastic part of [`scatter`]: forces, torques and the energy share (`keep` = 1 - D).
#[inline(always)]
fn scatter_loads<const DIAG: bool, L>(
    inp: &Inputs<L>,
    k: usize,
    l: &Loads<f64>,
    keep: f64,
    [axial2, bending]: [f64; 2],
    acc: &mut Acc,
) {
    let b = inp.bonds;
    let en = &b.entries[k];
    let (me, other) = (en.me as usize, en.other as usize);
    let (lo, _) = lo_hi(en);
    let spare = acc.force.len() - 1;
    let (s_me, s_other, inside) = slots(me, other, acc.first, spare);
    let f_me = if me == lo { l.force_a } else { -l.force_a };
    let (t_me, t_other) = if me == lo {
        (l.torque_a, l.torque_b)
    } else {
        (l.torque_b, l.torque_a)
    };
    add(&mut acc.force[s_me], f_me.to_array());
    sub(&mut acc.force[s_other], f_me.to_array());
    add(&mut acc.torque[s_me], t_me.to_array());
    add(&mut acc.torque[s_other], t_other.to_array());
    if DIAG {
        let share = energy_fraction(inside);
        acc.elastic += keep * share * axial2 + 2.0 * share * bending;
    }
}

/// The dashpot part of [`scatter`]: the axial dashpot force `fd` and the rotational dashpot
/// torque `td` on the lower node (the higher one gets the opposite).
#[inline(always)]
fn scatter_dashpots<L>(inp: &Inputs<L>, k: usize, fd: [f64; 3], td: DVec3, acc: &mut Acc) {
    let en = &inp.bonds.entries[k];
    let (me, other) = (en.me as usize, en.other as usize);
    let (lo, _) = lo_hi(en);
    let spare = acc.force.len() - 1;
    let (s_me, s_other, _) = slots(me, other, acc.first, spare);
    let fd_me = if me == lo { fd } else { fd.map(|c| -c) };
    add(&mut acc.damp[s_me], fd_me);
    sub(&mut acc.damp[s_other], fd_me);
    let td_me = if me == lo { td } else { -td };
    add(&mut acc.torque_damp[s_me], td_me.to_array());
    sub(&mut acc.torque_damp[s_other], td_me.to_array());
}

/// The energy of entry k's bond at the state half a step back (positions x - v h, the
/// orientations turned back by omega h), where the work sums have accounted for its forces.
#[cold]
#[inline(never)]
fn energy_half_step_back<L>(inp: &Inputs<L>, k: usize, h: f64) -> f64 {
    let b = inp.bonds;
    let (en, bm) = (&b.entries[k], &b.rows[k]);
    let (lo, hi) = lo_hi(en);
    let (x, v) = (inp.nodes.x, inp.nodes.v);
    let back = |i: usize| {
        let xi = DVec3::from_array(x[i]) - h * DVec3::from_array(v[i]);
        let ri = DMat3::from_quat(DQuat::from_scaled_axis(-h * inp.w[i])) * inp.m[i];
        (
            V::from_array(xi.to_array()),
            M::from_cols_array(&ri.to_cols_array()),
        )
    };
    let ((xa, ra), (xb, rb)) = (back(lo), back(hi));
    let p = Params::of(en, bm);
    let g = geometry(&p, xa, xb, &ra, &rb);
    0.5 * axial_energy2(&g, &p) + loads(&g, &p).energy
}

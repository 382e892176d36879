//! The beam kernel's node pass four nodes at a time with AVX2: each node's translation and
//! rotation (velocity Verlet's kick-drift) as [`super::kernel`] does it one node at a time,
//! with the same operations in the same order (glam's, for the quaternion product, its
//! normalization and the rotation matrix), so bit-identical results; the chunk's sums are
//! booked node by node in node order, as one at a time. The pass cost about a third of the
//! bond loop when it ran one node at a time.
#![cfg(target_arch = "x86_64")]

use super::entry::{Inputs, NodeSlots, Outputs};
use crate::bond::accumulate::Slot;
use crate::bond::group::{lanes4, records};
use crate::bond::node_lanes::{
    all_finite, book_translation, dot, slot_lanes, store_translation, translate_four,
    translation_terms, zero_slots, Kick, Translation,
};
use crate::bond::node_pass::Sums;
use crate::bond::simd::avx::{load_interleaved3, quad, store4, store_interleaved3, transpose4};
use crate::bond::simd::{Real, F4, V};
use crate::dynamics::Evaluation;
use crate::load::traits::Load;
use glam::{DMat3, DQuat, DVec3};

// Records read and written as rows of f64s.
const _: () = assert!(std::mem::size_of::<DQuat>() == 32);
const _: () = assert!(std::mem::size_of::<DVec3>() == 24);
const _: () = assert!(std::mem::size_of::<DMat3>() == 72);
const _: () = assert!(std::mem::size_of::<Slot>() == 32);

/// The nodes `from ..` of the chunk starting at node `first`, four at a time, until fewer than
/// four are left or a group has a node that turns too far for the series of the one-at-a-time
/// path's `turn` (its sin and cos then differ): returns the first node not done, which the
/// caller moves one at a time (its slots untouched here).
///
/// # Safety
/// AVX2 and FMA must be available; the slot arrays must have (at least) as many slots as the
/// chunk has nodes, which is the length of every output array; the node arrays of `inp` must
/// hold the chunk's nodes.
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn four_nodes<L: Load, const DAMP: bool, const DIAG: bool>(
    inp: &Inputs<L>,
    first: usize,
    from: usize,
    s: &mut NodeSlots,
    o: &mut Outputs,
    sums: &mut Sums,
    rotational: &mut f64,
    e: Evaluation,
    k: Kick,
) -> usize {
    let n = o.x.len();
    assert!(o.v.len() == n && o.q.len() == n && o.m.len() == n && o.w.len() == n);
    assert!(s.force.len() >= n && s.damp.len() >= n);
    assert!(s.torque.len() >= n && s.torque_damp.len() >= n);
    let nv = &inp.nodes;
    let end = first + n;
    assert!(nv.x.len() >= end && nv.v.len() >= end && nv.inv_mass.len() >= end);
    assert!(!DIAG || (nv.mass.len() >= end && inp.inertia.len() >= end));
    assert!(inp.w.len() >= end && inp.q.len() >= end && inp.inv_inertia.len() >= end);
    let mut local = from;
    while local + 4 <= n {
        let i = first + local;
        let nodes = [i, i + 1, i + 2, i + 3];
        // SAFETY (every access below): nodes local .. local + 4 of the chunk, inside every
        // array (asserted above); the records are f64s (sizes checked at compile time above).
        let (torque, damping, w, inv_inertia) = unsafe {
            (
                slot_lanes(s.torque, local),
                slot_lanes(s.torque_damp, local),
                load_interleaved3(inp.w.as_ptr().add(i) as *const f64),
                lanes4(inp.inv_inertia, i),
            )
        };
        // alpha = (torque + damping) * inv_inertia; wn = w + alpha * kick; theta = wn * drift.
        let alpha = (torque + damping).scale(inv_inertia);
        let wn = w + alpha.scale(F4::splat(k.kick));
        let theta = wn.scale(F4::splat(k.drift));
        let s2 = F4::splat(0.25) * dot(theta, theta);
        if !s2.all_less(F4::splat(1e-4)) {
            return local;
        }
        // SAFETY: as above.
        let t = unsafe { translate_four::<L, DAMP>(nv, i, s.force, s.damp, local, k) };
        // SAFETY: nodes i .. i + 4 are inside the mass and inertia arrays (asserted above).
        let (terms, spin_terms) = unsafe {
            (
                translation_terms::<L, DAMP, DIAG>(nv, i, &t, e),
                rotation_terms::<L, DAMP, DIAG>(inp, i, damping, alpha, w, e),
            )
        };
        let q = unsafe { quad(&records(inp.q, nodes), 0) };
        let qn = normalize(mul_quat(turn(s2, theta), q));
        if DIAG {
            sums.finite &= all_finite(&[t.xn, t.vn, wn]) && qn.iter().all(|c| c.all_finite());
        }
        // The sums node by node, in the one-at-a-time pass's order.
        for (tt, st) in terms.iter().zip(&spin_terms) {
            book_translation::<L, DAMP, DIAG>(sums, tt);
            if DAMP {
                sums.dissipated -= st[0];
            }
            if DIAG {
                *rotational += st[1];
            }
        }
        // SAFETY: local + 4 <= n, the length of every output and slot array (asserted above).
        unsafe { write_group(s, o, local, &t, wn, qn) };
        local += 4;
    }
    local
}

/// Each node's rotational terms of the chunk's sums, at the half-step spin ws = w + alpha h:
/// the rotational dashpots' dissipation and the spin energy.
///
/// # Safety
/// With `DIAG`, nodes i .. i + 4 must be inside the inertia array.
#[inline(always)]
unsafe fn rotation_terms<L, const DAMP: bool, const DIAG: bool>(
    inp: &Inputs<L>,
    i: usize,
    damping: V<F4>,
    alpha: V<F4>,
    w: V<F4>,
    e: Evaluation,
) -> [[f64; 2]; 4] {
    let mut terms = [[0.0f64; 2]; 4];
    if DAMP || DIAG {
        let ws = w + alpha.scale(F4::splat(e.half));
        if DAMP {
            let d = (dot(damping, ws) * F4::splat(e.dt)).lanes();
            for l in 0..4 {
                terms[l][0] = d[l];
            }
        }
        if DIAG {
            // SAFETY: the caller's contract.
            let half_inertia = F4::splat(0.5) * unsafe { lanes4(inp.inertia, i) };
            let r = (half_inertia * dot(ws, ws)).lanes();
            for l in 0..4 {
                terms[l][1] = r[l];
            }
        }
    }
    terms
}

/// Writes a group's new positions, velocities and spins (`xvw`), orientations and rotation
/// matrices to the chunk's outputs, and zeroes its slots for the next step (see
/// [`ready`](crate::bond::accumulate::ready)).
///
/// # Safety
/// AVX2 must be available and local + 4 must not exceed the outputs' and the slots' lengths.
#[inline(always)]
unsafe fn write_group(
    s: &mut NodeSlots,
    o: &mut Outputs,
    local: usize,
    t: &Translation,
    wn: V<F4>,
    qn: [F4; 4],
) {
    // SAFETY: the caller's contract.
    unsafe {
        for slots in [
            &mut *s.force,
            &mut *s.damp,
            &mut *s.torque,
            &mut *s.torque_damp,
        ] {
            zero_slots(slots, local);
        }
        store_translation(o.x, o.v, local, t);
        store_interleaved3(o.w.as_mut_ptr().add(local) as *mut f64, wn);
        let at = |p: *mut f64, stride: usize| [0, 1, 2, 3].map(|l| p.add((local + l) * stride));
        store4(&at(o.q.as_mut_ptr() as *mut f64, 4), qn);
        store_matrices(at(o.m.as_mut_ptr() as *mut f64, 9), from_quat(qn));
    }
}

/// Lane l of the columns `m` as the 9 f64s of a DMat3 at `p[l]` (column-major): two
/// transposes of four values each and one value by itself per lane.
///
/// # Safety
/// AVX must be available and every `p[l]` must point to 9 writable f64s.
#[inline(always)]
unsafe fn store_matrices(p: [*mut f64; 4], m: [V<F4>; 3]) {
    let [a, b, c] = m;
    unsafe {
        let head = transpose4([a.x.0, a.y.0, a.z.0, b.x.0]);
        let tail = transpose4([b.y.0, b.z.0, c.x.0, c.y.0]);
        let last = c.z.lanes();
        for l in 0..4 {
            head[l].store(&mut *(p[l] as *mut [f64; 4]));
            tail[l].store(&mut *(p[l].add(4) as *mut [f64; 4]));
            *p[l].add(8) = last[l];
        }
    }
}

/// The kernel's `turn` on four lanes, all inside its series' range (s2 = |theta|^2 / 4 below
/// 1e-4): (cos(a), sin(a) theta / |theta|) with a = |theta| / 2, as (x, y, z, w).
#[inline(always)]
fn turn(s: F4, theta: V<F4>) -> [F4; 4] {
    let c = F4::splat;
    let one = c(1.0);
    let cos = one - s * (c(0.5) - s * (c(1.0 / 24.0) - s / c(720.0)));
    let sinc = one - s * (c(1.0 / 6.0) - s * (c(1.0 / 120.0) - s / c(5040.0)));
    let v = theta.scale(c(0.5) * sinc);
    [v.x, v.y, v.z, cos]
}

/// glam's `DQuat::mul_quat` (a * b), lane by lane.
#[inline(always)]
fn mul_quat(a: [F4; 4], b: [F4; 4]) -> [F4; 4] {
    let [x0, y0, z0, w0] = a;
    let [x1, y1, z1, w1] = b;
    [
        w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1,
        w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1,
        w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1,
        w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1,
    ]
}

/// glam's `DQuat::normalize`: q times 1 / |q|, lane by lane.
#[inline(always)]
fn normalize(q: [F4; 4]) -> [F4; 4] {
    let [x, y, z, w] = q;
    let recip = F4::splat(1.0) / ((x * x + y * y) + z * z + w * w).sqrt();
    [x * recip, y * recip, z * recip, w * recip]
}

/// glam's `DMat3::from_quat`, lane by lane: the three columns.
#[inline(always)]
fn from_quat(q: [F4; 4]) -> [V<F4>; 3] {
    let [x, y, z, w] = q;
    let (x2, y2, z2) = (x + x, y + y, z + z);
    let (xx, xy, xz) = (x * x2, x * y2, x * z2);
    let (yy, yz, zz) = (y * y2, y * z2, z * z2);
    let (wx, wy, wz) = (w * x2, w * y2, w * z2);
    let one = F4::splat(1.0);
    [
        V::new(one - (yy + zz), xy + wz, xz - wy),
        V::new(xy - wz, one - (xx + zz), yz + wx),
        V::new(xz + wy, yz - wx, one - (xx + yy)),
    ]
}

//! The node pass four consecutive nodes at a time (AVX2), the part every bond model shares:
//! each node's translation (velocity Verlet's kick-drift) with [`translate`]'s operations in
//! its order, so bit-identical results, and its terms of the chunk's sums, which the caller
//! books node by node in node order as the one-at-a-time pass does. The beams add their
//! rotation ([`crate::bond::beam`]); the springs use it as it is.
#![cfg(target_arch = "x86_64")]

use super::accumulate::Slot;
use super::group::lanes4;
#[cfg(doc)]
use super::node_pass::translate;
use super::node_pass::{NodeView, Sums};
use super::simd::avx::{load_interleaved3, store_interleaved3, transpose4};
use super::simd::{Real, F4, V};
use crate::dynamics::Evaluation;
use crate::load::traits::Load;

const _: () = assert!(std::mem::size_of::<Slot>() == 32);
const _: () = assert!(std::mem::size_of::<[f64; 3]>() == 24);

/// Velocity Verlet's kick and drift factors of this evaluation.
#[derive(Clone, Copy)]
pub(crate) struct Kick {
    pub(crate) kick: f64,
    pub(crate) drift: f64,
}

/// Four nodes' translation: what they read and their new velocities and positions.
#[derive(Clone, Copy)]
pub(crate) struct Translation {
    pub(crate) x: V<F4>,
    pub(crate) v: V<F4>,
    /// The load's force, the bonds' dashpot force and the acceleration.
    pub(crate) fp: V<F4>,
    pub(crate) damp: V<F4>,
    pub(crate) a: V<F4>,
    pub(crate) vn: V<F4>,
    pub(crate) xn: V<F4>,
}

/// The translation of nodes i .. i + 4 (slots local .. local + 4 of `force` and, with `DAMP`,
/// `damp`): a = (f + fd + fp) / m, vn = v + a kick, xn = x + vn drift.
///
/// # Safety
/// AVX2 and FMA must be available; nodes i .. i + 4 must be inside the node arrays and
/// local + 4 inside the slot arrays.
#[inline(always)]
pub(crate) unsafe fn translate_four<L: Load, const DAMP: bool>(
    nv: &NodeView<L>,
    i: usize,
    force: &[Slot],
    damp: &[Slot],
    local: usize,
    k: Kick,
) -> Translation {
    let zero = V::new(F4::splat(0.0), F4::splat(0.0), F4::splat(0.0));
    // SAFETY: the caller's contract; positions and velocities are three f64s each.
    let (f, damp, x, v, inv_mass) = unsafe {
        (
            slot_lanes(force, local),
            if DAMP { slot_lanes(damp, local) } else { zero },
            load_interleaved3(nv.x.as_ptr().add(i) as *const f64),
            load_interleaved3(nv.v.as_ptr().add(i) as *const f64),
            lanes4(nv.inv_mass, i),
        )
    };
    let fp = if L::ACTS {
        V::gather(|l| nv.load.force(i + l, nv.x, nv.v))
    } else {
        zero
    };
    let a = ((f + damp) + fp).scale(inv_mass);
    let vn = v + a.scale(F4::splat(k.kick));
    let xn = x + vn.scale(F4::splat(k.drift));
    Translation {
        x,
        v,
        fp,
        damp,
        a,
        vn,
        xn,
    }
}

/// Each node's terms of the chunk's sums from its translation, at the half-step velocity
/// vs = v + a h: the load's work, the dashpots' dissipation, the kinetic energy and |x|.
///
/// # Safety
/// With `DIAG`, nodes i .. i + 4 must be inside the mass array.
#[inline(always)]
pub(crate) unsafe fn translation_terms<L: Load, const DAMP: bool, const DIAG: bool>(
    nv: &NodeView<L>,
    i: usize,
    t: &Translation,
    e: Evaluation,
) -> [[f64; 4]; 4] {
    let mut terms = [[0.0f64; 4]; 4];
    if L::ACTS || DAMP || DIAG {
        let vs = t.v + t.a.scale(F4::splat(e.half));
        let dt = F4::splat(e.dt);
        let mut put = |c: usize, value: F4| {
            let lanes = value.lanes();
            for l in 0..4 {
                terms[l][c] = lanes[l];
            }
        };
        if L::ACTS {
            put(0, dot(t.fp, vs) * dt);
        }
        if DAMP {
            put(1, dot(t.damp, vs) * dt);
        }
        if DIAG {
            // SAFETY: the caller's contract.
            let half_mass = F4::splat(0.5) * unsafe { lanes4(nv.mass, i) };
            put(2, half_mass * dot(vs, vs));
            put(3, dot(t.x, t.x).sqrt());
        }
    }
    terms
}

/// Books one node's [`translation_terms`] into the sums, as [`translate`] does.
#[inline(always)]
pub(crate) fn book_translation<L: Load, const DAMP: bool, const DIAG: bool>(
    sums: &mut Sums,
    terms: &[f64; 4],
) {
    if L::ACTS {
        sums.work += terms[0];
    }
    if DAMP {
        sums.dissipated -= terms[1];
    }
    if DIAG {
        sums.kinetic += terms[2];
        sums.radius_sum += terms[3];
    }
}

/// Whether every lane of every component is finite.
#[inline(always)]
pub(crate) fn all_finite(vs: &[V<F4>]) -> bool {
    vs.iter()
        .all(|v| v.x.all_finite() && v.y.all_finite() && v.z.all_finite())
}

/// Writes the new positions and velocities of nodes local .. local + 4 of a chunk.
///
/// # Safety
/// AVX must be available and local + 4 must not exceed the arrays' lengths.
#[inline(always)]
pub(crate) unsafe fn store_translation(
    xo: &mut [[f64; 3]],
    vo: &mut [[f64; 3]],
    local: usize,
    t: &Translation,
) {
    // SAFETY: the caller's contract.
    unsafe {
        store_interleaved3(xo.as_mut_ptr().add(local) as *mut f64, t.xn);
        store_interleaved3(vo.as_mut_ptr().add(local) as *mut f64, t.vn);
    }
}

/// Zeroes slots local .. local + 4 for the next step (see
/// [`ready`](super::accumulate::ready)).
///
/// # Safety
/// local + 4 <= acc.len().
#[inline(always)]
pub(crate) unsafe fn zero_slots(acc: &mut [Slot], local: usize) {
    for l in 0..4 {
        // SAFETY: the caller's contract.
        unsafe { *acc.get_unchecked_mut(local + l) = Slot::default() };
    }
}

/// Slots `local .. local + 4` as a vector of lanes (x, y, z; the fourth value unread).
///
/// # Safety
/// AVX2 must be available and local + 4 <= acc.len().
#[inline(always)]
pub(crate) unsafe fn slot_lanes(acc: &[Slot], local: usize) -> V<F4> {
    use std::arch::x86_64::_mm256_load_pd;
    unsafe {
        let p = acc.as_ptr().add(local) as *const f64;
        let [x, y, z, _] = transpose4([
            _mm256_load_pd(p),
            _mm256_load_pd(p.add(4)),
            _mm256_load_pd(p.add(8)),
            _mm256_load_pd(p.add(12)),
        ]);
        V::new(x, y, z)
    }
}

/// a . b as glam and the one-at-a-time node pass take it: (a_x b_x + a_y b_y) + a_z b_z,
/// unfused (unlike [`V::dot`]).
#[inline(always)]
pub(crate) fn dot(a: V<F4>, b: V<F4>) -> F4 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

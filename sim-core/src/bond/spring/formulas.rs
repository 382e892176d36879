//! The formulas of one central spring, written once over [`Real`] so that the kernel runs them
//! on one bond (`f64`) or on four (`F4`) with the same operations in the same order.

use crate::bond::simd::{Real, V};

/// Spring force on the node at the start of `d` = x_j - x_i (r2 = |d|^2), and 1 / |d|:
/// (k - k l0 / r) d.
#[inline(always)]
pub fn spring_force<R: Real>(k: R, k_l0: R, d: V<R>, r2: R) -> (V<R>, R) {
    let inv_r = R::splat(1.0) / r2.sqrt();
    let fs = k_l0.neg_mul_add(inv_r, k);
    (d.scale(fs), inv_r)
}

/// k (r - l0), the stretch scaled by the stiffness (so its square over k is twice the energy).
#[inline(always)]
pub fn scaled_stretch<R: Real>(k: R, k_l0: R, r2: R, inv_r: R) -> R {
    (k * r2).mul_sub(inv_r, k_l0)
}

/// The elastic energy one evaluation books, `share` dl^2 / k with the share of
/// [`energy_fraction`](crate::bond::accumulate::energy_fraction).
#[inline(always)]
pub fn energy_share<R: Real>(share: R, dl: R, k: R) -> R {
    share * dl * dl / k
}

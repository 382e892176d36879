//! The axial dashpot along a bond, the same for springs and beams, written once over
//! [`Real`] for one bond or four.

use super::simd::{Real, V};
use crate::geometry::voronoi::V3;

/// Dashpot force (coefficient c) on node i of a bond along `d` = x_j - x_i.
#[inline(always)]
pub fn dashpot<R: Real>(c: R, d: V<R>, vi: V<R>, vj: V<R>, inv_r: R) -> V<R> {
    let dv = vj - vi;
    d.scale(c * dv.dot(d) * inv_r * inv_r)
}

/// [`dashpot`] on arrays.
#[inline(always)]
pub fn dashpot_force(c: f64, d: V3, vi: V3, vj: V3, inv_r: f64) -> V3 {
    let v = V::from_array;
    dashpot(c, v(d), v(vi), v(vj), inv_r).to_array()
}

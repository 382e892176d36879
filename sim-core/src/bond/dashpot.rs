//! The axial dashpot along a bond, the same for springs and beams.

use crate::geometry::voronoi::V3;

/// Dashpot force (coefficient c) on node i of a bond along `d` = x_j - x_i.
#[inline(always)]
pub fn dashpot_force(c: f64, d: V3, vi: V3, vj: V3, inv_r: f64) -> V3 {
    let dv = [vj[0] - vi[0], vj[1] - vi[1], vj[2] - vi[2]];
    let s = c * (dv[0] * d[0] + dv[1] * d[1] + dv[2] * d[2]) * inv_r * inv_r;
    [s * d[0], s * d[1], s * d[2]]
}

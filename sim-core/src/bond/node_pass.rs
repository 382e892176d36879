//! The per-node end of a force evaluation, shared by the spring and the beam kernels: the
//! load's force, the integrator's update and the node's share of the diagnostics.

use crate::dynamics::{Evaluation, NodeUpdate};
use crate::geometry::voronoi::V3;
use crate::load::traits::Load;

/// What the node pass reads.
pub struct NodeView<'a, L> {
    pub load: &'a L,
    pub mass: &'a [f64],
    pub inv_mass: &'a [f64],
    pub x: &'a [V3],
    pub v: &'a [V3],
}

/// Running sums of a chunk.
#[derive(Clone, Copy, Debug)]
pub struct Sums {
    /// Work of the load, sum F_load . v_n dt.
    pub work: f64,
    /// Energy the dashpots took out, - sum F_d . v_n dt.
    pub dissipated: f64,
    pub kinetic: f64,
    pub elastic: f64,
    pub radius_sum: f64,
    /// Every value written was finite.
    pub finite: bool,
}

impl Default for Sums {
    fn default() -> Self {
        Sums {
            work: 0.0,
            dissipated: 0.0,
            kinetic: 0.0,
            elastic: 0.0,
            radius_sum: 0.0,
            finite: true,
        }
    }
}

/// The load's force on node i, then the integrator's update of its translation and the
/// diagnostics. `f`: the bonds' elastic force, `fd`: their dashpot force (booked as
/// dissipation).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn translate<L: Load, const DAMP: bool, const DIAG: bool>(
    inp: &NodeView<L>,
    i: usize,
    f: V3,
    fd: V3,
    xo: &mut V3,
    vo: &mut V3,
    sums: &mut Sums,
    e: Evaluation,
) {
    let x = inp.x;
    let xi = x[i];
    let vi = inp.v[i];
    let fp = if L::ACTS {
        inp.load.force(i, x, inp.v)
    } else {
        [0.0f64; 3]
    };
    let im = inp.inv_mass[i];
    let a = [
        (f[0] + fd[0] + fp[0]) * im,
        (f[1] + fd[1] + fp[1]) * im,
        (f[2] + fd[2] + fp[2]) * im,
    ];
    if L::ACTS || DAMP || DIAG {
        let h = e.half;
        let vs = [vi[0] + a[0] * h, vi[1] + a[1] * h, vi[2] + a[2] * h];
        if L::ACTS {
            sums.work += (fp[0] * vs[0] + fp[1] * vs[1] + fp[2] * vs[2]) * e.dt;
        }
        if DAMP {
            sums.dissipated -= (fd[0] * vs[0] + fd[1] * vs[1] + fd[2] * vs[2]) * e.dt;
        }
        if DIAG {
            sums.kinetic += 0.5 * inp.mass[i] * (vs[0] * vs[0] + vs[1] * vs[1] + vs[2] * vs[2]);
            sums.radius_sum += (xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]).sqrt();
        }
    }
    let (kick, drift) = match e.update {
        NodeUpdate::Acceleration => {
            if DIAG {
                sums.finite &= a.iter().chain(xi.iter()).all(|c| c.is_finite());
            }
            *vo = a;
            return;
        }
        NodeUpdate::KickDrift { kick, drift } => (kick, drift),
    };
    let vn = [
        vi[0] + a[0] * kick,
        vi[1] + a[1] * kick,
        vi[2] + a[2] * kick,
    ];
    let xn = [
        xi[0] + vn[0] * drift,
        xi[1] + vn[1] * drift,
        xi[2] + vn[2] * drift,
    ];
    if DIAG {
        sums.finite &= vn.iter().chain(xn.iter()).all(|c| c.is_finite());
    }
    *vo = vn;
    *xo = xn;
}

//! The fused force + velocity Verlet kernel: one pass over the nodes per time step.
//!
//! State convention (kick-drift form of velocity Verlet): the kernel reads x_n and the half-step
//! velocity v_{n-1/2}, computes the force F_n = F(x_n, v_{n-1/2}) and writes
//! v_{n+1/2} = v_{n-1/2} + F_n dt / m and x_{n+1} = x_n + v_{n+1/2} dt into the other buffers.
//! The synchronised velocity v_n = v_{n-1/2} + F_n dt / (2m) is what diagnostics use, so the
//! energies belong to time t_n and positions x_n.
//!
//! A bond whose length exceeds its breaking length at x_n is broken at t_n: it exerts no force in
//! this step (both of its nodes see the same length bit for bit, so they agree) and its elastic
//! energy at x_n is booked as released.

use super::bonds::{BondTable, Entry};
use super::pressure::TriangleTable;
use crate::geometry::voronoi::V3;
use rayon::prelude::*;

/// Nodes per work chunk. Fixed, so partial sums never depend on the thread count.
pub const CHUNK: usize = 2048;

/// What one kernel call does.
#[derive(Clone, Copy, Debug)]
pub struct KernelParams {
    /// Kick: v += a * kick.
    pub kick: f64,
    /// Drift: x += v * drift (0 for the half-kick that starts the integrator).
    pub drift: f64,
    /// The time step, for the work and dissipation of this step.
    pub dt: f64,
    /// Internal pressure P0 (0: no pressure forces).
    pub pressure: f64,
    /// Whether dashpots act.
    pub damping: bool,
    /// Compute kinetic and elastic energy and the mean radius at t_n.
    pub diagnostics: bool,
}

/// Results of one chunk of nodes; reused from step to step, so the kernel does not allocate.
#[derive(Clone, Debug, Default)]
pub struct ChunkOutput {
    /// Bonds broken in this step, reported by their lower node: (bond, released energy).
    pub broken: Vec<(u32, f64)>,
    /// Work of the pressure in this step, sum F_p . v_n dt.
    pub work: f64,
    /// Energy taken out by the dashpots in this step.
    pub dissipated: f64,
    /// Kinetic energy at t_n (diagnostic steps only).
    pub kinetic: f64,
    /// Elastic energy at x_n (diagnostic steps only).
    pub elastic: f64,
    /// Sum of |x_i| at x_n (diagnostic steps only).
    pub radius_sum: f64,
    /// Whether any coordinate or velocity came out non-finite.
    pub non_finite: bool,
}

impl ChunkOutput {
    fn reset(&mut self) {
        self.broken.clear();
        self.work = 0.0;
        self.dissipated = 0.0;
        self.kinetic = 0.0;
        self.elastic = 0.0;
        self.radius_sum = 0.0;
        self.non_finite = false;
    }
}

/// Read-only inputs of the kernel.
pub struct KernelInputs<'a> {
    pub bonds: &'a BondTable,
    pub triangles: &'a TriangleTable,
    pub mass: &'a [f64],
    pub inv_mass: &'a [f64],
    pub x: &'a [V3],
    pub v: &'a [V3],
}

/// One step over all nodes, in parallel over fixed chunks. `outs` must have one entry per chunk.
pub fn run(
    inp: &KernelInputs,
    x_out: &mut [V3],
    v_out: &mut [V3],
    outs: &mut [ChunkOutput],
    p: KernelParams,
) {
    let pressure = p.pressure != 0.0;
    match (p.damping, pressure, p.diagnostics) {
        (false, false, false) => dispatch::<false, false, false>(inp, x_out, v_out, outs, p),
        (false, false, true) => dispatch::<false, false, true>(inp, x_out, v_out, outs, p),
        (false, true, false) => dispatch::<false, true, false>(inp, x_out, v_out, outs, p),
        (false, true, true) => dispatch::<false, true, true>(inp, x_out, v_out, outs, p),
        (true, false, false) => dispatch::<true, false, false>(inp, x_out, v_out, outs, p),
        (true, false, true) => dispatch::<true, false, true>(inp, x_out, v_out, outs, p),
        (true, true, false) => dispatch::<true, true, false>(inp, x_out, v_out, outs, p),
        (true, true, true) => dispatch::<true, true, true>(inp, x_out, v_out, outs, p),
    }
}

fn dispatch<const DAMP: bool, const PRESS: bool, const DIAG: bool>(
    inp: &KernelInputs,
    x_out: &mut [V3],
    v_out: &mut [V3],
    outs: &mut [ChunkOutput],
    p: KernelParams,
) {
    x_out
        .par_chunks_mut(CHUNK)
        .zip(v_out.par_chunks_mut(CHUNK))
        .zip(outs.par_iter_mut())
        .enumerate()
        .for_each(|(c, ((xo, vo), out))| {
            out.reset();
            chunk::<DAMP, PRESS, DIAG>(inp, c * CHUNK, xo, vo, out, p);
        });
}

#[inline(always)]
fn chunk<const DAMP: bool, const PRESS: bool, const DIAG: bool>(
    inp: &KernelInputs,
    first: usize,
    xo: &mut [V3],
    vo: &mut [V3],
    out: &mut ChunkOutput,
    p: KernelParams,
) {
    let b = inp.bonds;
    let t = inp.triangles;
    let x = inp.x;
    let v = inp.v;
    let mut work = 0.0;
    let mut dissipated = 0.0;
    let mut kinetic = 0.0;
    let mut elastic = 0.0;
    let mut radius_sum = 0.0;
    let mut finite = true;
    for (local, (xo, vo)) in xo.iter_mut().zip(vo.iter_mut()).enumerate() {
        let i = first + local;
        let xi = x[i];
        let vi = v[i];
        let mut f = [0.0f64; 3];
        let mut fd = [0.0f64; 3];
        let s = b.start[i] as usize;
        let e_end = s + b.live[i] as usize;
        for (e, en) in b.entries[s..e_end].iter().enumerate() {
            let j = en.other as usize;
            let xj = x[j];
            let d = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
            let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if r2 > en.break_len2 {
                if i < j {
                    report_broken(en, d, vi, v[j], p.dt, out);
                }
                continue;
            }
            let inv_r = 1.0 / r2.sqrt();
            let fs = en.k - en.k_l0 * inv_r;
            f[0] += fs * d[0];
            f[1] += fs * d[1];
            f[2] += fs * d[2];
            if DAMP {
                let vj = v[j];
                let dv = [vj[0] - vi[0], vj[1] - vi[1], vj[2] - vi[2]];
                let c =
                    b.damp[s + e] * (dv[0] * d[0] + dv[1] * d[1] + dv[2] * d[2]) * inv_r * inv_r;
                fd[0] += c * d[0];
                fd[1] += c * d[1];
                fd[2] += c * d[2];
            }
            if DIAG {
                let dl = en.k * r2 * inv_r - en.k_l0;
                elastic += 0.25 * dl * dl / en.k;
            }
        }
        let mut fp = [0.0f64; 3];
        if PRESS {
            let ts = t.start[i] as usize;
            for e in ts..ts + t.live[i] as usize {
                let xa = x[t.next[e] as usize];
                let xb = x[t.prev[e] as usize];
                let u = [xa[0] - xi[0], xa[1] - xi[1], xa[2] - xi[2]];
                let w = [xb[0] - xi[0], xb[1] - xi[1], xb[2] - xi[2]];
                let c = [
                    u[1] * w[2] - u[2] * w[1],
                    u[2] * w[0] - u[0] * w[2],
                    u[0] * w[1] - u[1] * w[0],
                ];
                let c2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
                let mut h = t.half_share[e];
                if c2 > t.cap2[e] {
                    // A torn element: carry pressure on its largest intact area only.
                    h *= (t.cap2[e] / c2).sqrt();
                }
                fp[0] += h * c[0];
                fp[1] += h * c[1];
                fp[2] += h * c[2];
            }
            fp = [fp[0] * p.pressure, fp[1] * p.pressure, fp[2] * p.pressure];
        }
        let im = inp.inv_mass[i];
        let a = [
            (f[0] + fd[0] + fp[0]) * im,
            (f[1] + fd[1] + fp[1]) * im,
            (f[2] + fd[2] + fp[2]) * im,
        ];
        if PRESS || DAMP || DIAG {
            let h = 0.5 * p.dt;
            let vs = [vi[0] + a[0] * h, vi[1] + a[1] * h, vi[2] + a[2] * h];
            if PRESS {
                work += (fp[0] * vs[0] + fp[1] * vs[1] + fp[2] * vs[2]) * p.dt;
            }
            if DAMP {
                dissipated -= (fd[0] * vs[0] + fd[1] * vs[1] + fd[2] * vs[2]) * p.dt;
            }
            if DIAG {
                kinetic += 0.5 * inp.mass[i] * (vs[0] * vs[0] + vs[1] * vs[1] + vs[2] * vs[2]);
                radius_sum += (xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]).sqrt();
            }
        }
        let vn = [
            vi[0] + a[0] * p.kick,
            vi[1] + a[1] * p.kick,
            vi[2] + a[2] * p.kick,
        ];
        let xn = [
            xi[0] + vn[0] * p.drift,
            xi[1] + vn[1] * p.drift,
            xi[2] + vn[2] * p.drift,
        ];
        if DIAG {
            finite &= vn.iter().chain(xn.iter()).all(|c| c.is_finite());
        }
        *vo = vn;
        *xo = xn;
    }
    out.work = work;
    out.dissipated = dissipated;
    out.kinetic = kinetic;
    out.elastic = elastic;
    out.radius_sum = radius_sum;
    out.non_finite = !finite;
}

/// Books a bond that broke at x_n with its energy at x_{n-1/2} = x_n - v_{n-1/2} dt / 2: the
/// centred work sum of velocity Verlet has accounted for its force up to there.
#[cold]
#[inline(never)]
fn report_broken(en: &Entry, d: V3, vi: V3, vj: V3, dt: f64, out: &mut ChunkOutput) {
    let h = 0.5 * dt;
    let dm = [0, 1, 2].map(|c| d[c] - (vj[c] - vi[c]) * h);
    let r = (dm[0] * dm[0] + dm[1] * dm[1] + dm[2] * dm[2]).sqrt();
    let dl = en.k * r - en.k_l0;
    out.broken.push((en.bond, 0.5 * dl * dl / en.k));
}

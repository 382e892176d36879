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
use super::lanes::{LaneTable, LANES};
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
    /// Time from the velocities read to the positions read: dt / 2 for velocity Verlet
    /// (v_{n-1/2} against x_n), 0 for Gear (both predicted for t_n).
    pub half: f64,
    /// Write the acceleration F / m into the velocity output and leave the position output
    /// alone, instead of the Verlet update (Gear's corrector does the rest).
    pub accel_out: bool,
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
    /// The same bonds in lane layout, for the vectorised path (None: scalar only).
    pub lanes: Option<&'a LaneTable>,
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

/// Running sums of a chunk.
struct Sums {
    work: f64,
    dissipated: f64,
    kinetic: f64,
    elastic: f64,
    radius_sum: f64,
    finite: bool,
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
    let mut sums = Sums {
        work: 0.0,
        dissipated: 0.0,
        kinetic: 0.0,
        elastic: 0.0,
        radius_sum: 0.0,
        finite: true,
    };
    let n = xo.len();
    let mut local = 0;
    #[cfg(target_arch = "x86_64")]
    if !DAMP {
        if let Some(lanes) = inp.lanes {
            if std::arch::is_x86_feature_detected!("avx2") {
                while local + LANES <= n && first + local + LANES <= lanes.full_nodes {
                    let i0 = first + local;
                    // SAFETY: AVX2 was detected; i0 starts a full group of the lane table.
                    let f4 = unsafe {
                        group_forces::<DIAG>(
                            lanes,
                            inp.x,
                            inp.v,
                            i0,
                            p.half,
                            &mut sums.elastic,
                            out,
                        )
                    };
                    for (l, f) in f4.into_iter().enumerate() {
                        let k = local + l;
                        finish_node::<DAMP, PRESS, DIAG>(
                            inp,
                            i0 + l,
                            f,
                            [0.0; 3],
                            &mut xo[k],
                            &mut vo[k],
                            &mut sums,
                            p,
                        );
                    }
                    local += LANES;
                }
            }
        }
    }
    while local < n {
        let i = first + local;
        let (f, fd) = node_bonds::<DAMP, DIAG>(inp, i, &mut sums.elastic, out, p);
        finish_node::<DAMP, PRESS, DIAG>(
            inp,
            i,
            f,
            fd,
            &mut xo[local],
            &mut vo[local],
            &mut sums,
            p,
        );
        local += 1;
    }
    out.work = sums.work;
    out.dissipated = sums.dissipated;
    out.kinetic = sums.kinetic;
    out.elastic = sums.elastic;
    out.radius_sum = sums.radius_sum;
    out.non_finite = !sums.finite;
}

/// Spring (and dashpot) force on node i from its intact bonds, in entry order (scalar path).
#[inline(always)]
fn node_bonds<const DAMP: bool, const DIAG: bool>(
    inp: &KernelInputs,
    i: usize,
    elastic: &mut f64,
    out: &mut ChunkOutput,
    p: KernelParams,
) -> (V3, V3) {
    let b = inp.bonds;
    let (x, v) = (inp.x, inp.v);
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
                report_broken(en, d, vi, v[j], p.half, out);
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
            let c = b.damp[s + e] * (dv[0] * d[0] + dv[1] * d[1] + dv[2] * d[2]) * inv_r * inv_r;
            fd[0] += c * d[0];
            fd[1] += c * d[1];
            fd[2] += c * d[2];
        }
        if DIAG {
            let dl = en.k * r2 * inv_r - en.k_l0;
            *elastic += 0.25 * dl * dl / en.k;
        }
    }
    (f, fd)
}

/// Spring forces on the four nodes i0 .. i0+3 of one lane group, slot by slot with AVX2: the
/// same operations in the same order as [`node_bonds`], four nodes per instruction.
///
/// # Safety
/// AVX2 must be available and i0 must start a full group of `t`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn group_forces<const DIAG: bool>(
    t: &LaneTable,
    x: &[V3],
    v: &[V3],
    i0: usize,
    half: f64,
    elastic: &mut f64,
    out: &mut ChunkOutput,
) -> [V3; LANES] {
    use std::arch::x86_64::*;
    let g = i0 / LANES;
    let xp = x.as_ptr() as *const f64;
    let xi = [0, 1, 2].map(|c| _mm256_set_pd(x[i0 + 3][c], x[i0 + 2][c], x[i0 + 1][c], x[i0][c]));
    let mut f = [_mm256_setzero_pd(); 3];
    let mut el = _mm256_setzero_pd();
    let base = t.start[g] as usize;
    let slots = t.slots[g] as usize;
    assert!(base + LANES * slots <= t.other.len());
    let (one, tiny, quarter, zero) = (
        _mm256_set1_pd(1.0),
        _mm256_set1_pd(f64::MIN_POSITIVE),
        _mm256_set1_pd(0.25),
        _mm256_setzero_pd(),
    );
    for s in 0..slots {
        let idx = base + LANES * s;
        let o = _mm_loadu_si128(t.other.as_ptr().add(idx) as *const __m128i);
        let o3 = _mm_add_epi32(_mm_add_epi32(o, o), o);
        let d = [
            _mm256_sub_pd(_mm256_i32gather_pd::<8>(xp, o3), xi[0]),
            _mm256_sub_pd(_mm256_i32gather_pd::<8>(xp.add(1), o3), xi[1]),
            _mm256_sub_pd(_mm256_i32gather_pd::<8>(xp.add(2), o3), xi[2]),
        ];
        let r2 = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(d[0], d[0]), _mm256_mul_pd(d[1], d[1])),
            _mm256_mul_pd(d[2], d[2]),
        );
        let broken =
            _mm256_cmp_pd::<_CMP_GT_OQ>(r2, _mm256_loadu_pd(t.break_len2.as_ptr().add(idx)));
        let mask = _mm256_movemask_pd(broken);
        if mask != 0 {
            let mut dl = [[0.0f64; 4]; 3];
            for c in 0..3 {
                _mm256_storeu_pd(dl[c].as_mut_ptr(), d[c]);
            }
            #[allow(clippy::needless_range_loop)] // lane indexes four parallel arrays
            for lane in 0..LANES {
                let (i, j) = (i0 + lane, t.other[idx + lane] as usize);
                if mask & (1 << lane) != 0 && i < j {
                    let en = Entry {
                        break_len2: t.break_len2[idx + lane],
                        k: t.k[idx + lane],
                        k_l0: t.k_l0[idx + lane],
                        other: j as u32,
                        bond: t.bond[idx + lane],
                    };
                    report_broken(
                        &en,
                        [dl[0][lane], dl[1][lane], dl[2][lane]],
                        v[i],
                        v[j],
                        half,
                        out,
                    );
                }
            }
        }
        // Empty slots have r2 = 0: the floor keeps 0 * (1 / sqrt) finite (real bonds never
        // come near it, so their value is exactly that of the scalar loop).
        let inv_r = _mm256_div_pd(one, _mm256_sqrt_pd(_mm256_max_pd(r2, tiny)));
        let k = _mm256_loadu_pd(t.k.as_ptr().add(idx));
        let k_l0 = _mm256_loadu_pd(t.k_l0.as_ptr().add(idx));
        let fs = _mm256_andnot_pd(broken, _mm256_sub_pd(k, _mm256_mul_pd(k_l0, inv_r)));
        for c in 0..3 {
            f[c] = _mm256_add_pd(f[c], _mm256_mul_pd(fs, d[c]));
        }
        if DIAG {
            let dl = _mm256_sub_pd(_mm256_mul_pd(_mm256_mul_pd(k, r2), inv_r), k_l0);
            let e = _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(quarter, dl), dl), k);
            let keep = _mm256_andnot_pd(broken, _mm256_cmp_pd::<_CMP_GT_OQ>(k, zero));
            el = _mm256_add_pd(el, _mm256_and_pd(keep, e));
        }
    }
    let mut lanes = [[0.0f64; 4]; 3];
    for c in 0..3 {
        _mm256_storeu_pd(lanes[c].as_mut_ptr(), f[c]);
    }
    if DIAG {
        let mut e = [0.0f64; 4];
        _mm256_storeu_pd(e.as_mut_ptr(), el);
        for x in e {
            *elastic += x;
        }
    }
    [0, 1, 2, 3].map(|l| [lanes[0][l], lanes[1][l], lanes[2][l]])
}

/// Pressure on node i, then the velocity Verlet update and the diagnostics.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn finish_node<const DAMP: bool, const PRESS: bool, const DIAG: bool>(
    inp: &KernelInputs,
    i: usize,
    f: V3,
    fd: V3,
    xo: &mut V3,
    vo: &mut V3,
    sums: &mut Sums,
    p: KernelParams,
) {
    let t = inp.triangles;
    let x = inp.x;
    let xi = x[i];
    let vi = inp.v[i];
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
                // A torn element: carry pressure on its capped area only.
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
        let h = p.half;
        let vs = [vi[0] + a[0] * h, vi[1] + a[1] * h, vi[2] + a[2] * h];
        if PRESS {
            sums.work += (fp[0] * vs[0] + fp[1] * vs[1] + fp[2] * vs[2]) * p.dt;
        }
        if DAMP {
            sums.dissipated -= (fd[0] * vs[0] + fd[1] * vs[1] + fd[2] * vs[2]) * p.dt;
        }
        if DIAG {
            sums.kinetic += 0.5 * inp.mass[i] * (vs[0] * vs[0] + vs[1] * vs[1] + vs[2] * vs[2]);
            sums.radius_sum += (xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]).sqrt();
        }
    }
    if p.accel_out {
        if DIAG {
            sums.finite &= a.iter().chain(xi.iter()).all(|c| c.is_finite());
        }
        *vo = a;
        return;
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
        sums.finite &= vn.iter().chain(xn.iter()).all(|c| c.is_finite());
    }
    *vo = vn;
    *xo = xn;
}

/// Books a bond that broke at x_n with its energy at x_n - v h (velocity Verlet, h = dt / 2:
/// x_{n-1/2}, up to where its centred work sum has accounted for the force; Gear: h = 0).
#[cold]
#[inline(never)]
fn report_broken(en: &Entry, d: V3, vi: V3, vj: V3, h: f64, out: &mut ChunkOutput) {
    let dm = [0, 1, 2].map(|c| d[c] - (vj[c] - vi[c]) * h);
    let r = (dm[0] * dm[0] + dm[1] * dm[1] + dm[2] * dm[2]).sqrt();
    let dl = en.k * r - en.k_l0;
    out.broken.push((en.bond, 0.5 * dl * dl / en.k));
}

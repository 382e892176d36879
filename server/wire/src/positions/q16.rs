//! The q16 layout: a grid that holds every finite coordinate of the frame, and each
//! coordinate's 16-bit code on it.

use super::blocks::by_blocks;
use crate::protocol::put_f32s;

/// Largest quantised coordinate.
const Q16_MAX: f64 = 65535.0;

/// The q16 grid's margin on every side, as a fraction of the box's largest extent. A quarter
/// rather than an eighth: the grid is 11 % coarser (at the start 4.6e-5 R, 1/260 of the mesh
/// spacing at 10^5 nodes), which halves the nodes whose residual does not fit 4 bits during a
/// break-up (bench_stream: 1.6-1.8 instead of 4.1 MB of them per client).
pub(super) const GRID_MARGIN: f64 = 0.25;

/// Per-axis (lo, hi) of finite coordinates; lo > hi on an axis without any.
pub(super) type Bounds = ([f32; 3], [f32; 3]);

pub(super) const NO_BOUNDS: Bounds = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);

pub(super) fn merge(a: Bounds, b: Bounds) -> Bounds {
    (
        std::array::from_fn(|k| a.0[k].min(b.0[k])),
        std::array::from_fn(|k| a.1[k].max(b.1[k])),
    )
}

/// The q16 grid: origin and step per axis; code k of axis a stands for lo[a] + k q[a].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Grid {
    lo: [f32; 3],
    q: [f32; 3],
}

impl Grid {
    /// A grid over `bounds` widened by [`GRID_MARGIN`] of the largest extent on every side, so
    /// that the next frames, whose nodes have moved a little, still fit it and go as changes.
    pub(super) fn around((lo, hi): Bounds) -> Grid {
        let (lo, hi): (Vec<f64>, Vec<f64>) = (0..3)
            .map(|a| {
                if lo[a] > hi[a] {
                    (0.0, 0.0)
                } else {
                    (f64::from(lo[a]), f64::from(hi[a]))
                }
            })
            .unzip();
        let margin = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max) * GRID_MARGIN;
        let lo = [0, 1, 2].map(|a| (lo[a] - margin) as f32);
        let q = [0, 1, 2].map(|a| q16_step(lo[a], hi[a] + margin));
        Grid { lo, q }
    }

    /// Whether every finite coordinate within `bounds` has a code on this grid.
    pub(super) fn holds(&self, (lo, hi): Bounds) -> bool {
        (0..3).all(|a| {
            lo[a] > hi[a]
                || (lo[a] >= self.lo[a]
                    && f64::from(hi[a]) <= f64::from(self.lo[a]) + Q16_MAX * f64::from(self.q[a]))
        })
    }
}

/// Smallest f32 step q with 65535 q >= hi - lo, so every coordinate of the box has a code.
fn q16_step(lo: f32, hi: f64) -> f32 {
    let extent = hi - lo as f64;
    let mut q = (extent / Q16_MAX) as f32;
    while (q as f64) * Q16_MAX < extent {
        q = f32::from_bits(q.to_bits() + 1);
    }
    q
}

/// The grid (origin and step per axis, f32 x 3 each).
pub(super) fn put_grid(out: &mut Vec<u8>, g: &Grid) {
    put_f32s(out, g.lo.iter().chain(g.q.iter()).copied());
}

/// The q16 positions section (docs/protocol.md): the grid, then the u16 LE codes per node and
/// axis, padded to 4 bytes.
pub(super) fn q16_section(g: &Grid, codes: &[u16], parallel: bool) -> Vec<u8> {
    let mut out = Vec::with_capacity(q16_len(codes.len()));
    put_grid(&mut out, g);
    out.resize(q16_len(codes.len()), 0);
    let body = &mut out[24..24 + 2 * codes.len()];
    let block = |(o, c): (&mut [u8], &[u16])| {
        for (o, c) in o.chunks_exact_mut(2).zip(c) {
            o.copy_from_slice(&c.to_le_bytes());
        }
    };
    by_blocks(parallel, body, 6, codes, 3, block);
    out
}

/// Length of the q16 section of `codes` codes.
pub(super) fn q16_len(codes: usize) -> usize {
    24 + (2 * codes).next_multiple_of(4)
}

/// The u16 codes of `xyz` (starting at a node) on grid `g`, with AVX2 where the CPU has it:
/// the same operations four f64 lanes at a time, so the same codes (the q16 section 0.21
/// instead of 0.41 ms at 10^5 nodes, `bench frames`; the other passes of this module gained
/// nothing from it, the f32 copy lost).
pub(super) fn q16_codes(xyz: &[f32], g: &Grid, out: &mut [u16]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        #[target_feature(enable = "avx2")]
        fn avx2(xyz: &[f32], g: &Grid, out: &mut [u16]) {
            q16_codes_any(xyz, g, out)
        }
        // SAFETY: AVX2 was detected.
        return unsafe { avx2(xyz, g, out) };
    }
    q16_codes_any(xyz, g, out)
}

/// Four nodes (12 coordinates) at a time with the per-axis constants laid out to match, so the
/// loop has no axis index and compiles to vector instructions. The offset is >= 0 for a
/// coordinate the grid holds, so adding 0.5 and truncating rounds it to the nearest code
/// (without SSE4.1, `round` is a libm call); a non-finite coordinate of a diverged run lands on
/// the grid's edge (NaN and -inf on lo).
#[inline(always)]
fn q16_codes_any(xyz: &[f32], g: &Grid, out: &mut [u16]) {
    let lo12: [f64; 12] = std::array::from_fn(|k| f64::from(g.lo[k % 3]));
    let inv12: [f64; 12] = std::array::from_fn(|k| {
        let q = g.q[k % 3];
        if q > 0.0 {
            1.0 / q as f64
        } else {
            0.0
        }
    });
    let code = |x: f32, lo: f64, inv: f64| {
        let v = (x as f64 - lo) * inv + 0.5;
        let v = if v > 0.0 { v } else { 0.0 };
        let v = if v < Q16_MAX { v } else { Q16_MAX };
        // SAFETY: 0 <= v <= 65535 (a NaN became 0 above); a plain truncation, which
        // vectorises, where `as` would check the range again.
        unsafe { v.to_int_unchecked::<i32>() as u16 }
    };
    let split = xyz.len() / 12 * 12;
    let (body, tail) = xyz.split_at(split);
    let (out_body, out_tail) = out.split_at_mut(split);
    for (p, o) in body.chunks_exact(12).zip(out_body.chunks_exact_mut(12)) {
        for k in 0..12 {
            o[k] = code(p[k], lo12[k], inv12[k]);
        }
    }
    for (k, (&x, o)) in tail.iter().zip(out_tail).enumerate() {
        *o = code(x, lo12[k], inv12[k]);
    }
}

/// Per-axis bounds of the finite coordinates of `xyz` (x, y, z per node).
pub(super) fn finite_bounds(xyz: &[f32]) -> Bounds {
    // Twelve running bounds (four nodes' worth) for vector min/max, folded per axis at the
    // end; a non-finite value is replaced by a neutral one (+inf for lo, -inf for hi).
    let mut lo = [f32::INFINITY; 12];
    let mut hi = [f32::NEG_INFINITY; 12];
    let split = xyz.len() / 12 * 12;
    let mut take = |k: usize, x: f32| {
        let finite = x.abs() < f32::INFINITY;
        let (l, h) = if finite {
            (x, x)
        } else {
            (f32::INFINITY, f32::NEG_INFINITY)
        };
        lo[k] = if l < lo[k] { l } else { lo[k] };
        hi[k] = if h > hi[k] { h } else { hi[k] };
    };
    for p in xyz[..split].chunks_exact(12) {
        for (k, &x) in p.iter().enumerate() {
            take(k, x);
        }
    }
    for (k, &x) in xyz[split..].iter().enumerate() {
        take(k, x);
    }
    let mut b = NO_BOUNDS;
    for k in 0..12 {
        b.0[k % 3] = b.0[k % 3].min(lo[k]);
        b.1[k % 3] = b.1[k % 3].max(hi[k]);
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn q16_codes_are_the_same_with_and_without_avx2() {
        let g = Grid::around(([-1.0, -2.0, 0.0], [1.0, 2.0, 0.0]));
        let mut xyz: Vec<f32> = (0..3 * 1003)
            .map(|k| ((k as f32) * 0.618).sin() * 2.6)
            .collect();
        let q = g.q[0];
        xyz[..9].copy_from_slice(&[
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            g.lo[0],
            g.lo[0] + 0.5 * q,
            g.lo[0] + 1e-9,
            1e30,
            -1e30,
            0.0,
        ]);
        let (mut a, mut b) = (vec![0; xyz.len()], vec![0; xyz.len()]);
        q16_codes(&xyz, &g, &mut a);
        q16_codes_any(&xyz, &g, &mut b);
        assert_eq!(a, b);
        assert_eq!(a[..3], [0, 65535, 0]);
    }
}

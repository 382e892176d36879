//! The positions of one published frame and their wire layouts (docs/protocol.md): f32, q16
//! (16-bit codes on a grid that holds every finite coordinate), and q16 changes (the codes as
//! i8 changes against the frame before where the grid stayed the same: half the bytes again).
//!
//! The simulation thread fills the buffer and encodes the layouts its clients asked for in
//! blocks on its own rayon pool, between two time steps: the work is short and split over the
//! cores the simulation already holds, so a stream client does not preempt a time step for a
//! millisecond of encoding (a preempted thread holds up the whole step). A layout nobody had
//! asked for is encoded on first use by the client task that needs it.

use crate::protocol::{put_f32s, PositionLayout};
use bytes::Bytes;
use rayon::prelude::*;
use std::sync::OnceLock;

/// Nodes per block of the parallel passes (a multiple of 4, see [`q16_codes`]).
const BLOCK: usize = 4096;

/// Largest quantised coordinate.
const Q16_MAX: f64 = 65535.0;

/// The q16 grid's margin on every side, as a fraction of the box's largest extent. A quarter
/// rather than an eighth: the grid is 11 % coarser (at the start 4.6e-5 R, 1/260 of the mesh
/// spacing at 10^5 nodes), which halves the nodes whose residual does not fit 4 bits during a
/// break-up (bench_stream: 1.6-1.8 instead of 4.1 MB of them per client).
const GRID_MARGIN: f64 = 0.25;

/// Largest code change sent as an i8 (-128 is not used).
const MAX_CHANGE: i32 = 127;

/// Largest residual sent in 4 bits (stored as residual + 8, so 1 ..= 15).
const MAX_RESIDUAL: i32 = 7;

/// Per-axis (lo, hi) of finite coordinates; lo > hi on an axis without any.
type Bounds = ([f32; 3], [f32; 3]);

const NO_BOUNDS: Bounds = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);

fn merge(a: Bounds, b: Bounds) -> Bounds {
    (
        std::array::from_fn(|k| a.0[k].min(b.0[k])),
        std::array::from_fn(|k| a.1[k].max(b.1[k])),
    )
}

/// The q16 grid: origin and step per axis; code k of axis a stands for lo[a] + k q[a].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    lo: [f32; 3],
    q: [f32; 3],
}

impl Grid {
    /// A grid over `bounds` widened by [`GRID_MARGIN`] of the largest extent on every side, so
    /// that the next frames, whose nodes have moved a little, still fit it and go as changes.
    fn around((lo, hi): Bounds) -> Grid {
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
    fn holds(&self, (lo, hi): Bounds) -> bool {
        (0..3).all(|a| {
            lo[a] > hi[a]
                || (lo[a] >= self.lo[a]
                    && f64::from(hi[a]) <= f64::from(self.lo[a]) + Q16_MAX * f64::from(self.q[a]))
        })
    }
}

/// Positions of one frame (x, y, z per node as f32) and their encodings.
#[derive(Default)]
pub struct Positions {
    xyz: Vec<f32>,
    bounds: Option<Bounds>,
    /// The q16 codes and their grid, when a client wanted a q16 layout at the fill.
    codes: Vec<u16>,
    grid: Option<Grid>,
    f32_le: OnceLock<Bytes>,
    q16: OnceLock<Bytes>,
    /// Code changes against the frame before (same grid), when a client wanted changes: what
    /// the next frame's residuals are taken against.
    deltas: Vec<i32>,
    has_deltas: bool,
    /// Whether the q16 changes against the frame before are smaller than the codes; they are
    /// built on first use (a client gets them once after a key frame, then residuals).
    changes_fit: bool,
    changes: OnceLock<Bytes>,
    /// The q16 residuals (changes less the frame before's changes), when those were known
    /// and the residuals are smaller still.
    residuals: Option<Bytes>,
}

impl Positions {
    /// Overwrites the buffer with `positions` (reusing its allocations), forgets the old
    /// encodings and builds those of `layouts` now; q16 changes are taken against `before`
    /// (the frame published last) if it has codes on a grid that holds these positions.
    /// Runs in parallel blocks on the calling thread's rayon pool; the result does not depend
    /// on the pool.
    pub fn fill(
        &mut self,
        positions: &[[f64; 3]],
        layouts: &[PositionLayout],
        before: Option<&Positions>,
    ) {
        self.xyz.resize(3 * positions.len(), 0.0);
        let bounds = self
            .xyz
            .par_chunks_mut(3 * BLOCK)
            .zip(positions.par_chunks(BLOCK))
            .map(|(o, p)| to_f32(o, p))
            .reduce(|| NO_BOUNDS, merge);
        self.bounds = Some(bounds);
        self.f32_le = OnceLock::new();
        self.q16 = OnceLock::new();
        self.changes = OnceLock::new();
        self.changes_fit = false;
        self.residuals = None;
        self.has_deltas = false;
        self.grid = None;
        let q16 = layouts.contains(&PositionLayout::Q16);
        let changes = layouts.contains(&PositionLayout::Q16Changes);
        if q16 || changes {
            // The grid of the frame before if it still fits (so changes can be sent).
            let base = before.filter(|b| {
                b.grid.is_some_and(|g| g.holds(bounds)) && b.codes.len() == self.xyz.len()
            });
            let grid = base
                .and_then(|b| b.grid)
                .unwrap_or_else(|| Grid::around(bounds));
            self.codes.resize(self.xyz.len(), 0);
            by_blocks(true, &mut self.codes, 3, &self.xyz, 3, |(c, p)| {
                q16_codes(p, &grid, c)
            });
            self.grid = Some(grid);
            if let (true, Some(b)) = (changes, base) {
                self.deltas.resize(self.codes.len(), 0);
                let too_far = code_changes(&mut self.deltas, &self.codes, &b.codes);
                self.has_deltas = true;
                let q16_len = q16_len(self.codes.len());
                let changes_len = packed_len(Packing::I8, self.codes.len(), too_far);
                self.changes_fit = changes_len < q16_len;
                if b.has_deltas {
                    let cap = if self.changes_fit {
                        changes_len
                    } else {
                        q16_len
                    };
                    let residuals = (&self.deltas[..], Some(&b.deltas[..]));
                    self.residuals =
                        packed_section(&grid, &self.codes, residuals, Packing::I4, cap)
                            .map(Bytes::from);
                }
            }
            if q16 {
                let _ = self
                    .q16
                    .set(Bytes::from(q16_section(&grid, &self.codes, true)));
            }
        }
        if layouts.contains(&PositionLayout::F32) {
            let f32_le = positions_f32(&self.xyz, true);
            let _ = self.f32_le.set(Bytes::from(f32_le));
        }
    }

    /// Whether the code changes against the frame before were taken (it had codes on the same
    /// grid), whether or not a changes section was worth building.
    pub fn has_deltas(&self) -> bool {
        self.has_deltas
    }

    /// The layout whose section there is for `wanted`: for `Q16Residuals` the residuals if
    /// built, else as for `Q16Changes`: the changes if they fit, else the q16 codes.
    pub fn available(&self, wanted: PositionLayout) -> PositionLayout {
        use PositionLayout::*;
        match wanted {
            Q16Residuals if self.residuals.is_some() => Q16Residuals,
            Q16Residuals | Q16Changes if self.changes_fit => Q16Changes,
            Q16Residuals | Q16Changes => Q16,
            l => l,
        }
    }

    /// The section of [`Positions::available`]`(layout)`, encoded on first use (on this
    /// thread).
    pub fn section(&self, layout: PositionLayout) -> &Bytes {
        let changes = || {
            self.changes.get_or_init(|| {
                let g = self.grid.expect("changes come with a grid");
                let values = (&self.deltas[..], None);
                let s = packed_section(&g, &self.codes, values, Packing::I8, usize::MAX);
                Bytes::from(s.expect("no size cap"))
            })
        };
        match (self.available(layout), &self.residuals) {
            (PositionLayout::F32, _) => self
                .f32_le
                .get_or_init(|| Bytes::from(positions_f32(&self.xyz, false))),
            (PositionLayout::Q16Residuals, Some(r)) => r,
            (PositionLayout::Q16Changes, _) => changes(),
            // Q16 (residuals are available only when built).
            _ => self.q16.get_or_init(|| {
                Bytes::from(match self.grid {
                    Some(g) => q16_section(&g, &self.codes, false),
                    None => {
                        let bounds = self.bounds.unwrap_or_else(|| finite_bounds(&self.xyz));
                        let g = Grid::around(bounds);
                        let mut codes = vec![0; self.xyz.len()];
                        q16_codes(&self.xyz, &g, &mut codes);
                        q16_section(&g, &codes, false)
                    }
                })
            }),
        }
    }
}

/// The f32 positions section: x, y, z per node, LE (12 N bytes).
pub fn positions_f32(xyz: &[f32], parallel: bool) -> Vec<u8> {
    let mut out = vec![0u8; 4 * xyz.len()];
    let block = |(o, p): (&mut [u8], &[f32])| {
        for (o, x) in o.chunks_exact_mut(4).zip(p) {
            o.copy_from_slice(&x.to_le_bytes());
        }
    };
    by_blocks(parallel, &mut out, 12, xyz, 3, block);
    out
}

/// `f` on each block of BLOCK nodes: `out` has `out_per_node` items per node, `input`
/// `in_per_node`; in parallel on the calling thread's rayon pool, or in order on this thread.
fn by_blocks<A: Send, B: Sync>(
    parallel: bool,
    out: &mut [A],
    out_per_node: usize,
    input: &[B],
    in_per_node: usize,
    f: impl Fn((&mut [A], &[B])) + Send + Sync,
) {
    let (o, i) = (out_per_node * BLOCK, in_per_node * BLOCK);
    if parallel {
        out.par_chunks_mut(o).zip(input.par_chunks(i)).for_each(f);
    } else {
        out.chunks_mut(o).zip(input.chunks(i)).for_each(f);
    }
}

/// `out[k] = now[k] - before[k]` in parallel blocks; returns the number of nodes with a change
/// that does not fit an i8.
fn code_changes(out: &mut [i32], now: &[u16], before: &[u16]) -> usize {
    out.par_chunks_mut(3 * BLOCK)
        .zip(now.par_chunks(3 * BLOCK))
        .zip(before.par_chunks(3 * BLOCK))
        .map(|((o, n), b)| changes_block(o, n, b))
        .sum()
}

/// `out = now - before` of one block; the nodes with a change beyond an i8.
fn changes_block(out: &mut [i32], now: &[u16], before: &[u16]) -> usize {
    let mut too_far = 0;
    for ((o, n), b) in out
        .chunks_exact_mut(3)
        .zip(now.chunks_exact(3))
        .zip(before.chunks_exact(3))
    {
        let d = [0, 1, 2].map(|a| n[a] as i32 - b[a] as i32);
        too_far += d.iter().any(|d| d.abs() > MAX_CHANGE) as usize;
        o.copy_from_slice(&d);
    }
    too_far
}

/// Positions of one block as f32 (x, y, z per node) into `out`; their finite bounds.
fn to_f32(out: &mut [f32], positions: &[[f64; 3]]) -> Bounds {
    for (o, p) in out.chunks_exact_mut(3).zip(positions) {
        o.copy_from_slice(&[p[0] as f32, p[1] as f32, p[2] as f32]);
    }
    finite_bounds(out)
}

/// One block of a changes (I8) or residuals (I4) section: the packed values `now - minus` and
/// the nodes (from `first`) with a value that does not fit.
fn pack_block(
    now: &[i32],
    minus: Option<&[i32]>,
    packing: Packing,
    first: u32,
) -> (Vec<u8>, Vec<u32>) {
    let limit = match packing {
        Packing::I8 => MAX_CHANGE,
        Packing::I4 => MAX_RESIDUAL,
    };
    let fits = |v: &[i32]| v.iter().all(|v| v.abs() <= limit);
    // A node's three nibbles: value + 8, or 8 (a placeholder) for a node sent whole.
    let nibbles = |v: &[i32], fit: bool| match fit {
        true => [0, 1, 2].map(|a| (v[a] + 8) as u8),
        false => [8; 3],
    };
    let mut v = now.to_vec();
    if let Some(m) = minus {
        for (v, m) in v.iter_mut().zip(m) {
            *v -= m;
        }
    }
    let mut packed = vec![0u8; packing.bytes(v.len())];
    let mut whole = Vec::new();
    match packing {
        Packing::I8 => {
            let nodes = v.chunks_exact(3).zip(packed.chunks_exact_mut(3));
            for (k, (v, o)) in nodes.enumerate() {
                if fits(v) {
                    o.copy_from_slice(&[v[0] as i8 as u8, v[1] as i8 as u8, v[2] as i8 as u8]);
                } else {
                    whole.push(first + k as u32);
                }
            }
        }
        Packing::I4 => {
            // Two nodes (six nibbles) per three bytes; the last node may be alone.
            for (p, (v, o)) in v.chunks(6).zip(packed.chunks_mut(3)).enumerate() {
                let fa = fits(&v[..3]);
                if !fa {
                    whole.push(first + 2 * p as u32);
                }
                let na = nibbles(&v[..3], fa);
                o[0] = na[0] | na[1] << 4;
                if v.len() == 6 {
                    let fb = fits(&v[3..]);
                    if !fb {
                        whole.push(first + 2 * p as u32 + 1);
                    }
                    let nb = nibbles(&v[3..], fb);
                    o[1] = na[2] | nb[0] << 4;
                    o[2] = nb[1] | nb[2] << 4;
                } else {
                    o[1] = na[2];
                }
            }
        }
    }
    (packed, whole)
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
fn put_grid(out: &mut Vec<u8>, g: &Grid) {
    put_f32s(out, g.lo.iter().chain(g.q.iter()).copied());
}

/// The q16 positions section (docs/protocol.md): the grid, then the u16 LE codes per node and
/// axis, padded to 4 bytes.
fn q16_section(g: &Grid, codes: &[u16], parallel: bool) -> Vec<u8> {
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

/// How the per-code values of a q16 changes or residuals section are packed.
#[derive(Clone, Copy, PartialEq)]
enum Packing {
    /// One i8 per code, -127 ..= 127.
    I8,
    /// Four bits per code (value + 8, low nibble first), -7 ..= 7.
    I4,
}

impl Packing {
    /// Bytes for n packed values.
    fn bytes(self, n: usize) -> usize {
        match self {
            Packing::I8 => n,
            Packing::I4 => n.div_ceil(2),
        }
    }
}

/// Length of the q16 section of `codes` codes.
fn q16_len(codes: usize) -> usize {
    24 + (2 * codes).next_multiple_of(4)
}

/// Length of a changes or residuals section of `codes` codes with `whole` nodes sent whole.
fn packed_len(packing: Packing, codes: usize, whole: usize) -> usize {
    28 + packing.bytes(codes).next_multiple_of(4) + 12 * whole
}

/// A q16 changes (I8) or residuals (I4) section (docs/protocol.md): the grid, the number E of
/// nodes sent whole, the packed values `now - minus` of the codes (0 for the nodes sent whole) padded to
/// 4 bytes, then per such node (one of whose values does not fit) its index (u32) and its
/// three `codes` (u16, then a zero u16). `None` unless it is shorter than `cap` bytes.
fn packed_section(
    g: &Grid,
    codes: &[u16],
    (now, minus): (&[i32], Option<&[i32]>),
    packing: Packing,
    cap: usize,
) -> Option<Vec<u8>> {
    // Per block (an even number of nodes, so nibbles never straddle blocks): the packed values
    // and the nodes with a value that does not fit.
    let blocks: Vec<(Vec<u8>, Vec<u32>)> = (0..codes.len().div_ceil(3 * BLOCK))
        .into_par_iter()
        .map(|b| {
            let range = 3 * BLOCK * b..(3 * BLOCK * (b + 1)).min(codes.len());
            let minus = minus.map(|m| &m[range.clone()]);
            pack_block(&now[range], minus, packing, (b * BLOCK) as u32)
        })
        .collect();
    let n_whole: usize = blocks.iter().map(|b| b.1.len()).sum();
    let len = packed_len(packing, codes.len(), n_whole);
    if len >= cap {
        return None;
    }
    let padded = packing.bytes(codes.len()).next_multiple_of(4);
    let mut out = Vec::with_capacity(len);
    put_grid(&mut out, g);
    out.extend_from_slice(&(n_whole as u32).to_le_bytes());
    for (packed, _) in &blocks {
        out.extend_from_slice(packed);
    }
    out.resize(28 + padded, 0);
    for i in blocks.iter().flat_map(|b| &b.1) {
        out.extend_from_slice(&i.to_le_bytes());
        for a in 0..3 {
            out.extend_from_slice(&codes[3 * *i as usize + a].to_le_bytes());
        }
        out.extend_from_slice(&[0, 0]);
    }
    Some(out)
}

/// The u16 codes of `xyz` (starting at a node) on grid `g`, with AVX2 where the CPU has it:
/// the same operations four f64 lanes at a time, so the same codes (the q16 section 0.21
/// instead of 0.41 ms at 10^5 nodes, `bench frames`; the other passes of this module gained
/// nothing from it, the f32 copy lost).
fn q16_codes(xyz: &[f32], g: &Grid, out: &mut [u16]) {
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
fn finite_bounds(xyz: &[f32]) -> Bounds {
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

    fn filled(xyz: &[f32], layouts: &[PositionLayout], before: Option<&Positions>) -> Positions {
        let p: Vec<[f64; 3]> = xyz
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]].map(f64::from))
            .collect();
        let mut pos = Positions::default();
        pos.fill(&p, layouts, before);
        pos
    }

    fn f32_at(b: &[u8], o: usize) -> f64 {
        f32::from_le_bytes(b[o..o + 4].try_into().unwrap()) as f64
    }

    /// The codes of a q16 section.
    fn codes_of(b: &[u8], n: usize) -> Vec<u16> {
        (0..3 * n)
            .map(|i| u16::from_le_bytes([b[24 + 2 * i], b[25 + 2 * i]]))
            .collect()
    }

    #[test]
    fn q16_codes_are_within_half_a_step() {
        // Two blocks and a part block of 1001 nodes: the encoder's groups of four nodes and a
        // tail of one. Diverged nodes (non-finite) in a group and in the tail are left out of
        // the grid.
        let n = 2 * BLOCK + 1001;
        let mut xyz: Vec<f32> = (0..3 * n)
            .map(|k| ((k as f32) * 0.7369).sin() * (1.0 + (k % 3) as f32))
            .collect();
        let last = 3 * n - 1;
        xyz[1500] = f32::NAN;
        xyz[1501] = f32::INFINITY;
        xyz[last] = f32::NEG_INFINITY;
        let pos = filled(&xyz, &[PositionLayout::Q16], None);
        let b = pos.section(PositionLayout::Q16);
        assert_eq!(b.len(), 24 + (6 * n).next_multiple_of(4));
        // Encoded at the fill (in parallel blocks) or on first use (one pass): the same bytes.
        assert_eq!(b, filled(&xyz, &[], None).section(PositionLayout::Q16));
        let (lo, q) = (
            [0, 4, 8].map(|o| f32_at(b, o)),
            [12, 16, 20].map(|o| f32_at(b, o)),
        );
        let finite = |a: usize| xyz.iter().skip(a).step_by(3).filter(|x| x.is_finite());
        let min = [0, 1, 2].map(|a| finite(a).fold(f32::INFINITY, |m, &x| m.min(x)) as f64);
        let max = [0, 1, 2].map(|a| finite(a).fold(f32::NEG_INFINITY, |m, &x| m.max(x)) as f64);
        let margin = (0..3).map(|a| max[a] - min[a]).fold(0.0, f64::max) * GRID_MARGIN;
        for a in 0..3 {
            // The grid holds every finite coordinate, with a margin of GRID_MARGIN of the
            // largest extent on each side.
            assert!(
                lo[a] <= min[a] && min[a] - lo[a] <= margin + 1e-6,
                "{a}: {lo:?}"
            );
            assert!(lo[a] + 65535.0 * q[a] >= max[a]);
            assert!(65535.0 * q[a] <= max[a] - min[a] + 2.0 * margin + 1e-5);
        }
        let code = codes_of(b, n);
        for (i, &x) in xyz.iter().enumerate() {
            let a = i % 3;
            if x.is_finite() {
                let k = code[i] as f64;
                assert!((lo[a] + k * q[a] - x as f64).abs() <= 0.5 * q[a] * (1.0 + 1e-9));
            }
        }
        // NaN and -inf land on the low edge of the grid, +inf on the high one.
        assert_eq!([code[1500], code[1501], code[last]], [0, 65535, 0]);
    }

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

    #[test]
    fn q16_of_a_flat_or_odd_set_is_well_formed() {
        let b = filled(&[1.0, 2.0, 3.0], &[], None);
        let b = b.section(PositionLayout::Q16);
        assert_eq!(b.len(), 24 + 8);
        assert!(b[24..].iter().all(|&c| c == 0));
        assert_eq!(
            filled(&[], &[], None).section(PositionLayout::Q16).len(),
            24
        );
    }

    #[test]
    fn q16_changes_rebuild_the_next_codes() {
        let n = BLOCK + 3;
        let a: Vec<f32> = (0..3 * n).map(|k| ((k as f32) * 0.31).cos()).collect();
        // Small moves, and two nodes (in the first and the second block) that jump far.
        let mut b: Vec<f32> = a
            .iter()
            .enumerate()
            .map(|(k, x)| x + 1e-4 * (k % 7) as f32)
            .collect();
        let inward = |x: f32| x - 0.5 * x.signum();
        b[3 * 5] = inward(b[3 * 5]);
        b[3 * (BLOCK + 1) + 2] = inward(b[3 * (BLOCK + 1) + 2]);
        let want = [PositionLayout::Q16Changes];
        let first = filled(&a, &want, None);
        let (q16, changes) = (PositionLayout::Q16, PositionLayout::Q16Changes);
        assert_eq!(
            first.available(changes),
            q16,
            "nothing to take changes against"
        );
        let second = filled(&b, &want, Some(&first));
        assert_eq!(second.available(changes), changes);
        let full = second.section(PositionLayout::Q16);
        let c = second.section(PositionLayout::Q16Changes);
        // Same grid as the frame before.
        assert_eq!(c[..24], first.section(PositionLayout::Q16)[..24]);
        assert_eq!(c[..24], full[..24]);
        let whole = u32::from_le_bytes(c[24..28].try_into().unwrap()) as usize;
        assert_eq!(whole, 2);
        assert_eq!(c.len(), 28 + (3 * n).next_multiple_of(4) + 12 * whole);
        // Apply: the changes, then the nodes sent whole.
        let mut codes = codes_of(first.section(PositionLayout::Q16), n);
        for (i, k) in codes.iter_mut().enumerate() {
            *k = (*k as i32 + c[28 + i] as i8 as i32) as u16;
        }
        let mut o = 28 + (3 * n).next_multiple_of(4);
        let mut nodes = Vec::new();
        for _ in 0..whole {
            let i = u32::from_le_bytes(c[o..o + 4].try_into().unwrap()) as usize;
            nodes.push(i);
            for a in 0..3 {
                codes[3 * i + a] = u16::from_le_bytes([c[o + 4 + 2 * a], c[o + 5 + 2 * a]]);
            }
            assert_eq!(c[o + 10..o + 12], [0, 0]);
            o += 12;
        }
        assert_eq!(nodes, [5, BLOCK + 1]);
        assert_eq!(codes, codes_of(full, n));
        // Most nodes moving by more than 127 codes: the changes would be larger than the codes.
        let jumped: Vec<f32> = b.iter().map(|x| x * 0.9).collect();
        let fourth = filled(&jumped, &want, Some(&second));
        assert_eq!(fourth.available(changes), q16);
        assert_eq!(fourth.section(PositionLayout::Q16)[..24], full[..24]);
        // A frame that leaves the grid gets a new one, and no changes.
        let far: Vec<f32> = b.iter().map(|x| x * 3.0).collect();
        let third = filled(&far, &want, Some(&second));
        assert_eq!(third.available(changes), q16);
        assert_ne!(third.section(PositionLayout::Q16)[..24], full[..24]);
    }

    #[test]
    fn q16_residuals_rebuild_codes_moving_at_constant_speed() {
        // Three frames moving at (nearly) constant speed, by more than an i8 of codes per
        // frame: changes would send every node whole, residuals fit in 4 bits but for one node.
        let n = BLOCK + 5;
        let at = |t: f32| -> Vec<f32> {
            (0..3 * n)
                .map(|k| ((k as f32) * 0.37).sin() * 0.5 + t * 0.01 * (1.0 + (k % 3) as f32))
                .collect()
        };
        let want = [PositionLayout::Q16Changes];
        let mut c = at(2.0);
        c[3 * 7 + 1] -= 0.01; // about 400 codes off the straight line
        let f0 = filled(&at(0.0), &want, None);
        let f1 = filled(&at(1.0), &want, Some(&f0));
        let f2 = filled(&c, &want, Some(&f1));
        // Frame 1: changes taken, but every node would go whole; no residuals yet.
        let residuals = PositionLayout::Q16Residuals;
        assert!(f1.has_deltas());
        assert_eq!(f1.available(residuals), PositionLayout::Q16);
        assert_eq!(f2.available(residuals), residuals);
        let r = f2.section(PositionLayout::Q16Residuals);
        assert_eq!(r[..24], f0.section(PositionLayout::Q16)[..24], "one grid");
        let whole = u32::from_le_bytes(r[24..28].try_into().unwrap()) as usize;
        assert_eq!(whole, 1);
        let end = 28 + (3 * n).div_ceil(2).next_multiple_of(4);
        assert_eq!(r.len(), end + 12);
        // Rebuild: codes of frame 1 plus its change from frame 0 plus the residual.
        let (c0, c1) = (
            codes_of(f0.section(PositionLayout::Q16), n),
            codes_of(f1.section(PositionLayout::Q16), n),
        );
        let mut codes: Vec<u16> = (0..3 * n)
            .map(|k| {
                let nib = ((r[28 + k / 2] >> (4 * (k % 2))) & 15) as i32 - 8;
                (2 * c1[k] as i32 - c0[k] as i32 + nib) as u16
            })
            .collect();
        assert_eq!(u32::from_le_bytes(r[end..end + 4].try_into().unwrap()), 7);
        for a in 0..3 {
            codes[21 + a] = u16::from_le_bytes([r[end + 4 + 2 * a], r[end + 5 + 2 * a]]);
        }
        assert_eq!(codes, codes_of(f2.section(PositionLayout::Q16), n));
    }

    #[test]
    fn f32_section_is_the_positions_as_f32_le() {
        let p: Vec<[f64; 3]> = (0..BLOCK + 7)
            .map(|i| [i as f64, -0.1 * i as f64, 1e30])
            .collect();
        let want: Vec<u8> = p
            .iter()
            .flat_map(|x| x.iter().flat_map(|&c| (c as f32).to_le_bytes()))
            .collect();
        for layouts in [&[PositionLayout::F32][..], &[]] {
            let mut pos = Positions::default();
            pos.fill(&p, layouts, None);
            assert!(pos.section(PositionLayout::F32)[..] == want[..]);
        }
    }
}

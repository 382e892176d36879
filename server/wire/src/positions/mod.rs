//! The positions of one published frame and their wire layouts (docs/protocol.md): f32, q16
//! (16-bit codes on a grid that holds every finite coordinate), and q16 changes (the codes as
//! i8 changes against the frame before where the grid stayed the same: half the bytes again).
//!
//! The simulation thread fills the buffer and encodes the layouts its clients asked for in
//! blocks on its own rayon pool, between two time steps: the work is short and split over the
//! cores the simulation already holds, so a stream client does not preempt a time step for a
//! millisecond of encoding (a preempted thread holds up the whole step). A layout nobody had
//! asked for is encoded on first use by the client task that needs it.
//!
//! - [`q16`]: the grid and the 16-bit codes.
//! - [`packing`]: the codes as changes (i8) or residuals (4 bits) against the frames before.
//! - [`blocks`]: the passes over blocks of nodes, in parallel or in order.

mod blocks;
mod packing;
mod q16;

use crate::protocol::PositionLayout;
use blocks::{by_blocks, BLOCK};
use bytes::Bytes;
use packing::{code_changes, packed_len, packed_section, Packing};
use q16::{finite_bounds, merge, q16_codes, q16_len, q16_section, Bounds, Grid, NO_BOUNDS};
use rayon::prelude::*;
use std::sync::OnceLock;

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

/// Positions of one block as f32 (x, y, z per node) into `out`; their finite bounds.
fn to_f32(out: &mut [f32], positions: &[[f64; 3]]) -> Bounds {
    for (o, p) in out.chunks_exact_mut(3).zip(positions) {
        o.copy_from_slice(&[p[0] as f32, p[1] as f32, p[2] as f32]);
    }
    finite_bounds(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use q16::GRID_MARGIN;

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

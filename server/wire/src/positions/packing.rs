//! The q16 changes and residuals layouts: each code as its change against the frame before
//! (an i8) or as that change less the frame before's own change (4 bits), with the nodes
//! whose value does not fit sent whole.

use super::blocks::BLOCK;
use super::q16::{put_grid, Grid};
use rayon::prelude::*;

/// Largest code change sent as an i8 (-128 is not used).
const MAX_CHANGE: i32 = 127;

/// Largest residual sent in 4 bits (stored as residual + 8, so 1 ..= 15).
const MAX_RESIDUAL: i32 = 7;

/// `out[k] = now[k] - before[k]` in parallel blocks; returns the number of nodes with a change
/// that does not fit an i8.
pub(super) fn code_changes(out: &mut [i32], now: &[u16], before: &[u16]) -> usize {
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

/// How the per-code values of a q16 changes or residuals section are packed.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Packing {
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

/// Length of a changes or residuals section of `codes` codes with `whole` nodes sent whole.
pub(super) fn packed_len(packing: Packing, codes: usize, whole: usize) -> usize {
    28 + packing.bytes(codes).next_multiple_of(4) + 12 * whole
}

/// A q16 changes (I8) or residuals (I4) section (docs/protocol.md): the grid, the number E of
/// nodes sent whole, the packed values `now - minus` of the codes (0 for the nodes sent whole) padded to
/// 4 bytes, then per such node (one of whose values does not fit) its index (u32) and its
/// three `codes` (u16, then a zero u16). `None` unless it is shorter than `cap` bytes.
pub(super) fn packed_section(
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
